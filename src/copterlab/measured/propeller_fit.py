"""Error of the thesis propeller formula against the UIUC static tests, and its refit.

The thesis formula (eqs 3.3, 3.4, 3.5, ``copterlab.physics.propeller``) predicts one C_T and one
C_M per propeller from its blades B, diameter D and pitch H. This module compares it with
measured static coefficients (``copterlab.measured.uiuc``), point by point and propeller
by propeller, and refits four of its Table 2 constants to the data:

- ε (``downwash_correction``) and α0 (``zero_lift_angle_rad``) set the effective angle
  a = ε·atan(H/πD) − α0 that C_T is proportional to;
- C_fd (``zero_lift_drag``) and e (``oswald_efficiency``) set the blade drag
  C_d = C_fd + πA·K0²/e·a²/(πA + K0)² that C_M is proportional to.

λ, ξ, A and K0 stay at the thesis values: with ε and α0 free, a change of λ or ξ would only
rescale them (C_T ∝ λ·ξ²·(ε·φ − α0) and C_M ∝ λ·ξ²·C_d), so they are not identifiable
together. The objective is the sum of squared log-ratios log(model/measured) of C_T and C_M
over all test points, each point weighted 1/√(points of its propeller) so that every
propeller counts the same however many speeds it was tested at. Propellers flagged
``doubtful`` by the reader (pitch/diameter ratio outside 0.2-2, transcription errors in the
published file) are left out of the fit but kept in the error statistics.

Errors are relative, model/measured − 1. Per propeller the measured coefficient is the mean
over its test points (the formula has no speed dependence). The refit's error is reported in
sample (fitted on all propellers) and cross-validated (k folds by propeller: each propeller
is predicted by constants fitted without it).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from copterlab.measured import MeasuredDataError
from copterlab.physics import propeller as prop
from copterlab.physics.constants import (
    MIN_SERIES_PROPELLERS,
    UIUC_FAMILY_SERIES,
    FittedPropellerConstants,
    PropellerConstants,
    PropellerSeriesOffsets,
)

FITTED = ("downwash_correction", "zero_lift_angle_rad", "zero_lift_drag", "oswald_efficiency")
"""Constants the refit adjusts (fields of :class:`PropellerConstants`)."""

_BOUNDS = {
    "downwash_correction": (0.05, 5.0),
    "zero_lift_angle_rad": (-0.5, 0.5),
    "zero_lift_drag": (0.0, 0.5),
    "oswald_efficiency": (0.02, 20.0),
}

PITCH_RATIO_BINS = (0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 2.0, np.inf)
"""Edges of the pitch/diameter bins of the error report (left-closed)."""

UIUC_REFIT_CONSTANTS = PropellerConstants(
    downwash_correction=0.32180,
    zero_lift_angle_rad=-0.040041,
    zero_lift_drag=0.0,
    oswald_efficiency=0.37017,
)
"""Table 2 constants with ε, α0, C_fd and e refitted to the 235 plausible propellers of the
UIUC static set (volumes 1-3, 3,847 points) by :func:`refit`; the other constants are the
thesis's. C_fd ends on its bound 0: with the thesis's C_M ∝ B²·C_d the data want all of the
blade drag in the a²-term. Shipped so that ``model="refit"`` works without the data file;
``tests/measured/test_measured_propeller_fit.py`` checks that refitting the file gives these
values."""


BLADE_BINS = (2, 3, 4)
"""Blade counts of the error report; the last bin holds every count from it up."""

_FITTED_TERMS = ("log_coeff", "pitch_ratio_exponent", "pitch_ratio_curvature",
                 "blade_exponent", "diameter_exponent")
"""Terms c0..c4 of the fitted model (fields ``thrust_<term>`` and ``torque_<term>`` of
:class:`FittedPropellerConstants`)."""

UIUC_FITTED_CONSTANTS = FittedPropellerConstants()
"""The empirical static model fitted by :func:`fit_static_model` to the 235 plausible
propellers of the UIUC static set (volumes 1-3); the defaults of
:class:`FittedPropellerConstants`, shipped so that ``model="fitted"`` works without the data
file. ``tests/measured/test_measured_propeller_fit.py`` checks that refitting the file gives
these values."""


def formula_points(data, constants: PropellerConstants | None = None):
    """The formula's C_T and C_M at every UIUC test point.

    Returns
    -------
    thrust_coeff, torque_coeff : ndarray, shape (points,)
    """
    c = constants if constants is not None else PropellerConstants()
    pts = data.points
    d = pts["diameter_m"].to_numpy()
    h = pts["pitch_m"].to_numpy()
    b = pts["blades"].to_numpy(float)
    return prop.thrust_coefficient(d, h, b, c), prop.torque_coefficient(d, h, b, c)


@dataclass(frozen=True, eq=False)
class PropellerErrors:
    """Relative errors of a propeller model against measured static coefficients.

    Attributes
    ----------
    label : str
        Model name (``"formula"``, ``"refit (in sample)"``, ...).
    points : DataFrame
        Per test point: ``propeller, key, pitch_ratio, speed_rpm``, measured and model
        ``thrust_coeff``/``torque_coeff`` and ``thrust_error``/``torque_error``
        (model/measured − 1).
    propellers : DataFrame
        Per propeller (index id): ``key, blades, diameter_m, pitch_m, pitch_ratio,
        doubtful``, measured means ``thrust_coeff, torque_coeff``, model values
        ``model_thrust_coeff, model_torque_coeff`` and the errors ``thrust_error,
        torque_error``.
    """

    label: str
    points: object
    propellers: object

    def summary(self, doubtful: bool = True) -> dict:
        """Median and 90th percentile of |error| over propellers (and over points).

        Parameters
        ----------
        doubtful : bool
            Include the propellers flagged doubtful (default: yes, the whole set).

        Returns
        -------
        dict
            ``propellers``, ``points`` (counts) and for ``thrust``/``torque``:
            ``median``, ``p90``, ``bias`` (median signed error) over propellers, and
            ``point_median``, ``point_p90`` over test points (all as fractions).
        """
        props = self.propellers if doubtful else self.propellers[~self.propellers["doubtful"]]
        pts = self.points[self.points["propeller"].isin(props.index)]
        out = {"label": self.label, "propellers": int(len(props)), "points": int(len(pts))}
        for name in ("thrust", "torque"):
            e = props[f"{name}_error"].to_numpy()
            ep = pts[f"{name}_error"].to_numpy()
            out[name] = {"median": float(np.median(np.abs(e))),
                         "p90": float(np.percentile(np.abs(e), 90)),
                         "bias": float(np.median(e)),
                         "point_median": float(np.median(np.abs(ep))),
                         "point_p90": float(np.percentile(np.abs(ep), 90))}
        return out

    def by_pitch_ratio(self, bins=PITCH_RATIO_BINS):
        """Error distribution per pitch/diameter bin (over propellers).

        Returns
        -------
        DataFrame
            One row per non-empty bin: ``bin``, ``propellers``, ``thrust_median``,
            ``thrust_p90``, ``thrust_bias``, ``torque_median``, ``torque_p90``,
            ``torque_bias`` (fractions).
        """
        import pandas as pd

        props = self.propellers
        rows = []
        for lo, hi in zip(bins[:-1], bins[1:], strict=True):
            sel = props[(props["pitch_ratio"] >= lo) & (props["pitch_ratio"] < hi)]
            if len(sel) == 0:
                continue
            rows.append(_bin_row(f"{lo:g}-{hi:g}" if np.isfinite(hi) else f">={lo:g}", sel))
        return pd.DataFrame(rows)

    def by_blades(self, bins=BLADE_BINS):
        """Error distribution per blade count (over propellers); the last bin holds every
        count from it up.

        Returns
        -------
        DataFrame
            One row per non-empty bin: ``bin`` ("2", "3", "4+" ...), ``propellers``, and
            the columns of :meth:`by_pitch_ratio`.
        """
        import pandas as pd

        props = self.propellers
        blades = props["blades"].to_numpy()
        rows = []
        for i, lo in enumerate(bins):
            last = i == len(bins) - 1
            mask = blades >= lo if last else blades == lo
            sel = props[mask]
            if len(sel) == 0:
                continue
            rows.append(_bin_row(f"{lo}+" if last else f"{lo}", sel))
        return pd.DataFrame(rows)


def _bin_row(label: str, propellers) -> dict:
    """One bin of an error breakdown: its label, propeller count, and per coefficient the
    median and 90th percentile of |model/measured − 1| and the median signed error."""
    row = {"bin": label, "propellers": int(len(propellers))}
    for name in ("thrust", "torque"):
        e = propellers[f"{name}_error"].to_numpy()
        row[f"{name}_median"] = float(np.median(np.abs(e)))
        row[f"{name}_p90"] = float(np.percentile(np.abs(e), 90))
        row[f"{name}_bias"] = float(np.median(e))
    return row


def errors(data, thrust_coeff, torque_coeff, label: str) -> PropellerErrors:
    """Errors of model coefficients given at every test point of ``data``.

    Parameters
    ----------
    data : UiucData
    thrust_coeff, torque_coeff : array, shape (points,)
        Model C_T and C_M at each test point (constant per propeller for the formula).
    label : str
    """
    pts = data.points[["propeller", "key", "pitch_ratio", "speed_rpm", "thrust_coeff",
                       "torque_coeff"]].copy()
    pts["model_thrust_coeff"] = np.asarray(thrust_coeff, float)
    pts["model_torque_coeff"] = np.asarray(torque_coeff, float)
    pts["thrust_error"] = pts["model_thrust_coeff"] / pts["thrust_coeff"] - 1.0
    pts["torque_error"] = pts["model_torque_coeff"] / pts["torque_coeff"] - 1.0
    mean = pts.groupby("propeller")[["thrust_coeff", "torque_coeff", "model_thrust_coeff",
                                     "model_torque_coeff"]].mean()
    props = data.propellers[["key", "blades", "diameter_m", "pitch_m", "pitch_ratio",
                             "doubtful"]].join(mean)
    props["thrust_error"] = props["model_thrust_coeff"] / props["thrust_coeff"] - 1.0
    props["torque_error"] = props["model_torque_coeff"] / props["torque_coeff"] - 1.0
    return PropellerErrors(label, pts, props)


def formula_errors(data, constants: PropellerConstants | None = None,
                   label: str = "formula") -> PropellerErrors:
    """Errors of the formula with given constants (default: thesis Table 2)."""
    ct, cm = formula_points(data, constants)
    return errors(data, ct, cm, label)


@dataclass(frozen=True)
class RefitResult:
    """Constants refitted to measured data.

    Attributes
    ----------
    constants : PropellerConstants
        Table 2 with the :data:`FITTED` fields replaced.
    propellers, points : int
        How many propellers and points the fit used.
    rms_log_error : float
        Weighted RMS of the log-ratio residuals at the optimum [-].
    """

    constants: PropellerConstants
    propellers: int
    points: int
    rms_log_error: float


def refit(data, propeller_ids=None, exclude_doubtful: bool = True,
          start: PropellerConstants | None = None) -> RefitResult:
    """Refit ε, α0, C_fd and e of the formula to measured static coefficients.

    Parameters
    ----------
    data : UiucData
    propeller_ids : iterable of int, optional
        Propellers to fit on (default: all).
    exclude_doubtful : bool
        Leave out propellers flagged doubtful (default True).
    start : PropellerConstants, optional
        Starting point and source of the fixed constants (default: thesis Table 2).

    Returns
    -------
    RefitResult
    """
    from scipy.optimize import least_squares

    base = start if start is not None else PropellerConstants()
    props = data.propellers
    keep = np.ones(len(props), bool) if propeller_ids is None else props.index.isin(
        list(propeller_ids))
    if exclude_doubtful:
        keep &= ~props["doubtful"].to_numpy()
    chosen = props.index[keep]
    if len(chosen) < len(FITTED):
        raise MeasuredDataError(f"refit needs at least {len(FITTED)} propellers, got "
                                f"{len(chosen)}")
    pts = data.points[data.points["propeller"].isin(chosen)]
    d = pts["diameter_m"].to_numpy()
    h = pts["pitch_m"].to_numpy()
    b = pts["blades"].to_numpy(float)
    ct_measured = pts["thrust_coeff"].to_numpy(float)
    cm_measured = pts["torque_coeff"].to_numpy(float)
    for label, values in (("C_T", ct_measured), ("C_P", cm_measured)):
        bad = ~(np.isfinite(values) & (values > 0))
        if bad.any():  # checked before np.log, which would warn on them
            line = int(pts["line"].to_numpy()[np.argmax(bad)])
            raise MeasuredDataError(f"{data.source}, line {line}: refit needs positive "
                                    f"measured {label} at every point")
    log_ct = np.log(ct_measured)
    log_cm = np.log(cm_measured)
    counts = pts.groupby("propeller")["propeller"].transform("size").to_numpy(float)
    weight = 1.0 / np.sqrt(counts)

    def constants_of(x) -> PropellerConstants:
        return replace(base, **dict(zip(FITTED, (float(v) for v in x), strict=True)))

    def residuals(x):
        c = constants_of(x)
        ct = np.maximum(prop.thrust_coefficient(d, h, b, c), 1e-12)
        cm = np.maximum(prop.torque_coefficient(d, h, b, c), 1e-12)
        return np.concatenate([weight * (np.log(ct) - log_ct), weight * (np.log(cm) - log_cm)])

    x0 = np.array([getattr(base, f) for f in FITTED])
    lo = np.array([_BOUNDS[f][0] for f in FITTED])
    hi = np.array([_BOUNDS[f][1] for f in FITTED])
    sol = least_squares(residuals, np.clip(x0, lo, hi), bounds=(lo, hi), x_scale="jac",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    rms = float(np.sqrt(np.sum(sol.fun**2) / (2.0 * np.sum(weight**2))))
    return RefitResult(constants_of(sol.x), int(len(chosen)), int(len(pts)), rms)


def _check_folds(data, folds: int) -> None:
    """The k of a by-propeller cross-validation: 2 to the number of propellers."""
    count = len(data.propellers)
    if not 2 <= folds <= max(2, count):
        raise MeasuredDataError(f"cross-validation needs 2 to {max(2, count)} folds (the "
                                f"number of propellers), got {folds}")


def cross_validated_errors(data, folds: int = 5, exclude_doubtful: bool = True,
                           label: str = "refit (cross-validated)") -> PropellerErrors:
    """Out-of-fold errors of the refit: propeller id p is in fold (p − 1) mod ``folds``,
    and is predicted by constants fitted on the other folds."""
    ids = data.propellers.index.to_numpy()
    _check_folds(data, folds)
    point_ids = data.points["propeller"].to_numpy()
    ct = np.empty(len(point_ids))
    cm = np.empty(len(point_ids))
    for k in range(folds):
        held = ids[(ids - 1) % folds == k]
        fit = refit(data, propeller_ids=ids[(ids - 1) % folds != k],
                    exclude_doubtful=exclude_doubtful)
        sel = np.isin(point_ids, held)
        all_ct, all_cm = formula_points(data, fit.constants)
        ct[sel] = all_ct[sel]
        cm[sel] = all_cm[sel]
    return errors(data, ct, cm, label)


@dataclass(frozen=True, eq=False)
class ValidationReport:
    """``copterlab validate propellers``: the propeller models against measured data.

    Attributes
    ----------
    source : str
        The measured file.
    formula : PropellerErrors
        Thesis Table 2 constants.
    refit : RefitResult
        Constants fitted to this file.
    refit_in_sample : PropellerErrors
        The fitted constants on the same data.
    refit_cross_validated : PropellerErrors
        Out-of-fold errors (k folds by propeller).
    shipped : PropellerErrors
        :data:`UIUC_REFIT_CONSTANTS` (the ``refit`` model option) on this data.
    fitted : StaticFitResult
        The fitted static model (``model="fitted"``) fitted to this file.
    fitted_in_sample : PropellerErrors
        Its constants on the same data.
    fitted_shipped : PropellerErrors
        :data:`UIUC_FITTED_CONSTANTS` (the ``fitted`` model option) on this data.
    leave_one_out : dict of str to PropellerErrors
        Leave-one-propeller-out errors of every constant model (``formula``, ``refit``,
        ``fitted`` = the pooled model, ``fitted-series`` = with series offsets;
        :func:`leave_one_out_errors`): the cross-validated error of each; and
        ``fitted-series, series known`` / ``fitted, series known``: the two restricted to
        the propellers whose series has an offset.
    series_offsets : PropellerSeriesOffsets or None
        The series offsets fitted to this file (after the pooled ``fitted``).
    """

    source: str
    formula: PropellerErrors
    refit: RefitResult
    refit_in_sample: PropellerErrors
    refit_cross_validated: PropellerErrors
    shipped: PropellerErrors
    fitted: StaticFitResult | None = None
    fitted_in_sample: PropellerErrors | None = None
    fitted_shipped: PropellerErrors | None = None
    leave_one_out: dict = field(default_factory=dict)
    series_offsets: PropellerSeriesOffsets | None = None
    speed_trend: SpeedTrend | None = None

    def all_errors(self) -> list[PropellerErrors]:
        """Every error set of the report, in table order."""
        out = [self.formula, self.refit_in_sample, self.refit_cross_validated]
        if "refit" in self.leave_one_out:
            out.append(self.leave_one_out["refit"])
        out.append(self.shipped)
        out += [e for e in (self.fitted_in_sample, self.leave_one_out.get("fitted"),
                            self.fitted_shipped) if e is not None]
        return out

    def summary_table(self):
        """One row per model: propeller and point medians and p90 of |error| (fractions)."""
        import pandas as pd

        rows = []
        for e in self.all_errors():
            s = e.summary()
            rows.append({"model": e.label, "propellers": s["propellers"],
                         **{f"{q}_{k}": s[q][k] for q in ("thrust", "torque")
                            for k in ("median", "p90", "bias", "point_median", "point_p90")}})
        return pd.DataFrame(rows)

    def to_dict(self) -> dict:
        """JSON-ready summary (errors as fractions)."""
        out = {
            "source": self.source,
            "fitted_constants": {f.name: getattr(self.refit.constants, f.name)
                                 for f in fields(self.refit.constants)},
            "fit_propellers": self.refit.propellers,
            "fit_points": self.refit.points,
            "models": [e.summary() for e in self.all_errors()],
            "by_pitch_ratio": {e.label: e.by_pitch_ratio().to_dict(orient="records")
                               for e in (self.formula, self.refit_cross_validated)},
        }
        if self.fitted is not None:
            out["static_fit_constants"] = {f.name: getattr(self.fitted.constants, f.name)
                                           for f in fields(self.fitted.constants)}
            out["static_fit_propellers"] = self.fitted.propellers
        if self.series_offsets is not None:
            out["series_offsets"] = self.series_offsets.as_dict()
        if self.speed_trend is not None:
            out["speed_trend"] = self.speed_trend.to_dict()
        out["leave_one_out"] = {
            model: {"summary": e.summary(), "summary_plausible": e.summary(doubtful=False),
                    "by_pitch_ratio": e.by_pitch_ratio().to_dict(orient="records"),
                    "by_blades": e.by_blades().to_dict(orient="records")}
            for model, e in self.leave_one_out.items()}
        return out


def validate_propellers(data, folds: int = 5) -> ValidationReport:
    """Compare every constant propeller model with measured static coefficients: the
    formula, the refit (in sample, k-fold and leave-one-out cross-validated, shipped) and
    the fitted static model (in sample, leave-one-out, shipped)."""
    _check_folds(data, folds)  # before the fits: a bad --folds is the user's first error
    fit = refit(data)
    static = fit_static_model(data)
    loo = {model: leave_one_out_errors(data, model) for model in CROSS_VALIDATED_MODELS}
    offsets = fit_series_offsets(data, static.constants)
    known = series_known(data, offsets)
    if len(known):  # a file without Family codes has no series
        for model in ("fitted-series", "fitted"):
            loo[f"{model}, series known"] = restrict(
                loo[model], known, f"{model} (leave-one-out), series known")
    return ValidationReport(
        data.source,
        formula_errors(data, PropellerConstants(), "formula (thesis Table 2)"),
        fit,
        formula_errors(data, fit.constants, "refit (in sample)"),
        cross_validated_errors(data, folds),
        formula_errors(data, UIUC_REFIT_CONSTANTS, "refit (shipped constants)"),
        static,
        fitted_errors(data, static.constants, "fitted (in sample)"),
        fitted_errors(data, UIUC_FITTED_CONSTANTS, "fitted (shipped constants)"),
        loo,
        offsets,
        _speed_trend_or_none(data),
    )


def _speed_trend_or_none(data) -> SpeedTrend | None:
    """:func:`speed_trend`, or None for a file whose propellers have one speed each."""
    try:
        return speed_trend(data)
    except MeasuredDataError:
        return None


@dataclass(frozen=True)
class SpeedTrend:
    """How a propeller's coefficients change with its speed, within each propeller
    (``copterlab validate propellers``; docs/measured-data.md, "speed dependence").

    The static models here are speed-independent: each propeller's C_T and C_M are
    constants. The measured ones are not: at a higher speed the blade Reynolds number
    Re ∝ n·D² is higher and the airfoils work better. The trend is the least-squares slope
    of ln C against ln(n·D²) after removing each propeller's mean (a fixed-effects
    regression), so it measures the speed effect alone, not differences between
    propellers.

    Attributes
    ----------
    thrust_slope, torque_slope : float
        d ln C_T / d ln(n·D²) and d ln C_M / d ln(n·D²) [-].
    thrust_slope_se, torque_slope_se : float
        Their standard errors, clustered by propeller (the points of one propeller are
        not independent) [-].
    median_log_nd2 : float
        Median ln(n·D² / (1 m²/s)) of the test points, n in rev/s: the condition the
        static fit describes.
    propellers, points : int
        Propellers with at least two speeds, and their points.
    """

    thrust_slope: float
    torque_slope: float
    thrust_slope_se: float
    torque_slope_se: float
    median_log_nd2: float
    propellers: int
    points: int

    def correction(self, speed_rad_s, diameter_m) -> tuple[np.ndarray, np.ndarray]:
        """Factors (C_T, C_M) that carry a static fit from the data's median condition to
        the speed ``speed_rad_s`` of a propeller of diameter ``diameter_m`` [-]."""
        x = np.log(np.asarray(speed_rad_s, float) / (2.0 * np.pi)
                   * np.asarray(diameter_m, float) ** 2) - self.median_log_nd2
        return np.exp(self.thrust_slope * x), np.exp(self.torque_slope * x)

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def speed_trend(data) -> SpeedTrend:
    """The within-propeller speed trend of the measured C_T and C_M (:class:`SpeedTrend`).

    Raises
    ------
    MeasuredDataError
        Fewer than two propellers tested at two or more speeds, or a coefficient ≤ 0.
    """
    return _speed_trend_of(data.points, data.source)


def _speed_trend_of(pts, source) -> SpeedTrend:
    """:func:`speed_trend` of the test points ``pts`` (``source``: for messages)."""
    ct = pts["thrust_coeff"].to_numpy(float)
    cm = pts["torque_coeff"].to_numpy(float)
    bad = ~(np.isfinite(ct) & np.isfinite(cm) & (ct > 0) & (cm > 0))
    if bad.any():
        line = int(pts["line"].to_numpy()[np.argmax(bad)])
        raise MeasuredDataError(f"{source}, line {line}: the speed trend needs "
                                f"positive measured C_T and C_P at every point")
    n = pts["speed_rpm"].to_numpy(float) / 60.0
    x = np.log(n * pts["diameter_m"].to_numpy(float) ** 2)
    groups = pts["propeller"].to_numpy()
    _, inverse, counts = np.unique(groups, return_inverse=True, return_counts=True)
    use = counts[inverse] >= 2
    if np.count_nonzero(counts >= 2) < 2:
        raise MeasuredDataError(f"{source}: the speed trend needs at least two "
                                f"propellers tested at two or more speeds")

    def demeaned(values):
        v = values[use]
        g = inverse[use]
        return v - (np.bincount(g, v) / np.bincount(g))[g]

    xd = demeaned(x)
    sxx = float(xd @ xd)
    slopes, errors = [], []
    for values in (np.log(ct), np.log(cm)):
        yd = demeaned(values)
        slope = float(xd @ yd) / sxx
        # clustered by propeller: the points of one propeller are not independent
        score = np.bincount(inverse[use], xd * (yd - slope * xd))
        slopes.append(slope)
        errors.append(float(np.sqrt(score @ score) / sxx))
    return SpeedTrend(slopes[0], slopes[1], errors[0], errors[1], float(np.median(x)),
                      int(np.count_nonzero(counts >= 2)), int(use.sum()))


# --- the fitted static model (``model="fitted"``) -----------------------------------------


def _design_matrix(diameter_m, pitch_m, blades, c: FittedPropellerConstants):
    """Columns 1, x, x², ln(B/B_ref), ln(D/D_ref) of the fitted model (x = ln H/D clamped)."""
    d = np.asarray(diameter_m, float)
    ratio = np.clip(np.asarray(pitch_m, float) / d, c.pitch_ratio_min, c.pitch_ratio_max)
    size = np.clip(d, c.diameter_min_m, c.diameter_max_m) / c.reference_diameter_m
    x = np.log(ratio)
    return np.column_stack([np.ones_like(x), x, x * x,
                            np.log(np.asarray(blades, float) / c.reference_blades),
                            np.log(size)])


@dataclass(frozen=True)
class StaticFitResult:
    """The fitted static model's constants and the quality of its fit.

    Attributes
    ----------
    constants : FittedPropellerConstants
    propellers, points : int
        Propellers fitted on, and their test points.
    rms_log_thrust, rms_log_torque : float
        RMS of the residuals ln(model/measured) over the propellers [-].
    """

    constants: FittedPropellerConstants
    propellers: int
    points: int
    rms_log_thrust: float
    rms_log_torque: float


def point_trend_factors(pts, c: FittedPropellerConstants):
    """Factors C(ω)/C0 of the speed trend (:func:`copterlab.physics.propeller.
    speed_trend_factor`) at UIUC test points ``pts``: (C_T factors, C_M factors)."""
    d = pts["diameter_m"].to_numpy(float)
    w = pts["speed_rpm"].to_numpy(float) * (2.0 * np.pi / 60.0)
    w0, w_lo, w_hi = prop.trend_speeds(d, c.reference_nd2_m2_s, c.nd2_min_m2_s,
                                       c.nd2_max_m2_s)
    return (prop.speed_trend_factor(w, w0, w_lo, w_hi, c.thrust_speed_exponent),
            prop.speed_trend_factor(w, w0, w_lo, w_hi, c.torque_speed_exponent))


def _propeller_means(pts, c: FittedPropellerConstants):
    """Mean C_T0 and C_M0 of every propeller of ``pts``: the measured coefficients divided
    by the speed trend's factors (the measured ones when the exponents are 0)."""
    ft, fm = point_trend_factors(pts, c)
    norm = pts.assign(thrust_coeff=pts["thrust_coeff"].to_numpy(float) / ft,
                      torque_coeff=pts["torque_coeff"].to_numpy(float) / fm)
    return norm.groupby("propeller")[["thrust_coeff", "torque_coeff"]].mean()


