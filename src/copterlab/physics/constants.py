"""Physical constants and the thesis's model constants (Tables 1-2, section 3)."""

from dataclasses import dataclass

GRAVITY = 9.81
"""Gravitational acceleration used by the thesis [m/s²]."""

AIR_DENSITY_0C = 1.293
"""Air density at 0 °C and sea level, ρ0 of eq 3.2 [kg/m³]."""

SEA_LEVEL_AIR_DENSITY = 1.225
"""ISA sea-level air density (15 °C, 101325 Pa), the default of a thrust stand [kg/m³]."""


@dataclass(frozen=True)
class PropellerConstants:
    """Blade-element constants of the propeller model (thesis Table 2, eqs 3.3, 3.4, 3.5).

    Attributes
    ----------
    aspect_ratio : float
        Blade aspect ratio A [-].
    downwash_correction : float
        ε, correction of the geometric pitch angle [-].
    chord_ratio : float
        λ, mean chord correction [-].
    span_fraction : float
        ξ, effective radius fraction [-].
    oswald_efficiency : float
        e, Oswald efficiency of the blade [-].
    zero_lift_drag : float
        C_fd, zero-lift drag coefficient of the blade [-].
    zero_lift_angle_rad : float
        α0, zero-lift angle of attack [rad].
    lift_slope : float
        K0, lift-curve slope of the blade section [1/rad].
    """

    aspect_ratio: float = 5.0
    downwash_correction: float = 0.85
    chord_ratio: float = 0.75
    span_fraction: float = 0.55
    oswald_efficiency: float = 0.83
    zero_lift_drag: float = 0.015
    zero_lift_angle_rad: float = 0.0
    lift_slope: float = 6.11


@dataclass(frozen=True)
class FittedPropellerConstants:
    """Constants of the empirical static propeller model (``physics.propeller``,
    :func:`~copterlab.physics.propeller.fitted_thrust_coefficient`).

    ln C = c0 + c1·x + c2·x² + c3·ln(B/B_ref) + c4·ln(D/D_ref) for C_T (``thrust_*``) and
    C_M (``torque_*``), with x = ln(H/D); H/D and D are first clamped to the fitted range.
    The defaults are the fit to the 235 plausible propellers of the UIUC static set
    (volumes 1-3), :data:`copterlab.measured.propeller_fit.UIUC_FITTED_CONSTANTS`.

    Attributes
    ----------
    thrust_log_coeff, torque_log_coeff : float
        c0, ln C at H/D = 1, B = B_ref, D = D_ref [-].
    thrust_pitch_ratio_exponent, torque_pitch_ratio_exponent : float
        c1, slope in ln(H/D) [-].
    thrust_pitch_ratio_curvature, torque_pitch_ratio_curvature : float
        c2, curvature in ln(H/D) [-].
    thrust_blade_exponent, torque_blade_exponent : float
        c3, exponent of the blade count [-].
    thrust_diameter_exponent, torque_diameter_exponent : float
        c4, exponent of the diameter (the size, a Reynolds-number proxy) [-].
    reference_blades : float
        B_ref [-].
    reference_diameter_m : float
        D_ref [m] (10 in).
    pitch_ratio_min, pitch_ratio_max : float
        Range of H/D of the fitted propellers; H/D outside it is clamped [-].
    diameter_min_m, diameter_max_m : float
        Range of D of the fitted propellers; D outside it is clamped (in the size term
        only) [m].
    thrust_speed_exponent, torque_speed_exponent : float
        a_T, a_M of the speed (Reynolds) trend C(ω) = C0·(n·D²/X0)^a, n = ω/2π: the
        within-propeller slopes d ln C / d ln(n·D²) [-]; 0: a speed-independent model.
        c0...c4 give C0, the coefficient at n·D² = X0.
    reference_nd2_m2_s : float
        X0, the n·D² at which c0...c4 give the coefficients (the tests' median) [m²/s].
    nd2_min_m2_s, nd2_max_m2_s : float
        Range of n·D² of the fitted test points; n·D² outside it is clamped in the trend
        (the coefficients stay at their end values, never extrapolated) [m²/s].
    """

    thrust_log_coeff: float = -2.1083716
    thrust_pitch_ratio_exponent: float = 0.11841504
    thrust_pitch_ratio_curvature: float = -0.41732533
    thrust_blade_exponent: float = 0.62546795
    thrust_diameter_exponent: float = -0.27291289
    torque_log_coeff: float = -4.1960564
    torque_pitch_ratio_exponent: float = 1.5754383
    torque_pitch_ratio_curvature: float = 0.36868057
    torque_blade_exponent: float = 0.76060702
    torque_diameter_exponent: float = -0.21926623
    reference_blades: float = 2.0
    reference_diameter_m: float = 0.254
    pitch_ratio_min: float = 0.27272727
    pitch_ratio_max: float = 1.2857143
    diameter_min_m: float = 0.057
    diameter_max_m: float = 0.4826
    thrust_speed_exponent: float = 0.10201076
    torque_speed_exponent: float = -0.0533933
    reference_nd2_m2_s: float = 3.6638206
    nd2_min_m2_s: float = 0.19780424
    nd2_max_m2_s: float = 19.077058


