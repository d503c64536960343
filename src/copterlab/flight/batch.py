"""Batched simulation of many vehicles and Monte-Carlo studies.

Every vehicle runs the same kernel as :func:`copterlab.flight.simulate.simulate`
(:func:`~copterlab.flight.simulate.run_kernel`), without time series: only the exit status
and the error statistics are kept, so memory stays at a few hundred bytes per vehicle.
Vehicles differ by their plant parameters (mass, inertia, motor lag, …) and their
controller parameters (gains); the trajectory, the rates and the mixers are shared.
Vehicles run in parallel over numba threads (``numba.set_num_threads`` picks how many).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from copterlab.errors import CopterlabError
from copterlab.flight import controllers as C
from copterlab.flight.dynamics import P_JX, P_JY, P_JZ, P_MASS, P_TM
from copterlab.flight.simulate import (
    _STATUS,
    N_REC_FIXED,
    N_SUMMARY,
    O_T0,
    S_COUNT,
    S_MAX_H,
    S_MAX_H_SET,
    S_MAX_TILT,
    S_MAXE_SET_X,
    S_MAXE_SET_Z,
    S_MAXE_X,
    S_MAXE_Z,
    S_SSQ_X,
    S_SSQ_Z,
    ExitStatus,
    SimulationSetup,
    build_setup,
    run_kernel,
)


@numba.njit(cache=True, parallel=True)
def _batch_kernel(model, S0, PP, Mp, ctrl, CP, Mc, inv, ref, dt, n_steps, pos_every,
                  att_every, opt, status, steps, summary):
    nv = S0.shape[0]
    n = Mp.shape[1]
    for v in numba.prange(nv):
        s = S0[v].copy()
        rec = np.empty((0, N_REC_FIXED + n))
        summ = np.zeros(N_SUMMARY)
        st, k, _ = run_kernel(model, s, PP[v], Mp, ctrl, CP[v], Mc, inv, ref, dt, n_steps,
                              pos_every, att_every, opt, rec, summ)
        status[v] = st
        steps[v] = k
        for i in range(N_SUMMARY):
            summary[v, i] = summ[i]


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Outcome of N simulated vehicles.

    Attributes
    ----------
    exit_status : ndarray of object (N,)
        :class:`~copterlab.flight.simulate.ExitStatus` per vehicle.
    exit_time_s : ndarray (N,)
    max_abs_error_m, rms_error_m, max_abs_error_after_settle_m : ndarray (N, 3)
        Tracking errors per axis [m] (position-loop instants).
    max_horizontal_error_m, max_horizontal_error_after_settle_m : ndarray (N,)
    max_tilt_rad : ndarray (N,)
    steps : ndarray (N,) of int
        Plant steps simulated per vehicle.
    """

    exit_status: np.ndarray
    exit_time_s: np.ndarray
    max_abs_error_m: np.ndarray
    rms_error_m: np.ndarray
    max_abs_error_after_settle_m: np.ndarray
    max_horizontal_error_m: np.ndarray
    max_horizontal_error_after_settle_m: np.ndarray
    max_tilt_rad: np.ndarray
    steps: np.ndarray

    @property
    def vehicles(self) -> int:
        return int(self.exit_status.shape[0])

    @property
    def failed(self) -> np.ndarray:
        """True where the flight did not complete (crash, divergence, tilt limit)."""
        return np.array([s is not ExitStatus.COMPLETED for s in self.exit_status])

    @property
    def failure_rate(self) -> float:
        return float(np.mean(self.failed)) if self.vehicles else 0.0


