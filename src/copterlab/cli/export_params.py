"""``copterlab export-params``: a build's parameter file for PX4 or ArduPilot."""

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app
from copterlab.cli._build import FlightCatalogOption, FlightFrameOption, FlightRotorsOption
from copterlab.cli._help import choices
from copterlab.design.builds import BUILD_HELP

BuildOption = Annotated[str | None, typer.Option(
    "--build", help=BUILD_HELP + " Default: the thesis's best quadrotor 32,1,37,20.")]
DesignOption = Annotated[Path | None, typer.Option(
    "--design", help="Export the build that this 'copterlab design --json' file chose.")]
ByOption = Annotated[str | None, typer.Option(
    "--by", help="With --design: the objective whose pick to export (default "
                 "best_criterion).")]


class Autopilot(StrEnum):
    px4 = "px4"
    ardupilot = "ardupilot"


class ParamFormat(StrEnum):
    qgc = "qgc"
    mp = "mp"


def file_format(out: Path, autopilot: str, given: str | None) -> str:
    """The file format: ``--format``, else ``.params`` → qgc and ``.param`` → mp, else
    qgc for PX4 and mp for ArduPilot (the ground station each is usually tuned with)."""
    if given is not None:
        return given
    suffix = out.suffix.lower()
    if suffix == ".params":
        return "qgc"
    if suffix == ".param":
        return "mp"
    return "qgc" if autopilot == "px4" else "mp"


@app.command("export-params")
def export_params(
    autopilot: Annotated[Autopilot, typer.Option(
        "--autopilot", metavar=choices(Autopilot),
        help="The autopilot whose parameter names and units to write.")],
    out: Annotated[Path, typer.Option(
        "--out", help="Parameter file to write (.params: QGroundControl, .param: Mission "
                      "Planner).")],
    build: BuildOption = None,
    design_path: DesignOption = None,
    by: ByOption = None,
    rotors: FlightRotorsOption = None,
    catalog_path: FlightCatalogOption = None,
    fmt: Annotated[ParamFormat | None, typer.Option(
        "--format", metavar=choices(ParamFormat),
        help="qgc: QGroundControl's tab-separated '1 1 NAME VALUE TYPE'; mp: Mission "
             "Planner's 'NAME,VALUE'. Default: from the --out suffix, else qgc for px4 "
             "and mp for ardupilot.")] = None,
    frame: FlightFrameOption = "formula",
) -> None:
    """Write the build's parameters for a real autopilot: frame, hover thrust, thrust
    curve, battery failsafes, tilt and speed limits, gains and filters, each derived from
    the design model and the default controller, with its source as a comment
    (docs/autopilot-params.md). Default build: the thesis's best quadrotor 32,1,37,20."""
    from copterlab.autopilot import export_parameters
    from copterlab.catalog import load_catalog
    from copterlab.design.builds import resolve_build
    from copterlab.design.options import DesignOptions
    from copterlab.errors import CopterlabError
    from copterlab.io import check_writable, write_text
    from copterlab.mission.vehicle_from_build import THESIS_BEST_QUAD, vehicle_from_build

    try:
        check_writable(out)
        picked = resolve_build(build, design_path, by, rotors)
        if picked is None:
            b, e, m, p = THESIS_BEST_QUAD
            ids = {"rotors": rotors or 4, "battery": b, "esc": e, "motor": m, "propeller": p}
            note = "the thesis's best quadrotor"
        else:
            ids, note = picked
        bv = vehicle_from_build(load_catalog(catalog_path), ids["battery"], ids["esc"],
                                ids["motor"], ids["propeller"], ids["rotors"],
                                DesignOptions(frame=frame))
        f = file_format(out, autopilot.value, fmt.value if fmt is not None else None)
        text, params, fig = export_parameters(bv, autopilot.value, f, note=note)
        write_text(out, text)
    except CopterlabError as exc:
        typer.echo(str(exc), err=True)
        raise typer.Exit(2) from None
    typer.echo(f"build {bv.label} ({note}): {len(params)} {autopilot.value} parameters, "
               f"hover thrust {100 * fig.hover_thrust_fraction:.1f} % (design hover "
               f"throttle {fig.hover_throttle:.3f}), {fig.cells}S {fig.capacity_mah:.0f} mAh")
    kind = 'QGroundControl .params' if f == 'qgc' else 'Mission Planner .param'
    typer.echo(f"wrote {out} ({kind})")