PROPELLER_SERIES: dict[str, str] = {
    "aeronaut-cam-folding": "Aeronaut CAM Carbon folding (UIUC ancf)",
    "aeronaut-cam": "Aeronaut CAM, fixed blades (UIUC ance)",
    "apc-sport": "APC Sport, the glow-engine line; APC names without suffix (UIUC apcsp)",
    "apc-e": "APC Thin Electric, suffix E (UIUC apce)",
    "apc-sf": "APC Slow Flyer, suffix SF (UIUC apcsf)",
    "apc-cf": "APC carbon-fibre (composite) propellers, suffix C (UIUC apccf)",
    "apc-ff": "APC free-flight propellers (UIUC apcff)",
    "apc-29ff": "APC free-flight propellers, UIUC code apc29ff",
    "gws-dd": "GWS Direct Drive (UIUC gwsdd)",
    "gws-sf": "GWS Slow Flyer (UIUC gwssf)",
    "graupner-sn": "Graupner Super Nylon (UIUC grsn)",
    "graupner-cam": "Graupner CAM Prop (UIUC grcp)",
    "graupner-cam-slim": "Graupner CAM Slim Prop (UIUC grcsp)",
    "ma": "Master Airscrew, UIUC code ma",
    "ma-gf": "Master Airscrew G/F, glass-filled nylon (UIUC magf)",
    "ma-e": "Master Airscrew Electric (UIUC mae)",
    "ma-s": "Master Airscrew, UIUC code mas",
    "kyosho": "Kyosho (UIUC kyosho)",
    "kavan-fk": "Kavan FK folding (UIUC kavfk)",
    "zinger": "Zinger (UIUC zin)",
    "uiuc-da4002": "UIUC research propellers with the DA4002 airfoil (UIUC da4002)",
    "uiuc-da4022": "UIUC research propellers with the DA4022 airfoil (UIUC da4022)",
    "uiuc-da4052": "UIUC research propellers with the DA4052 airfoil (UIUC da4052)",
    "uiuc-nr640": "UIUC research propellers with the NR640 airfoil (UIUC nr640)",
    "uiuc-pl": "UIUC code pl (maker not given in the file)",
    "uiuc-mi": "UIUC code mi (maker not given in the file)",
    "uiuc-mit": "UIUC code mit (maker not given in the file)",
    "uiuc-ef": "UIUC code ef (maker not given in the file)",
    "uiuc-kpf": "UIUC code kpf (maker not given in the file)",
    "uiuc-rusp": "UIUC code rusp (maker not given in the file)",
    "uiuc-union": "UIUC code union (maker not given in the file)",
    "uiuc-vp": "UIUC code vp (maker not given in the file)",
}
"""The vocabulary of a propeller's ``series`` (catalog column, docs/catalog.md): series
name -> readable description. Names whose maker or line the UIUC file does not state are
``uiuc-<code>``. Any other text in the column is accepted and treated as unknown (the pooled
model)."""