STATIC_TREND_OFF = {"thrust_speed_exponent": 0.0, "torque_speed_exponent": 0.0,
                    "reference_nd2_m2_s": 1.0, "nd2_min_m2_s": 0.0, "nd2_max_m2_s": 1.0}
"""The trend fields of :class:`FittedPropellerConstants` for a speed-independent model."""


def fit_static_model(data, propeller_ids=None, exclude_doubtful: bool = True,
                     with_speed_trend: bool = True) -> StaticFitResult:
    """Fit the empirical static model to measured static coefficients
    (:func:`copterlab.physics.propeller.fitted_thrust_coefficient` and
    :func:`~copterlab.physics.propeller.fitted_torque_coefficient`).

    With ``with_speed_trend`` (the default) the speed trend is fitted first: its exponents
    are the within-propeller slopes of :func:`speed_trend` on the same points, its X0 the
    points' median n·D² and its clamping range their range of n·D². Each propeller is then
    one observation, its mean C_T0 and C_M0 (the measured coefficients divided by the
    trend's factors) over its test points (the error metric of :class:`PropellerErrors` is
    per propeller), every propeller weighted the same; without the trend, its mean measured
    C_T and C_M (the speed-independent model; also for data with fewer than two propellers
    tested at two speeds, where the trend is not identifiable: the constants then have
    exponents 0). ln C_T and ln C_M are each fitted by
    ordinary least squares in the five terms 1, x, x², ln(B/2), ln(D/0.254 m) with
    x = ln(H/D); the clamping range of H/D and D is the range of the propellers fitted.

    Parameters
    ----------
    data : UiucData
    propeller_ids : iterable of int, optional
        Propellers to fit on (default: all).
    exclude_doubtful : bool
        Leave out propellers flagged doubtful (default True).

    Returns
    -------
    StaticFitResult
    """
    props = data.propellers
    keep = np.ones(len(props), bool) if propeller_ids is None else props.index.isin(
        list(propeller_ids))
    if exclude_doubtful:
        keep &= ~props["doubtful"].to_numpy()
    chosen = props.index[keep]
    if len(chosen) < 2 * len(_FITTED_TERMS):
        raise MeasuredDataError(f"the static fit needs at least {2 * len(_FITTED_TERMS)} "
                                f"propellers, got {len(chosen)}")
    pts = data.points[data.points["propeller"].isin(chosen)]
    for label, col in (("C_T", "thrust_coeff"), ("C_P", "torque_coeff")):
        values = pts[col].to_numpy(float)
        bad = ~(np.isfinite(values) & (values > 0))
        if bad.any():
            line = int(pts["line"].to_numpy()[np.argmax(bad)])
            raise MeasuredDataError(f"{data.source}, line {line}: the static fit needs "
                                    f"positive measured {label} at every point")
    trend = dict(STATIC_TREND_OFF)
    groups = pts.groupby("propeller")["speed_rpm"].nunique()
    if with_speed_trend and int((groups >= 2).sum()) >= 2:
        t = _speed_trend_of(pts, data.source)
        nd2 = pts["speed_rpm"].to_numpy(float) / 60.0 * pts["diameter_m"].to_numpy(float) ** 2
        trend = {"thrust_speed_exponent": t.thrust_slope,
                 "torque_speed_exponent": t.torque_slope,
                 "reference_nd2_m2_s": float(np.exp(t.median_log_nd2)),
                 "nd2_min_m2_s": float(nd2.min()), "nd2_max_m2_s": float(nd2.max())}
    base = replace(FittedPropellerConstants(), **trend)
    mean = _propeller_means(pts, base)
    sel = props.loc[chosen].join(mean)
    d = sel["diameter_m"].to_numpy(float)
    h = sel["pitch_m"].to_numpy(float)
    b = sel["blades"].to_numpy(float)
    ratio = h / d
    base = replace(base, pitch_ratio_min=float(ratio.min()),
                   pitch_ratio_max=float(ratio.max()), diameter_min_m=float(d.min()),
                   diameter_max_m=float(d.max()))
    x = _design_matrix(d, h, b, base)
    values = {}
    rms = {}
    for prefix, col in (("thrust", "thrust_coeff"), ("torque", "torque_coeff")):
        y = np.log(sel[col].to_numpy(float))
        coef, *_ = np.linalg.lstsq(x, y, rcond=None)
        values.update({f"{prefix}_{t}": float(v) for t, v in zip(_FITTED_TERMS, coef,
                                                                  strict=True)})
        rms[prefix] = float(np.sqrt(np.mean((x @ coef - y) ** 2)))
    return StaticFitResult(replace(base, **values), int(len(chosen)), int(len(pts)),
                           rms["thrust"], rms["torque"])


