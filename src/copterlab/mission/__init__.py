"""From design to delivery: the chosen build becomes a vehicle and flies a delivery mission
with its battery drained by the propulsion model of the design (docs/mission.md).

Modules: :mod:`~copterlab.mission.vehicle_from_build` (mass, inertia, c_T, c_M, limits),
:mod:`~copterlab.mission.energy` (motor/ESC/battery chain in the loop),
:mod:`~copterlab.mission.plan` (mission phases → trajectory and events),
:mod:`~copterlab.mission.simulate` (the njit mission loop and its verdict),
:mod:`~copterlab.mission.radius` (largest delivery radius, static estimate),
:mod:`~copterlab.mission.flight_adapter` (the only place that touches flight internals).
"""
