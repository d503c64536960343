"""``copterlab fly`` (one simulated flight) and ``copterlab montecarlo`` (many vehicles)."""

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
    FlightFrameOption,
    FlightRotorsOption,
    flight_vehicle,
)
from copterlab.cli._cluster import SchedulerOption, WorkersOption
from copterlab.cli._command import command, options
from copterlab.cli._help import choices

MONTECARLO_PNG = "montecarlo_errors.png"


class Scenario(StrEnum):
    thesis_square = "thesis-square"
    smooth_square = "smooth-square"
    hover = "hover"


class Mode(StrEnum):
    thesis = "thesis"
    full = "full"


class ControllerName(StrEnum):
    thesis = "thesis"
    default = "default"


SCENARIO_HELP = "Reference trajectory: " + ", ".join(s.value for s in Scenario) + "."


def _trajectory(scenario: "Scenario"):
    from copterlab.flight import trajectory as tr

    if scenario is Scenario.thesis_square:
        return tr.thesis_square()
    if scenario is Scenario.smooth_square:
        return tr.smooth_square()
    return tr.hover((0.0, 0.0, -10.0), 0.0, 20.0)  # the thesis start point (eq 4.36)


SummaryJsonOption = Annotated[Path | None, typer.Option(
    "--json", help="Write the summary as JSON to this file.")]
ControllerOption = Annotated[ControllerName, typer.Option(
    help="Flight controller.", metavar=choices(ControllerName))]


@options
class FlyOptions:
    scenario: Annotated[Scenario, typer.Option(help=SCENARIO_HELP, metavar="<name>")] = \
        Scenario.thesis_square
    mode: Annotated[Mode, typer.Option(
        metavar=choices(Mode),
        help="thesis: appendix G's program with all its quirks; full: nonlinear model.")] = \
        Mode.full
    controller: ControllerOption = ControllerName.default
    payload_kg: Annotated[float, typer.Option(
        "--payload-kg", help="Payload the controller is not told about, kg.")] = 0.0
    motor_time_constant_s: Annotated[float | None, typer.Option(
        "--motor-time-constant-s", help="Plant motor lag T_m, s (default 0.09).")] = None
    build: FlightBuildOption = None
    design_path: FlightDesignOption = None
    by: FlightByOption = None
    rotors: FlightRotorsOption = None
    catalog_path: FlightCatalogOption = None
    frame: FlightFrameOption = "formula"
    plots: Annotated[Path | None, typer.Option(
        "--plots", help="Write the position, attitude and trajectory PNGs into this "
                         "folder.")] = None
    json_path: SummaryJsonOption = None


@command(app, FlyOptions, outputs=("plots/", "json_path"))
def fly(o: FlyOptions) -> None:
    """Fly the thesis vehicle (Table 25), or a catalog build, along a scenario and report
    the tracking errors."""
    from copterlab.cli._help import compile_notice
    from copterlab.flight.simulate import simulate
    from copterlab.flight.vehicle import thesis_vehicle
    from copterlab.io import write_json
    from copterlab.report.summaries import flight_lines

    picked = flight_vehicle(o)
    if picked is None:
        vehicle = thesis_vehicle()
    else:
        vehicle, line = picked
        typer.echo(line)
    plant = None
    if o.motor_time_constant_s is not None:
        plant = vehicle.replace(motor_time_constant_s=o.motor_time_constant_s)
        plant = plant.with_payload(o.payload_kg)
    compile_notice("fly")
    result = simulate(vehicle, _trajectory(o.scenario), controller=o.controller.value,
                      mode=o.mode.value, payload_kg=o.payload_kg, plant_vehicle=plant)
    name = f"{o.scenario.value}, {o.mode.value} mode, {o.controller.value} controller"
    for text in flight_lines(result, name):
        typer.echo(text)
    if o.plots is not None:
        label = (o.scenario.value if picked is None else
                 f"{o.scenario.value}, build {line.split(' ')[1]}")
        for p in result.plot(o.plots, prefix=f"{o.scenario.value}_{o.mode.value}_"
                                             f"{o.controller.value}", scenario=label):
            typer.echo(f"  wrote {p}")
    if o.json_path is not None:
        d = result.to_dict()
        d["inertia_kg_m2"] = [float(x) for x in vehicle.inertia_kg_m2]
        write_json(o.json_path, d)