def fitted_points(data, constants: FittedPropellerConstants | None = None,
                  offsets: PropellerSeriesOffsets | None = None):
    """The fitted model's C_T and C_M at every UIUC test point (C0 of the propeller times
    the speed trend's factor at the point's speed), pooled, or with the series offsets
    ``offsets`` (series from :func:`uiuc_series`).

    Returns
    -------
    thrust_coeff, torque_coeff : ndarray, shape (points,)
    """
    c = constants if constants is not None else UIUC_FITTED_CONSTANTS
    pts = data.points
    d = pts["diameter_m"].to_numpy()
    h = pts["pitch_m"].to_numpy()
    b = pts["blades"].to_numpy(float)
    series = None
    if offsets is not None:
        series = uiuc_series(data).reindex(pts["propeller"]).to_numpy(object)
    ft, fm = point_trend_factors(pts, c)
    return (np.asarray(prop.fitted_thrust_coefficient(d, h, b, c, series, offsets), float) * ft,
            np.asarray(prop.fitted_torque_coefficient(d, h, b, c, series, offsets), float) * fm)


def fitted_errors(data, constants: FittedPropellerConstants | None = None,
                  label: str = "fitted",
                  offsets: PropellerSeriesOffsets | None = None) -> PropellerErrors:
    """Errors of the fitted model with given constants (default: the shipped fit), pooled
    or with series offsets."""
    ct, cm = fitted_points(data, constants, offsets)
    return errors(data, ct, cm, label)