UIUC_FAMILY_SERIES: dict[str, str] = {
    "ancf": "aeronaut-cam-folding", "ance": "aeronaut-cam", "apcsp": "apc-sport",
    "apce": "apc-e", "apcsf": "apc-sf", "apccf": "apc-cf", "apcff": "apc-ff",
    "apc29ff": "apc-29ff", "gwsdd": "gws-dd", "gwssf": "gws-sf", "grsn": "graupner-sn",
    "grcp": "graupner-cam", "grcsp": "graupner-cam-slim", "ma": "ma", "magf": "ma-gf",
    "mae": "ma-e", "mas": "ma-s", "kyosho": "kyosho", "kavfk": "kavan-fk", "zin": "zinger",
    "da4002": "uiuc-da4002", "da4022": "uiuc-da4022", "da4052": "uiuc-da4052",
    "nr640": "uiuc-nr640", "pl": "uiuc-pl", "mi": "uiuc-mi", "mit": "uiuc-mit",
    "ef": "uiuc-ef", "kpf": "uiuc-kpf", "rusp": "uiuc-rusp", "union": "uiuc-union",
    "vp": "uiuc-vp",
}
"""UIUC ``Family`` code -> propeller series (:data:`PROPELLER_SERIES`), the mapping the
series offsets are fitted with. A family not in it has no series (pooled)."""

MIN_SERIES_PROPELLERS = 2
"""Fewest propellers of a series in the fitted data for it to get an offset; a series with
fewer (one) gets none and is predicted by the pooled model. The same rule holds inside
leave-one-out: a held-out propeller gets an offset only when 2 others of its series remain.
Of the minimums tried (2, 3, 4) 2 gave the lowest LOPO error (docs/measured-data.md)."""


