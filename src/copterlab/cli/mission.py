"""``copterlab mission``: fly a delivery mission with a build, or find its largest radius."""

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import EXIT_INCOMPLETE, app
from copterlab.cli._build import mission_build
from copterlab.cli._command import JsonOption, command, options
from copterlab.cli._help import choices
from copterlab.cli._propeller import PROPELLER_MODEL_HELP, FallbackOption
from copterlab.design.builds import BUILD_HELP


class DesignMode(StrEnum):
    default = "default"
    thesis = "thesis"


class PropellerModel(StrEnum):
    formula = "formula"
    refit = "refit"
    fitted = "fitted"
    measured = "measured"
    auto = "auto"


@options
class MissionOptions:
    build: Annotated[str | None, typer.Option(
        help=BUILD_HELP[:-1] + ', or "best" (the default) for the pick by the criterion P '
             "of a new search with default settings.")] = None
    design_path: Annotated[Path | None, typer.Option(
        "--design", help="Fly the build that this 'copterlab design --json' file chose.")] \
        = None
    by: Annotated[str | None, typer.Option(
        "--by", help="With --design: the objective whose pick to fly (default "
                     "best_criterion, i.e. best by P; e.g. max_distance, min_cost).")] = None
    rotors: Annotated[int | None, typer.Option(
        help="Rotor count (default 4; with --design: 4 if the file has it).")] = None
    catalog_path: Annotated[Path | None, typer.Option(
        "--catalog", help="Catalog folder or workbook (default: the thesis catalog).")] = None
    payload_kg: Annotated[float, typer.Option("--payload-kg", help="Payload delivered (kg).")
                          ] = 1.0
    distance_m: Annotated[float, typer.Option(
        "--distance-m", help="Distance to the destination (m).")] = 1000.0
    bearing_deg: Annotated[float, typer.Option(
        "--bearing-deg", help="Bearing of the destination, clockwise from north (deg).")] \
        = 0.0
    wind_m_s: Annotated[float, typer.Option("--wind-m-s", help="Steady wind speed (m/s).")
                        ] = 0.0
    wind_from_deg: Annotated[float | None, typer.Option(
        "--wind-from-deg", help="Direction the wind blows FROM, clockwise from north (deg) "
                                "(default: from the destination, a headwind out).")] = None
    cruise_altitude_m: Annotated[float, typer.Option("--cruise-altitude-m")] = 30.0
    cruise_speed_m_s: Annotated[float | None, typer.Option(
        "--cruise-speed-m-s", help="Cruise ground speed (m/s) (default: the design model's "
                                   "range-optimal speed per leg).")] = None
    max_radius: Annotated[bool, typer.Option(
        "--max-radius", help="Find the largest delivery distance by repeated simulation.")] \
        = False
    range_check: Annotated[bool, typer.Option(
        "--range-check", help="Fly the design's range Z_max (straight cruise at V(θ_Z) "
                              "with the payload kept on board) and compare.")] = False
    tolerance_m: Annotated[float, typer.Option("--tolerance-m",
                                               help="Radius search tolerance (m).")] = 10.0
    design_mode: Annotated[DesignMode, typer.Option(
        "--design-mode", metavar=choices(DesignMode), help="Design-model mode.")] = \
        DesignMode.default
    propeller_model: Annotated[PropellerModel | None, typer.Option(
        "--propeller-model", metavar=choices(PropellerModel), help=PROPELLER_MODEL_HELP,
        show_default=False)] = None
    fallback: FallbackOption = None
    plots: Annotated[Path | None, typer.Option(
        "--plots", help="Write the path and time-series PNGs into this folder.")] = None
    json_path: JsonOption = None
    frame: Annotated[str, typer.Option(
        "--frame", help="Airframe mass: formula (eqs 3.6, 3.7, 3.8, 3.9) or generated (the "
        "parametric frame of 'copterlab frame', sized from D and n; default mode only).")] \
        = "formula"
    via_sitl: Annotated[bool, typer.Option(
        "--via-sitl", help="Fly the delivery through the onboard flight controller and the "
                           "MAVLink mission protocol (SITL) and print the same summary.")] \
        = False