# --- propeller series offsets (issue 10, item 1) -----------------------------------------


SERIES_SHRINKAGE = 0.0
"""k of the offsets' shrinkage toward 0: offset = sum of the n residuals / (n + k)."""


def uiuc_series(data):
    """Series of every UIUC propeller from its ``family`` code (:data:`UIUC_FAMILY_SERIES`;
    "" for a family the table does not name).

    Returns
    -------
    Series of str, indexed by propeller id
    """
    return data.propellers["family"].map(lambda f: UIUC_FAMILY_SERIES.get(f, "")).astype(str)


def fit_series_offsets(data, constants: FittedPropellerConstants | None = None,
                       propeller_ids=None, exclude_doubtful: bool = True,
                       minimum: int = MIN_SERIES_PROPELLERS,
                       shrinkage: float = SERIES_SHRINKAGE) -> PropellerSeriesOffsets:
    """Per-series log offsets of the fitted static model, fitted after the pooled model.

    The pooled coefficients ``constants`` are held fixed (fitted first, by
    :func:`fit_static_model` on the same propellers); the offset of a series is the sum of
    the residuals ln(measured/pooled) of C_T (and of C_M) over its n propellers divided by
    n + ``shrinkage`` (default 0: their mean, unshrunk; docs/measured-data.md). A
    series with fewer than ``minimum`` propellers, and propellers without a series, get no
    offset (the pooled model).

    Parameters
    ----------
    data : UiucData
    constants : FittedPropellerConstants, optional
        The pooled model (default: :func:`fit_static_model` on the same propellers).
    propeller_ids : iterable of int, optional
        Propellers to fit on (default: all).
    exclude_doubtful : bool
        Leave out propellers flagged doubtful (default True).
    minimum : int
        Fewest propellers a series needs for an offset.
    shrinkage : float
        k of the shrinkage toward 0 (:data:`SERIES_SHRINKAGE`).

    Returns
    -------
    PropellerSeriesOffsets
        Series in alphabetical order.
    """
    if constants is None:
        constants = fit_static_model(data, propeller_ids, exclude_doubtful).constants
    props = data.propellers
    keep = np.ones(len(props), bool) if propeller_ids is None else props.index.isin(
        list(propeller_ids))
    if exclude_doubtful:
        keep &= ~props["doubtful"].to_numpy()
    chosen = props.index[keep]
    pts = data.points[data.points["propeller"].isin(chosen)]
    sel = props.loc[chosen].join(_propeller_means(pts, constants))
    d = sel["diameter_m"].to_numpy(float)
    h = sel["pitch_m"].to_numpy(float)
    b = sel["blades"].to_numpy(float)
    rt = np.log(sel["thrust_coeff"].to_numpy(float)
                / prop.fitted_thrust_coefficient(d, h, b, constants))
    rm = np.log(sel["torque_coeff"].to_numpy(float)
                / prop.fitted_torque_coefficient(d, h, b, constants))
    series = uiuc_series(data).loc[chosen].to_numpy(str)
    names, t, m, n = [], [], [], []
    for s in sorted(set(series) - {""}):
        mask = series == s
        if mask.sum() < minimum:
            continue
        names.append(str(s))
        t.append(float(rt[mask].sum() / (mask.sum() + shrinkage)))
        m.append(float(rm[mask].sum() / (mask.sum() + shrinkage)))
        n.append(int(mask.sum()))
    return PropellerSeriesOffsets(tuple(names), tuple(t), tuple(m), tuple(n))


