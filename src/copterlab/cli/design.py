"""``copterlab design``: the component search over a catalog (the main job).

With no arguments: the thesis catalog, 3, 4 and 6 rotors, the default mode, and per rotor
count the best set for each objective with its components and metrics, the way the thesis
presents its results.
"""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli import app
from copterlab.cli.evaluate import FALLBACK_HELP, PROPELLER_MODEL_HELP, propeller_model_summary

PARETO_ROWS = 40
"""Most rows of a printed Pareto table; a longer front is shown evenly spaced."""

_OBJECTIVE_LABELS = {
    "max_hover_endurance": "max hover endurance",
    "min_cost": "min cost",
    "max_endurance_per_cost": "max endurance/cost",
    "max_efficiency": "max efficiency",
    "max_efficiency_per_cost": "max efficiency/cost",
    "max_thrust": "max thrust",
    "max_payload": "max payload",
    "max_payload_per_cost": "max payload/cost",
    "max_pitch": "max pitch",
    "max_speed": "max speed",
    "max_distance": "max distance",
    "max_distance_per_cost": "max distance/cost",
    "min_mass": "min mass",
    "best_criterion": "best by P",
}


_METRIC_HEADERS = ("t_hover\n\\[min]", "η\n\\[%]", "T_max\n\\[N]", "payload\n\\[kg]",
                   "θ_max\n\\[°]", "V_max\n\\[m/s]", "Z_max\n\\[m]", "mass\n\\[kg]",
                   "cost\n\\[USD]", "P")


def _rotor_table(r, mode: str, part: slice = slice(None), continued: bool = False):
    """The best set per objective; ``part``: which metric columns (the compact layout
    prints the table in two parts that each fit the terminal)."""
    from rich.table import Table

    title = (f"n = {r.rotors} rotors ({mode} mode): {r.total_sets:,} sets, "
             f"{r.feasible_sets:,} feasible")
    if r.admissible_sets != r.feasible_sets:
        title += f", {r.admissible_sets:,} meet the requirements"
    if r.evaluated_sets != r.total_sets:
        title += f" [interrupted after {r.evaluated_sets:,} sets]"
    if continued:
        title = f"n = {r.rotors} rotors, continued"
    table = Table(title=title, title_justify="left", padding=(0, 1))
    table.add_column("objective", no_wrap=True)
    table.add_column("set (b,e,m,p)", no_wrap=True)
    headers = list(_METRIC_HEADERS)
    if mode == "thesis":
        headers[4] += "*"
    for name in headers[part]:
        table.add_column(name, justify="right", no_wrap=True)
    import math

    # thesis mode shows θ_max as the thesis does: rounded to 0.01 rad, then in degrees
    def pitch(rad):
        return round(rad, 2) if mode == "thesis" else rad

    for name, s in r.best.items():
        label = _OBJECTIVE_LABELS.get(name, name)
        if s is None:
            table.add_row(label, "-", *["-"] * len(headers[part]))
            continue
        m = s.metrics
        cells = [
            f"{m['hover_endurance_min']:.2f}", f"{100 * m['efficiency']:.2f}",
            f"{m['max_thrust_per_rotor_n']:.2f}", f"{m['payload_kg']:.3f}",
            f"{math.degrees(pitch(m['max_pitch_rad'])):.2f}", f"{m['max_speed_m_s']:.2f}",
            f"{m['max_distance_m']:.1f}", f"{m['mass_kg']:.4f}", f"{m['cost_usd']:.2f}",
            "" if s.criterion is None else f"{s.criterion:.3f}"]
        table.add_row(label, f"{s.battery},{s.esc},{s.motor},{s.propeller}", *cells[part])
    return table


def _print_rotor_table(console, r, mode: str) -> None:
    """One table when it fits the console's width, else the compact layout: the metric
    columns split over as many tables as it takes (each with the objective and the set)
    so that no cell is cut."""
    from rich.measure import Measurement

    wide = console.options.update(width=10_000, max_width=10_000)

    def fits(table) -> bool:
        return Measurement.get(console, wide, table).maximum <= console.width

    total = len(_METRIC_HEADERS)
    start = 0
    while start < total:
        stop = total
        while stop > start + 1 and not fits(_rotor_table(r, mode, slice(start, stop),
                                                         continued=start > 0)):
            stop -= 1
        console.print(_rotor_table(r, mode, slice(start, stop), continued=start > 0))
        start = stop


