"""Closed-loop flights: thesis mode against the spec's figures, the thesis controller on
the real plant, the default controller, payloads, exits, the result object and the CLI."""

import json
import math

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.flight.simulate import (
    ExitStatus,
    FlightChecks,
    SimulationOptions,
    ThesisQuirks,
    simulate,
)
from copterlab.flight.trajectory import hover, smooth_square, thesis_square
from copterlab.flight.vehicle import thesis_vehicle


@pytest.fixture(scope="module")
def thesis_run():
    return simulate(thesis_vehicle(), thesis_square(), controller="thesis", mode="thesis")


def test_thesis_mode_reproduces_the_published_behaviour(thesis_run):
    # Spec (flight.md, "What appendix G actually does"): altitude error under 3 cm; an
    # independent port gives max |x| ≈ 0.63 m, |y| ≈ 0.26 m, |z| ≈ 2.8 cm. That port's
    # sampling of the two-step mean is not given; tests/flight/test_thesis_mode_port.py
    # ports the spec's listed behaviour with the sampling written out and matches the
    # kernel to 1e-9 m (0.604 / 0.213 / 0.0291 m). Here: z < 3 cm (the published claim),
    # z and x near the quoted port (10 %, 5 %), y at the port of the spec (±0.5 mm).
    r = thesis_run
    assert r.exit_status is ExitStatus.COMPLETED
    assert r.max_abs_error_m[2] < 0.03
    assert r.max_abs_error_m[2] == pytest.approx(0.028, rel=0.1)
    assert r.max_abs_error_m[0] == pytest.approx(0.63, rel=0.05)
    assert r.max_abs_error_m[1] == pytest.approx(0.213, abs=5e-4)
    # the program's negative ω_d² happen at the corners, and are counted (the signed ω_d²
    # is applied, docs/flight.md "Negative ω_d²")
    assert r.negative_speed_squared_clamps > 0


def test_negative_speed_squared_only_without_rotor_limits(thesis_run):
    # With Table 25's speed limits (quirk off) ω_d² is clipped to [ω_min², ω_max²] and can
    # never be negative: the count is exactly 0 and no recorded speed exceeds ω_max (the
    # start-up ramp ω_d·(1 − e^(−t/T_m)) keeps early speeds below ω_min, so no lower bound
    # holds); with the quirk on (thesis_run) the count is positive (test above).
    v = thesis_vehicle()
    r = simulate(v, thesis_square(), controller="thesis", mode="thesis",
                 quirks=ThesisQuirks.all().without("no_rotor_speed_limits"))
    assert r.negative_speed_squared_clamps == 0
    assert thesis_run.negative_speed_squared_clamps > 0
    # rotor "speeds" are in √N there (c_T = 1): the limits scale by √c_T (1e-9 relative)
    k = math.sqrt(v.thrust_coefficient_n_s2)
    assert r.rotor_unit == "sqrt_n"
    assert np.all(r.rotor_speed <= v.rotor_speed_max_rad_s * k * (1 + 1e-9))


def test_each_thesis_quirk_switches_on_its_own():
    q = ThesisQuirks.all()
    assert all(getattr(q, f) for f in q.__dataclass_fields__)
    assert not any(getattr(ThesisQuirks.none(), f) for f in q.__dataclass_fields__)
    assert not q.without("program_f_min").program_f_min
    with pytest.raises(CopterlabError, match="unknown thesis quirk"):
        q.without("no_such_quirk")
    # f_min = 0.1·m·g of the program vs Table 25's 1.4554 N changes nothing here (thrust
    # never drops that low) — the run is the same to rounding
    r = simulate(controller="thesis", mode="thesis", quirks=q.without("program_f_min"),
                 record=False)
    assert r.max_abs_error_m[2] < 0.03


def _thesis_without(name):
    return simulate(controller="thesis", mode="thesis",
                    quirks=ThesisQuirks.all().without(name), record=False)