def run_batch(setup: SimulationSetup, plant_params: np.ndarray, controller_params: np.ndarray,
              chunk: int = 1000, progress=None) -> BatchResult:
    """Fly N vehicles that share ``setup`` except for their parameter rows.

    Parameters
    ----------
    setup : SimulationSetup
        From :func:`~copterlab.flight.simulate.build_setup` for the nominal vehicle.
    plant_params : ndarray (N, 10)
        Plant parameter rows (``dynamics.P_*``).
    controller_params : ndarray (N, N_CTRL_PARAMS)
        Controller parameter rows (``controllers.C_*``).
    chunk : int
        Vehicles per kernel call (progress granularity; Ctrl-C stops between chunks).
    progress : callable(done, total), optional
        Called after each chunk.
    """
    PP = np.ascontiguousarray(plant_params, dtype=np.float64)
    CP = np.ascontiguousarray(controller_params, dtype=np.float64)
    if PP.ndim != 2 or CP.ndim != 2 or PP.shape[0] != CP.shape[0]:
        raise CopterlabError(f"plant_params {PP.shape} and controller_params {CP.shape} must "
                             "be 2-D with one row per vehicle")
    nv = PP.shape[0]
    S0 = np.ascontiguousarray(np.broadcast_to(setup.state0, (nv, setup.state0.size)))
    status = np.zeros(nv, dtype=np.int64)
    steps = np.zeros(nv, dtype=np.int64)
    summary = np.zeros((nv, N_SUMMARY))
    for a in range(0, nv, max(1, chunk)):
        b = min(nv, a + max(1, chunk))
        _batch_kernel(setup.model, S0[a:b], PP[a:b], setup.plant_mixer, setup.controller,
                      CP[a:b], setup.controller_mixer, setup.controller_inverse,
                      setup.reference, setup.dt_s, setup.n_steps, setup.pos_every,
                      setup.att_every, setup.options, status[a:b], steps[a:b], summary[a:b])
        if progress is not None:
            progress(b, nv)
    count = np.maximum(summary[:, S_COUNT], 1.0)[:, None]
    t0 = setup.options[O_T0]
    return BatchResult(
        exit_status=np.array([_STATUS[int(s)] for s in status], dtype=object),
        exit_time_s=t0 + steps * setup.dt_s,
        max_abs_error_m=summary[:, S_MAXE_X:S_MAXE_Z + 1].copy(),
        rms_error_m=np.sqrt(summary[:, S_SSQ_X:S_SSQ_Z + 1] / count),
        max_abs_error_after_settle_m=summary[:, S_MAXE_SET_X:S_MAXE_SET_Z + 1].copy(),
        max_horizontal_error_m=summary[:, S_MAX_H].copy(),
        max_horizontal_error_after_settle_m=summary[:, S_MAX_H_SET].copy(),
        max_tilt_rad=summary[:, S_MAX_TILT].copy(), steps=steps)


# ------------------------------------------------------------------------ Monte Carlo