def series_known(data, offsets: PropellerSeriesOffsets | None = None) -> np.ndarray:
    """Ids of the UIUC propellers whose series has an offset in ``offsets`` (default: the
    shipped :data:`UIUC_SERIES_OFFSETS`)."""
    o = offsets if offsets is not None else UIUC_SERIES_OFFSETS
    s = uiuc_series(data)
    return s.index[s.isin(o.series)].to_numpy()


def restrict(errs: PropellerErrors, ids, label: str) -> PropellerErrors:
    """The errors of the propellers ``ids`` only."""
    props = errs.propellers[errs.propellers.index.isin(list(ids))]
    pts = errs.points[errs.points["propeller"].isin(props.index)]
    return PropellerErrors(label, pts, props)


UIUC_SERIES_OFFSETS = PropellerSeriesOffsets()
"""The series offsets fitted by :func:`fit_series_offsets` (after the pooled fit) to the
plausible UIUC propellers: the defaults of :class:`PropellerSeriesOffsets`, used by
``physics.propeller.fitted_thrust_coefficient`` for a propeller with a ``series``.
``tests/measured/test_series_offsets.py`` checks that refitting the file gives them."""


CROSS_VALIDATED_MODELS = ("formula", "refit", "fitted", "fitted-series")
"""Constant propeller models that :func:`leave_one_out_errors` validates."""


