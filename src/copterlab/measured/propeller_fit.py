"""Error of the thesis propeller formula against the UIUC static tests, and its refit.

The thesis formula (eqs 3.3-3.5, ``copterlab.physics.propeller``) predicts one C_T and one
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

from dataclasses import dataclass, fields, replace

import numpy as np

from copterlab.measured import MeasuredDataError
from copterlab.physics import propeller as prop
from copterlab.physics.constants import PropellerConstants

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
            row = {"bin": f"{lo:g}-{hi:g}" if np.isfinite(hi) else f">={lo:g}",
                   "propellers": int(len(sel))}
            for name in ("thrust", "torque"):
                e = sel[f"{name}_error"].to_numpy()
                row[f"{name}_median"] = float(np.median(np.abs(e)))
                row[f"{name}_p90"] = float(np.percentile(np.abs(e), 90))
                row[f"{name}_bias"] = float(np.median(e))
            rows.append(row)
        return pd.DataFrame(rows)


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


def cross_validated_errors(data, folds: int = 5, exclude_doubtful: bool = True,
                           label: str = "refit (cross-validated)") -> PropellerErrors:
    """Out-of-fold errors of the refit: propeller id p is in fold (p − 1) mod ``folds``,
    and is predicted by constants fitted on the other folds."""
    ids = data.propellers.index.to_numpy()
    if not 2 <= folds <= max(2, len(ids)):
        raise MeasuredDataError(f"cross-validation needs 2 to {max(2, len(ids))} folds (the "
                                f"number of propellers), got {folds}")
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
    """``copterlab validate propellers``: the formula against measured data.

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
        Out-of-fold errors (5 folds by propeller).
    shipped : PropellerErrors
        :data:`UIUC_REFIT_CONSTANTS` (the ``refit`` model option) on this data.
    """

    source: str
    formula: PropellerErrors
    refit: RefitResult
    refit_in_sample: PropellerErrors
    refit_cross_validated: PropellerErrors
    shipped: PropellerErrors

    def summary_table(self):
        """One row per model: propeller and point medians and p90 of |error| (fractions)."""
        import pandas as pd

        rows = []
        for e in (self.formula, self.refit_in_sample, self.refit_cross_validated, self.shipped):
            s = e.summary()
            rows.append({"model": e.label, "propellers": s["propellers"],
                         **{f"{q}_{k}": s[q][k] for q in ("thrust", "torque")
                            for k in ("median", "p90", "bias", "point_median", "point_p90")}})
        return pd.DataFrame(rows)

    def to_dict(self) -> dict:
        """JSON-ready summary (errors as fractions)."""
        return {
            "source": self.source,
            "fitted_constants": {f.name: getattr(self.refit.constants, f.name)
                                 for f in fields(self.refit.constants)},
            "fit_propellers": self.refit.propellers,
            "fit_points": self.refit.points,
            "models": [e.summary() for e in (self.formula, self.refit_in_sample,
                                             self.refit_cross_validated, self.shipped)],
            "by_pitch_ratio": {e.label: e.by_pitch_ratio().to_dict(orient="records")
                               for e in (self.formula, self.refit_cross_validated)},
        }


def validate_propellers(data, folds: int = 5) -> ValidationReport:
    """Compare the formula, the refit (in sample and cross-validated) and the shipped refit
    constants with measured static coefficients."""
    fit = refit(data)
    return ValidationReport(
        data.source,
        formula_errors(data, PropellerConstants(), "formula (thesis Table 2)"),
        fit,
        formula_errors(data, fit.constants, "refit (in sample)"),
        cross_validated_errors(data, folds),
        formula_errors(data, UIUC_REFIT_CONSTANTS, "refit (shipped constants)"),
    )
