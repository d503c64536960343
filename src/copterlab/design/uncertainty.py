"""Uncertainty bands of the design model's metrics (issue 10, item 5).

A build's metrics are as good as the propeller coefficients and the catalog values they
come from. :func:`build_band` propagates both through the same evaluation code
(:meth:`~copterlab.design.evaluate.PowertrainParameters.from_tables` and
:func:`~copterlab.design.evaluate.evaluate_arrays`) by sampling: N perturbed copies of the
build (default 256, seeded, so the band is reproducible), each metric's 10th and 90th
percentile over them is its band.

What is perturbed, per sample (docs/design-model.md, "Uncertainty bands"):

- the propeller coefficients of a model (``formula``, ``refit``, ``fitted``,
  ``fitted-series``): C_T and C_M are multiplied by exp(r_T), exp(r_M), with (r_T, r_M)
  bivariate normal with the mean, standard deviations and correlation of that model's
  leave-one-propeller-out log-ratios ln(measured/model) on the UIUC static tests
  (:data:`copterlab.measured.propeller_fit.UIUC_LOPO_ERRORS`); the fitted model's row of a
  propeller whose series has an offset (source ``fitted-series``) takes the residuals of
  the model with series offsets, one without (``fitted``) the pooled model's; a measured
  table is taken as exact (no model error);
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
        """``{metric: (low, high)}``, the percentiles of each metric over the samples.

        A metric that is not a number in some sample (the cost of a set with a part of
        unknown price, NaN) has no band and is left out."""
        q = [100.0 * p for p in self.probabilities]
        return {name: tuple(float(v) for v in np.percentile(values, q))
                for name, values in self.samples.items() if np.isfinite(values).all()}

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
    return build_bands(catalog, [(battery, esc, motor, propeller, rotors)], options, samples,
                       seed, tolerances, model_error)[0]


def build_bands(catalog, builds, options: DesignOptions | None = None,
                samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED,
                tolerances: CatalogTolerances | None = None, model_error: bool = True
                ) -> list[BuildBand]:
    """:func:`build_band` of several builds ``(battery, esc, motor, propeller, rotors)`` in
    one batched evaluation. Every build takes the same random numbers (so each band equals
    its own :func:`build_band`)."""
    options = options if options is not None else DesignOptions()
    tol = tolerances if tolerances is not None else CatalogTolerances()
    if isinstance(samples, bool) or int(samples) != samples or samples < 2:
        raise CopterlabError(f"a band needs at least 2 samples, got {samples!r}")
    ids = np.array([[int(x) for x in b] for b in builds], dtype=np.int64).reshape(-1, 5)
    if ids.shape[0] == 0:
        return []
    n_samples, k = int(samples), ids.shape[0]
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((2, n_samples))
    u = rng.uniform(-1.0, 1.0, (3, n_samples))
    distinct = np.unique(ids[:, 3])
    packed = propeller_coefficients(catalog, options, distinct.tolist())
    rows = np.searchsorted(distinct, ids[:, 3])
    sources = [str(packed.source[r]) for r in rows]
    ct_factor = np.ones((k, n_samples))
    cm_factor = np.ones((k, n_samples))
    for j, source in enumerate(sources):
        err = coefficient_error_of(source) if model_error else None
        if err is not None:
            rho = err.correlation
            ct_factor[j] = np.exp(err.thrust_log_mean + err.thrust_log_sd * z[0])
            cm_factor[j] = np.exp(err.torque_log_mean + err.torque_log_sd
                                  * (rho * z[0] + np.sqrt(1.0 - rho * rho) * z[1]))
    shape = (k, n_samples)

    def rows_of(kind, column):
        return {name: np.broadcast_to(v[:, None], shape).astype(v.dtype)
                for name, v in component_rows(catalog, kind, ids[:, column]).items()}

    prop = rows_of("propeller", 3)
    prop["id"] = np.arange(1, k * n_samples + 1, dtype=np.int64).reshape(shape)
    mot = rows_of("motor", 2)
    mot["kv_rpm_per_v"] = mot["kv_rpm_per_v"] * (1.0 + tol.kv_fraction * u[0])
    mot["resistance_ohm"] = mot["resistance_ohm"] * (1.0 + tol.motor_resistance_fraction * u[1])
    bat = rows_of("battery", 0)
    bat["capacity_mah"] = bat["capacity_mah"] * (1.0 + tol.capacity_fraction * u[2])
    coefficients = PackedCoefficients(
        np.arange(1, k * n_samples + 1, dtype=np.int64), packed.count[np.repeat(rows, n_samples)],
        packed.speed_rad_s[np.repeat(rows, n_samples)],
        packed.thrust_coeff[np.repeat(rows, n_samples)] * ct_factor.reshape(-1, 1),
        packed.torque_coeff[np.repeat(rows, n_samples)] * cm_factor.reshape(-1, 1),
        packed.source[np.repeat(rows, n_samples)],
        None if packed.trend is None else packed.trend[np.repeat(rows, n_samples)])
    params = PowertrainParameters.from_tables(
        prop, mot, rows_of("esc", 1), bat,
        np.broadcast_to(check_rotors(ids[:, 4])[:, None], shape), options,
        coefficients=coefficients)
    arrays = evaluate_arrays(params, options)
    metrics = arrays.metrics()
    feasible = np.asarray(arrays.feasible)
    return [BuildBand({name: np.array(np.broadcast_to(metrics[name], shape)[j], float)
                       for name in METRIC_NAMES}, feasible[j].copy(), sources[j])
            for j in range(k)]
