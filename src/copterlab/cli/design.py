"""``copterlab design``: the component search over a catalog (the main job).

With no arguments: the thesis catalog, 3, 4 and 6 rotors, the default mode, and per rotor
count the best set for each objective with its components and metrics, the way the thesis
presents its results.
"""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import EXIT_INTERRUPTED, app
from copterlab.cli._cluster import SchedulerOption, WorkersOption
from copterlab.cli._command import command, options
from copterlab.cli._propeller import (
    FallbackOption,
    MassModelOption,
    PropellerModelOption,
    models_in_force,
    propeller_model_summary,
)
from copterlab.units import DEG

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
    from copterlab.cli._table import TextTable as Table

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
            f"{pitch(m['max_pitch_rad']) / DEG:.2f}", f"{m['max_speed_m_s']:.2f}",
            f"{m['max_distance_m']:.1f}", f"{m['mass_kg']:.4f}", _cost(m['cost_usd']),
            "" if s.criterion is None else f"{s.criterion:.3f}"]
        table.add_row(label, f"{s.battery},{s.esc},{s.motor},{s.propeller}", *cells[part])
    return table


def _print_split(console, make, columns: int) -> None:
    """Print ``make(part, continued)`` as one table when it fits the console's width, else
    the compact layout: the metric columns split over as many tables as it takes (each with
    the objective and the set) so that no cell is cut."""
    def fits(table) -> bool:
        return table.width <= console.width

    start = 0
    while start < columns:
        # a table's width grows with its columns: bisect for the widest part that fits
        if fits(make(slice(start, columns), start > 0)):
            stop = columns
        else:
            low, high = start + 1, columns - 1  # low: known to be printed; high: candidate
            while low < high:
                middle = (low + high + 1) // 2
                if fits(make(slice(start, middle), start > 0)):
                    low = middle
                else:
                    high = middle - 1
            stop = low
        console.print(make(slice(start, stop), start > 0))
        start = stop


def _print_rotor_table(console, r, mode: str) -> None:
    """The best-set table of a rotor count, split to fit the terminal (:func:`_print_split`)."""
    _print_split(console, lambda part, continued: _rotor_table(r, mode, part, continued),
                 len(_METRIC_HEADERS))


def _cost(value: float) -> str:
    """A set's cost, or "?" when a part's price is unknown (NaN)."""
    return "?" if value != value else f"{value:.2f}"


_KINDS = (("battery", "batteries"), ("esc", "escs"), ("motor", "motors"),
          ("propeller", "propellers"))


def _parts_table(cat, sets):
    """The named parts of ``sets`` (id and name per table), or None when the catalog has no
    names (the thesis catalog)."""
    from rich.markup import escape
    from rich.table import Table

    named = {table: dict(zip(cat.core(table).ids.tolist(), cat.core(table)["name"],
                             strict=True))
             for _, table in _KINDS if "name" in cat.core(table)}
    if not named:
        return None
    table = Table(title="parts of the sets above", title_justify="left", padding=(0, 1),
                  show_header=True)
    table.add_column("part", no_wrap=True)
    table.add_column("id", justify="right", no_wrap=True)
    table.add_column("name")
    for kind, name in _KINDS:
        if name not in named:
            continue
        ids = sorted({getattr(s, kind) for s in sets if s is not None})
        for pid in ids:
            text = named[name].get(pid)
            table.add_row(kind, str(pid), escape("" if text is None or text != text
                                                 else str(text)))
    return table


def _unknown_cost_note(r, result) -> str | None:
    """How many sets of unknown cost the cost-based picks skipped (None: no such set)."""
    if not r.unknown_cost_sets:
        return None
    skipped = ["the per-cost objectives"]
    if result.weights[1] > 0:
        skipped.append("P")
    if any(o.metric == "cost_usd" for o in result.pareto_objectives):
        skipped.append("the Pareto front")
    note = (f"{r.unknown_cost_sets:,} of the {r.admissible_sets:,} sets have an unknown cost "
            f"(a part without a price): {', '.join(skipped)} skipped them")
    if result.cost_term_dropped:
        note += ("; no set has a known price, so P ranks by its other five terms (cost "
                 "weight 0)")
    return note


