"""``copterlab catalog [DIR]``: list a catalog's components and report every problem in it."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import EXIT_BAD_INPUT, app
from copterlab.cli._command import command, options


@options
class CatalogOptions:
    directory: Annotated[Path | None, typer.Argument(
        help="Catalog folder (propellers/motors/escs/batteries as .csv, .xlsx or .parquet) "
             "or one .xlsx workbook, or a built-in catalog: thesis (default) or market.")
    ] = None
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Also write counts and problems as JSON to this file.")] = None
    notes: Annotated[bool, typer.Option(
        "--notes", help="Also list the note of every component that has one.")] = False


@command(app, CatalogOptions, outputs=("json_path",))
def catalog(o: CatalogOptions) -> int | None:
    """List a catalog's components and report every problem in it (exit code 2 if any)."""
    from copterlab.catalog import inspect_catalog

    inspection = inspect_catalog(o.directory)
    _print_tables(inspection, o.notes)
    _print_measured(inspection)
    problems = inspection.problems
    if problems:
        typer.echo(f"\n{len(problems)} problem{'s' if len(problems) != 1 else ''} in "
                   f"{inspection.source}:")
        for p in problems:
            typer.echo(f"  {p}")
    else:
        typer.echo(f"\nno problems in {inspection.source}")
    warnings = _warnings(inspection)
    if warnings:
        typer.echo(f"{len(warnings)} plausibility warning{'s' if len(warnings) != 1 else ''} "
                   f"(not errors; the values are used as given):")
        for w in warnings:
            typer.echo(f"  {w}")
    if o.json_path is not None:
        _write_json(o.json_path, inspection)
    return EXIT_BAD_INPUT if problems else None


def _print_tables(inspection, notes: bool) -> None:
    from rich import box
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from copterlab.catalog import SCHEMAS, TABLES

    console = Console(highlight=False)
    if not inspection.tables:
        return  # nothing could be read: the problems say why
    for name in TABLES:
        checked = inspection.tables.get(name)
        if checked is None:
            console.print(f"{name}: not found", markup=False)
            continue
        frame = checked.frame
        valid, read = len(frame), checked.rows_read
        title = f"{name}: {valid} components" if valid == read else (
            f"{name}: {valid} valid of {read} rows")
        schema = SCHEMAS[name]
        shown = ["id"] + [c.name for c in schema.columns[1:]
                          if c.name in frame.columns and c.name != "note"]
        shown += [c for c in frame.columns if c not in schema.names]
        table = Table(title=escape(title), title_justify="left", box=box.SIMPLE_HEAD,
                      caption=escape("columns: " + ", ".join(shown)), caption_justify="left")
        for column in shown:
            header = _header(column)
            table.add_column(escape(header), min_width=max(map(len, header.split())),
                             justify="left" if column in ("name", "designation") else "right")
        for row_id, row in frame.iterrows():
            cells = [str(row_id)] + [_cell(row[c]) for c in shown[1:]]
            table.add_row(*(escape(c) for c in cells))
        console.print(table)
        if notes and "note" in frame.columns:
            for row_id, note in frame["note"].dropna().items():
                console.print(f"  {name} id={row_id}: {note}", markup=False, soft_wrap=True)
        console.print()


def _print_measured(inspection) -> None:
    """The measured propeller tables of the folder (``measured_propellers.csv``)."""
    from copterlab.measured.measured_propeller import MEASURED_FILE
    from copterlab.units import RPM

    tables = inspection.measured_propellers
    if not tables:
        if inspection.measured_error is None:
            typer.echo(f"measured propeller tables: none ({MEASURED_FILE} not found)")
        return
    typer.echo(f"measured propeller tables ({MEASURED_FILE}): {len(tables)}")
    for pid in sorted(tables):
        m = tables[pid]
        typer.echo(f"  propeller id {pid} {m.name!r}: {m.speed_rad_s.size} points, "
                   f"{m.speed_rad_s[0] / RPM:,.0f}-{m.speed_rad_s[-1] / RPM:,.0f} rpm, "
                   f"C_T {m.thrust_coeff.min():.4g}-{m.thrust_coeff.max():.4g}, "
                   f"C_M {m.torque_coeff.min():.4g}-{m.torque_coeff.max():.4g}")


_LABELS = {
    "diameter_m": "D [m]", "pitch_m": "H [m]", "blades": "B", "mass_kg": "mass [kg]",
    "cost_usd": "cost [USD]", "kv_rpm_per_v": "KV [rpm/V]", "max_current_a": "I max [A]",
    "no_load_current_a": "I0 [A]", "no_load_voltage_v": "U0 [V]", "resistance_ohm": "R [ohm]",
    "max_speed_rpm": "N max [rpm]", "capacity_mah": "C [mAh]", "voltage_v": "U [V]",
    "max_discharge_c": "K [C]", "min_cells": "min S", "max_cells": "max S",
    "min_propeller_diameter_m": "D min [m]", "max_propeller_diameter_m": "D max [m]",
    "max_voltage_v": "U max [V]", "cells": "S",
}
"""Short column headers (thesis symbols with units); the caption names the columns."""


def _header(name: str) -> str:
    return _LABELS.get(name, name)


def _cell(value) -> str:
    import math

    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return str(value)


def _warnings(inspection) -> list:
    from copterlab.catalog.plausibility import plausibility_warnings

    return plausibility_warnings({name: t.frame for name, t in inspection.tables.items()})


def _write_json(path: Path, inspection) -> None:
    from copterlab.io import write_json

    write_json(path, {
        "source": inspection.source,
        "ok": inspection.ok,
        "rows_read": inspection.rows_read,
        "valid_rows": {name: len(t.frame) for name, t in inspection.tables.items()},
        "measured_propellers": sorted(int(pid) for pid in inspection.measured_propellers),
        "problem_count": len(inspection.problems),
        "problems": [p.to_dict() for p in inspection.problems],
        "warnings": [w.to_dict() for w in _warnings(inspection)],
    })