def _rejections(r) -> str:
    parts = [f"{name} {count:,}" for name, count in r.rejected_by_check.items() if count]
    return "rejected (first failing check): " + (", ".join(parts) if parts else "none")


def _sets_table(title, sets):
    from rich.table import Table

    table = Table(title=title, title_justify="left", padding=(0, 1))
    for name in ("#", "set (b,e,m,p)", "t_hover\n[min]", "payload\n[kg]", "Z_max\n[m]",
                 "mass\n[kg]", "cost\n[USD]", "P"):
        table.add_column(name.replace("[", "\\["), justify="right", no_wrap=True)
    for q, s in enumerate(sets, 1):
        m = s.metrics
        table.add_row(str(q), f"{s.battery},{s.esc},{s.motor},{s.propeller}",
                      f"{m['hover_endurance_min']:.2f}", f"{m['payload_kg']:.3f}",
                      f"{m['max_distance_m']:.1f}", f"{m['mass_kg']:.4f}",
                      f"{m['cost_usd']:.2f}",
                      "" if s.criterion is None else f"{s.criterion:.3f}")
    return table


class _Progress:
    """A rich progress bar on stderr that appears once a search takes more than a moment."""

    def __init__(self, delay_s: float = 0.4):
        import time

        self.start = time.perf_counter()
        self.delay_s = delay_s
        self.bar = None
        self.task = None

    def __call__(self, done: int, total: int) -> None:
        import time

        if self.bar is None:
            if time.perf_counter() - self.start < self.delay_s or done >= total:
                return
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(TextColumn("searching sets"), BarColumn(),
                                MofNCompleteColumn(), TimeRemainingColumn(),
                                console=Console(stderr=True), transient=True)
            self.bar.start()
            self.task = self.bar.add_task("search", total=total)
        self.bar.update(self.task, completed=done, total=total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


@app.command()
def design(
    mode: Annotated[str, typer.Option(
        "--mode", help="thesis: exactly the thesis program (sets that cannot hover stay "
        "feasible); default: also reject them.")] = "default",
    rotors: Annotated[str, typer.Option(
        "--rotors", help="Rotor counts, comma-separated (each ≥ 3).")] = "3,4,6",
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Catalog folder or workbook (default: the thesis catalog).")] = None,
    weights: Annotated[str, typer.Option(
        "--weights", help="Weights of P: hover endurance, cost, efficiency, payload, speed, "
        "distance.")] = "4,1,1,4,1,2",
    require: Annotated[list[str] | None, typer.Option(
        "--require", help="Constraint on a metric, e.g. 'payload_kg>=1' (repeatable; "
        ">=, <=, >, <).")] = None,
    pareto: Annotated[str, typer.Option(
        "--pareto", help="Pareto objectives metric:max|min, comma-separated; '' for none.")
    ] = "payload_kg:max,cost_usd:min",
    top: Annotated[int, typer.Option("--top", help="Also list the top K sets.")] = 0,
    by: Annotated[str, typer.Option(
        "--by", help="Objective of --top (e.g. max_distance, min_cost, best_criterion).")
    ] = "best_criterion",
    mass_model: Annotated[str, typer.Option(
        "--mass-model", help="program: m_af + 1.25·(m_b + n·(m_p+m_m+m_e)); eq3.19: the "
        "battery outside the 1.25 factor.")] = "program",
    propeller_model: Annotated[str, typer.Option(
        "--propeller-model", help=PROPELLER_MODEL_HELP)] = "formula",
    fallback: Annotated[str | None, typer.Option("--fallback", help=FALLBACK_HELP)] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Folder for plots (PNG) and tables (CSV).")] = None,
    parquet: Annotated[bool, typer.Option(
        "--parquet", help="With --out: write every feasible set to feasible_sets.parquet.")
    ] = False,
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the results as JSON to this file.")] = None,
    theta_search: Annotated[str, typer.Option(
        "--theta-search", help="fast (bisection on the unimodal distance curve, verified "
        "exact on the thesis catalog; use scan to check another catalog) or scan (reference "
        "linear scan). Propellers with measured tables always take the scan.")
    ] = "fast",
    threads: Annotated[int, typer.Option(
        "--threads", help="1, or 2 to run the next chunk on a second thread (same results).")
    ] = 1,
) -> None:
    """Search every (battery, ESC, motor, propeller) set of a catalog for each rotor count
    and print the best set per objective (the thesis's component optimisation)."""
    from rich.console import Console
    from rich.markup import escape

    from copterlab.errors import CopterlabError

    console = Console()  # the terminal's width ($COLUMNS; 80 when it cannot be told)
    progress = _Progress()
    try:
        from copterlab.catalog import load_catalog
        from copterlab.design.options import DesignOptions, propeller_model_options
        from copterlab.design.search import search

        try:
            rotor_list = [int(t) for t in rotors.split(",") if t.strip()]
        except ValueError:
            raise CopterlabError(f"--rotors must be integers separated by commas, got "
                                 f"{rotors!r}") from None
        if parquet and out is None:
            raise CopterlabError("--parquet needs --out DIR")
        from copterlab.io import check_writable, write_json

        # refuse an unwritable output before the search, not after it
        if json_path is not None:
            check_writable(json_path)
        if out is not None:
            check_writable(out, folder=True)
        options = DesignOptions(mode=mode, mass_model=mass_model,
                                **propeller_model_options(propeller_model, fallback))
        cat = load_catalog(catalog)
        parquet_path = out / "feasible_sets.parquet" if (parquet and out is not None) else None
        result = search(cat, rotors=rotor_list, options=options, weights=weights,
                        requirements=require or (), pareto=pareto or None, top=top,
                        top_by=by, parquet_path=parquet_path, progress=progress,
                        theta_search=theta_search, threads=threads,
                        sample_rows=200_000 if out is not None else 0)
        progress.close()
        console.print(f"catalog: {escape(cat.source)}")
        console.print(f"mode: [bold]{options.mode}[/] "
                      + ("(the thesis program: sets that cannot hover stay feasible)"
                         if options.thesis_mode else
                         "(sets that cannot hover are rejected; --mode thesis reproduces "
                         "the thesis)")
                      + f", mass model {options.mass_model}, propeller model "
                      f"{propeller_model}, weights of P "
                      f"{','.join(f'{w:g}' for w in result.weights)}", highlight=False)
        console.print(propeller_model_summary(propeller_model, fallback,
                                              result.coefficient_sources), highlight=False)
        if result.requirements:
            console.print("requirements: " + ", ".join(str(q) for q in result.requirements),
                          highlight=False)
        for r in result.rotors.values():
            _print_rotor_table(console, r, options.mode)
            if options.thesis_mode:
                console.print("* θ_max rounded to 0.01 rad, then in degrees, as the thesis "
                              "tables show it (--json has the exact angle)", highlight=False)
            console.print(_rejections(r), highlight=False)
            if r.pareto:
                axes = ", ".join(str(o) for o in result.pareto_objectives)
                first = result.pareto_objectives[0].metric
                front = sorted(r.pareto, key=lambda s, _m=first: s.metrics[_m])
                shown = front if len(front) <= PARETO_ROWS else [
                    front[round(k * (len(front) - 1) / (PARETO_ROWS - 1))]
                    for k in range(PARETO_ROWS)]
                more = ("" if len(shown) == len(front) else
                        f" ({len(shown)} shown, evenly spaced; all in --json and --out)")
                console.print(_sets_table(
                    f"Pareto front ({axes}) of n = {r.rotors}: {len(front)} sets, by "
                    f"{first}{more}", shown))
            if r.top:
                console.print(_sets_table(f"top {len(r.top)} by {by}", r.top))
        total = sum(r.evaluated_sets for r in result.rotors.values())
        console.print(f"{total:,} sets in {result.seconds:.2f} s", highlight=False)
        if not result.complete:
            console.print("[bold yellow]interrupted[/]: the results cover the sets done")
        if json_path is not None:
            write_json(json_path, result.to_json_dict())
            console.print(f"wrote {escape(str(json_path))}")
        if out is not None:
            from copterlab.report.search_plots import (
                plot_endurance_vs_payload,
                plot_metrics_vs_cost,
                plot_pareto,
                write_tables,
            )

            written = write_tables(result, out)
            written += plot_metrics_vs_cost(result, out)
            for extra in (plot_pareto(result, out),
                          plot_endurance_vs_payload(cat, result, out)):
                if extra is not None:
                    written.append(extra)
            if parquet_path is not None:
                written.append(parquet_path)
            console.print(f"wrote {len(written)} files to {escape(str(out))}")
        if not result.complete:
            raise typer.Exit(130)
    except CopterlabError as e:
        progress.close()
        typer.echo(str(e), err=True)
        raise typer.Exit(2) from None