_BAND_COLUMNS = (("t_hover\n\\[min]", "hover_endurance_min", ".2f", 1.0),
                 ("T_max\n\\[N]", "max_thrust_per_rotor_n", ".2f", 1.0),
                 ("payload\n\\[kg]", "payload_kg", ".3f", 1.0),
                 ("V_max\n\\[m/s]", "max_speed_m_s", ".2f", 1.0),
                 ("Z_max\n\\[m]", "max_distance_m", ".0f", 1.0),
                 ("η\n\\[%]", "efficiency", ".1f", 100.0))


def _pick_bands(catalog, result, options) -> dict:
    """Bands of every distinct pick of every rotor count, in one batched evaluation:
    ``{(b, e, m, p, n): {metric: (low, high)}}``."""
    from copterlab.design.uncertainty import build_bands

    keys = list(dict.fromkeys((s.battery, s.esc, s.motor, s.propeller, r.rotors)
                              for r in result.rotors.values()
                              for s in r.best.values() if s is not None))
    return {key: band.band() for key, band in zip(
        keys, build_bands(catalog, keys, options), strict=True)}


def _band_table(r, cache, part: slice = slice(None), continued: bool = False):
    """Bands (p10–p90) of each pick of a rotor count (``part``: which metric columns, as in
    :func:`_rotor_table`): the table and ``{objective: band}``."""
    from copterlab.cli._table import TextTable as Table
    from copterlab.design.uncertainty import DEFAULT_SAMPLES

    title = (f"n = {r.rotors}: uncertainty bands of the picks, p10–p90 of "
             f"{DEFAULT_SAMPLES} perturbed evaluations (propeller model error, "
             f"K_V ±5 %, R_m ±10 %, capacity ±5 %)")
    if continued:
        title = f"n = {r.rotors}: uncertainty bands, continued"
    table = Table(title=title, title_justify="left", padding=(0, 1))
    table.add_column("objective", no_wrap=True)
    table.add_column("set (b,e,m,p)", no_wrap=True)
    columns = _BAND_COLUMNS[part]
    for head, *_ in columns:
        table.add_column(head, justify="right", no_wrap=True)
    picked = {}
    for name, s in r.best.items():
        if s is None:
            continue
        key = (s.battery, s.esc, s.motor, s.propeller, r.rotors)
        picked[name] = cache[key]
        table.add_row(_OBJECTIVE_LABELS.get(name, name), ",".join(map(str, key[:4])),
                      *[_band_text(cache[key], m, f, k) for _, m, f, k in columns])
    return table, picked


def _band_text(band: dict, metric: str, fmt: str, scale: float) -> str:
    """``low–high`` of a metric's band, formatted like its value; "-" without a band."""
    if metric not in band:
        return "-"
    low, high = band[metric]
    return f"{format(scale * low, fmt)}–{format(scale * high, fmt)}"


def _print_band_table(console, r, cache) -> dict:
    """The band table of a rotor count, split to fit the terminal; ``{objective: band}``."""
    _print_split(console, lambda part, continued: _band_table(r, cache, part, continued)[0],
                 len(_BAND_COLUMNS))
    return _band_table(r, cache)[1]


def _rejections(r) -> str:
    parts = [f"{name} {count:,}" for name, count in r.rejected_by_check.items() if count]
    return "rejected (first failing check): " + (", ".join(parts) if parts else "none")


def _sets_table(title, sets):
    from copterlab.cli._table import TextTable as Table

    table = Table(title=title, title_justify="left", padding=(0, 1))
    for name in ("#", "set (b,e,m,p)", "t_hover\n[min]", "payload\n[kg]", "Z_max\n[m]",
                 "mass\n[kg]", "cost\n[USD]", "P"):
        table.add_column(name.replace("[", "\\["), justify="right", no_wrap=True)
    for q, s in enumerate(sets, 1):
        m = s.metrics
        table.add_row(str(q), f"{s.battery},{s.esc},{s.motor},{s.propeller}",
                      f"{m['hover_endurance_min']:.2f}", f"{m['payload_kg']:.3f}",
                      f"{m['max_distance_m']:.1f}", f"{m['mass_kg']:.4f}",
                      _cost(m['cost_usd']),
                      "" if s.criterion is None else f"{s.criterion:.3f}")
    return table


def _partial_paths(json_path, out):
    """Where an interrupted search writes: ``NAME.partial.json`` and ``DIR/partial/``."""
    if json_path is not None:
        json_path = json_path.with_name(f"{json_path.stem}.partial{json_path.suffix}")
    return json_path, (out / "partial" if out is not None else None)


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