@command(app, MissionOptions, outputs=("plots/", "json_path"))
def mission(o: MissionOptions) -> int | None:
    """Turn a build into a vehicle and fly a delivery mission with its battery in the loop."""
    from copterlab.catalog import load_catalog
    from copterlab.cli._help import compile_notice
    from copterlab.design.options import DesignOptions, propeller_model_options
    from copterlab.errors import CopterlabError
    from copterlab.mission.plan import MissionSpec, wind_e
    from copterlab.mission.radius import check_payload
    from copterlab.mission.vehicle_from_build import vehicle_from_build

    if o.via_sitl and (o.max_radius or o.range_check or o.plots is not None):
        raise CopterlabError("--via-sitl flies one delivery: not with --max-radius, "
                             "--range-check or --plots")
    # the propeller model as copterlab evaluate reads it (formula/refit/fitted: constants;
    # measured/auto: the catalog's measured tables, auto falling back to --fallback;
    # none given: the mode's default, auto+fitted or, in thesis mode, formula)
    model = None if o.propeller_model is None else o.propeller_model.value
    design_options = DesignOptions(mode=o.design_mode.value, frame=o.frame,
                                   **propeller_model_options(model, o.fallback))
    catalog = load_catalog(o.catalog_path)
    ids, note = mission_build(o, catalog, design_options)
    bv = vehicle_from_build(catalog, ids["battery"], ids["esc"], ids["motor"],
                            ids["propeller"], ids["rotors"], design_options)
    typer.echo(f"build {bv.label} ({note})")
    _echo(bv.summary_lines(o.payload_kg))
    check_payload(bv, o.payload_kg)  # before the notice: a refusal is one line
    compile_notice("mission")
    wind = wind_e(o.wind_m_s, o.wind_from_deg, o.bearing_deg, what="--wind-from-deg")
    spec = MissionSpec(distance_m=o.distance_m, bearing_deg=o.bearing_deg,
                       payload_kg=o.payload_kg, cruise_altitude_m=o.cruise_altitude_m,
                       cruise_speed_m_s=o.cruise_speed_m_s, wind_e=wind)
    if o.range_check:
        return _range_check(o, bv)
    if o.max_radius:
        return _max_radius(o, bv, spec)
    if o.via_sitl:
        return _via_sitl(o, bv, spec)
    from copterlab.mission.simulate import simulate_mission
    from copterlab.report.summaries import mission_lines

    r = simulate_mission(bv, spec)
    _echo(mission_lines(r, spec))
    _write(o, r, r.to_dict())
    return None if r.completed else EXIT_INCOMPLETE  # ran, but did not complete


def _range_check(o: MissionOptions, bv) -> None:
    """``--range-check``: the design's range flown."""
    from copterlab.mission.radius import range_by_flight

    rc = range_by_flight(bv, o.payload_kg, o.cruise_altitude_m)
    _echo(rc.summary_lines())
    _write(o, rc.result, rc.to_dict(), prefix="mission_range")


def _max_radius(o: MissionOptions, bv, spec) -> None:
    """``--max-radius``: the largest delivery radius by bisection on missions."""
    from copterlab.cli._progress import spinner
    from copterlab.mission.radius import max_radius

    with spinner("bisecting the delivery radius") as update:
        res = max_radius(bv, o.payload_kg, spec, tolerance_m=o.tolerance_m,
                         progress=lambda n, lo, hi: update(
                             description=f"radius in [{lo:.0f}, {hi:.0f}] m ({n} missions)"))
    _echo(res.summary_lines())
    d = res.to_dict()
    d["build"] = bv.label
    _write(o, res.completed_result, d, prefix="mission_max_radius")


def _via_sitl(o: MissionOptions, bv, spec) -> int | None:
    """``--via-sitl``: the same delivery flown by the onboard controller over MAVLink."""
    from copterlab.report.summaries import sitl_delivery_lines
    from copterlab.sitl.delivery import fly_delivery_via_sitl

    v = fly_delivery_via_sitl(bv, spec)
    _echo(sitl_delivery_lines(v, spec))
    _write(o, None, v.to_dict())
    return None if v.completed else EXIT_INCOMPLETE


def _echo(lines) -> None:
    for line in lines:
        typer.echo(line)


def _write(o: MissionOptions, flown, doc: dict, prefix: str | None = None) -> None:
    """The plots of the mission ``flown`` (none when it is None) and the JSON ``doc``."""
    from copterlab.io import write_json

    if o.plots is not None and flown is not None:
        paths = flown.plot(o.plots) if prefix is None else flown.plot(o.plots, prefix=prefix)
        _echo(f"  wrote {p}" for p in paths)
    if o.json_path is not None:
        write_json(o.json_path, doc)