def test_each_thesis_quirk_has_its_documented_effect(thesis_run):
    # Direction of each quirk's effect, from the table in docs/flight.md ("Thesis mode and
    # its quirks"); only the robust, large effects are asserted, with margins far from
    # the measured values so that rounding or a small model change cannot flip them.
    base = thesis_run.max_abs_error_m
    # finite_difference_attitude_rates off: y error 0.213 → 0.530 m (2.5×); assert > 1.8×
    r = _thesis_without("finite_difference_attitude_rates")
    assert r.exit_status is ExitStatus.COMPLETED
    assert r.max_abs_error_m[1] > 1.8 * base[1]
    # start_up_ramp_motor off (a true 90 ms lag): diverges (50 m check at 15.5 s)
    r = _thesis_without("start_up_ramp_motor")
    assert r.exit_status is ExitStatus.DIVERGED
    assert "position error" in r.exit_reason
    # no_rotor_speed_limits off (Table 25 limits): y 0.213 → 0.404 m (1.9×), x 0.604 →
    # 0.642 m; assert y > 1.5× and x larger; no negative ω_d² any more
    r = _thesis_without("no_rotor_speed_limits")
    assert r.max_abs_error_m[1] > 1.5 * base[1]
    assert r.max_abs_error_m[0] > base[0]
    assert r.negative_speed_squared_clamps == 0
    # finite_difference_reference off: y 0.213 → 0.193 m (−9 %), x 0.604 → 0.618 m;
    # assert only that y does not grow (a 9 % drop is small but its sign is stable)
    r = _thesis_without("finite_difference_reference")
    assert r.max_abs_error_m[1] < base[1]
    # yaw_fixed_at_start off: the square keeps yaw 0, so nothing changes (1e-12 m)
    r = _thesis_without("yaw_fixed_at_start")
    np.testing.assert_allclose(r.max_abs_error_m, base, rtol=0, atol=1e-12)


def test_thesis_controller_on_the_full_plant_is_reported_honestly():
    # Full nonlinear body + 90 ms rotor lag + the thesis gains on the thesis square: the
    # 2 m/s velocity step asks for θ_max = 82° and the vehicle loses control within 1 s
    # (docs/flight.md). The result must say so, with a time and a reason.
    r = simulate(thesis_vehicle(), thesis_square(), controller="thesis", mode="full")
    assert r.exit_status is ExitStatus.TILT_LIMIT_EXCEEDED
    assert r.exit_time_s < 1.0
    assert "tilt" in r.exit_reason
    assert r.time_s[-1] == pytest.approx(r.exit_time_s)
    # a slower motor (T_m = 0.12 s, inside the Monte-Carlo range) loses it on the smooth
    # square too: the thesis loop has almost no phase margin left for the lag
    slow = thesis_vehicle().replace(motor_time_constant_s=0.12)
    r = simulate(thesis_vehicle(), smooth_square(), controller="thesis", plant_vehicle=slow,
                 record=False)
    assert r.exit_status is not ExitStatus.COMPLETED


@pytest.fixture(scope="module")
def default_smooth():
    return simulate(thesis_vehicle(), smooth_square(), controller="default", mode="full")


def test_default_controller_flies_the_smooth_square(default_smooth):
    # Done criterion: T_m = 0.09 s, max horizontal error ≤ 0.3 m, altitude ≤ 5 cm.
    r = default_smooth
    assert r.exit_status is ExitStatus.COMPLETED
    assert r.max_horizontal_error_m <= 0.3
    assert r.max_abs_error_m[2] <= 0.05
    assert r.max_tilt_rad < math.radians(35.0) + 1e-6  # the controller's tilt limit


def test_default_controller_with_unknown_payload():
    # Done criterion: 1 kg the controller is not told about; errors ≤ 0.5 m horizontal and
    # ≤ 0.1 m altitude after the first 3 s. The mass estimate converges to 2.342 kg (1 %).
    r = simulate(thesis_vehicle(), smooth_square(), payload_kg=1.0)
    assert r.exit_status is ExitStatus.COMPLETED
    assert r.max_horizontal_error_after_settle_m <= 0.5
    assert r.max_abs_error_after_settle_m[2] <= 0.1
    assert r.mass_estimate_kg[-1] == pytest.approx(2.342, rel=0.01)


