"""numpy scalars are numbers wherever the API takes numbers (issue 11, item 17): they used
to be refused ("mass_kg must be a finite number > 0, got np.float32(1.3)")."""

import numpy as np
import pytest

from copterlab.errors import CopterlabError
from copterlab.flight.vehicle import thesis_vehicle
from copterlab.mission.plan import MissionSpec


def test_vehicle_takes_numpy_scalars():
    v = thesis_vehicle()
    w = v.replace(mass_kg=np.float32(1.3), n_rotors=np.int64(4),
                  arm_length_m=np.float64(v.arm_length_m))
    assert w.mass_kg == float(np.float32(1.3)) and type(w.mass_kg) is float
    assert w.n_rotors == 4 and type(w.n_rotors) is int
    assert w.arm_length_m == v.arm_length_m
    with pytest.raises(CopterlabError, match="mass_kg must be a finite number"):
        v.replace(mass_kg=np.float64("nan"))
    with pytest.raises(CopterlabError, match="mass_kg must be a finite number"):
        v.replace(mass_kg=True)


def test_mission_spec_takes_numpy_scalars():
    a = MissionSpec(distance_m=np.float32(500.0), payload_kg=np.float64(0.5),
                    bearing_deg=np.int32(10))
    b = MissionSpec(distance_m=500.0, payload_kg=0.5, bearing_deg=10.0)
    assert a == b
    assert type(a.distance_m) is float


@pytest.mark.parametrize("kwargs, message", [
    ({"wind_e": (0.0, 1e308, 0.0)}, "wind_e is beyond the plausible range"),
    ({"distance_m": 1e300}, "distance_m is beyond the plausible range"),
])
def test_mission_spec_refuses_finite_but_huge(kwargs, message):
    with pytest.raises(CopterlabError, match=message):
        MissionSpec(**kwargs)


def test_parameter_index_takes_numpy_integers():
    from copterlab.onboard.params import default_parameter_store

    store = default_parameter_store()
    assert store.name_at(np.int64(0)) == store.name_at(0)
