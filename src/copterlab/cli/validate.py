"""``copterlab validate propellers``: the propeller models (thesis formula, its refit, the
fitted static model) against the UIUC static tests, cross-validated; ``copterlab validate
bench``: the model against a thrust-stand sweep."""

import math
from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import WholeSentenceGroup, app
from copterlab.cli._command import check_outputs, command, options
from copterlab.cli._stand import CommandMaxOption, CommandMinOption, StandAirDensityOption
from copterlab.physics.constants import SEA_LEVEL_AIR_DENSITY

validate_app = typer.Typer(help="Compare copterlab's models with measured data.",
                           no_args_is_help=True, cls=WholeSentenceGroup)
app.add_typer(validate_app, name="validate")

UIUC_ENV = "COPTERLAB_UIUC"
"""Environment variable with the path of the UIUC static-propeller CSV."""

NoPlotOption = Annotated[bool, typer.Option("--no-plot", help="Do not write the plot.")]


@options
class PropellersOptions:
    uiuc: Annotated[Path | None, typer.Option(
        "--uiuc", envvar=UIUC_ENV, show_envvar=True,
        help="UIUC static-propeller CSV (not bundled: give its path or set the environment "
        "variable).")] = None
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="PNG of the errors.")] = Path("propeller_validation.png")
    no_plot: NoPlotOption = False
    folds: Annotated[int, typer.Option(
        "--folds", help="Folds of the by-propeller cross-validation of the refit.")] = 5
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the report as JSON to this file.")] = None


@command(validate_app, PropellersOptions, name="propellers")
def propellers(o: PropellersOptions) -> None:
    """Error of every propeller model's C_T and C_M (= C_P/2π) against every UIUC
    propeller: the thesis formula, its refit and the fitted static model, in sample and
    leave-one-propeller-out; median, 90th percentile, by pitch/diameter ratio and blade
    count."""
    from rich.console import Console

    from copterlab.errors import CopterlabError
    from copterlab.io import write_json
    from copterlab.measured.propeller_fit import validate_propellers
    from copterlab.measured.uiuc import read_uiuc

    console = Console()
    if o.uiuc is None:
        raise CopterlabError(
            f"no UIUC data: give --uiuc PATH or set {UIUC_ENV} to the UIUC static "
            f"propeller CSV (copterlab does not bundle it)")
    plot = None if o.no_plot else o.plot
    check_outputs((plot, False), (o.json_path, False))
    data = read_uiuc(o.uiuc)
    with console.status("fitting and cross-validating the propeller models"):
        report = validate_propellers(data, folds=o.folds)
    props = data.propellers
    doubtful = list(props.loc[props["doubtful"], "key"])
    console.print(f"{o.uiuc}: {len(props)} propellers, {len(data.points)} points"
                  + (f"; {len(doubtful)} with doubtful geometry ({', '.join(doubtful)}) "
                     f"are kept in the statistics but left out of the fit"
                     if doubtful else ""), highlight=False)
    console.print(_summary_table(report))
    console.print(_leave_one_out_table(report, props))
    for table in _binned_tables(report):
        console.print(table)
    for line in _fit_lines(report):
        console.print(line, highlight=False)
    if plot is not None:
        from copterlab.report.measured_plots import plot_propeller_validation

        console.print(f"wrote {plot_propeller_validation(report, plot)}")
    if o.json_path is not None:
        write_json(o.json_path, report.to_dict())
        console.print(f"wrote {o.json_path}")


def _table(title: str, columns, left: str | None = None, no_wrap: bool = False):
    """A left-titled table with these column heads (right-aligned but ``left``)."""
    from rich.table import Table
    from rich.text import Text

    t = Table(title=title, title_justify="left")
    for name in columns:
        t.add_column(Text(name), justify="left" if name == left else "right",
                     no_wrap=no_wrap)
    return t


