"""The Monte-Carlo of :func:`copterlab.flight.batch.monte_carlo` on a Dask cluster (issue 14).

The vehicles are cut into batches; each batch is one task that draws its vehicles'
parameters, flies them with :func:`~copterlab.flight.batch.run_batch` and returns only what
the statistics need: the exit status of each vehicle and, for the completed flights, the
errors whose percentiles are reported. The statistics are exact: the draws of a batch are
the very numbers the in-process study draws for those vehicles (the batch jumps the
generator's stream to them, ``PCG64.advance``), each vehicle's flight is independent of the
others, and the percentiles are taken over the gathered per-vehicle errors in vehicle order,
so :meth:`MonteCarloSummary.to_dict` equals ``monte_carlo(...).to_dict()`` bit for bit.
The client holds 16 bytes per completed vehicle (two errors; 16 MB for 10⁶ vehicles) and a
worker one batch (about 1.5 kB per vehicle, 3 MB for the default 2,000).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field

import numpy as np

from copterlab.design.distributed import ClusterOptions
from copterlab.errors import CopterlabError

DEFAULT_BATCH = 2000
"""Vehicles per task (about 1-2 s of one core for the default 20 s flight)."""

MC_CLIENT_BYTES_PER_VEHICLE = 24
"""Client memory per vehicle [B]: two float64 errors and an exit code, with margin."""


@dataclass(frozen=True)
class _Study:
    """Everything a batch needs (sent to the workers once)."""

    vehicles: int
    seed: int
    ranges: object
    vehicle: object
    trajectory: object
    controller: str
    mode: str
    gains: object
    simulate_options: dict
    chunk: int
    _setup: dict = field(default_factory=dict, compare=False, repr=False)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_setup"] = {}
        return state

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)

    def setup(self):
        """The simulation setup of the nominal vehicle (built once per process)."""
        if "setup" not in self._setup:
            from copterlab.flight.simulate import build_setup

            self._setup["setup"] = build_setup(
                self.vehicle, self.trajectory, controller=self.controller, mode=self.mode,
                gains=self.gains, **self.simulate_options)
        return self._setup["setup"]

    def slots(self):
        from copterlab.flight import batch as B
        from copterlab.flight import controllers as C

        return B._GAIN_SLOTS if self.setup().controller == C.DEFAULT else B._GAIN_SLOTS[:-1]


def _uniform(seed: int, position: int, low: float, high: float, size):
    """Draws ``position …`` of ``default_rng(seed)``'s stream as ``uniform(low, high)``:
    one 64-bit output per double, so a batch starts exactly where the in-process study is."""
    bits = np.random.PCG64(seed)
    bits.advance(position)
    return np.random.Generator(bits).uniform(low, high, size=size)


def draws(study: _Study, start: int, stop: int) -> dict:
    """The parameters of vehicles [start, stop), in the order ``monte_carlo`` draws them
    (payload, mass, inertia (3), motor lag, gains (k) for all N vehicles, one after the
    other)."""
    n, m, r = study.vehicles, stop - start, study.ranges
    k = len(study.slots())
    payload = _uniform(study.seed, start, *r.payload_kg, m)
    mass = study.vehicle.mass_kg * _uniform(study.seed, n + start, *r.mass_scale, m)
    inertia = np.asarray(study.vehicle.inertia_kg_m2) * _uniform(
        study.seed, 2 * n + 3 * start, *r.inertia_scale, (m, 3))
    tm = _uniform(study.seed, 5 * n + start, *r.motor_time_constant_s, m)
    gscale = _uniform(study.seed, 6 * n + k * start, *r.gain_scale, (m, k))
    return {"payload": payload, "mass": mass, "inertia": inertia, "tm": tm, "gscale": gscale}


def _fly_batch(study: _Study, start: int, stop: int) -> dict:
    """One batch on a worker: the statistics' inputs of vehicles [start, stop)."""
    from copterlab.flight import dynamics as D
    from copterlab.flight.batch import run_batch
    from copterlab.flight.simulate import ExitStatus

    setup = study.setup()
    d = draws(study, start, stop)
    m = stop - start
    PP = np.repeat(setup.plant_params[None, :], m, axis=0)
    PP[:, D.P_MASS] = d["mass"] + d["payload"]
    PP[:, D.P_JX], PP[:, D.P_JY], PP[:, D.P_JZ] = (d["inertia"][:, 0], d["inertia"][:, 1],
                                                  d["inertia"][:, 2])
    PP[:, D.P_TM] = d["tm"]
    CP = np.repeat(setup.controller_params[None, :], m, axis=0)
    CP[:, study.slots()] *= d["gscale"]
    b = run_batch(setup, PP, CP, chunk=study.chunk)
    statuses = list(ExitStatus)
    code = np.array([statuses.index(s) for s in b.exit_status], dtype=np.int64)
    ok = code == statuses.index(ExitStatus.COMPLETED)
    return {"start": start, "stop": stop, "code": code,
            "horizontal": b.max_horizontal_error_m[ok].copy(),
            "altitude": b.max_abs_error_m[ok, 2].copy(),
            "horizontal_after_settle": _max(b.max_horizontal_error_after_settle_m[ok]),
            "altitude_after_settle": _max(b.max_abs_error_after_settle_m[ok, 2]),
            "steps": int(b.steps.sum())}


