"""``copterlab sitl``: the onboard flight controller flown against the simulator."""

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app
from copterlab.cli._build import (
    FlightBuildOption,
    FlightByOption,
    FlightCatalogOption,
    FlightDesignOption,
    FlightRotorsOption,
    flight_vehicle,
)
from copterlab.cli._command import command, options
from copterlab.cli._help import choices


class BatteryModel(StrEnum):
    energy = "energy"
    voltage = "voltage"


class SitlScenario(StrEnum):
    hover = "hover"
    square = "square"
    idle = "idle"


@options
class SitlOptions:
    scenario: Annotated[SitlScenario, typer.Option(
        metavar=choices(SitlScenario),
        help="hover: take off, hold 10 s, land; square: the Table 27 square with smooth "
             "legs; idle: wait for a ground station (needs --duration).")] = \
        SitlScenario.hover
    mavlink: Annotated[str | None, typer.Option(
        "--mavlink", help="Telemetry link, e.g. udpout:127.0.0.1:14550 (runs in real "
                          "time so that a ground station can follow).")] = None
    speed_factor: Annotated[float | None, typer.Option(
        "--speed-factor", help="With --mavlink: run K x real time (default 1; the "
                               "link-loss timeout FS_GCS_TIMEOUT is scaled by K).")] = None
    lockstep: Annotated[bool, typer.Option(
        "--lockstep", help="With --mavlink: hold simulated time within one tick of K x "
                           "wall time; an overloaded machine slows the simulation instead "
                           "of bursting to catch up (docs/sitl.md).")] = False
    duration: Annotated[float | None, typer.Option(
        "--duration", help="Simulated-time limit, s (default: until the script ends).")] = \
        None
    altitude_m: Annotated[float | None, typer.Option(
        "--altitude-m", help="Take-off altitude above home, m (default TKOFF_ALT, 10).")] = \
        None
    seed: Annotated[int, typer.Option(help="Seed of the IMU chip and the sensor noise.")] = 0
    home: Annotated[str | None, typer.Option(
        "--home", help="Home (where the vehicle stands) as LAT,LON,ALT: degrees, degrees, "
                       "m above sea level (default PX4's SITL home, 47.397742,8.545594,488).")] \
        = None
    payload_kg: Annotated[float, typer.Option(
        "--payload-kg", help="Parcel carried (kg); a mission's DO_GRIPPER release drops it.")] \
        = 0.0
    battery: Annotated[BatteryModel, typer.Option(
        "--battery", metavar=choices(BatteryModel),
        help="energy: the energy model of 'copterlab mission' (thesis 4S 3850 mAh pack: "
             "voltage sag, current, state of charge, low-battery failsafe); voltage: a "
             "constant 16 V.")] = BatteryModel.energy
    state_of_charge: Annotated[float, typer.Option(
        "--state-of-charge", help="Charge of the energy-model battery at the start, 0..1.")] \
        = 1.0
    build: FlightBuildOption = None
    design_path: FlightDesignOption = None
    by: FlightByOption = None
    rotors: FlightRotorsOption = None
    catalog_path: FlightCatalogOption = None
    json_path: Annotated[Path | None, typer.Option(
        "--json", help="Write the summary as JSON to this file.")] = None


@command(app, SitlOptions, outputs=("json_path",), interrupted="interrupted")
def sitl(o: SitlOptions) -> None:
    """Run the onboard flight controller (MPU6050 driver, calibration, EKF, modes,
    failsafes, ESC arming, telemetry) in the loop with the flight simulator."""
    from rich.progress import BarColumn, Progress, TextColumn

    from copterlab.cli._help import compile_notice
    from copterlab.errors import CopterlabError
    from copterlab.io import write_json
    from copterlab.report.summaries import sitl_lines
    from copterlab.sitl.harness import Sitl
    from copterlab.sitl.scenario import run_scenario

    if o.mavlink is None and o.scenario is SitlScenario.idle and o.duration is None:
        raise CopterlabError("--scenario idle waits for a ground station: give --mavlink "
                             "and --duration")
    picked = flight_vehicle(o)
    vehicle = None
    if picked is not None:
        vehicle, line = picked
        typer.echo(line)
    import math

    from copterlab.sitl.gnss import parse_home

    try:
        home_point = parse_home(o.home)
    except CopterlabError as e:
        raise CopterlabError(f"--home: {e}") from None
    if not (math.isfinite(o.payload_kg) and 0.0 <= o.payload_kg <= 100.0):
        raise CopterlabError(f"--payload-kg must be within [0, 100] kg, got {o.payload_kg}")
    if not (math.isfinite(o.state_of_charge) and 0.0 < o.state_of_charge <= 1.0):
        raise CopterlabError(f"--state-of-charge must be in (0, 1], got {o.state_of_charge}")
    if (o.speed_factor is not None or o.lockstep) and o.mavlink is None:
        raise CopterlabError("--speed-factor and --lockstep pace a run with a ground "
                             "station: give --mavlink (without it the SITL runs as fast "
                             "as it can)")
    from copterlab.sitl.harness import Pacing, SitlBattery, paced_params
    compile_notice("sitl")
    battery = SitlBattery(energy=True if o.battery is BatteryModel.energy else None,
                          state_of_charge=o.state_of_charge)
    pacing = Pacing(realtime=o.mavlink is not None, speed_factor=o.speed_factor,
                    lockstep=o.lockstep)
    sim = Sitl(vehicle, seed=o.seed, mavlink_url=o.mavlink, home=home_point,
               payload_kg=o.payload_kg, battery=battery, pacing=pacing,
               params=paced_params(o.speed_factor))
    try:
        with Progress(TextColumn("[progress.description]{task.description}"), BarColumn(),
                      TextColumn("{task.completed:.1f} s simulated"),
                      transient=True) as progress:
            task = progress.add_task(f"sitl {o.scenario.value}", total=o.duration)
            result = run_scenario(sim, o.scenario.value, duration_s=o.duration,
                                  altitude_m=o.altitude_m,
                                  progress=lambda t: progress.update(task, completed=t))
    finally:
        sim.close()
    for text in sitl_lines(result, o.scenario.value):
        typer.echo(text)
    if o.json_path is not None:
        write_json(o.json_path, result.to_dict())
        typer.echo(f"wrote {o.json_path}")