def _summary_table(report):
    t = _table("|model/measured − 1| in % over propellers (over points); bias: median "
               "signed error", ("model", "C_T\nmedian", "C_T\np90", "C_T\nbias",
                                "C_M\nmedian", "C_M\np90", "C_M\nbias"), left="model")
    for _, r in report.summary_table().iterrows():
        t.add_row(r.model,
                  f"{100 * r.thrust_median:.1f} ({100 * r.thrust_point_median:.1f})",
                  f"{100 * r.thrust_p90:.1f} ({100 * r.thrust_point_p90:.1f})",
                  f"{100 * r.thrust_bias:+.1f}",
                  f"{100 * r.torque_median:.1f} ({100 * r.torque_point_median:.1f})",
                  f"{100 * r.torque_p90:.1f} ({100 * r.torque_point_p90:.1f})",
                  f"{100 * r.torque_bias:+.1f}")
    return t


def _leave_one_out_table(report, props):
    loo = report.leave_one_out
    known = (loo["fitted-series, series known"].summary()["propellers"]
             if "fitted-series, series known" in loo else 0)
    t = _table(f"leave-one-propeller-out error in % (every propeller predicted by the model "
               f"fitted without it): all {len(props)} propellers (and the "
               f"{int((~props['doubtful']).sum())} with plausible geometry); 'series known': "
               f"the {known} whose series has an offset. The default mode uses fitted-series "
               f"for a propeller with a known series, the pooled fitted for one without",
               ("model", "C_T\nmedian", "C_T\np90", "C_M\nmedian", "C_M\np90"), left="model",
               no_wrap=True)
    for model, errs in loo.items():
        for s, label in ((errs.summary(), model),
                         (errs.summary(doubtful=False), "  plausible geometry")):
            t.add_row(label, *(f"{100 * s[q][k]:.1f}" for q in ("thrust", "torque")
                               for k in ("median", "p90")))
    return t


def _binned_tables(report) -> list:
    """The leave-one-out errors of each model by H/D and by blade count."""
    tables = []
    for kind, column in (("pitch/diameter H/D", "H/D"), ("blade count", "B")):
        for model, errs in report.leave_one_out.items():
            if "series known" in model:
                continue
            frame = (errs.by_pitch_ratio() if column == "H/D" else errs.by_blades())
            t = _table(f"{errs.label}, by {kind}, errors in %",
                       (column, "props", "C_T\nmedian", "C_T\np90", "C_T\nbias",
                        "C_M\nmedian", "C_M\np90", "C_M\nbias"))
            for _, r in frame.iterrows():
                t.add_row(r.bin, str(r.propellers), f"{100 * r.thrust_median:.1f}",
                          f"{100 * r.thrust_p90:.1f}", f"{100 * r.thrust_bias:+.1f}",
                          f"{100 * r.torque_median:.1f}", f"{100 * r.torque_p90:.1f}",
                          f"{100 * r.torque_bias:+.1f}")
            tables.append(t)
    return tables


def _fit_lines(report) -> list[str]:
    """The refit's constants, the fitted model's RMS and the series offsets."""
    c = report.refit.constants
    f = report.fitted
    lines = [f"refit on {report.refit.propellers} propellers, {report.refit.points} points: "
             f"ε = {c.downwash_correction:.5g}, α0 = {c.zero_lift_angle_rad:.5g} rad, "
             f"C_fd = {c.zero_lift_drag:.5f}, e = {c.oswald_efficiency:.5g} (select with "
             f"propeller model 'refit')",
             f"fitted static model on {f.propellers} propellers: RMS of ln(model/measured) "
             f"{f.rms_log_thrust:.3f} (C_T), {f.rms_log_torque:.3f} (C_M) (propeller model "
             f"'fitted', the default mode's fallback where a catalog has no measured table)"]
    s = report.series_offsets
    if s.series:
        lines.append(f"series offsets (after the pooled fit, series with >= 2 propellers): "
                     f"{len(s.series)} series, {sum(s.propellers)} propellers; ln C_T offsets "
                     f"{min(s.thrust_log_offset):+.3f} to {max(s.thrust_log_offset):+.3f}, "
                     f"ln C_M {min(s.torque_log_offset):+.3f} to "
                     f"{max(s.torque_log_offset):+.3f}")
    else:
        lines.append("series offsets: none (no UIUC Family with >= 2 propellers in the "
                     "file; fitted-series is the pooled model)")
    t = report.speed_trend
    if t is not None:
        from copterlab import fmt

        lines.append(f"speed trend within a propeller ({t.propellers} propellers, {t.points} "
                     f"points): d ln C_T / d ln(n·D²) = {t.thrust_slope:+.3f} ± "
                     f"{t.thrust_slope_se:.3f}, d ln C_M / d ln(n·D²) = {t.torque_slope:+.3f} "
                     f"± {t.torque_slope_se:.3f}; the static models describe the median test "
                     f"condition n·D² = {fmt.num(math.exp(t.median_log_nd2))} m²/s "
                     f"(docs/measured-data.md)")
    return lines


