"""Declared layouts of the design search: check slots, metric columns, objectives, options.

Each layout is one declared list here; everything else derives from it: the names the
results use (``CHECK_NAMES``, ``METRIC_NAMES``, ``OBJECTIVES``, the metric units), the
``IntEnum`` the numba kernels index with (an ``IntEnum`` member is a compile-time integer
constant in numba), and the array sizes. No bare slot or column number appears elsewhere.

To add a feasibility check or a metric, see docs/contributing.md: one entry here and one
line in one kernel function (:func:`copterlab.design._kernels._set_check_values` or
:func:`copterlab.design._kernels._set_metrics`), which one-build evaluation runs too.
"""

from __future__ import annotations

from enum import IntEnum

CHECKS = (
    # name (a count slot of the search, in canonical order: a rejected set is counted
    # under the first failing one), where it is decided
    ("esc_motor_current_margin", "pair"),  # I_eMAX ≥ margin·I_mMAX per (ESC, motor)
    ("battery_esc_voltage", "pair"),  # copterlab.design.compatibility
    ("battery_motor_cells", "pair"),
    ("propeller_motor_size", "pair"),  # per (motor, propeller)
    ("hover_speed", "set"),  # eq 3.43 in hover: ω_h ≤ ω_max
    ("hover_esc_current", "set"),  # eq 3.44 in hover: I_e ≤ I_eMAX
    ("hover_battery_current", "set"),  # eq 3.45 in hover: I_b ≤ I_bMAX
    ("full_throttle_speed", "set"),  # eq 3.43 at σ = 1
    ("full_throttle_esc_current", "set"),  # eq 3.44 at σ = 1
    ("full_throttle_battery_current", "set"),  # eq 3.45 at σ = 1
    ("cannot_hover", "survivor"),  # n·T_max ≤ m·g (default mode only)
    ("distance_speed", "survivor"),  # eq 3.43 at θ_Z
    ("distance_esc_current", "survivor"),  # eq 3.44 at θ_Z
    ("distance_battery_current", "survivor"),  # eq 3.45 at θ_Z
)
"""Feasibility checks (name, stage): "pair" checks reject whole blocks (or a motor's
propellers) before any physics, "set" checks run branch-free over the propellers of a
(battery, ESC, motor) (decided by ``_kernels._set_check_values``, one line per check, in
this order), "survivor" checks run on the sets that passed the "set" checks."""

METRICS = (
    # name, unit (SI except the named units)
    ("hover_endurance_min", "min"),
    ("hover_speed_rpm", "rpm"),
    ("hover_torque_nm", "N·m"),
    ("hover_current_a", "A"),
    ("hover_throttle", "-"),
    ("full_throttle_speed_rpm", "rpm"),
    ("full_throttle_current_a", "A"),
    ("efficiency", "-"),
    ("max_thrust_per_rotor_n", "N"),
    ("payload_kg", "kg"),
    ("max_pitch_rad", "rad"),
    ("max_speed_m_s", "m/s"),
    ("max_distance_m", "m"),
    ("max_distance_pitch_rad", "rad"),
    ("mass_kg", "kg"),
    ("cost_usd", "USD"),
)
"""Metrics of a set: the columns of a result row, in order (name, unit)."""

OBJECTIVE_DEFINITIONS = (
    # objective, metric, divided by cost, sign: value = sign·metric[/cost], larger is better
    ("max_hover_endurance", "hover_endurance_min", False, 1.0),
    ("min_cost", "cost_usd", False, -1.0),
    ("max_endurance_per_cost", "hover_endurance_min", True, 1.0),
    ("max_efficiency", "efficiency", False, 1.0),
    ("max_efficiency_per_cost", "efficiency", True, 1.0),
    ("max_thrust", "max_thrust_per_rotor_n", False, 1.0),
    ("max_payload", "payload_kg", False, 1.0),
    ("max_payload_per_cost", "payload_kg", True, 1.0),
    ("max_pitch", "max_pitch_rad", False, 1.0),
    ("max_speed", "max_speed_m_s", False, 1.0),
    ("max_distance", "max_distance_m", False, 1.0),
    ("max_distance_per_cost", "max_distance_m", True, 1.0),
    ("min_mass", "mass_kg", False, -1.0),
)
"""The 13 objectives of the spec (the picks), in the kernel's order."""

OPTIONS = ("rho", "g", "bmcf", "i_other", "step", "mass_factor", "cd_level", "cd_tilted")
"""The kernel's option vector: air density [kg/m³], gravity [m/s²], minimum charge fraction
[-], other current [A], pitch grid step [rad], mass factor [-], drag constants [-]."""

OPERATORS = (">=", "<=", ">", "<")
"""Requirement operators (``payload_kg>=1``), as the kernel codes them."""

THETA_SEARCHES = ("fast", "scan")
"""Flight-distance angle searches: exact bisection, reference linear scan."""

CRITERION_TERMS = ("hover_endurance_min", "cost_usd", "efficiency", "payload_kg",
                   "max_speed_m_s", "max_distance_m")
"""The metrics of the six terms of P (eq 3.46), in the order of its weights; the cost term
is min_cost/cost."""

ROW_OUTPUTS = ("none", "metrics", "criterion")
"""What the search kernel writes per admissible set: nothing (only counted), its metric
row (every metric, row-major), or the six P-term metrics only (column-major, one column
per term of ``CRITERION_TERMS``: when nothing but P needs the rows, docs/search.md)."""


def _enum(name: str, names) -> type[IntEnum]:
    return IntEnum(name, [(str(n).upper(), q) for q, n in enumerate(names)])


Check = _enum("Check", (c for c, _ in CHECKS))
Metric = _enum("Metric", (m for m, _ in METRICS))
Objective = _enum("Objective", (o[0] for o in OBJECTIVE_DEFINITIONS))
Opt = _enum("Opt", OPTIONS)
Op = IntEnum("Op", [("GE", 0), ("LE", 1), ("GT", 2), ("LT", 3)])
Theta = _enum("Theta", THETA_SEARCHES)
RowOutput = _enum("RowOutput", ROW_OUTPUTS)

CHECK_NAMES = tuple(c for c, _ in CHECKS)
METRIC_NAMES = tuple(m for m, _ in METRICS)
METRIC_UNITS = dict(METRICS)
OBJECTIVES = tuple(o[0] for o in OBJECTIVE_DEFINITIONS)
N_CHECKS = len(CHECKS)
N_METRICS = len(METRICS)
N_OBJECTIVES = len(OBJECTIVE_DEFINITIONS)
N_OPT = len(OPTIONS)
N_CRITERION = len(CRITERION_TERMS)
CRITERION_COLUMNS = tuple(int(Metric[name.upper()]) for name in CRITERION_TERMS)
"""Metric column of each P term."""
SET_CHECK_NAMES = tuple(c for c, stage in CHECKS if stage == "set")
"""The "set" checks, in the order of ``_kernels._set_check_values``."""
SET_CHECK_SLOTS = tuple(int(Check[c.upper()]) for c in SET_CHECK_NAMES)
"""Their count slots."""
FEASIBLE = N_CHECKS
"""Count slot of the feasible sets (after the check slots): counts have N_CHECKS + 1."""
PASSED = N_CHECKS
"""Code of a set that passed the "set" checks (a check slot otherwise)."""
