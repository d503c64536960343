"""Uncertainty bands of the design model's metrics (issue 10, item 5).

A build's metrics are as good as the propeller coefficients and the catalog values they
come from. :func:`build_band` propagates both through the same evaluation code
(:meth:`~copterlab.design.evaluate.PowertrainParameters.from_tables` and
:func:`~copterlab.design.evaluate.evaluate_arrays`) by sampling: N perturbed copies of the
build (default 256, seeded, so the band is reproducible), each metric's 10th and 90th
percentile over them is its band.

What is perturbed, per sample (docs/design-model.md, "Uncertainty bands"):

- the propeller coefficients of a model (``formula``, ``refit``, ``fitted``): C_T and C_M
  are multiplied by exp(r_T), exp(r_M), with (r_T, r_M) bivariate normal with the mean,
  standard deviations and correlation of that model's leave-one-propeller-out log-ratios
  ln(measured/model) on the UIUC static tests
  (:data:`copterlab.measured.propeller_fit.UIUC_LOPO_ERRORS`); a measured table is taken
  as exact (no model error);
- catalog tolerances (:class:`CatalogTolerances`, assumed, uniform within ± the
  tolerance): motor K_V ±5 %, motor winding resistance R_m ±10 %, battery capacity ±5 %
  (the battery's maximum current C·K_b follows the capacity).

:func:`pessimistic_factors` gives the "pessimistic corner" of ``design --robust``: C_T at
the 10th percentile of its validated error and C_M at the 90th.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from copterlab.design.evaluate import (
    METRIC_NAMES,
    PowertrainParameters,
    check_rotors,
    component_rows,
    evaluate_arrays,
    propeller_coefficients,
)
from copterlab.design.options import DesignOptions
from copterlab.errors import CopterlabError
from copterlab.measured.measured_propeller import PackedCoefficients

BAND_PROBABILITIES = (0.10, 0.90)
"""Lower and upper probability of a band (p10-p90) [-]."""

DEFAULT_SAMPLES = 256
"""Perturbed evaluations per band."""

DEFAULT_SEED = 10
"""Seed of the band's random numbers (a band is reproducible)."""


@dataclass(frozen=True)
class CatalogTolerances:
    """Assumed tolerances of catalog values (relative, uniform within ±).

    Attributes
    ----------
    kv_fraction : float
        Motor speed constant K_V [-] (±5 %).
    motor_resistance_fraction : float
        Motor winding resistance R_m [-] (±10 %).
    capacity_fraction : float
        Battery capacity C_b [-] (±5 %).
    """

    kv_fraction: float = 0.05
    motor_resistance_fraction: float = 0.10
    capacity_fraction: float = 0.05

    def __post_init__(self):
        for name in ("kv_fraction", "motor_resistance_fraction", "capacity_fraction"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value)
                    and 0.0 <= value < 1.0):
                raise CopterlabError(f"tolerance {name} must be in [0, 1), got {value!r}")


NO_TOLERANCES = CatalogTolerances(0.0, 0.0, 0.0)
"""Exact catalog values (only the propeller model's error)."""


def coefficient_error_of(source: str):
    """The validated error distribution of a coefficient source, or None for a measured
    table (taken as exact) and a calibration."""
    from copterlab.measured.propeller_fit import UIUC_LOPO_ERRORS

    return UIUC_LOPO_ERRORS.get(str(source))


def pessimistic_factors(source: str, probability: float = BAND_PROBABILITIES[0]
                        ) -> tuple[float, float]:
    """Factors (on C_T, on C_M) of the pessimistic corner of a model's validated error:
    C_T at its ``probability`` quantile (p10), C_M at its 1 − ``probability`` quantile
    (p90). (1, 1) for a source without a model error (a measured table)."""
    err = coefficient_error_of(source)
    if err is None:
        return 1.0, 1.0
    return err.quantile_factors(probability)[0], err.quantile_factors(1.0 - probability)[1]


def _scaled_coefficients(packed: PackedCoefficients, thrust_factor, torque_factor
                         ) -> PackedCoefficients:
    """One packed row per sample: the single row of ``packed`` scaled by each factor."""
    n = np.size(thrust_factor)
    tile = (n, 1)
    return PackedCoefficients(
        np.arange(1, n + 1, dtype=np.int64), np.repeat(packed.count, n),
        np.tile(packed.speed_rad_s, tile),
        np.tile(packed.thrust_coeff, tile) * np.asarray(thrust_factor)[:, None],
        np.tile(packed.torque_coeff, tile) * np.asarray(torque_factor)[:, None],
        np.repeat(packed.source, n))


