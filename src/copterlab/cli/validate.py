"""``copterlab validate propellers``: the thesis propeller formula against the UIUC static
tests, and its refit."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli import app

validate_app = typer.Typer(help="Compare copterlab's models with measured data.",
                           no_args_is_help=True)
app.add_typer(validate_app, name="validate")

UIUC_ENV = "COPTERLAB_UIUC"
"""Environment variable with the path of the UIUC static-propeller CSV."""


@validate_app.command("propellers")
def propellers(
    uiuc: Annotated[Path | None, typer.Option(
        "--uiuc", envvar=UIUC_ENV, show_envvar=True,
        help="UIUC static-propeller CSV (not bundled: give its path or set the environment "
        "variable).")] = None,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="PNG of the errors.")] = Path("propeller_validation.png"),
    no_plot: Annotated[bool, typer.Option("--no-plot", help="Do not write the plot.")] = False,
    folds: Annotated[int, typer.Option(
        "--folds", help="Folds of the by-propeller cross-validation of the refit.")] = 5,
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the report as JSON to this file.")] = None,
) -> None:
    """Error of the formula's C_T and C_M (= C_P/2π) against every UIUC propeller, before
    and after refitting its constants: median, 90th percentile, by pitch/diameter ratio."""
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    from copterlab.errors import CopterlabError

    console = Console()
    try:
        if uiuc is None:
            raise CopterlabError(
                f"no UIUC data: give --uiuc PATH or set {UIUC_ENV} to the UIUC static "
                f"propeller CSV (copterlab does not bundle it)")
        from copterlab.io import check_writable, write_json
        from copterlab.measured.propeller_fit import validate_propellers

        if plot is not None and not no_plot:
            check_writable(plot)
        if json_path is not None:
            check_writable(json_path)
        from copterlab.measured.uiuc import read_uiuc

        data = read_uiuc(uiuc)
        with console.status("fitting and cross-validating the propeller constants"):
            report = validate_propellers(data, folds=folds)
        props = data.propellers
        doubtful = list(props.loc[props["doubtful"], "key"])
        console.print(f"{uiuc}: {len(props)} propellers, {len(data.points)} points"
                      + (f"; {len(doubtful)} with doubtful geometry ({', '.join(doubtful)}) "
                         f"are kept in the statistics but left out of the fit"
                         if doubtful else ""), highlight=False)
        summary = Table(title="|model/measured − 1| in % over propellers (over points); "
                              "bias: median signed error", title_justify="left")
        for name in ("model", "C_T\nmedian", "C_T\np90", "C_T\nbias", "C_M\nmedian",
                     "C_M\np90", "C_M\nbias"):
            summary.add_column(Text(name), justify="left" if name == "model" else "right")
        for _, r in report.summary_table().iterrows():
            summary.add_row(
                r.model,
                f"{100 * r.thrust_median:.1f} ({100 * r.thrust_point_median:.1f})",
                f"{100 * r.thrust_p90:.1f} ({100 * r.thrust_point_p90:.1f})",
                f"{100 * r.thrust_bias:+.1f}",
                f"{100 * r.torque_median:.1f} ({100 * r.torque_point_median:.1f})",
                f"{100 * r.torque_p90:.1f} ({100 * r.torque_point_p90:.1f})",
                f"{100 * r.torque_bias:+.1f}")
        console.print(summary)
        for errs in (report.formula, report.refit_cross_validated):
            t = Table(title=f"{errs.label}, by pitch/diameter H/D, errors in %",
                      title_justify="left")
            for name in ("H/D", "props", "C_T\nmedian", "C_T\np90", "C_T\nbias",
                         "C_M\nmedian", "C_M\np90", "C_M\nbias"):
                t.add_column(Text(name), justify="right")
            for _, r in errs.by_pitch_ratio().iterrows():
                t.add_row(r.bin, str(r.propellers), f"{100 * r.thrust_median:.1f}",
                          f"{100 * r.thrust_p90:.1f}", f"{100 * r.thrust_bias:+.1f}",
                          f"{100 * r.torque_median:.1f}", f"{100 * r.torque_p90:.1f}",
                          f"{100 * r.torque_bias:+.1f}")
            console.print(t)
        c = report.refit.constants
        console.print(f"refit on {report.refit.propellers} propellers, {report.refit.points} "
                      f"points: ε = {c.downwash_correction:.5g}, α0 = "
                      f"{c.zero_lift_angle_rad:.5g} rad, C_fd = {c.zero_lift_drag:.5f}, "
                      f"e = {c.oswald_efficiency:.5g} (select with propeller model 'refit')",
                      highlight=False)
        if plot is not None and not no_plot:
            from copterlab.report.measured_plots import plot_propeller_validation

            console.print(f"wrote {plot_propeller_validation(report, plot)}")
        if json_path is not None:
            write_json(json_path, report.to_dict())
            console.print(f"wrote {json_path}")
    except CopterlabError as e:
        typer.echo(str(e), err=True)
        raise typer.Exit(2) from None
