"""Plots and tables of the design search, like the thesis's result figures.

- :func:`plot_metrics_vs_cost`: hover endurance, efficiency, payload and flight distance
  against cost for every admissible set, one figure per rotor count (the thesis's scatter
  figures), with the best set by P marked.
- :func:`plot_pareto`: the Pareto front over the first two chosen objectives, every rotor
  count on one axis over the admissible sets.
- :func:`plot_endurance_vs_payload`: hover endurance against payload for the P-best set of
  each rotor count, on one axis.
- :func:`write_tables`: the best-set, Pareto, top-k and count tables as CSV.

Every file is written atomically (temp file, then rename).
"""

from __future__ import annotations

from pathlib import Path

from copterlab.design.search import CRITERION, METRIC_UNITS, SearchResult
from copterlab.io import save_figure, write_file

_LABELS = {
    "hover_endurance_min": "hover endurance [min]",
    "efficiency": "efficiency at full throttle [%]",
    "payload_kg": "payload [kg]",
    "max_distance_m": "maximum flight distance [km]",
    "cost_usd": "cost [USD]",
}
_SCALE = {"efficiency": 100.0, "max_distance_m": 1e-3}


def _label(metric: str) -> str:
    return _LABELS.get(metric, f"{metric} [{METRIC_UNITS[metric]}]")


def _save(fig, path) -> Path:
    return save_figure(fig, path, dpi=120)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_metrics_vs_cost(result: SearchResult, out_dir) -> list[Path]:
    """One PNG per rotor count: endurance, efficiency, payload and distance against cost.

    Needs the sets of the search (``search(..., sample_rows=k)``).

    Returns
    -------
    list of Path
        ``metrics_vs_cost_n{n}.png`` per rotor count with admissible sets.
    """
    plt = _pyplot()
    paths = []
    for n, r in result.rotors.items():
        table = r.sample
        if table is None or len(table) == 0:
            continue
        fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True)
        best = r.best.get(CRITERION)
        for ax, metric in zip(axes.ravel(), ("hover_endurance_min", "efficiency",
                                              "payload_kg", "max_distance_m"), strict=True):
            scale = _SCALE.get(metric, 1.0)
            ax.scatter(table["cost_usd"], table[metric] * scale, s=2, alpha=0.3,
                       color="tab:blue", rasterized=True, label="admissible sets")
            if best is not None:
                ax.scatter([best.metrics["cost_usd"]], [best.metrics[metric] * scale], s=60,
                           marker="*", color="tab:red", zorder=3,
                           label=f"best by P {best.ids}")
            ax.set_ylabel(_label(metric))
            ax.grid(True, alpha=0.3)
        for ax in axes[1]:
            ax.set_xlabel(_label("cost_usd"))
        axes[0, 0].legend(loc="best", fontsize=8, markerscale=2)
        shown = "" if len(table) == r.admissible_sets else f" (sample of {len(table):,})"
        fig.suptitle(f"n = {n}: {r.admissible_sets:,} admissible of {r.total_sets:,} sets"
                     f"{shown}, mode {result.mode}")
        fig.tight_layout()
        paths.append(_save(fig, Path(out_dir) / f"metrics_vs_cost_n{n}.png"))
        plt.close(fig)
    return paths