def test_hover_holds_position_exactly():
    # Started in equilibrium at hover speed, nothing should move (1e-9 m).
    r = simulate(thesis_vehicle(), hover((0.0, 0.0, -10.0), 0.0, 5.0))
    assert r.exit_status is ExitStatus.COMPLETED
    assert np.max(r.max_abs_error_m) < 1e-9


def test_crash_into_ground_is_detected():
    # A controller with no position feedback and no mass adaptation commands the nominal
    # weight while the vehicle carries 5 kg more: it sinks at g·(1 − 1.342/6.342) =
    # 7.73 m/s² and reaches the default ground 10 m below the start after √(2·10/7.73) =
    # 1.61 s (allow 0.1 s for the attitude transient and the 10 ms position loop).
    from copterlab.flight.controllers import DefaultGains

    blind = DefaultGains(kp_pos=(0, 0, 0), kd_pos=(0, 0, 0), ki_pos=(0, 0, 0),
                         mass_estimator_time_constant_s=0.0)
    r = simulate(thesis_vehicle(), hover((0.0, 0.0, -10.0), 0.0, 5.0), gains=blind,
                 payload_kg=5.0)
    assert r.exit_status is ExitStatus.CRASHED_GROUND
    assert r.exit_time_s == pytest.approx(math.sqrt(20.0 / (9.81 * (1 - 1.342 / 6.342))),
                                          abs=0.1)
    assert "ground" in r.exit_reason


def test_result_dataframe_and_dict(default_smooth):
    r = default_smooth
    df = r.to_dataframe()
    assert len(df) == len(r.time_s)
    for col in ("time_s", "x_m", "x_ref_m", "roll_rad", "roll_cmd_rad", "rotor1_rad_s"):
        assert col in df.columns
    d = r.to_dict()
    for key in ("exit_status", "exit_time_s", "max_abs_error_m", "rms_error_m",
                "max_tilt_rad", "sim_time_s", "steps"):
        assert key in d
    assert set(d["max_abs_error_m"]) == {"x", "y", "z"}
    assert d["steps"] == 20000  # 20 s at 1 kHz
    assert np.all(np.isfinite(df.to_numpy(dtype=float)))