@options
class BenchSweepOptions:
    file: Annotated[Path, typer.Argument(help="Thrust-stand sweep (rcbenchmark text or an "
                                              "RCbenchmark/Tyto CSV export).")]
    motor: Annotated[int, typer.Option("--motor", help="Motor id.")]
    propeller: Annotated[int, typer.Option("--propeller", help="Propeller id.")]
    esc: Annotated[int | None, typer.Option(
        "--esc", help="ESC id (resistance, switching loss, throttle map); default: an ideal "
        "ESC with σ = throttle.")] = None
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Catalog folder (default: the thesis catalog).")] = None
    voltage: Annotated[float | None, typer.Option(
        "--voltage", help="Supply voltage in V for a sweep without a voltage column.")] = None
    propeller_model: Annotated[str, typer.Option(
        "--propeller-model", help="auto (measured table if the catalog has one, else "
        "the fitted static model), fitted, formula, refit or measured.")] = "auto"
    format: Annotated[str | None, typer.Option(
        "--format", help="rcbenchmark or csv; default: detected.")] = None
    air_density: StandAirDensityOption = SEA_LEVEL_AIR_DENSITY
    command_min: CommandMinOption = 1000.0
    command_max: CommandMaxOption = 2000.0
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="PNG of measured against predicted.")] = Path("bench_validation.png")
    no_plot: NoPlotOption = False
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the errors and the per-point table as JSON.")] = None


@command(validate_app, BenchSweepOptions, name="bench")
def bench_sweep(o: BenchSweepOptions) -> None:
    """Compare a measured sweep with the model's prediction at the sweep's voltages: median
    and p90 error of thrust at command, current at thrust and speed at thrust."""
    from rich.console import Console

    from copterlab.catalog import load_catalog
    from copterlab.design.bench import validate_sweep_catalog
    from copterlab.io import write_json
    from copterlab.measured.thrust_stand import read_thrust_stand

    console = Console()
    plot = None if o.no_plot else o.plot
    check_outputs((plot, False), (o.json_path, False))
    sweep = read_thrust_stand(o.file, o.format)
    cat = load_catalog(o.catalog)
    result = validate_sweep_catalog(sweep, cat, o.motor, o.propeller, o.esc, o.voltage,
                                    o.propeller_model, air_density_kg_m3=o.air_density,
                                    command_min_us=o.command_min,
                                    command_max_us=o.command_max, directory=o.catalog)
    volts = result.points.loc[result.used, "supply_voltage_v"]
    console.print(f"{o.file}: {len(sweep)} rows, {int(result.used.sum())} compared at "
                  f"{volts.min():.3g}-{volts.max():.3g} V "
                  f"({'per-point' if sweep.voltage_v is not None else '--voltage'}); "
                  f"{result.motor}, {result.propeller} ({result.propeller_model}), "
                  f"{result.esc}", highlight=False)
    for note in sweep.notes:
        console.print(note, highlight=False, markup=False)
    excluded = result.points[~result.used]
    if len(excluded):
        console.print("excluded: " + ", ".join(f"line {r.line} ({r.excluded})"
                                               for r in excluded.itertuples()),
                      highlight=False)
    t = _table("|model/measured − 1| over the compared points [%]",
               ("quantity", "median", "p90", "bias (median signed)"), left="quantity")
    for metric, e in result.errors().items():
        t.add_row(metric.replace("_", " "), f"{100 * e['median']:.1f}",
                  f"{100 * e['p90']:.1f}", f"{100 * e['bias']:+.1f}")
    console.print(t)
    if plot is not None:
        from copterlab.report.measured_plots import plot_bench_validation

        console.print(f"wrote {plot_bench_validation(result, plot)}")
    if o.json_path is not None:
        write_json(o.json_path, result.to_dict(), default=float)
        console.print(f"wrote {o.json_path}")