def _max(a):
    return float(np.max(a)) if a.size else None


def _worse(a, b):
    if a is None:
        return b
    return a if b is None else max(a, b)


@dataclass(frozen=True)
class MonteCarloSummary:
    """The statistics of a distributed Monte-Carlo (what ``--json`` reports).

    Attributes
    ----------
    vehicles : int
    seed : int
    exit_status_counts : dict
        :class:`~copterlab.flight.simulate.ExitStatus` value → vehicles.
    horizontal_errors_m, altitude_errors_m : ndarray
        Max horizontal and max |z| error of every completed flight, in vehicle order [m].
    after_settle : dict
        Worst completed vehicle from the settle time on [m].
    vehicle_steps : int
        Plant steps simulated, summed over the vehicles.
    """

    vehicles: int
    seed: int
    exit_status_counts: dict
    horizontal_errors_m: np.ndarray
    altitude_errors_m: np.ndarray
    after_settle: dict
    vehicle_steps: int

    @property
    def failure_rate(self) -> float:
        """Fraction of vehicles whose flight did not complete."""
        from copterlab.flight.simulate import ExitStatus

        failed = self.vehicles - self.exit_status_counts[ExitStatus.COMPLETED.value]
        return failed / self.vehicles if self.vehicles else 0.0

    def horizontal_error_percentiles(self, q=(50, 95)) -> dict:
        e = self.horizontal_errors_m
        return {f"p{int(p)}": (float(np.percentile(e, p)) if e.size else float("nan"))
                for p in q}

    def to_dict(self) -> dict:
        """The same document as :meth:`MonteCarloResult.to_dict` (exact percentiles)."""
        from copterlab.flight.batch import monte_carlo_document

        return monte_carlo_document(self.vehicles, self.failure_rate,
                                    self.horizontal_error_percentiles(),
                                    self.altitude_errors_m, self.after_settle,
                                    self.exit_status_counts, self.seed)