def leave_one_out_errors(data, model: str, exclude_doubtful: bool = True,
                         label: str | None = None,
                         with_speed_trend: bool = True) -> PropellerErrors:
    """Leave-one-propeller-out errors of a constant propeller model.

    Every propeller is predicted by the model fitted without it (``refit``: the formula's
    four constants, :func:`refit`, started from the fit on all propellers; ``fitted``:
    :func:`fit_static_model`). A propeller left out of every fit (doubtful geometry) is
    predicted by the fit on all the others. ``formula`` fits nothing: its errors are those
    of thesis Table 2.

    Parameters
    ----------
    data : UiucData
    model : {"formula", "refit", "fitted", "fitted-series"}
        ``fitted-series``: the fitted model with series offsets, the pooled model and the
        offsets both fitted without the held-out propeller (:func:`fit_series_offsets`), so
        its own data never enter its series' offset; a series left with fewer than
        :data:`MIN_SERIES_PROPELLERS` other propellers is predicted pooled.
    exclude_doubtful : bool
        Leave doubtful propellers out of every fit (default True).
    label : str, optional
        Default ``"<model> (leave-one-out)"``; ``"formula (thesis Table 2)"`` for the formula.
    with_speed_trend : bool
        ``fitted`` and ``fitted-series``: with the speed trend, fitted without the held-out
        propeller too (default), or the speed-independent model.
    """
    if model not in CROSS_VALIDATED_MODELS:
        raise MeasuredDataError(f"unknown propeller model {model!r} for cross-validation; "
                                f"choose one of {', '.join(CROSS_VALIDATED_MODELS)}")
    if model == "formula":
        return formula_errors(data, PropellerConstants(), label or "formula (thesis Table 2)")
    props = data.propellers
    ids = props.index.to_numpy()
    fitted_on = ids[~props["doubtful"].to_numpy()] if exclude_doubtful else ids
    point_ids = data.points["propeller"].to_numpy()
    ct = np.empty(len(point_ids))
    cm = np.empty(len(point_ids))

    if model == "refit":
        full = refit(data, exclude_doubtful=exclude_doubtful).constants

        def predict(train):
            c = refit(data, propeller_ids=train, exclude_doubtful=exclude_doubtful,
                      start=full).constants
            return formula_points(data, c)
    elif model == "fitted":
        def predict(train):
            c = fit_static_model(data, propeller_ids=train, exclude_doubtful=exclude_doubtful,
                                 with_speed_trend=with_speed_trend).constants
            return fitted_points(data, c)
    else:
        def predict(train):
            c = fit_static_model(data, propeller_ids=train, exclude_doubtful=exclude_doubtful,
                                 with_speed_trend=with_speed_trend).constants
            o = fit_series_offsets(data, c, train, exclude_doubtful)
            return fitted_points(data, c, o)

    outside = np.isin(point_ids, np.setdiff1d(ids, fitted_on))
    if outside.any():
        all_ct, all_cm = predict(fitted_on)
        ct[outside], cm[outside] = all_ct[outside], all_cm[outside]
    for pid in fitted_on:
        sel = point_ids == pid
        one_ct, one_cm = predict(fitted_on[fitted_on != pid])
        ct[sel], cm[sel] = one_ct[sel], one_cm[sel]
    return errors(data, ct, cm, label or f"{model} (leave-one-out)")