@options
class MonteCarloOptions:
    vehicles: Annotated[int, typer.Option("--vehicles", help="Number of vehicles N.")] = 1000
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0
    scenario: Annotated[Scenario, typer.Option(help=SCENARIO_HELP, metavar="<name>")] = \
        Scenario.smooth_square
    controller: ControllerOption = ControllerName.default
    payload_max_kg: Annotated[float, typer.Option(
        "--payload-max-kg", help="Payload drawn uniformly from 0 to this, kg.")] = 1.0
    inertia_spread: Annotated[float, typer.Option(
        help="Inertia factor drawn from 1 ± this, per axis.")] = 0.2
    motor_lag_min_s: Annotated[float, typer.Option(help="T_m lower bound, s.")] = 0.06
    motor_lag_max_s: Annotated[float, typer.Option(help="T_m upper bound, s.")] = 0.12
    gain_spread: Annotated[float, typer.Option(
        help="Each gain's factor drawn from 1 ± this.")] = 0.1
    threads: Annotated[int | None, typer.Option(help="numba threads (default: all).")] = None
    plots: Annotated[Path | None, typer.Option(
        "--plots", help=f"Write the error histograms ({MONTECARLO_PNG}) into this folder.")] \
        = None
    plot: Annotated[Path | None, typer.Option(
        "--plot", hidden=True, help="Deprecated: the histogram PNG file; use --plots DIR.")] \
        = None
    json_path: SummaryJsonOption = None
    scheduler: SchedulerOption = None
    workers: WorkersOption = None


@command(app, MonteCarloOptions, interrupted="interrupted: no results (the Monte-Carlo "
         "summarises complete runs only)")
def montecarlo(o: MonteCarloOptions) -> None:
    """Fly N randomly perturbed thesis vehicles (full model) and report the failure rate."""
    import numba
    from rich.progress import MofNCompleteColumn, Progress

    from copterlab.cli._command import check_outputs
    from copterlab.cli._help import compile_notice
    from copterlab.errors import CopterlabError
    from copterlab.flight.batch import MonteCarloRanges, monte_carlo
    from copterlab.io import write_json
    from copterlab.report.summaries import montecarlo_lines

    if o.plot is not None and o.plots is not None:
        raise CopterlabError("--plot is the old name of --plots: give one of them")
    check_outputs((o.plots, True), (o.plot, False), (o.json_path, False))
    if o.plot is not None:
        typer.echo("--plot FILE is deprecated: use --plots DIR", err=True)
    if o.threads is not None:
        numba.set_num_threads(max(1, min(o.threads, numba.config.NUMBA_NUM_THREADS)))
    ranges = MonteCarloRanges(
        payload_kg=(0.0, o.payload_max_kg),
        inertia_scale=(1.0 - o.inertia_spread, 1.0 + o.inertia_spread),
        motor_time_constant_s=(o.motor_lag_min_s, o.motor_lag_max_s),
        gain_scale=(1.0 - o.gain_spread, 1.0 + o.gain_spread))
    distributed = o.scheduler is not None or o.workers is not None
    if distributed and (o.plots is not None or o.plot is not None):
        raise CopterlabError("--plots needs every vehicle's outcome: run without "
                             "--scheduler/--workers")
    if not distributed:
        compile_notice("montecarlo")
    with Progress(*Progress.get_default_columns(), MofNCompleteColumn(),
                  transient=True) as progress:
        task = progress.add_task("simulating vehicles", total=o.vehicles)
        kw = dict(trajectory=_trajectory(o.scenario), controller=o.controller.value,
                  chunk=max(1, min(500, o.vehicles // 20 or 1)),
                  progress=lambda done, total: progress.update(task, completed=done))
        if distributed:
            from copterlab.cli._cluster import dashboard
            from copterlab.design.distributed import ClusterOptions
            from copterlab.flight.distributed import monte_carlo_distributed

            cluster = ClusterOptions(scheduler=o.scheduler, workers=o.workers,
                                     on_dashboard=dashboard)
            result = monte_carlo_distributed(o.vehicles, ranges, o.seed, cluster=cluster, **kw)
        else:
            result = monte_carlo(o.vehicles, ranges, o.seed, **kw)
    for text in montecarlo_lines(result):
        typer.echo(text)
    if o.plots is not None:
        typer.echo(f"  wrote {result.plot(o.plots / MONTECARLO_PNG)}")
    if o.plot is not None:
        typer.echo(f"  wrote {result.plot(o.plot)}")
    if o.json_path is not None:
        write_json(o.json_path, result.to_dict())
        typer.echo(f"  wrote {o.json_path}")