def plot_pareto(result: SearchResult, out_dir) -> Path | None:
    """The Pareto front over the first two objectives, every rotor count on one axis.

    Returns
    -------
    Path or None
        ``pareto_front.png``; None without at least two Pareto objectives or when every
        front is empty.
    """
    if len(result.pareto_objectives) < 2:
        return None
    if not any(r.pareto for r in result.rotors.values()):
        return None  # e.g. a front over cost when every set's cost is unknown
    plt = _pyplot()
    ox, oy = result.pareto_objectives[:2]
    fig, ax = plt.subplots(figsize=(8, 6))
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
    sx, sy = _SCALE.get(ox.metric, 1.0), _SCALE.get(oy.metric, 1.0)
    background = False
    for r in result.rotors.values():  # the admissible sets: one light grey background
        if r.sample is not None and len(r.sample):
            ax.scatter(r.sample[ox.metric] * sx, r.sample[oy.metric] * sy, s=1, alpha=0.15,
                       color="0.75", rasterized=True, zorder=1,
                       label=None if background else "admissible sets (sample)")
            background = True
    for q, (n, r) in enumerate(result.rotors.items()):
        color = colors[q % len(colors)]
        if r.pareto:
            pts = sorted((s.metrics[ox.metric] * sx, s.metrics[oy.metric] * sy)
                         for s in r.pareto)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=4, lw=2, color=color,
                    markeredgecolor="black", markeredgewidth=0.5, zorder=3,
                    label=f"n = {n}: {len(r.pareto)} non-dominated sets")
    sense = {"max": "maximised", "min": "minimised"}
    ax.set_xlabel(f"{_label(ox.metric)}, {sense.get(ox.sense, ox.sense)}")
    ax.set_ylabel(f"{_label(oy.metric)}, {sense.get(oy.sense, oy.sense)}")
    extra = (f"; also {', '.join(str(o) for o in result.pareto_objectives[2:])}"
             if len(result.pareto_objectives) > 2 else "")
    reqs = ", ".join(str(q) for q in result.requirements)
    ax.set_title(f"Pareto front{extra}" + (f"\nrequirements: {reqs}" if reqs else ""))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8, markerscale=2, framealpha=0.9)
    fig.tight_layout()
    path = _save(fig, Path(out_dir) / "pareto_front.png")
    plt.close(fig)
    return path


def plot_endurance_vs_payload(catalog, result: SearchResult, out_dir) -> Path | None:
    """Hover endurance against payload for the P-best set of each rotor count, one axis.

    The curves come from :func:`copterlab.design.curves.endurance_vs_payload` (0 to the
    set's payload in 0.01 kg steps, spec "Curves").

    Returns
    -------
    Path or None
        ``endurance_vs_payload.png``; None when no rotor count has a P-best set.
    """
    from copterlab.design.curves import endurance_vs_payload

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    drawn = 0
    for n, r in result.rotors.items():
        best = r.best.get(CRITERION)
        if best is None:
            continue
        build = {"rotors": n, "battery": best.battery, "esc": best.esc, "motor": best.motor,
                 "propeller": best.propeller}
        curve = endurance_vs_payload(catalog, build, result.options)
        ax.plot(curve.payload_kg, curve.hover_endurance_min,
                label=f"n = {n}: battery {best.battery}, ESC {best.esc}, motor {best.motor}, "
                      f"propeller {best.propeller}")
        drawn += 1
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("payload [kg]")
    ax.set_ylabel("hover endurance [min]")
    ax.set_title(f"Hover endurance against payload, best set by P (mode {result.mode})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = _save(fig, Path(out_dir) / "endurance_vs_payload.png")
    plt.close(fig)
    return path


def _write_csv(df, path: Path, index: bool = True) -> Path:
    """``index``: write the frame's index as the first column (a named one: ``objective``,
    ``rotors``); False for tables whose index is only the row number."""
    return write_file(path, lambda tmp: df.to_csv(tmp, index=index))


def _sets_frame(sets):
    import pandas as pd

    rows = []
    for s in sets:
        row = {"rotors": s.rotors, "battery": s.battery, "esc": s.esc, "motor": s.motor,
               "propeller": s.propeller}
        row.update(s.metrics)
        if s.criterion is not None:
            row["criterion"] = s.criterion
        rows.append(row)
    return pd.DataFrame(rows)


def write_tables(result: SearchResult, out_dir) -> list[Path]:
    """CSV tables: ``best_n{n}.csv``, ``pareto_n{n}.csv``, ``top_n{n}.csv``, ``counts.csv``."""
    import pandas as pd

    out = Path(out_dir)
    paths = []
    counts = []
    for n, r in result.rotors.items():
        paths.append(_write_csv(r.best_table(), out / f"best_n{n}.csv"))
        if r.pareto:
            paths.append(_write_csv(_sets_frame(r.pareto), out / f"pareto_n{n}.csv",
                                    index=False))
        if r.top:
            paths.append(_write_csv(_sets_frame(r.top), out / f"top_n{n}.csv", index=False))
        counts.append({"rotors": n, "total_sets": r.total_sets,
                       "evaluated_sets": r.evaluated_sets, "feasible_sets": r.feasible_sets,
                       "admissible_sets": r.admissible_sets, **r.rejected_by_check})
    paths.append(_write_csv(pd.DataFrame(counts).set_index("rotors"), out / "counts.csv"))
    return paths
