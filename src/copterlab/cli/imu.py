"""``copterlab imu``: run a synthetic motion through the simulated MPU6050, its driver, the
calibration at rest and the attitude estimators, and report the roll/pitch errors."""

from pathlib import Path
from typing import Annotated

import typer

from copterlab.cli._app import app
from copterlab.cli._command import check_outputs, command, options


@options
class ImuOptions:
    truth: Annotated[str, typer.Option(
        help="Synthetic motion: 'hover' (wander and rotor vibration) or 'manoeuvre' "
             "(±20° roll/pitch swings at constant altitude).")] = "manoeuvre"
    estimator: Annotated[str, typer.Option(
        help="'complementary', 'ekf' or 'both'.")] = "both"
    duration: Annotated[float, typer.Option(help="Flight time after the 5 s rest [s].")] = 20.0
    seed: Annotated[int, typer.Option(
        help="Seed of the simulated chip (its errors within the datasheet bands, its "
             "noise).")] = 1
    vibration: Annotated[float, typer.Option(
        help="Rotor vibration amplitude on z [m/s²].")] = 3.0
    plot: Annotated[Path | None, typer.Option(
        help="Write a PNG of true/estimated roll and pitch here.")] = None
    csv: Annotated[Path | None, typer.Option(
        help="Write the per-sample table here (one file per estimator: NAME_<estimator>.csv "
             "when 'both').")] = None


@command(app, ImuOptions)
def imu(o: ImuOptions) -> None:
    """Roll/pitch accuracy of the onboard sensor chain on synthetic truth."""
    _report(o.truth, o.estimator, o.duration, o.seed, o.vibration, o.plot, o.csv)


def _csv_paths(csv: Path, names) -> dict:
    """The CSV file of each estimator: ``csv`` itself for one, NAME_<estimator>.csv else."""
    if len(names) == 1:
        return {names[0]: csv}
    return {n: csv.with_name(f"{csv.stem}_{n}{csv.suffix}") for n in names}


def _report(truth, estimator, duration, seed, vibration, plot, csv) -> None:
    from copterlab.io import write_file

    # refuse unwritable outputs before the run
    names = ["complementary", "ekf"] if estimator == "both" else [estimator]
    csv_paths = [] if csv is None else _csv_paths(csv, names).values()
    check_outputs((plot, False), *((path, False) for path in csv_paths))
    results = _run(truth, estimator, duration, seed, vibration)
    first = next(iter(results.values()))
    cal = first.calibration
    typer.echo(f"{truth}, {duration:g} s after a 5 s rest, chip seed {seed}")
    from copterlab.units import DEG

    bias = ", ".join(f"{v / DEG:.3f}" for v in cal.gyro_bias_rad_s)
    offset = ", ".join(f"{v:.3f}" for v in cal.accel_offset_m_s2)
    typer.echo(f"calibration: gyro bias {bias} °/s, accel offset {offset} m/s², "
               f"still: {cal.still}")
    for name, r in results.items():
        typer.echo(f"{name:14s} roll RMS {r.roll_rms_deg:.3f}° max {r.roll_max_deg:.3f}°   "
                   f"pitch RMS {r.pitch_rms_deg:.3f}° max {r.pitch_max_deg:.3f}°")
    if plot is not None:
        from copterlab.report.onboard_sensors_plots import plot_sensor_chain

        typer.echo(f"wrote {plot_sensor_chain(results, plot, title=f'{truth}, seed {seed}')}")
    if csv is not None:
        for name, path in _csv_paths(csv, list(results)).items():
            df = results[name].to_dataframe()
            write_file(path, lambda tmp, _df=df: _df.to_csv(tmp, index=False))
            typer.echo(f"wrote {path}")


def _run(truth, estimator, duration, seed, vibration):
    import math

    from copterlab.errors import CopterlabError
    from copterlab.onboard.estimators import AttitudeEKF, ComplementaryFilter
    from copterlab.onboard.sim.synthetic import hover_truth, manoeuvre_truth, run_sensor_chain

    makers = {"hover": hover_truth, "manoeuvre": manoeuvre_truth}
    if truth not in makers:
        raise CopterlabError(f"--truth must be one of {sorted(makers)}, got {truth!r}")
    kinds = {"complementary": ComplementaryFilter, "ekf": AttitudeEKF}
    names = list(kinds) if estimator == "both" else [estimator]
    if any(n not in kinds for n in names):
        raise CopterlabError(f"--estimator must be 'complementary', 'ekf' or 'both', "
                             f"got {estimator!r}")
    if not 0.0 < duration < math.inf:
        raise CopterlabError(f"--duration must be a finite number > 0 s, got {duration}")
    if not 0.0 <= vibration < math.inf:
        raise CopterlabError(f"--vibration must be a finite number >= 0 m/s², got {vibration}")
    motion = makers[truth](duration_s=duration, vibration_m_s2=vibration)
    return {n: run_sensor_chain(motion, kinds[n](), seed=seed) for n in names}