def test_bad_arguments():
    with pytest.raises(CopterlabError, match="mode"):
        simulate(mode="fast")
    O, K = SimulationOptions, FlightChecks
    for kw, name in ((dict(options=O(attitude_rate_hz=0.0)), "attitude_rate_hz"),
                     (dict(options=O(position_rate_hz=-100.0)), "position_rate_hz"),
                     (dict(options=O(plant_rate_hz=float("nan"))), "plant_rate_hz"),
                     (dict(options=O(plant_rate_hz=float("inf"))), "plant_rate_hz"),
                     (dict(duration_s=float("inf")), "duration_s"),
                     (dict(duration_s=0.0), "duration_s"),
                     (dict(duration_s=1e-4), "duration_s"),
                     (dict(checks=K(divergence_distance_m=float("nan"))),
                      "divergence_distance_m"),
                     (dict(checks=K(divergence_distance_m=0.0)), "divergence_distance_m"),
                     (dict(checks=K(divergence_rate_rad_s=float("nan"))),
                      "divergence_rate_rad_s"),
                     (dict(checks=K(settle_time_s=float("nan"))), "settle_time_s"),
                     (dict(checks=K(settle_time_s=-1.0)), "settle_time_s"),
                     (dict(options=O(initial_rotor_speed_rad_s=float("nan"))),
                      "initial_rotor_speed_rad_s"),
                     (dict(options=O(initial_rotor_speed_rad_s=-1.0)),
                      "initial_rotor_speed_rad_s"),
                     (dict(checks=K(tilt_exit_rad=float("nan"))), "tilt_exit_rad"),
                     (dict(checks=K(ground_z_m=float("nan"))), "ground_z_m")):
        with pytest.raises(CopterlabError, match=name):
            simulate(record=False, **kw)
    # 0 is meaningful for the settle time and the initial rotor speed; +inf switches a
    # divergence check off explicitly
    r = simulate(trajectory=hover((0.0, 0.0, -10.0), 0.0, 0.1),
                 checks=K(settle_time_s=0.0, divergence_distance_m=float("inf")), record=False)
    assert r.exit_status is ExitStatus.COMPLETED
    # the two-step mean integrates a whole position step: attitude updates in between
    # would be thrown away, so a faster attitude loop is refused
    with pytest.raises(CopterlabError, match="mean_of_two_step_integration"):
        simulate(controller="thesis", mode="thesis", options=O(attitude_rate_hz=500.0))
    # quirks of the thesis controller's code are off for the default controller in thesis
    # mode, and refused if asked for
    from copterlab.flight.simulate import THESIS_CONTROLLER_ONLY_QUIRKS, build_setup

    assert {"yaw_fixed_at_start", "per_scalar_saturation"} <= set(THESIS_CONTROLLER_ONLY_QUIRKS)
    setup = build_setup(thesis_vehicle(), thesis_square(), controller="default",
                        mode="thesis")
    assert setup.mode == "thesis"
    for q in ("yaw_fixed_at_start", "per_scalar_saturation"):
        quirks = ThesisQuirks.all().without(
            *(x for x in THESIS_CONTROLLER_ONLY_QUIRKS if x != q))
        with pytest.raises(CopterlabError, match="thesis controller only"):
            simulate(controller="default", mode="thesis", quirks=quirks, record=False)
    with pytest.raises(CopterlabError, match="divide the plant rate"):
        simulate(options=O(attitude_rate_hz=300.0))
    with pytest.raises(CopterlabError, match="payload"):
        simulate(payload_kg=-1.0)


def test_plots_are_written(tmp_path, default_smooth):
    paths = default_smooth.plot(tmp_path)
    assert len(paths) == 3
    assert all(p.stat().st_size > 1000 for p in paths)


def test_cli_fly_json(tmp_path):
    from typer.testing import CliRunner

    from copterlab.cli import app

    out = tmp_path / "fly.json"
    res = CliRunner().invoke(app, ["fly", "--scenario", "smooth-square", "--mode", "full",
                                   "--controller", "default", "--json", str(out)])
    assert res.exit_code == 0, res.output
    d = json.loads(out.read_text())
    assert d["exit_status"] == "completed"
    assert set(d["max_abs_error_m"]) == {"x", "y", "z"}
    assert set(d["rms_error_m"]) == {"x", "y", "z"}
    for key in ("exit_time_s", "max_tilt_rad", "sim_time_s", "steps"):
        assert key in d
    res = CliRunner().invoke(app, ["fly", "--payload-kg", "-2"])
    assert res.exit_code == 2
    assert "payload" in res.output


@pytest.mark.parametrize("n,layout", [(6, "x"), (4, "+")])
def test_default_controller_flies_other_layouts(n, layout):
    # Hexacopter (pseudo-inverse mixer, priority allocation over 6 rotors) and the +
    # quadrotor, same total thrust limits as Table 25 (ω limits scaled by √(4/n)), with an
    # unknown 0.5 kg: the Done criterion's bounds (≤ 0.3 m, ≤ 5 cm after 3 s) hold.
    v = thesis_vehicle()
    k = math.sqrt(4 / n)
    vv = v.replace(n_rotors=n, layout=layout, spin=None,
                   rotor_speed_max_rad_s=v.rotor_speed_max_rad_s * k,
                   rotor_speed_min_rad_s=v.rotor_speed_min_rad_s * k)
    r = simulate(vv, smooth_square(), payload_kg=0.5, record=False)
    assert r.exit_status is ExitStatus.COMPLETED
    assert r.max_horizontal_error_m <= 0.3
    assert r.max_abs_error_after_settle_m[2] <= 0.05