@options
class DesignCommandOptions:
    mode: Annotated[str, typer.Option(
        "--mode", help="thesis: exactly the thesis program (sets that cannot hover stay "
        "feasible); default: also reject them.")] = "default"
    rotors: Annotated[str, typer.Option(
        "--rotors", help="Rotor counts, comma-separated (each ≥ 3).")] = "3,4,6"
    catalog: Annotated[Path | None, typer.Option(
        "--catalog", help="Catalog folder or workbook, or a built-in catalog: thesis "
        "(default) or market (real parts).")] = None
    weights: Annotated[str, typer.Option(
        "--weights", help="Weights of P: hover endurance, cost, efficiency, payload, speed, "
        "distance.")] = "4,1,1,4,1,2"
    require: Annotated[list[str] | None, typer.Option(
        "--require", help="Constraint on a metric, e.g. 'payload_kg>=1' (repeatable; "
        ">=, <=, >, <).")] = None
    pareto: Annotated[str, typer.Option(
        "--pareto", help="Pareto objectives metric:max|min, comma-separated; '' for none.")
    ] = "payload_kg:max,cost_usd:min"
    top: Annotated[int, typer.Option("--top", help="Also list the top K sets.")] = 0
    by: Annotated[str, typer.Option(
        "--by", help="Objective of --top (e.g. max_distance, min_cost, best_criterion).")
    ] = "best_criterion"
    mass_model: MassModelOption = "program"
    propeller_model: PropellerModelOption = None
    fallback: FallbackOption = None
    out: Annotated[Path | None, typer.Option(
        "--out", help="Folder for plots (PNG) and tables (CSV).")] = None
    parquet: Annotated[bool, typer.Option(
        "--parquet", help="With --out: write every feasible set to feasible_sets.parquet.")
    ] = False
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the results as JSON to this file.")] = None
    theta_search: Annotated[str, typer.Option(
        "--theta-search", help="fast (bisection on the unimodal distance curve, verified "
        "exact on the thesis catalog; use scan to check another catalog) or scan (reference "
        "linear scan). Propellers with measured tables always take the scan.")
    ] = "fast"
    threads: Annotated[int, typer.Option(
        "--threads", help="1, or 2 to run the next chunk on a second thread (same results).")
    ] = 1
    robust: Annotated[bool, typer.Option(
        "--robust", help="Rank by the pessimistic end of the band: search with the "
        "propeller model's C_T at the p10 and C_M at the p90 of its validated error "
        "(measured tables unchanged).")] = False
    band: Annotated[bool | None, typer.Option(
        "--band/--no-band", help="Uncertainty bands (p10–p90) of the picks (default: on in "
        "default mode, off in thesis mode).", show_default=False)] = None
    frame: Annotated[str, typer.Option(
        "--frame", help="Airframe mass: formula (eqs 3.6, 3.7, 3.8, 3.9) or generated (the "
        "parametric frame of 'copterlab frame', sized from D and n; default mode only).")] \
        = "formula"
    packs: Annotated[int, typer.Option(
        "--packs", help="Also every battery in 2..K parallel packs (capacity, mass, cost × "
        "k, resistance / k; id 10·id + k).")] = 1
    scheduler: SchedulerOption = None
    workers: WorkersOption = None
    resume: Annotated[bool, typer.Option(
        "--resume", help="With --scheduler/--workers and --out --parquet: keep the "
        "finished parts of an interrupted run and compute the rest.")] = False