@dataclass(frozen=True, eq=False)
class BuildBand:
    """The sampled metrics of one build and their bands.

    Attributes
    ----------
    samples : dict of str to ndarray, shape (N,)
        Every metric of :data:`~copterlab.design.evaluate.METRIC_NAMES` per sample.
    feasible : ndarray of bool, shape (N,)
        Feasibility of each sample.
    source : str
        Coefficient source of the propeller (``fitted``, ``formula``, ``measured`` ...).
    probabilities : tuple of float
        The band's probabilities (p10, p90).
    """

    samples: dict
    feasible: np.ndarray
    source: str
    probabilities: tuple = BAND_PROBABILITIES

    def band(self) -> dict[str, tuple[float, float]]:
        """``{metric: (low, high)}``, the percentiles of each metric over the samples."""
        q = [100.0 * p for p in self.probabilities]
        return {name: tuple(float(v) for v in np.percentile(values, q))
                for name, values in self.samples.items()}

    @property
    def feasible_fraction(self) -> float:
        """Fraction of the samples that pass every check [-]."""
        return float(np.mean(self.feasible))


def build_band(catalog, battery: int, esc: int, motor: int, propeller: int, rotors: int,
               options: DesignOptions | None = None, samples: int = DEFAULT_SAMPLES,
               seed: int = DEFAULT_SEED, tolerances: CatalogTolerances | None = None,
               model_error: bool = True) -> BuildBand:
    """Sample perturbed evaluations of one build (module docstring).

    Parameters
    ----------
    catalog : Catalog
    battery, esc, motor, propeller, rotors : int
        The build.
    options : DesignOptions, optional
        Default ``DesignOptions()``.
    samples : int
        N ≥ 2.
    seed : int
        Seed of ``numpy.random.default_rng``.
    tolerances : CatalogTolerances, optional
        Default :class:`CatalogTolerances` (K_V ±5 %, R_m ±10 %, capacity ±5 %).
    model_error : bool
        Perturb the propeller coefficients by the model's validated error (default True).

    Returns
    -------
    BuildBand
    """
    options = options if options is not None else DesignOptions()
    tol = tolerances if tolerances is not None else CatalogTolerances()
    if isinstance(samples, bool) or int(samples) != samples or samples < 2:
        raise CopterlabError(f"a band needs at least 2 samples, got {samples!r}")
    n_samples = int(samples)
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((2, n_samples))
    u = rng.uniform(-1.0, 1.0, (3, n_samples))
    packed = propeller_coefficients(catalog, options, [int(propeller)])
    source = str(packed.source[0])
    err = coefficient_error_of(source) if model_error else None
    if err is None:
        ct_factor = np.ones(n_samples)
        cm_factor = np.ones(n_samples)
    else:
        rho = err.correlation
        ct_factor = np.exp(err.thrust_log_mean + err.thrust_log_sd * z[0])
        cm_factor = np.exp(err.torque_log_mean + err.torque_log_sd
                           * (rho * z[0] + np.sqrt(1.0 - rho * rho) * z[1]))
    shape = (n_samples,)
    prop = {k: np.broadcast_to(v, shape).astype(float)
            for k, v in component_rows(catalog, "propeller", [int(propeller)]).items()}
    prop["id"] = np.arange(1, n_samples + 1, dtype=np.int64)
    mot = {k: np.broadcast_to(v, shape).astype(float)
           for k, v in component_rows(catalog, "motor", [int(motor)]).items()}
    mot["kv_rpm_per_v"] = mot["kv_rpm_per_v"] * (1.0 + tol.kv_fraction * u[0])
    mot["resistance_ohm"] = mot["resistance_ohm"] * (1.0 + tol.motor_resistance_fraction * u[1])
    bat = {k: np.broadcast_to(v, shape).astype(float)
           for k, v in component_rows(catalog, "battery", [int(battery)]).items()}
    bat["capacity_mah"] = bat["capacity_mah"] * (1.0 + tol.capacity_fraction * u[2])
    esc_rows = component_rows(catalog, "esc", [int(esc)])
    params = PowertrainParameters.from_tables(
        prop, mot, esc_rows, bat, check_rotors(rotors), options,
        coefficients=_scaled_coefficients(packed, ct_factor, cm_factor))
    arrays = evaluate_arrays(params, options)
    metrics = arrays.metrics()
    return BuildBand({name: np.asarray(np.broadcast_to(metrics[name], shape), float)
                      for name in METRIC_NAMES}, np.asarray(arrays.feasible), source)
