"""A simulated monotonic clock (implements :class:`copterlab.onboard.hal.Clock`)."""

from __future__ import annotations

from collections.abc import Callable

from copterlab.errors import CopterlabError


class SimClock:
    """A clock whose time moves only by :meth:`advance`, :meth:`set_time` or
    :meth:`sleep_until`.

    In software-in-the-loop the runner owns time: it steps the flight simulator and the
    clock together. When the flight-controller code sleeps until its next loop deadline,
    the clock jumps to the deadline and calls ``on_advance(t_from_s, t_to_s)`` so that the
    runner can integrate the simulator over that interval (the code never busy-waits).

    Parameters
    ----------
    start_s : float
        Initial time [s].
    on_advance : callable, optional
        ``on_advance(t_from_s, t_to_s)`` called whenever time moves forward.
    """

    def __init__(self, start_s: float = 0.0,
                 on_advance: Callable[[float, float], None] | None = None) -> None:
        self._t_s = float(start_s)
        self.on_advance = on_advance

    def now_s(self) -> float:
        """Current simulated time [s]."""
        return self._t_s

    def sleep_until(self, t_s: float) -> None:
        """Jump forward to ``t_s`` [s]; no-op if ``t_s`` is not in the future."""
        if t_s > self._t_s:
            self._move_to(float(t_s))

    def advance(self, dt_s: float) -> None:
        """Move time forward by ``dt_s`` [s] (≥ 0)."""
        if not dt_s >= 0.0:
            raise CopterlabError(f"SimClock.advance: dt_s must be >= 0, got {dt_s!r}")
        if dt_s > 0.0:
            self._move_to(self._t_s + float(dt_s))

    def set_time(self, t_s: float) -> None:
        """Set the time to ``t_s`` [s]; it may not go backwards (the clock is monotonic)."""
        if not t_s >= self._t_s:
            raise CopterlabError(
                f"SimClock.set_time: {t_s!r} s is before the current time {self._t_s} s"
            )
        if t_s > self._t_s:
            self._move_to(float(t_s))

    def _move_to(self, t_s: float) -> None:
        t_from = self._t_s
        self._t_s = t_s
        if self.on_advance is not None:
            self.on_advance(t_from, t_s)