@command(app, DesignCommandOptions, outputs=("json_path", "out/"))
def design(o: DesignCommandOptions) -> int | None:
    """Search every (battery, ESC, motor, propeller) set of a catalog for each rotor count
    and print the best set per objective (the thesis's component optimisation)."""
    from rich.console import Console
    from rich.markup import escape

    from copterlab.catalog import load_catalog
    from copterlab.cli._help import compile_notice
    from copterlab.design.options import SearchExecution
    from copterlab.design.search import search

    console = Console()  # the terminal's width ($COLUMNS; 80 when it cannot be told)
    progress = _Progress()
    try:
        rotor_list = _rotor_counts(o.rotors)
        if o.parquet and o.out is None:
            from copterlab.errors import CopterlabError

            raise CopterlabError("--parquet needs --out DIR")
        nominal, options, corner_model = _search_options(o)
        cat = load_catalog(o.catalog)
        compile_notice("design")  # after the catalog: a bad file is still one line
        if o.packs != 1:
            from copterlab.catalog.packs import parallel_packs

            cat = parallel_packs(cat, o.packs)
        if o.scheduler is not None or o.workers is not None:
            parquet_path = o.out / "feasible_sets" if o.parquet else None
            result = _search_on_cluster(o, cat, options, rotor_list, parquet_path, progress)
        else:
            if o.resume:
                from copterlab.errors import CopterlabError

                raise CopterlabError("--resume needs --scheduler or --workers and --out DIR "
                                     "--parquet (it resumes the Parquet parts)")
            parquet_path = o.out / "feasible_sets.parquet" if o.parquet else None
            result = search(cat, rotors=rotor_list, options=options, weights=o.weights,
                            requirements=o.require or (), pareto=o.pareto or None, top=o.top,
                            top_by=o.by, parquet_path=parquet_path,
                            sample_rows=200_000 if o.out is not None else 0,
                            execution=SearchExecution(progress=progress, threads=o.threads,
                                                      theta_search=o.theta_search))
    finally:
        progress.close()
    console.print(f"catalog: {escape(cat.source)}")
    for line in _header_lines(o, options, result, corner_model):
        console.print(line, highlight=False)
    with_band = o.band if o.band is not None else not options.thesis_mode
    cache = _pick_bands(cat, result, nominal) if with_band else {}
    bands = {}
    for r in result.rotors.values():
        band = _print_rotor(console, cat, r, result, options, cache if with_band else None,
                            o.by)
        if band is not None:
            bands[r.rotors] = band
    total = sum(r.evaluated_sets for r in result.rotors.values())
    console.print(f"{total:,} sets in {result.seconds:.2f} s", highlight=False)
    json_path, out = o.json_path, o.out
    if not result.complete:
        # keep the last complete outputs: partial ones go beside them, named so
        json_path, out = _partial_paths(json_path, out)
        console.print("[bold yellow]interrupted[/]: the results cover the sets done; "
                      "partial outputs are written as *.partial.json and to "
                      "DIR/partial/", highlight=False)
    if json_path is not None:
        _write_json(json_path, result, options if o.robust else None, bands)
        console.print(f"wrote {escape(str(json_path))}")
    if out is not None:
        written = _write_out(out, cat, result, parquet_path)
        console.print(f"wrote {len(written)} files to {escape(str(out))}")
    return None if result.complete else EXIT_INTERRUPTED


def _rotor_counts(text: str) -> list[int]:
    """``--rotors 3,4,6`` as integers."""
    from copterlab.errors import CopterlabError
    from copterlab.numbers import NumberError, parse_int

    try:
        return [parse_int(t) for t in text.split(",") if t.strip()]
    except NumberError:
        raise CopterlabError(f"--rotors must be integers separated by commas, got "
                             f"{text!r}") from None


def _search_options(o: DesignCommandOptions):
    """(nominal options, options searched with, the model of the --robust corner)."""
    from copterlab.design.options import DesignOptions, propeller_model_options

    nominal = DesignOptions(mode=o.mode, mass_model=o.mass_model, frame=o.frame,
                            **propeller_model_options(o.propeller_model, o.fallback))
    if not o.robust:
        return nominal, nominal, None
    import dataclasses

    from copterlab.design.uncertainty import pessimistic_factors

    model, fallback = models_in_force(o.propeller_model, o.fallback, nominal.mode)
    corner_model = fallback if model == "auto" else model
    options = dataclasses.replace(
        nominal, propeller_coefficient_factors=pessimistic_factors(corner_model))
    return nominal, options, corner_model


def _header_lines(o: DesignCommandOptions, options, result, corner_model) -> list[str]:
    """The mode, models, weights, requirements and --robust corner of the search."""
    model, fallback = models_in_force(o.propeller_model, o.fallback, options.mode)
    lines = [f"mode: [bold]{options.mode}[/] "
             + ("(the thesis program: sets that cannot hover stay feasible)"
                if options.thesis_mode else
                "(sets that cannot hover are rejected; --mode thesis reproduces the thesis)")
             + f", mass model {options.mass_model}, propeller model {model}, weights of P "
             f"{','.join(f'{w:g}' for w in result.weights)}",
             propeller_model_summary(model, fallback, result.coefficient_sources)]
    if result.requirements:
        lines.append("requirements: " + ", ".join(str(q) for q in result.requirements))
    if o.robust:
        ct_f, cm_f = options.propeller_coefficient_factors
        lines.append(f"robust: searched and ranked at the pessimistic corner, C_T × "
                     f"{ct_f:.3f} and C_M × {cm_f:.3f} (p10 and p90 of the {corner_model} "
                     f"model's validated error) on every propeller without a measured "
                     f"table; the tables show those pessimistic metrics, the bands the "
                     f"nominal p10–p90")
    return lines


