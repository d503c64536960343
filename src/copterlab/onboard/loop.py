"""Fixed-rate loop timing with a guarded time step.

The thesis program (appendix H) divided by the measured loop time, which can be zero; a
stalled loop also produces one huge time step that kicks every integrator and derivative.
:class:`FixedRateLoop` paces a loop on a :class:`copterlab.onboard.hal.Clock` and hands each
iteration a time step that is always finite and inside ``[min_dt_s, max_dt_s]``
(:func:`guard_dt`), counting every guarded step and every overrun (an iteration whose work
ran past the next deadline).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from copterlab.errors import CopterlabError
from copterlab.onboard.hal import Clock

__all__ = ["DtGuard", "FixedRateLoop", "LoopTick", "guard_dt"]


@dataclass(frozen=True)
class DtGuard:
    """A guarded time step.

    Attributes
    ----------
    dt_s : float
        Time step to use [s]: finite, in ``[min_dt_s, max_dt_s]``.
    guarded : bool
        True if the measured step was replaced or clipped.
    reason : str
        "" or "non-finite", "non-positive", "too small", "too large".
    """

    dt_s: float
    guarded: bool
    reason: str = ""


def guard_dt(raw_dt_s: float, nominal_dt_s: float, min_dt_s: float,
             max_dt_s: float) -> DtGuard:
    """Guard a measured time step.

    A NaN, infinite, zero or negative step is replaced by ``nominal_dt_s`` (the clock
    did not move, or jumped back: the best estimate of the elapsed time is the period);
    a positive step below ``min_dt_s`` is raised to it; a step above ``max_dt_s`` is
    clipped to it (a stall must not kick integrators).

    Parameters
    ----------
    raw_dt_s : float
        Measured time since the previous iteration [s].
    nominal_dt_s, min_dt_s, max_dt_s : float
        Loop period and accepted bounds [s], 0 < min ≤ nominal ≤ max.

    Returns
    -------
    DtGuard
    """
    dt = float(raw_dt_s)
    if not math.isfinite(dt):
        return DtGuard(nominal_dt_s, True, "non-finite")
    if dt <= 0.0:
        return DtGuard(nominal_dt_s, True, "non-positive")
    if dt < min_dt_s:
        return DtGuard(min_dt_s, True, "too small")
    if dt > max_dt_s:
        return DtGuard(max_dt_s, True, "too large")
    return DtGuard(dt, False)


@dataclass(frozen=True)
class LoopTick:
    """One iteration of :class:`FixedRateLoop`.

    Attributes
    ----------
    index : int
        Iteration number, from 0.
    time_s : float
        Clock time at the start of the iteration [s].
    dt_s : float
        Guarded time step since the previous iteration [s] (the period on the first).
    raw_dt_s : float
        Measured time step [s] (NaN on the first iteration).
    dt_guarded : bool
        True if ``dt_s`` differs from ``raw_dt_s`` because of the guard.
    overrun : bool
        True if the previous iteration's work ran past this iteration's deadline.
    """

    index: int
    time_s: float
    dt_s: float
    raw_dt_s: float
    dt_guarded: bool
    overrun: bool


class FixedRateLoop:
    """Pace a loop at ``rate_hz`` on ``clock``.

    Call :meth:`wait` at the top of every iteration: it sleeps until the iteration's
    deadline (deadlines are ``t0 + k/rate``; after an overrun of more than a period the
    missed deadlines are dropped, never run back to back) and returns a :class:`LoopTick`.

    Parameters
    ----------
    clock : Clock
        Time source (``now_s``, ``sleep_until``).
    rate_hz : float
        Loop rate [Hz], > 0.
    max_dt_factor : float
        ``max_dt_s = max_dt_factor / rate_hz`` (default 5 periods).
    min_dt_factor : float
        ``min_dt_s = min_dt_factor / rate_hz`` (default 0.1 period).
    """

    def __init__(self, clock: Clock, rate_hz: float, *, max_dt_factor: float = 5.0,
                 min_dt_factor: float = 0.1) -> None:
        rate = float(rate_hz)
        if not (math.isfinite(rate) and rate > 0.0):
            raise CopterlabError(f"loop rate must be a positive finite number, got {rate_hz!r}")
        if not 0.0 < min_dt_factor <= 1.0 <= max_dt_factor:
            raise CopterlabError("loop dt bounds need 0 < min_dt_factor <= 1 <= max_dt_factor")
        self.clock = clock
        self.rate_hz = rate
        self.period_s = 1.0 / rate
        self.min_dt_s = min_dt_factor * self.period_s
        self.max_dt_s = max_dt_factor * self.period_s
        self._deadline: float | None = None
        self._last_t: float | None = None
        self.n_iterations = 0
        self.n_overruns = 0
        """Iterations whose previous work ran past their deadline."""
        self.n_dt_guarded = 0
        """Iterations whose measured dt was replaced or clipped."""
        self.max_raw_dt_s = 0.0
        """Largest finite measured dt [s]."""

    def wait(self) -> LoopTick:
        """Sleep until the next deadline and return the iteration's timing."""
        clock = self.clock
        if self._deadline is None:
            t = float(clock.now_s())
            self._deadline = t + self.period_s
            self._last_t = t
            tick = LoopTick(0, t, self.period_s, math.nan, False, False)
            self.n_iterations = 1
            return tick
        before = float(clock.now_s())
        overrun = before > self._deadline
        clock.sleep_until(self._deadline)
        t = float(clock.now_s())
        raw = t - self._last_t if self._last_t is not None else math.nan
        g = guard_dt(raw, self.period_s, self.min_dt_s, self.max_dt_s)
        if math.isfinite(raw) and raw > self.max_raw_dt_s:
            self.max_raw_dt_s = raw
        # Next deadline: one period on; if we are a full period late, re-synchronise.
        self._deadline += self.period_s
        if not math.isfinite(t) or t >= self._deadline:
            self._deadline = (t if math.isfinite(t) else before) + self.period_s
        if math.isfinite(t) and (self._last_t is None or t > self._last_t):
            self._last_t = t
        tick = LoopTick(self.n_iterations, t, g.dt_s, raw, g.guarded, overrun)
        self.n_iterations += 1
        self.n_overruns += int(overrun)
        self.n_dt_guarded += int(g.guarded)
        return tick