# --- the validated error as a distribution (uncertainty bands, issue 10 item 5) ---------


@dataclass(frozen=True)
class CoefficientError:
    """The validated error of a constant propeller model as a distribution: the per-propeller
    log-ratios r = ln(measured/model) of C_T and C_M, taken as bivariate normal.

    A true coefficient is then model·exp(r): ``thrust_log_mean`` and ``torque_log_mean`` are
    the mean log-ratios (the model's bias, with the opposite sign), ``thrust_log_sd`` and
    ``torque_log_sd`` their standard deviations and ``correlation`` theirs [-].
    """

    thrust_log_mean: float
    torque_log_mean: float
    thrust_log_sd: float
    torque_log_sd: float
    correlation: float

    def quantile_factors(self, probability: float) -> tuple[float, float]:
        """exp of the ``probability`` quantile of each log-ratio: (C_T factor, C_M factor)."""
        from scipy.stats import norm

        z = float(norm.ppf(probability))
        return (float(np.exp(self.thrust_log_mean + z * self.thrust_log_sd)),
                float(np.exp(self.torque_log_mean + z * self.torque_log_sd)))


def coefficient_error(errs: PropellerErrors, doubtful: bool = False) -> CoefficientError:
    """:class:`CoefficientError` of per-propeller errors (e.g. :func:`leave_one_out_errors`),
    without the doubtful propellers unless ``doubtful``."""
    props = errs.propellers if doubtful else errs.propellers[~errs.propellers["doubtful"]]
    rt = np.log(props["thrust_coeff"].to_numpy(float)
                / props["model_thrust_coeff"].to_numpy(float))
    rm = np.log(props["torque_coeff"].to_numpy(float)
                / props["model_torque_coeff"].to_numpy(float))
    return CoefficientError(float(rt.mean()), float(rm.mean()), float(rt.std()),
                            float(rm.std()), float(np.corrcoef(rt, rm)[0, 1]))


UIUC_LOPO_ERRORS: dict[str, CoefficientError] = {
    "formula": CoefficientError(-0.47687, -0.48054, 0.22123, 0.24579, 0.69182),
    "refit": CoefficientError(0.0015121, 0.0011799, 0.18073, 0.24578, 0.66965),
    "fitted": CoefficientError(-0.00046663, -0.00028539, 0.16714, 0.18257, 0.79880),
    "fitted-series": CoefficientError(-0.0010583, 0.00053981, 0.11461, 0.11696, 0.65554),
}
"""Leave-one-propeller-out error distribution of each constant model on the 235 plausible
UIUC propellers (:func:`coefficient_error` of :func:`leave_one_out_errors`), shipped for
the uncertainty bands of ``copterlab evaluate`` and ``design``; a test recomputes them
from the file. The key is the coefficient source of a catalog row: ``fitted`` (the pooled
model, for a propeller without a known series) has the pooled model's residuals;
``fitted-series`` (a propeller whose series has an offset) those of the model with series
offsets, over the 230 plausible propellers whose series has one (:func:`series_known`)."""
