"""Parameter store (validation, callbacks, order) and the ENU/FLU → NED/FRD conversions.

References: controller gains of the thesis, Table 26 (spec/flight.md), exact; MAVLink
MAV_PARAM_TYPE numbering (common.xml); frame conversions checked against closed-form
rotations (tolerance 1e-12).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.onboard.params import (
    DEFAULT_PARAMETERS,
    ParameterError,
    ParameterSpec,
    ParameterStore,
    ParamType,
    default_parameter_store,
)
from copterlab.onboard.telemetry import attitude_ned, body_rates_frd, enu_to_ned

TABLE_26 = {  # thesis Table 26
    "POS_XY_P": 16.0, "POS_XY_D": 8.0, "POS_XY_I": 0.01,
    "POS_Z_P": 64.0, "POS_Z_D": 160.0, "POS_Z_I": 0.4,
    "ATT_RLL_P": 0.273, "ATT_RLL_D": 0.0607, "ATT_PIT_P": 0.435, "ATT_PIT_D": 0.0967,
    "ATT_YAW_P": 0.405, "ATT_YAW_D": 0.0900,
}


def test_link_params_defaults_are_table_26():
    p = default_parameter_store()
    for name, value in TABLE_26.items():
        assert p.get(name) == value, name
    assert p.get("TKOFF_ALT") == 10.0  # thesis flight altitude z = 10 m (Table 27)


def test_link_params_names_unique_short_and_order_stable():
    p = default_parameter_store()
    names = [s.name for s in DEFAULT_PARAMETERS]
    assert list(p) == names and len(set(names)) == len(names) == len(p)
    assert all(1 <= len(n) <= 16 for n in names)
    for i, n in enumerate(names):
        assert p.index_of(n) == i and p.name_at(i) == n
    p.set("POS_Z_P", 50.0)
    assert list(p) == names  # a write never reorders
    for s in DEFAULT_PARAMETERS:
        assert s.description and s.min_value <= s.default <= s.max_value


def test_link_params_mav_param_type_numbers():
    # MAV_PARAM_TYPE in MAVLink common.xml
    assert (ParamType.UINT8, ParamType.INT8, ParamType.UINT16, ParamType.INT16,
            ParamType.UINT32, ParamType.INT32, ParamType.REAL32) == (1, 2, 3, 4, 5, 6, 9)


@pytest.mark.parametrize(
    ("name", "value", "why"),
    [
        ("POS_Z_P", 1000.5, "outside"),
        ("POS_Z_P", -1.0, "outside"),
        ("POS_Z_P", math.nan, "finite"),
        ("POS_Z_P", math.inf, "finite"),
        ("POS_Z_P", "12", "number"),
        ("POS_Z_P", True, "number"),
        ("POS_Z_P", None, "number"),
        ("FS_GCS_ACT", 1.5, "integer"),
        ("FS_GCS_ACT", 3, "outside"),
        ("ESC_IDLE_US", 999, "outside"),
        ("NO_SUCH", 1.0, "unknown"),
    ],
)
def test_link_params_rejected_writes_leave_store_unchanged(name, value, why):
    p = default_parameter_store()
    before = p.as_dict()
    with pytest.raises(ParameterError, match=why) as e:
        p.set(name, value)
    assert isinstance(e.value, CopterlabError)
    assert p.as_dict() == before
    r = p.try_set(name, value)
    assert not r.accepted and why in r.reason
    if name in p:
        assert r.value == before[name]  # what PARAM_VALUE echoes


def test_link_params_accepted_writes_and_normalisation():
    p = default_parameter_store()
    assert p.set("FS_GCS_ACT", 1.0) == 1 and isinstance(p.get("FS_GCS_ACT"), int)
    assert p.set("POS_Z_P", 1000) == 1000.0  # range end inclusive
    # A range end that went through float32 (1000 is exact; 0.005 is not) is accepted.
    f32 = float(np.float32(0.005))
    assert p.set("FS_IMU_TIMEOUT", f32) == pytest.approx(0.005, rel=1e-7)
    assert p.try_set("ATT_YAW_D", np.float32(0.1)).accepted
    p.reset()
    assert p.as_dict() == default_parameter_store().as_dict()


def test_link_params_change_callbacks_and_veto():
    p = default_parameter_store()
    calls = []
    p.subscribe(lambda n, old, new: calls.append((n, old, new)))
    p.set("POS_XY_P", 12.0)
    p.set("POS_XY_P", 12.0)  # unchanged: no call
    assert calls == [("POS_XY_P", 16.0, 12.0)]

    def veto(name, old, new):
        if name == "POS_XY_D" and new > 10.0:
            raise ParameterError(name, "vetoed by controller")

    p.subscribe(veto)
    r = p.try_set("POS_XY_D", 20.0)
    assert not r.accepted and r.reason == "vetoed by controller" and r.value == 8.0
    assert p.get("POS_XY_D") == 8.0


@pytest.mark.parametrize(
    ("kwargs", "why"),
    [
        (dict(name="A_NAME_OF_17_CHAR"), "1-16"),
        (dict(name="lower"), "1-16"),
        (dict(default=5.0, max_value=1.0), "default"),
        (dict(param_type=ParamType.UINT8, default=1.5), "integral"),
        (dict(param_type=ParamType.UINT8, max_value=300), "outside UINT8"),
        (dict(min_value=math.nan), "finite"),
    ],
)
def test_link_params_bad_spec_is_a_clear_error(kwargs, why):
    base = dict(name="GOOD", param_type=ParamType.REAL32, default=1.0, min_value=0.0,
                max_value=2.0, description="d", unit="m")
    base.update(kwargs)
    with pytest.raises(ParameterError, match=why):
        ParameterSpec(**base)


def test_link_params_duplicate_name_rejected():
    s = ParameterSpec("DUP", ParamType.REAL32, 0.0, 0.0, 1.0, "d")
    with pytest.raises(ParameterError, match="defined twice"):
        ParameterStore([s, s])


# --- frames ---------------------------------------------------------------------------------
def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_link_frames_vectors():
    # ENU (x east, y north, z up) -> NED: north = y, east = x, down = -z
    assert enu_to_ned((1.0, 2.0, 3.0)) == (2.0, 1.0, -3.0)
    # FLU -> FRD: (p, -q, -r)
    assert body_rates_frd((0.1, 0.2, 0.3)) == (0.1, -0.2, -0.3)


@pytest.mark.parametrize("psi_deg", [0.0, 30.0, 90.0, 180.0, -120.0])
def test_link_frames_yaw_is_heading_from_north(psi_deg):
    roll, pitch, yaw = attitude_ned(_rz(math.radians(psi_deg)))
    expected = math.remainder(math.radians(90.0 - psi_deg), 2 * math.pi)
    assert math.remainder(yaw - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert roll == pytest.approx(0.0, abs=1e-12) and pitch == pytest.approx(0.0, abs=1e-12)


def test_link_frames_roll_same_sign_pitch_opposite_sign():
    # Positive copterlab roll (about forward x, z-up) lowers the right side: NED roll +.
    roll, pitch, _ = attitude_ned(_rx(0.2))
    assert roll == pytest.approx(0.2, abs=1e-12) and pitch == pytest.approx(0.0, abs=1e-12)
    # Positive copterlab pitch (about the left y axis) lowers the nose: NED pitch -.
    roll, pitch, _ = attitude_ned(_ry(0.3))
    assert pitch == pytest.approx(-0.3, abs=1e-12) and roll == pytest.approx(0.0, abs=1e-12)


def test_link_frames_roundtrip_general_attitude():
    # R_eb = Rz(psi) Rx(phi) Ry(theta) (ZXY, spec/flight.md); the NED angles rebuild
    # T R_eb T_b exactly as Rz(yaw) Ry(pitch) Rx(roll) (aerospace ZYX).
    R_eb = _rz(0.5) @ _rx(0.2) @ _ry(-0.4)
    roll, pitch, yaw = attitude_ned(R_eb)
    T = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    Tb = np.diag([1, -1, -1])
    np.testing.assert_allclose(_rz(yaw) @ _ry(pitch) @ _rx(roll), T @ R_eb @ Tb, atol=1e-12)
