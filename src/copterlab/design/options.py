"""Options of the design model shared by one-build evaluation and the search.

The exact semantics are fixed in ``docs/design-model.md``; one-build evaluation
(:mod:`copterlab.design.evaluate`) and the search (:mod:`copterlab.design.search`) both read
these options, so that they compute the same numbers.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields

from copterlab.design._layout import THETA_SEARCHES
from copterlab.errors import CopterlabError
from copterlab.numbers import check_range
from copterlab.physics.atmosphere import air_density, air_pressure, check_atmosphere
from copterlab.physics.constants import (
    GRAVITY,
    AirframeConstants,
    BodyDragConstants,
    PropellerConstants,
)
from copterlab.physics.motor import THESIS_TORQUE_CONSTANT_FACTOR

MODES = ("thesis", "default")
"""Feasibility semantics: ``"thesis"`` keeps sets that cannot hover (zero payload, pitch,
speed and distance) as the thesis program did; ``"default"`` rejects them."""

MASS_MODELS = ("program", "eq3.19")
"""Total-mass models: ``"program"`` m = m_af + 1.25·(m_b + n·(m_p + m_m + m_e)) as the
thesis program computed it; ``"eq3.19"`` m = m_af + m_b + 1.25·n·(m_p + m_m + m_e) as the
equation prints it."""


def _is_number(value) -> bool:
    """A finite real number (not a bool)."""
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(value))


def _positive_finite(name: str, value: float) -> None:
    if not (_is_number(value) and value > 0):
        raise CopterlabError(f"design option {name} must be a finite number > 0, got {value!r}")


MIN_PITCH_STEP_RAD = 1e-4
"""Smallest pitch step of the flight-distance grid [rad]: θ_max < π/2 then needs at most
~16,000 evaluations per set (a tiny step would make the search loop without bound)."""

_RULES: dict[str, tuple[str, float, float]] = {
    # field: (rule text, lower bound, upper bound); "> a" excludes a, ">= a" includes it
    # propeller (eqs 3.3, 3.4, 3.5): every factor of C_T and C_M positive, so they are > 0
    "aspect_ratio": ("> 0", 0.0, math.inf),
    "downwash_correction": ("> 0", 0.0, math.inf),
    "chord_ratio": ("> 0", 0.0, math.inf),
    "span_fraction": ("in (0, 1]", 0.0, 1.0),
    "oswald_efficiency": ("> 0", 0.0, math.inf),
    "zero_lift_drag": (">= 0", 0.0, math.inf),
    "zero_lift_angle_rad": ("in (-π/2, π/2)", -math.pi / 2, math.pi / 2),
    "lift_slope": ("> 0", 0.0, math.inf),
    # airframe (eqs 3.6, 3.7, 3.8, 3.9, 3.10, 3.11, 3.19): positive sizes and mass
    "arm_factor": ("> 0", 0.0, math.inf),
    "arm_width_ratio": ("> 0", 0.0, math.inf),
    "arm_thickness_m": ("> 0", 0.0, math.inf),
    "material_density_kg_m3": ("> 0", 0.0, math.inf),
    "mass_factor": ("> 0", 0.0, math.inf),
    # body drag (eq 3.32): C_D(θ) > 0 needs C_D1 > 0 (θ = 0), C_D2 >= 0
    "level": ("> 0", 0.0, math.inf),
    "tilted": (">= 0", 0.0, math.inf),
}
"""Sign rule of every model constant (docs/design-model.md, "Options"). The propeller
angle α0 may make C_T ≤ 0 for a flat propeller; that is caught per propeller when the
coefficients are computed."""


def _within(rule: str, value: float, low: float, high: float) -> bool:
    if rule.startswith(">="):
        return value >= low
    if rule.startswith(">"):
        return value > low
    if rule.startswith("in ("):
        upper_ok = value <= high if rule.endswith("]") else value < high
        return value > low and upper_ok
    raise AssertionError(rule)


def _check_constants(name: str, constants) -> None:
    for f in fields(constants):
        value = getattr(constants, f.name)
        if not _is_number(value):
            raise CopterlabError(
                f"design option {name}.{f.name} must be a finite number, got {value!r}")
        rule, low, high = _RULES[f.name]
        if not _within(rule, value, low, high):
            raise CopterlabError(
                f"design option {name}.{f.name} must be {rule}, got {value!r}")


FRAMES = ("formula", "generated")
"""Airframe models (``DesignOptions.frame``): eqs 3.6, 3.7, 3.8, 3.9, or
:mod:`copterlab.airframe`."""

PROPELLER_COEFFICIENT_SOURCES = ("formula", "fitted", "measured", "auto")
"""Sources of the propeller coefficients (``DesignOptions.propeller_coefficients``)."""

PROPELLER_FALLBACKS = ("formula", "fitted")
"""Constant models of ``propeller_coefficients == "auto"`` for a propeller without a
measured table (``DesignOptions.propeller_fallback``)."""


@dataclass(frozen=True)
class DesignOptions:
    """Options of the propulsion design model (thesis chapter 3); validated on creation.

    Attributes
    ----------
    mode : str
        ``"default"`` (default) or ``"thesis"``. Thesis mode is exactly what the thesis
        program computed: a set that cannot hover at full throttle (n·T_max < m·g) stays
        feasible with zero payload, pitch, speed and distance. Default mode additionally
        rejects such a set (check ``cannot_hover``).
    mass_model : str
        ``"program"`` (default): m = m_af + 1.25·(m_b + n·(m_p + m_m + m_e));
        ``"eq3.19"``: m = m_af + m_b + 1.25·n·(m_p + m_m + m_e) [kg].
    altitude_m : float
        Design altitude h [m] (Table 1: 200 m).
    temperature_c : float
        Design air temperature T_t [°C] (Table 1: 40 °C).
    min_charge_fraction : float
        BMCF, the fraction of the capacity never used, C_min = BMCF·C_b, in [0, 1) [-].
    other_current_a : float
        I_other, current of avionics and losses, ≥ 0 [A].
    gravity_m_s2 : float
        g [m/s²] (the thesis's 9.81).
    pitch_step_rad : float
        Step of the pitch grid of the flight-distance search [rad] (0.01; at least
        :data:`MIN_PITCH_STEP_RAD` = 1e-4).
    esc_current_margin : float
        Required ratio of ESC to motor maximum current, I_eMAX ≥ margin·I_mMAX [-] (1.2).
    propeller_constants : PropellerConstants
        Blade-element constants of eqs 3.3, 3.4, 3.5 (Table 2). Each constant of the three
        constant sets must obey its sign rule (:data:`_RULES`, docs/design-model.md).
        :func:`propeller_constants_for` gives the thesis's and the UIUC refit's.
    propeller_coefficients : str or None
        Where C_T and C_M come from (:data:`PROPELLER_COEFFICIENT_SOURCES`): ``"formula"``
        eqs 3.3, 3.4 with ``propeller_constants`` for every propeller; ``"fitted"`` the
        empirical static model fitted to the UIUC tests
        (``physics.propeller.fitted_thrust_coefficient``); ``"measured"`` the catalog's
        measured C_T(ω), C_M(ω) table of every propeller (an error for a propeller without
        one); ``"auto"`` the measured table where the catalog has one, else
        ``propeller_fallback``. None (default): the mode's default, ``"formula"`` in thesis
        mode and ``"auto"`` in default mode (stored resolved).
    propeller_fallback : str or None
        Model of ``"auto"`` for a propeller without a table (:data:`PROPELLER_FALLBACKS`):
        ``"formula"`` (with ``propeller_constants``) or ``"fitted"``. None (default): the
        mode's default, ``"formula"`` in thesis mode and ``"fitted"`` in default mode
        (stored resolved), except that ``propeller_constants`` other than Table 2's (e.g.
        the refit's) make it ``"formula"``, so that the constants given are used. So
        ``DesignOptions()`` uses measured tables where the catalog has them and the fitted
        model elsewhere, and ``DesignOptions.thesis()`` is the thesis formula everywhere.
    propeller_coefficient_factors : tuple of two floats
        Factors (on C_T, on C_M) applied to every propeller whose coefficients come from a
        model (formula, refit, fitted), not to measured tables [-]; (1, 1) by default.
        ``copterlab design --robust`` sets the pessimistic corner of the model's validated
        error (:func:`copterlab.design.uncertainty.pessimistic_factors`).
    airframe_constants : AirframeConstants
        Airframe geometry and the 1.25 mass factor (eqs 3.6, 3.7, 3.8, 3.9, 3.19).
    drag_constants : BodyDragConstants
        Body drag fit C_D1, C_D2 (eq 3.32).
    frame : str
        Where the airframe mass m_af comes from (:data:`FRAMES`): ``"formula"`` (default)
        eqs 3.6, 3.7, 3.8, 3.9; ``"generated"`` the parametric frame of :mod:`copterlab.airframe`
        (sized from D and n, needs the ``frame`` extra; not in thesis mode).
    """

    mode: str = "default"
    mass_model: str = "program"
    altitude_m: float = 200.0
    temperature_c: float = 40.0
    min_charge_fraction: float = 0.20
    other_current_a: float = 1.0
    gravity_m_s2: float = GRAVITY
    pitch_step_rad: float = 0.01
    esc_current_margin: float = 1.2
    propeller_constants: PropellerConstants = field(default_factory=PropellerConstants)
    propeller_coefficients: str | None = None
    propeller_fallback: str | None = None
    propeller_coefficient_factors: tuple = (1.0, 1.0)
    airframe_constants: AirframeConstants = field(default_factory=AirframeConstants)
    drag_constants: BodyDragConstants = field(default_factory=BodyDragConstants)
    frame: str = "formula"

    def __post_init__(self) -> None:
        if self.frame not in FRAMES:
            raise CopterlabError(f"design option frame must be one of {', '.join(FRAMES)}, "
                                 f"got {self.frame!r}")
        if self.frame == "generated" and self.mode == "thesis":
            raise CopterlabError("design option frame 'generated' needs the default mode: "
                                 "thesis mode keeps the airframe of eqs 3.6, 3.7, 3.8, "
                                 "3.9, 3.10, 3.11")
        if self.mode not in MODES:
            raise CopterlabError(
                f"design option mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.mass_model not in MASS_MODELS:
            raise CopterlabError(
                f"design option mass_model must be one of {', '.join(MASS_MODELS)}, "
                f"got {self.mass_model!r}")
        for name in ("altitude_m", "temperature_c"):
            value = getattr(self, name)
            if not _is_number(value):
                raise CopterlabError(f"design option {name} must be a finite number, "
                                     f"got {value!r}")
        try:
            check_atmosphere(self.altitude_m, self.temperature_c)
        except ValueError as e:
            raise CopterlabError(
                f"design options altitude_m={self.altitude_m} m, temperature_c="
                f"{self.temperature_c} °C: {e}") from None
        # plausible ranges (docs/design-model.md): eq 3.1 is a troposphere model
        check_range(self.altitude_m, "design option altitude_m", -500.0, 11_000.0, "m")
        check_range(self.temperature_c, "design option temperature_c", -90.0, 60.0, "°C")
        bmcf = self.min_charge_fraction
        if not (_is_number(bmcf) and 0.0 <= bmcf < 1.0):
            raise CopterlabError(
                f"design option min_charge_fraction (BMCF) must be in [0, 1), got {bmcf!r}")
        current = self.other_current_a
        if not (_is_number(current) and current >= 0):
            raise CopterlabError(
                f"design option other_current_a (I_other) must be a finite number >= 0 A, "
                f"got {current!r}")
        check_range(current, "design option other_current_a (I_other)", 0.0, 1e3, "A")
        _positive_finite("gravity_m_s2", self.gravity_m_s2)
        _positive_finite("pitch_step_rad", self.pitch_step_rad)
        if self.pitch_step_rad < MIN_PITCH_STEP_RAD:
            raise CopterlabError(
                f"design option pitch_step_rad must be >= {MIN_PITCH_STEP_RAD:g} rad, got "
                f"{self.pitch_step_rad!r}")
        _positive_finite("esc_current_margin", self.esc_current_margin)
        if not isinstance(self.propeller_constants, PropellerConstants):
            raise CopterlabError("design option propeller_constants must be PropellerConstants")
        # mode-dependent defaults, stored resolved (frozen: set through object.__setattr__)
        if self.propeller_coefficients is None:
            object.__setattr__(self, "propeller_coefficients",
                               "formula" if self.mode == "thesis" else "auto")
        if self.propeller_fallback is None:  # constants given: the formula uses them
            object.__setattr__(self, "propeller_fallback",
                               "formula" if self.mode == "thesis"
                               or self.propeller_constants != PropellerConstants() else "fitted")
        if self.propeller_coefficients not in PROPELLER_COEFFICIENT_SOURCES:
            raise CopterlabError(
                f"design option propeller_coefficients must be one of "
                f"{', '.join(PROPELLER_COEFFICIENT_SOURCES)}, got {self.propeller_coefficients!r}")
        if self.propeller_fallback not in PROPELLER_FALLBACKS:
            raise CopterlabError(
                f"design option propeller_fallback must be one of "
                f"{', '.join(PROPELLER_FALLBACKS)}, got {self.propeller_fallback!r}")
        factors = self.propeller_coefficient_factors
        if not (isinstance(factors, tuple) and len(factors) == 2
                and all(_is_number(f) and f > 0 for f in factors)):
            raise CopterlabError(
                f"design option propeller_coefficient_factors must be two finite numbers "
                f"> 0 (on C_T, on C_M), got {factors!r}")
        if not isinstance(self.airframe_constants, AirframeConstants):
            raise CopterlabError("design option airframe_constants must be AirframeConstants")
        if not isinstance(self.drag_constants, BodyDragConstants):
            raise CopterlabError("design option drag_constants must be BodyDragConstants")
        _check_constants("propeller_constants", self.propeller_constants)
        _check_constants("airframe_constants", self.airframe_constants)
        _check_constants("drag_constants", self.drag_constants)

    @property
    def thesis_mode(self) -> bool:
        """True in thesis mode (sets that cannot hover stay feasible)."""
        return self.mode == "thesis"

    @property
    def torque_constant_factor(self) -> float:
        """K_T/K_E in SI: the thesis's rounded 9.55 in thesis mode, exactly 1 otherwise."""
        return THESIS_TORQUE_CONSTANT_FACTOR if self.thesis_mode else 1.0

    @property
    def battery_in_factor(self) -> bool:
        """Whether the 1.25 mass factor applies to the battery (``mass_model == "program"``)."""
        return self.mass_model == "program"

    @property
    def air_density_kg_m3(self) -> float:
        """ρ at the design altitude and temperature, eq 3.2 [kg/m³]."""
        return float(air_density(self.altitude_m, self.temperature_c))

    @property
    def air_pressure_pa(self) -> float:
        """P_a at the design altitude and temperature, eq 3.1 [Pa] (public, for reports;
        the model itself needs only the density)."""
        return float(air_pressure(self.altitude_m, self.temperature_c))

    @classmethod
    def thesis(cls, **overrides) -> DesignOptions:
        """Options of the thesis program (``mode="thesis"``), with optional overrides."""
        return cls(mode="thesis", **overrides)


CONSTANT_PROPELLER_MODELS = ("formula", "refit", "fitted")
"""Propeller models with speed-independent coefficients, selectable by name: the thesis
formula with Table 2's constants, the same formula with the constants refitted to the UIUC
static tests, or the empirical static model fitted to them (docs/measured-data.md)."""

PROPELLER_MODELS = ("formula", "refit", "fitted", "measured", "auto")
"""Every propeller model of ``--propeller-model``: the three constant ones, ``measured`` (the
catalog's measured C_T(ω), C_M(ω) table of every propeller; an error for one without) and
``auto`` (the measured table where the catalog has one, else the fallback model)."""


def propeller_constants_for(model: str) -> PropellerConstants:
    """The formula constants of a named constant model (:data:`CONSTANT_PROPELLER_MODELS`).

    ``"formula"``: Table 2 (the thesis); ``"refit"``:
    :data:`copterlab.measured.propeller_fit.UIUC_REFIT_CONSTANTS`; ``"fitted"`` does not use
    the formula: Table 2 (unused).
    """
    if model in ("formula", "fitted"):
        return PropellerConstants()
    if model == "refit":
        from copterlab.measured.propeller_fit import UIUC_REFIT_CONSTANTS

        return UIUC_REFIT_CONSTANTS
    raise CopterlabError(
        f"propeller model must be one of {', '.join(CONSTANT_PROPELLER_MODELS)}, got {model!r}")


def propeller_model_options(model: str | None, fallback: str | None = None) -> dict:
    """The :class:`DesignOptions` fields of a named propeller model (the CLI's
    ``--propeller-model`` and ``--fallback``).

    Parameters
    ----------
    model : {"formula", "refit", "fitted", "measured", "auto"} or None
        ``formula``/``refit``: the formula's constants for every propeller; ``fitted``: the
        fitted static model for every propeller; ``measured``: every propeller's measured
        table; ``auto``: the measured table where there is one, else the fallback. None:
        the mode's default (no fields; :class:`DesignOptions` resolves them: ``auto`` with
        fallback ``fitted`` in default mode, ``formula`` in thesis mode).
    fallback : {"formula", "refit", "fitted"} or None
        Model of ``auto`` for propellers without a table (None: the mode's default,
        ``fitted`` in default mode, ``formula`` in thesis mode, so that thesis mode on a
        catalog without measured data gives exactly the thesis's numbers). Only ``auto``
        takes one.

    Returns
    -------
    dict
        Some of ``propeller_coefficients``, ``propeller_fallback`` and
        ``propeller_constants``.
    """
    if model is not None and model not in PROPELLER_MODELS:
        raise CopterlabError(
            f"propeller model must be one of {', '.join(PROPELLER_MODELS)}, got {model!r}")
    if fallback is not None and model not in ("auto", None):
        raise CopterlabError(f"a fallback propeller model applies to the propeller model "
                             f"auto only, not {model!r}")
    if fallback is not None and fallback not in CONSTANT_PROPELLER_MODELS:
        raise CopterlabError(f"fallback propeller model must be one of "
                             f"{', '.join(CONSTANT_PROPELLER_MODELS)}, got {fallback!r}")
    if model is None and fallback is None:
        return {}
    if model == "fitted":
        return {"propeller_coefficients": "fitted",
                "propeller_constants": propeller_constants_for("formula")}
    if model in CONSTANT_PROPELLER_MODELS:
        return {"propeller_coefficients": "formula",
                "propeller_constants": propeller_constants_for(model)}
    out = {"propeller_coefficients": model or "auto"}
    if fallback is not None:
        out["propeller_fallback"] = "fitted" if fallback == "fitted" else "formula"
        out["propeller_constants"] = propeller_constants_for(fallback)
    return out


SEARCH_CHUNK_SETS = 1 << 21
"""Sets per kernel call of the design search (progress and interrupt granularity)."""
SEARCH_CRITERION_BUFFER_ROWS = 1 << 22
"""Admissible rows the design search keeps per rotor count for P in one pass."""


@dataclass(frozen=True)
class SearchExecution:
    """How :func:`copterlab.design.search.search` runs, not what it finds: every value gives
    the same results (docs/search.md), only the speed, memory and progress reports differ.

    Attributes
    ----------
    progress : callable(done_sets, total_sets) or None
        Called after every chunk; may raise ``KeyboardInterrupt`` to stop the search.
    chunk_sets : int
        Approximate sets per kernel call (progress and interrupt granularity).
    theta_search : "fast" or "scan"
        Flight-distance angle search: exact bisection (default) or the reference linear scan.
    criterion_buffer_rows : int
        Admissible rows kept per rotor count to compute P in one pass; above it, a second
        pass.
    threads : int
        1 (default) or 2: evaluate the next chunk on a second thread while the current one
        runs (a bonus over the single-threaded design target).
    """

    progress: object = None
    chunk_sets: int = SEARCH_CHUNK_SETS
    theta_search: str = "fast"
    criterion_buffer_rows: int = SEARCH_CRITERION_BUFFER_ROWS
    threads: int = 1

    def __post_init__(self) -> None:
        if self.threads not in (1, 2):
            raise CopterlabError(f"threads must be 1 or 2, got {self.threads!r}")
        if self.theta_search not in THETA_SEARCHES:
            raise CopterlabError(f"theta_search must be 'fast' or 'scan', got "
                                 f"{self.theta_search!r}")
        if self.progress is not None and not callable(self.progress):
            raise CopterlabError(f"progress must be callable, got {self.progress!r}")