@dataclass(frozen=True)
class MonteCarloRanges:
    """Uniform ranges the Monte-Carlo draws each vehicle's parameters from.

    Attributes
    ----------
    payload_kg : (low, high)
        Unknown point-mass payload at the centre of mass [kg].
    mass_scale : (low, high)
        Factor on the vehicle's own mass before the payload (a mass the controller has
        wrong) [-].
    inertia_scale : (low, high)
        Factor on each diagonal inertia entry, drawn per axis [-].
    motor_time_constant_s : (low, high)
        T_m of the plant's rotor lag [s] (the controller is not told).
    gain_scale : (low, high)
        Factor on each controller gain, drawn per gain [-].
    """

    payload_kg: tuple[float, float] = (0.0, 1.0)
    mass_scale: tuple[float, float] = (1.0, 1.0)
    inertia_scale: tuple[float, float] = (0.8, 1.2)
    motor_time_constant_s: tuple[float, float] = (0.06, 0.12)
    gain_scale: tuple[float, float] = (0.9, 1.1)

    def __post_init__(self):
        for name in ("payload_kg", "mass_scale", "inertia_scale", "motor_time_constant_s",
                     "gain_scale"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
                raise CopterlabError(f"MonteCarloRanges.{name} must be 0 ≤ low ≤ high, got "
                                     f"{(lo, hi)!r}")
        if (self.motor_time_constant_s[0] <= 0 or self.inertia_scale[0] <= 0
                or self.mass_scale[0] <= 0):
            raise CopterlabError("MonteCarloRanges: motor_time_constant_s, mass_scale and "
                                 "inertia_scale must be > 0")


def _max(a):
    return float(np.max(a)) if a.size else None


_GAIN_SLOTS = (list(range(C.C_KPX, C.C_KIZ + 1)) + list(range(C.C_KPA_X, C.C_KDA_Z + 1))
               + [C.C_ROTOR_FB])


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """A Monte-Carlo study: the drawn parameters and each vehicle's outcome.

    Attributes
    ----------
    batch : BatchResult
    payload_kg, motor_time_constant_s : ndarray (N,)
    inertia_kg_m2 : ndarray (N, 3)
    gain_scale : ndarray (N, k)
        Factors drawn for the controller gains (position PID, attitude PD, rotor feedback).
    seed : int
    ranges : MonteCarloRanges
    """

    batch: BatchResult
    payload_kg: np.ndarray
    mass_kg: np.ndarray
    motor_time_constant_s: np.ndarray
    inertia_kg_m2: np.ndarray
    gain_scale: np.ndarray
    seed: int
    ranges: MonteCarloRanges = field(default_factory=MonteCarloRanges)

    @property
    def vehicles(self) -> int:
        return self.batch.vehicles

    @property
    def failure_rate(self) -> float:
        """Fraction of vehicles whose flight did not complete."""
        return self.batch.failure_rate

    def horizontal_error_percentiles(self, q=(50, 95)) -> dict:
        """Percentiles of the per-vehicle max horizontal error over completed flights [m]."""
        ok = ~self.batch.failed
        e = self.batch.max_horizontal_error_m[ok]
        return {f"p{int(p)}": (float(np.percentile(e, p)) if e.size else float("nan"))
                for p in q}

    def to_dict(self) -> dict:
        """The JSON of ``copterlab montecarlo --json``."""
        b = self.batch
        ok = ~b.failed
        z = b.max_abs_error_m[ok, 2]
        pct = self.horizontal_error_percentiles()
        return {
            "vehicles": self.vehicles,
            "failure_rate": self.failure_rate,
            "max_horizontal_error_m": {k: (v if math.isfinite(v) else None)
                                       for k, v in pct.items()},
            "max_altitude_error_m": {
                "p50": float(np.percentile(z, 50)) if z.size else None,
                "p95": float(np.percentile(z, 95)) if z.size else None},
            "after_settle": {  # worst vehicle from settle_time_s (3 s) on
                "max_horizontal_error_m": _max(b.max_horizontal_error_after_settle_m[ok]),
                "max_altitude_error_m": _max(b.max_abs_error_after_settle_m[ok, 2]),
            },
            "exit_status_counts": {s.value: int(sum(1 for x in self.batch.exit_status
                                                    if x is s)) for s in ExitStatus},
            "seed": self.seed,
        }

    def to_dataframe(self):
        """One row per vehicle: drawn parameters and outcome."""
        import pandas as pd

        b = self.batch
        d = {"payload_kg": self.payload_kg, "mass_kg": self.mass_kg,
             "motor_time_constant_s": self.motor_time_constant_s,
             "jxx_kg_m2": self.inertia_kg_m2[:, 0], "jyy_kg_m2": self.inertia_kg_m2[:, 1],
             "jzz_kg_m2": self.inertia_kg_m2[:, 2],
             "exit_status": [s.value for s in b.exit_status], "exit_time_s": b.exit_time_s,
             "max_horizontal_error_m": b.max_horizontal_error_m,
             "max_abs_error_z_m": b.max_abs_error_m[:, 2],
             "max_horizontal_error_after_settle_m": b.max_horizontal_error_after_settle_m,
             "max_abs_error_z_after_settle_m": b.max_abs_error_after_settle_m[:, 2],
             "max_tilt_rad": b.max_tilt_rad}
        for i in range(self.gain_scale.shape[1]):
            d[f"gain_scale_{i}"] = self.gain_scale[:, i]
        return pd.DataFrame(d)

    def plot(self, path):
        """Histogram of the per-vehicle errors, written to ``path`` (PNG)."""
        from copterlab.report.flight_plots import plot_monte_carlo

        return plot_monte_carlo(self, path)


def monte_carlo(vehicles: int, ranges: MonteCarloRanges | None = None, seed: int = 0, *,
                vehicle=None, trajectory=None, controller="default", mode="full", gains=None,
                chunk: int = 1000, progress=None, **simulate_options) -> MonteCarloResult:
    """Fly ``vehicles`` randomly perturbed copies of a vehicle and summarise.

    Each vehicle draws, uniformly from ``ranges``: an unknown payload, a factor on its own
    mass (default none), a factor on each
    inertia axis, the motor time constant, and a factor on each controller gain. The
    controller keeps the nominal vehicle's model (mass, inertia) — only its gains change.

    Parameters
    ----------
    vehicles : int
        N ≥ 1.
    ranges : MonteCarloRanges, optional
    seed : int
        Seed of ``numpy.random.default_rng``; the same seed gives the same study.
    vehicle, trajectory, controller, mode, gains
        As :func:`~copterlab.flight.simulate.simulate` (defaults: thesis vehicle, smooth
        square, default controller, full model).
    chunk, progress
        As :func:`run_batch`.
    **simulate_options
        Further keywords of :func:`~copterlab.flight.simulate.build_setup` (rates, limits).
    """
    from copterlab.flight.trajectory import smooth_square
    from copterlab.flight.vehicle import thesis_vehicle

    if not (isinstance(vehicles, int | np.integer) and vehicles >= 1):
        raise CopterlabError(f"vehicles must be an integer ≥ 1, got {vehicles!r}")
    ranges = MonteCarloRanges() if ranges is None else ranges
    vehicle = thesis_vehicle() if vehicle is None else vehicle
    trajectory = smooth_square() if trajectory is None else trajectory
    setup = build_setup(vehicle, trajectory, controller=controller, mode=mode, gains=gains,
                        **simulate_options)
    rng = np.random.default_rng(seed)
    n = int(vehicles)
    payload = rng.uniform(*ranges.payload_kg, size=n)
    mass = vehicle.mass_kg * rng.uniform(*ranges.mass_scale, size=n)
    inertia = np.asarray(vehicle.inertia_kg_m2) * rng.uniform(*ranges.inertia_scale, size=(n, 3))
    tm = rng.uniform(*ranges.motor_time_constant_s, size=n)
    slots = _GAIN_SLOTS if setup.controller == C.DEFAULT else _GAIN_SLOTS[:-1]
    gscale = rng.uniform(*ranges.gain_scale, size=(n, len(slots)))
    PP = np.repeat(setup.plant_params[None, :], n, axis=0)
    PP[:, P_MASS] = mass + payload
    too_heavy = (mass + payload) * vehicle.gravity_m_s2 >= vehicle.max_thrust_n
    if np.any(too_heavy):
        raise CopterlabError(f"MonteCarloRanges: {int(np.sum(too_heavy))} drawn vehicles are "
                             "heavier than the maximum thrust can lift; narrow payload_kg or "
                             "mass_scale")
    PP[:, P_JX], PP[:, P_JY], PP[:, P_JZ] = inertia[:, 0], inertia[:, 1], inertia[:, 2]
    PP[:, P_TM] = tm
    CP = np.repeat(setup.controller_params[None, :], n, axis=0)
    CP[:, slots] *= gscale
    batch = run_batch(setup, PP, CP, chunk=chunk, progress=progress)
    return MonteCarloResult(batch=batch, payload_kg=payload, mass_kg=mass,
                            motor_time_constant_s=tm,
                            inertia_kg_m2=inertia, gain_scale=gscale, seed=int(seed),
                            ranges=ranges)
