"""PNG plots of the measured-data commands: the propeller model's error against the UIUC
tests (``copterlab validate propellers``) and a thrust-stand calibration
(``copterlab calibrate``). Matplotlib with the Agg backend; files written atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _figure(rows: int, cols: int, size=(11.0, 8.0)):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(rows, cols, figsize=size, dpi=110)


def _save(fig, path) -> Path:
    from copterlab.io import save_figure

    return save_figure(fig, path, tight=True)


def plot_propeller_validation(report, path) -> Path:
    """Four panels: model against measured C_T and C_M per propeller (formula,
    cross-validated refit and, when the report has them, the leave-one-out fitted model
    without and with series offsets),
    and the relative errors against pitch/diameter ratio.

    Parameters
    ----------
    report : copterlab.measured.propeller_fit.ValidationReport
    path : path of the PNG
    """
    fig, ax = _figure(2, 2)
    models = ((report.formula, "tab:red"), (report.refit_cross_validated, "tab:blue"))
    for key, colour in (("fitted", "tab:green"), ("fitted-series", "tab:purple")):
        if key in getattr(report, "leave_one_out", {}):
            models += ((report.leave_one_out[key], colour),)
    for j, (name, symbol) in enumerate((("thrust", "C_T"), ("torque", "C_M"))):
        a = ax[0, j]
        top = 0.0
        for errs, colour in models:
            p = errs.propellers[~errs.propellers["doubtful"]]
            a.scatter(p[f"{name}_coeff"], p[f"model_{name}_coeff"], s=9, color=colour,
                      alpha=0.7, label=errs.label)
            top = max(top, float(p[f"{name}_coeff"].max()), float(p[f"model_{name}_coeff"].max()))
        a.plot([0, top], [0, top], color="black", lw=0.8, label="model = measured")
        a.set_xlabel(f"measured {symbol} (mean over speeds) [-]")
        a.set_ylabel(f"model {symbol} [-]")
        a.set_title(f"{symbol} per UIUC propeller (doubtful geometry left out)")
        a.legend(fontsize=7)
        b = ax[1, j]
        for errs, colour in models:
            p = errs.propellers[~errs.propellers["doubtful"]]
            b.scatter(p["pitch_ratio"], 100.0 * p[f"{name}_error"], s=9, color=colour,
                      alpha=0.7, label=errs.label)
        b.axhline(0.0, color="black", lw=0.8)
        b.set_xlabel("pitch / diameter H/D [-]")
        b.set_ylabel(f"{symbol} error, model/measured − 1 [%]")
        b.legend(fontsize=7)
    return _save(fig, path)


def plot_calibration(calibration, path) -> Path:
    """Four panels of a calibration: thrust and current against speed (measured, constant
    coefficients, measured table), the per-point C_T and C_M, and the throttle map.

    Parameters
    ----------
    calibration : copterlab.measured.motor_fit.Calibration
    path : path of the PNG
    """
    fig, ax = _figure(2, 2)
    pts = calibration.points[calibration.used]
    order = np.argsort(pts["speed_rpm"].to_numpy())
    rpm = pts["speed_rpm"].to_numpy()[order]

    def line(a, column, label, **kw):
        a.plot(rpm, pts[column].to_numpy()[order], label=label, **kw)

    a = ax[0, 0]
    a.scatter(pts["speed_rpm"], pts["thrust_n"], s=14, color="black", label="measured")
    line(a, "thrust_at_speed_n", "constant C_T", color="tab:red")
    line(a, "thrust_at_speed_table_n", "measured C_T(ω) table", color="tab:blue", ls="--")
    a.set_xlabel("speed [rpm]")
    a.set_ylabel("thrust [N]")
    a.legend(fontsize=7)
    a = ax[0, 1]
    a.scatter(pts["speed_rpm"], pts["current_a"], s=14, color="black", label="measured")
    line(a, "current_at_speed_a", "model, constant C_M", color="tab:red")
    line(a, "current_at_speed_table_a", "model, C_M(ω) table", color="tab:blue", ls="--")
    a.set_xlabel("speed [rpm]")
    a.set_ylabel("supply current [A]")
    a.set_title(f"motor: K_V {calibration.motor.kv_rpm_per_v:.0f} rpm/V, "
                f"R {calibration.motor.resistance_ohm * 1000:.0f} mΩ, "
                f"I0 {calibration.motor.no_load_current_a:.2f} A", fontsize=9)
    a.legend(fontsize=7)
    a = ax[1, 0]
    a.scatter(pts["speed_rpm"], pts["thrust_coeff"], s=14, color="tab:red", label="C_T")
    a.axhline(calibration.propeller.thrust_coeff, color="tab:red", lw=0.8)
    a2 = a.twinx()
    a2.scatter(pts["speed_rpm"], pts["torque_coeff"], s=14, color="tab:blue", marker="s",
               label="C_M")
    a2.axhline(calibration.propeller.torque_coeff, color="tab:blue", lw=0.8)
    a.set_xlabel("speed [rpm]")
    a.set_ylabel("C_T [-] (red)")
    a2.set_ylabel("C_M [-] (blue)")
    a = ax[1, 1]
    tm = calibration.throttle_map
    lo, hi = calibration.command_min_us, calibration.command_max_us
    a.plot(lo + (hi - lo) * tm.throttle, tm.voltage_fraction, color="tab:green",
           marker="o", ms=3, label="calibrated map")
    a.scatter(pts["command_us"], pts["voltage_fraction"], s=10, color="black",
              label="per point")
    a.plot([lo, hi], [0.0, 1.0], color="grey", ls=":", label="thesis σ = u")
    a.set_xlabel("ESC command [µs]")
    a.set_ylabel("ESC output / supply voltage σ [-]")
    a.legend(fontsize=7)
    return _save(fig, path)


def plot_bench_validation(validation, path) -> Path:
    """Three panels of ``copterlab validate bench``: thrust against ESC command, supply
    current against thrust and speed against thrust, measured and predicted.

    Parameters
    ----------
    validation : copterlab.design.bench.BenchValidation
    path : path of the PNG
    """
    fig, ax = _figure(1, 3, size=(14.0, 4.6))
    p = validation.points[validation.used]
    errs = validation.errors()
    panels = (
        ("command_us", "thrust_n", "thrust_at_command_n", "ESC command [µs]", "thrust [N]",
         "thrust_at_command"),
        ("thrust_n", "current_a", "current_at_thrust_a", "thrust [N]", "supply current [A]",
         "current_at_thrust"),
        ("thrust_n", "speed_rpm", "speed_at_thrust_rpm", "thrust [N]", "rotor speed [rpm]",
         "speed_at_thrust"),
    )
    for a, (x, measured, model, xlabel, ylabel, metric) in zip(ax, panels, strict=True):
        order = np.argsort(p[x].to_numpy(), kind="stable")
        a.scatter(p[x], p[measured], s=14, color="black", label="measured")
        a.plot(p[x].to_numpy()[order], p[model].to_numpy()[order], color="tab:red", lw=1.2,
               marker=".", label="model")
        e = errs[metric]
        a.set_title(f"{metric.replace('_', ' ')}: median {100 * e['median']:.1f} %, "
                    f"p90 {100 * e['p90']:.1f} %", fontsize=9)
        a.set_xlabel(xlabel)
        a.set_ylabel(ylabel)
        a.legend(fontsize=8)
    fig.suptitle(f"{Path(validation.source).name}: {validation.motor}, "
                 f"{validation.propeller} ({validation.propeller_model}), {validation.esc}",
                 fontsize=9)
    return _save(fig, path)