def _print_rotor(console, cat, r, result, options, cache, by: str) -> dict | None:
    """Everything printed for one rotor count; its ``{objective: band}`` (None without
    bands)."""
    _print_rotor_table(console, r, options.mode)
    band = None if cache is None else _print_band_table(console, r, cache)
    if options.thesis_mode:
        console.print("* θ_max rounded to 0.01 rad, then in degrees, as the thesis "
                      "tables show it (--json has the exact angle)", highlight=False)
    parts = _parts_table(cat, list(r.best.values()) + list(r.top))
    if parts is not None:
        console.print(parts)
    console.print(_rejections(r), highlight=False)
    note = _unknown_cost_note(r, result)
    if note is not None:
        console.print(note, highlight=False)
    if r.pareto:
        console.print(_pareto_table(r, result))
    if r.top:
        console.print(_sets_table(f"top {len(r.top)} by {by}", r.top))
    return band


def _pareto_table(r, result):
    """The Pareto front of a rotor count, at most :data:`PARETO_ROWS` evenly spaced rows."""
    axes = ", ".join(str(o) for o in result.pareto_objectives)
    first = result.pareto_objectives[0].metric
    front = sorted(r.pareto, key=lambda s: s.metrics[first])
    shown = front if len(front) <= PARETO_ROWS else [
        front[round(k * (len(front) - 1) / (PARETO_ROWS - 1))] for k in range(PARETO_ROWS)]
    more = ("" if len(shown) == len(front) else
            f" ({len(shown)} shown, evenly spaced; all in --json and --out)")
    return _sets_table(f"Pareto front ({axes}) of n = {r.rotors}: {len(front)} sets, by "
                       f"{first}{more}", shown)


def _write_json(path: Path, result, robust_options, bands: dict) -> None:
    """The search's JSON with the --robust factors and the picks' bands."""
    from copterlab.io import write_json

    doc = result.to_json_dict()
    if robust_options is not None:
        doc["robust"] = {"propeller_coefficient_factors":
                         list(robust_options.propeller_coefficient_factors)}
    for n, picked in bands.items():
        for name, pick in doc["rotors"][str(n)]["best"].items():
            if pick is not None and name in picked:
                pick["metrics_band"] = {k: list(v) for k, v in picked[name].items()}
    write_json(path, doc)


def _search_on_cluster(o: DesignCommandOptions, cat, options, rotor_list, parquet_path,
                       progress):
    """The search of ``--scheduler`` / ``--workers`` (cli/_cluster.py)."""
    from copterlab.cli._cluster import search_on_cluster
    from copterlab.errors import CopterlabError

    if o.resume and parquet_path is None:
        raise CopterlabError("--resume needs --scheduler or --workers and --out DIR "
                             "--parquet (it resumes the Parquet parts)")
    if o.threads != 1:
        raise CopterlabError("--threads is for the in-process search; a cluster runs one "
                             "task per worker thread")
    return search_on_cluster(cat, o.scheduler, o.workers, o.resume, progress,
                             rotors=rotor_list, options=options, weights=o.weights,
                             requirements=o.require or (), pareto=o.pareto or None,
                             top=o.top, top_by=o.by, parquet_dir=parquet_path,
                             theta_search=o.theta_search,
                             sample_rows=200_000 if o.out is not None else 0)


def _write_out(out: Path, cat, result, parquet_path) -> list:
    """The tables and plots of ``--out`` (and the Parquet file the search wrote)."""
    from copterlab.report.search_plots import (
        plot_endurance_vs_payload,
        plot_metrics_vs_cost,
        plot_pareto,
        write_tables,
    )

    written = write_tables(result, out)
    written += plot_metrics_vs_cost(result, out)
    for extra in (plot_pareto(result, out), plot_endurance_vs_payload(cat, result, out)):
        if extra is not None:
            written.append(extra)
    if parquet_path is not None and parquet_path.is_dir():
        written.append(parquet_path)  # the cluster's parts (complete runs only)
    elif parquet_path is not None:
        written.append(parquet_path if result.complete else parquet_path.with_name(
            "feasible_sets.partial.parquet"))
    return written
