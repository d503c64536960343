"""One grammar for numbers a user types, and the range checks of ids, counts and seeds.

Every number copterlab reads from text (catalog cells, ``--require`` limits, ``--weights``,
build ids, the measured-data readers' cells where they use it) goes through
:func:`parse_real` or :func:`parse_int`, so a text that is a number in one place is a number
everywhere (docs/catalog.md, "Numbers"):

- ASCII decimal only: an optional sign, digits with an optional point, an optional
  exponent (``12``, ``-0.5``, ``.5``, ``1e-3``, ``2.5E+2``); surrounding spaces ignored.
- Refused: ``_`` separators (``1_0``), non-ASCII digits (Arabic-Indic ``٣``, full-width),
  ``inf``/``nan``, hexadecimal, decimal commas, and numbers that overflow a float
  (``1e999``).

Ids are whole numbers from 1 to :data:`MAX_ID` = 2^53 (the largest range where every
integer is exact in the float64 tables); a larger id is refused, never rounded. Seeds are
whole numbers from 0 to 2^64 − 1. Values from Python code may be any real number:
``int``, ``float``, :class:`numbers.Real` and numpy scalars (:func:`is_real`).
"""

from __future__ import annotations

import math
import numbers
import re

from copterlab.errors import CopterlabError

__all__ = ["MAX_ID", "MAX_SEED", "NumberError", "as_count", "as_real", "check_id",
           "check_range", "check_seed", "is_integer", "is_real", "parse_int", "parse_real",
           "random_generator"]

MAX_ID = 2**53
"""Largest catalog id (every integer up to 2^53 is exact in float64)."""

MAX_SEED = 2**64 - 1
"""Largest random seed accepted (numpy's generators take any non-negative integer; 64 bits
is plenty and keeps seeds printable and storable)."""

_REAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INT = re.compile(r"[+-]?[0-9]+")


class NumberError(CopterlabError, ValueError):
    """A text is not a number of the grammar, or a number is outside its range."""


def _show(value) -> str:
    return repr(value) if isinstance(value, str) else str(value)


def parse_real(text: str, what: str = "value") -> float:
    """Parse a real number of the grammar (module notes) as a finite float.

    Parameters
    ----------
    text : str
    what : str
        How the message names the number (``"--require limit"``).

    Raises
    ------
    NumberError
        ``"<what> '<text>' is not a number"`` (or ``"… is out of range"`` for overflow).
    """
    if not isinstance(text, str):
        raise NumberError(f"{what} {text!r} is not a number")
    s = text.strip()
    if s.lstrip("+-").lower() in ("nan", "inf", "infinity"):
        raise NumberError(f"{what} {text!r} is not finite")
    if _REAL.fullmatch(s) is None:
        hint = ""
        if s.count(",") == 1 and _REAL.fullmatch(s.replace(",", ".")) is not None:
            hint = " (decimal comma? use a point)"
        raise NumberError(f"{what} {text!r} is not a number{hint}")
    value = float(s)
    if not math.isfinite(value):
        raise NumberError(f"{what} {text!r} is out of range (beyond ±1.8e308)")
    return value


def parse_int(text: str, what: str = "value") -> int:
    """Parse a whole number: digits exactly (any size), or a real of the grammar with a
    whole value of magnitude at most 2^53 (``32.0``, ``1e3``).

    Raises
    ------
    NumberError
        Not a number of the grammar, or not whole.
    """
    s = text.strip() if isinstance(text, str) else text
    if isinstance(s, str) and _INT.fullmatch(s) is not None:
        return int(s)
    value = parse_real(text, what)
    if value != math.floor(value) or abs(value) > 2.0**53:
        raise NumberError(f"{what} {text!r} is not a whole number")
    return int(value)


def is_real(value) -> bool:
    """Whether ``value`` is a real number of Python or numpy (``bool`` excluded)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_integer(value) -> bool:
    """Whether ``value`` is an integer of Python or numpy (``bool`` excluded)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def as_real(value, what: str = "value") -> float:
    """``value`` (int, float, numbers.Real, numpy scalar) as a finite float."""
    if not is_real(value):
        raise NumberError(f"{what} must be a number, got {value!r}")
    try:
        f = float(value)
    except OverflowError:
        f = math.inf
    if not math.isfinite(f):
        raise NumberError(f"{what} must be finite, got {_show(value)}")
    return f


def check_id(value, what: str = "id") -> int:
    """A catalog id: a whole number from 1 to 2^53 (ints, numpy ints, whole floats).

    Raises
    ------
    NumberError
        ``"<what> <value> is out of range (ids are 1 to 2^53 = 9007199254740992)"``, or not
        a whole number.
    """
    if isinstance(value, str):
        value = parse_int(value, what)
    if is_integer(value):
        n = int(value)
    elif is_real(value) and math.isfinite(float(value)) and float(value) == math.floor(
            float(value)) and abs(float(value)) <= 2.0**53:
        n = int(value)
    else:
        raise NumberError(f"{what} must be a whole number, got {_show(value)}")
    if not 1 <= n <= MAX_ID:
        raise NumberError(f"{what} {n} is out of range (ids are 1 to 2^53 = {MAX_ID})")
    return n


def check_seed(value, what: str = "seed") -> int:
    """A random seed: a whole number from 0 to 2^64 − 1."""
    if not is_integer(value):
        raise NumberError(f"{what} must be a whole number from 0 to 2^64-1, got "
                          f"{_show(value)}")
    n = int(value)
    if not 0 <= n <= MAX_SEED:
        raise NumberError(f"{what} {n} is out of range (0 to 2^64-1)")
    return n


def as_count(value, what: str, low: int = 1, high: int | None = None) -> int:
    """A count (vehicles, rotors, rows): a whole number from ``low`` to ``high``."""
    if not is_integer(value):
        raise NumberError(f"{what} must be a whole number, got {_show(value)}")
    n = int(value)
    if n < low or (high is not None and n > high):
        upper = f" to {high:,}" if high is not None else " or more"
        raise NumberError(f"{what} {n} is out of range ({low:,}{upper})")
    return n


def random_generator(seed, what: str = "seed"):
    """``numpy.random.default_rng(seed)`` for a seed checked by :func:`check_seed` (a
    Generator is passed through)."""
    import numpy as np

    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(check_seed(seed, what))


def check_range(value, what: str, low: float, high: float, unit: str = "") -> float:
    """``value`` as a finite float inside its plausible range [low, high], else a
    :class:`NumberError` naming the range (``"--voltage 1e+308 V is outside the plausible
    range 0.1 to 10000 V"``)."""
    v = as_real(value, what)
    if not low <= v <= high:
        u = f" {unit}" if unit else ""
        raise NumberError(f"{what} {v:g}{u} is outside the plausible range {low:g} to "
                          f"{high:g}{u}")
    return v