@dataclass(frozen=True)
class PropellerSeriesOffsets:
    """Per-series log offsets of the fitted static model (docs/measured-data.md).

    A propeller of series s has ln C_T = pooled + ``thrust_log_offset[s]`` and likewise
    C_M; a series not listed (too few fitted propellers, unknown, empty) has offset 0, the
    pooled model. The defaults are the fit to the UIUC static set,
    :data:`copterlab.measured.propeller_fit.UIUC_SERIES_OFFSETS`.

    Attributes
    ----------
    series : tuple of str
        Series with an offset.
    thrust_log_offset, torque_log_offset : tuple of float
        Mean of ln(measured/pooled model) of C_T and C_M over the series' propellers [-].
    propellers : tuple of int
        Propellers of each series the offset was fitted on.
    """

    series: tuple[str, ...] = (
        "aeronaut-cam", "aeronaut-cam-folding", "apc-29ff", "apc-cf", "apc-e", "apc-ff", "apc-sf",
        "apc-sport", "graupner-cam", "graupner-cam-slim", "graupner-sn", "gws-dd", "gws-sf",
        "kavan-fk", "kyosho", "ma", "ma-e", "ma-gf", "ma-s", "uiuc-da4002", "uiuc-da4022",
        "uiuc-da4052", "uiuc-mi", "uiuc-mit", "uiuc-nr640", "uiuc-pl", "zinger",
    )
    thrust_log_offset: tuple[float, ...] = (
        -0.066211484, -0.01410355, -0.028065236, -0.088401648, -0.047770857, 0.0011904796,
        0.25998481, -0.059963004, -0.1583549, 0.075842019, 0.11764328, 0.019068096, 0.24762266,
        -0.0028847958, -0.028687782, -0.090509631, 0.079648816, -0.047644706, -0.12580134,
        0.12063567, 0.28984626, -0.054555481, -0.19738526, 0.28542358, -0.27991119, 0.21928153,
        -0.25217748,
    )
    torque_log_offset: tuple[float, ...] = (
        -0.13501776, -0.085617429, 0.066474512, -0.048214652, -0.0076004254, 0.058268618,
        0.27371259, 0.034291, -0.13187144, 0.12746685, 0.052298439, -0.10130051, 0.22611309,
        -0.0053834331, 0.0052669928, -0.17171617, 0.20662251, -0.089724541, -0.065800634,
        0.21869233, 0.26690187, -0.055344443, -0.40440461, 0.15174898, -0.25530879, 0.33708947,
        -0.060236119,
    )
    propellers: tuple[int, ...] = (
        2, 36, 2, 3, 17, 2, 11, 32, 7, 4, 10, 14, 8, 4, 5, 9, 3, 10, 8, 8, 6, 11, 3, 2, 8, 3, 2,
    )

    def log_offsets(self, series):
        """Offsets (ln C_T, ln C_M) of one series or an array of them (0 for unknown).

        Parameters
        ----------
        series : str, None or array-like of them
            Series names; None, NaN and "" mean none.

        Returns
        -------
        thrust, torque : float or ndarray
        """
        index = self._index
        if series is None or isinstance(series, str):  # one propeller: no arrays
            k = index.get(series, -1) if isinstance(series, str) else -1
            return ((float(self.thrust_log_offset[k]), float(self.torque_log_offset[k]))
                    if k >= 0 else (0.0, 0.0))
        import numpy as np  # here, not at import: the CLI's --help reads these constants

        t = np.array((0.0,) + tuple(self.thrust_log_offset))
        m = np.array((0.0,) + tuple(self.torque_log_offset))
        arr = np.asarray(series, dtype=object)
        k = np.array([index.get(v, -1) + 1 if isinstance(v, str) else 0
                      for v in arr.ravel()], dtype=np.int64).reshape(arr.shape)
        return t[k][()], m[k][()]

    def __post_init__(self):
        n = len(self.series)
        if not (len(self.thrust_log_offset) == len(self.torque_log_offset)
                == len(self.propellers) == n) or len(set(self.series)) != n:
            raise ValueError("series offsets: series (unique), thrust_log_offset, "
                             "torque_log_offset and propellers must have one entry each")
        object.__setattr__(self, "_index", {s: i for i, s in enumerate(self.series)})

    def as_dict(self) -> dict:
        """{series: {"thrust_log_offset", "torque_log_offset", "propellers"}}."""
        return {s: {"thrust_log_offset": t, "torque_log_offset": m, "propellers": n}
                for s, t, m, n in zip(self.series, self.thrust_log_offset,
                                      self.torque_log_offset, self.propellers, strict=True)}


@dataclass(frozen=True)
class AirframeConstants:
    """Geometry and material of the thesis's sized airframe (eqs 3.6, 3.7, 3.8, 3.9, 3.10, 3.11).

    Attributes
    ----------
    arm_factor : float
        Arm length is ``arm_factor · D / sin(π/n)`` [-] (eq 3.6; 0.6 leaves 20 % tip clearance).
    arm_width_ratio : float
        Arm width l as a fraction of the propeller diameter [-] (l = D/8).
    arm_thickness_m : float
        Arm plate thickness d [m].
    material_density_kg_m3 : float
        Frame material density ρ_af [kg/m³] (carbon composite).
    mass_factor : float
        Allowance for fasteners, wiring and mounts applied to frame and component masses [-].
    """

    arm_factor: float = 0.6
    arm_width_ratio: float = 0.125
    arm_thickness_m: float = 0.010
    material_density_kg_m3: float = 1800.0
    mass_factor: float = 1.25


@dataclass(frozen=True)
class BodyDragConstants:
    """Body drag fit of eq 3.32: C_D(θ) = C_D1·(1 − sin³θ) + C_D2·(1 − cos³θ).

    Attributes
    ----------
    level : float
        C_D1, drag coefficient of the level body [-].
    tilted : float
        C_D2, drag coefficient added as the body tilts [-].
    """

    level: float = 3.0
    tilted: float = 1.5