def monte_carlo_distributed(vehicles: int, ranges=None, seed: int = 0, *,
                            cluster: ClusterOptions | None = None, vehicle=None,
                            trajectory=None, controller="default", mode="full", gains=None,
                            chunk: int = 500, progress=None,
                            **simulate_options) -> MonteCarloSummary:
    """:func:`copterlab.flight.batch.monte_carlo` on a Dask cluster: the same statistics.

    Parameters
    ----------
    vehicles, ranges, seed, vehicle, trajectory, controller, mode, gains, **simulate_options
        As :func:`~copterlab.flight.batch.monte_carlo`.
    cluster : copterlab.design.distributed.ClusterOptions
        The cluster (a client, a scheduler address or a local cluster of N processes), the
        vehicles per task (``task_size``, default :data:`DEFAULT_BATCH`) and the dashboard
        callback.
    chunk : int
        Vehicles per kernel call inside a task.
    progress : callable(done, total), optional
        Called as batches finish.

    Returns
    -------
    MonteCarloSummary
        ``to_dict()`` equals the in-process ``monte_carlo(...).to_dict()``.
    """
    from copterlab.design.distributed import _raise_lost
    from copterlab.flight.batch import MonteCarloRanges
    from copterlab.flight.simulate import ExitStatus
    from copterlab.flight.trajectory import smooth_square
    from copterlab.flight.vehicle import thesis_vehicle
    from copterlab.numbers import check_seed

    if not (isinstance(vehicles, int | np.integer) and not isinstance(vehicles, bool)
            and vehicles >= 1):
        raise CopterlabError(f"vehicles must be an integer ≥ 1, got {vehicles!r}")
    cluster = ClusterOptions() if cluster is None else cluster
    batch = DEFAULT_BATCH if cluster.task_size is None else cluster.task_size
    if not (isinstance(batch, int) and batch >= 1):
        raise CopterlabError(f"batch must be an integer ≥ 1, got {batch!r}")
    check_seed(seed)
    from copterlab.memory import check_memory

    # the client keeps two errors per completed vehicle and a future per batch
    check_memory(vehicles, MC_CLIENT_BYTES_PER_VEHICLE + 2000 / batch,
                 f"a distributed Monte-Carlo of {int(vehicles):,} vehicles", "vehicle")
    n = int(vehicles)
    study = _Study(n, int(seed), MonteCarloRanges() if ranges is None else ranges,
                   thesis_vehicle() if vehicle is None else vehicle,
                   smooth_square() if trajectory is None else trajectory, controller, mode,
                   gains, dict(simulate_options), max(1, int(chunk)))
    study.setup()  # bad options fail here, before any cluster work
    # the in-process study refuses drawn vehicles its thrust cannot lift: same check, in
    # slices of the same draws (bounded memory)
    v = study.vehicle
    heavy = 0
    for a in range(0, n, 1 << 20):
        b = min(n, a + (1 << 20))
        d_payload = _uniform(study.seed, a, *study.ranges.payload_kg, b - a)
        d_mass = v.mass_kg * _uniform(study.seed, n + a, *study.ranges.mass_scale, b - a)
        heavy += int(np.sum((d_mass + d_payload) * v.gravity_m_s2 >= v.max_thrust_n))
    if heavy:
        raise CopterlabError(f"MonteCarloRanges: {heavy} drawn vehicles are heavier than the "
                             "maximum thrust can lift; narrow payload_kg or mass_scale")
    edges = list(range(0, n, batch)) + [n]
    parts = {}
    with cluster.connect() as client:
        from distributed import as_completed

        futures = []
        try:
            study_future = client.scatter(study, broadcast=True, hash=False)
            futures = [client.submit(_fly_batch, study_future, a, b, pure=False)
                       for a, b in zip(edges[:-1], edges[1:], strict=True)]
            done = 0
            for future, part in as_completed(futures, with_results=True):
                future.release()
                if isinstance(part, BaseException):  # a cancelled future (scheduler lost)
                    raise part
                parts[part["start"]] = part
                done += part["stop"] - part["start"]
                if progress is not None:
                    progress(done, n)
        except KeyboardInterrupt:
            with contextlib.suppress(Exception):
                client.cancel(futures)
            raise
        except CopterlabError:
            raise
        except Exception as e:
            _raise_lost(e, None)
    ordered = [parts[a] for a in sorted(parts)]
    codes = np.concatenate([p["code"] for p in ordered])
    statuses = list(ExitStatus)
    counts = np.bincount(codes, minlength=len(statuses))
    after = {"max_horizontal_error_m": None, "max_altitude_error_m": None}
    for p in ordered:
        after["max_horizontal_error_m"] = _worse(after["max_horizontal_error_m"],
                                                 p["horizontal_after_settle"])
        after["max_altitude_error_m"] = _worse(after["max_altitude_error_m"],
                                               p["altitude_after_settle"])
    return MonteCarloSummary(
        vehicles=n, seed=int(seed),
        exit_status_counts={s.value: int(counts[q]) for q, s in enumerate(statuses)},
        horizontal_errors_m=np.concatenate([p["horizontal"] for p in ordered]),
        altitude_errors_m=np.concatenate([p["altitude"] for p in ordered]),
        after_settle=after, vehicle_steps=sum(p["steps"] for p in ordered))
