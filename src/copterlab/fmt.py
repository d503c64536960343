"""Numbers in printed text: short, exact to the digits shown, no binary-float noise.

``num(12.600000000000001)`` is ``"12.6"``, ``num(0.01903393521852742)`` is ``"0.01903"``;
command output and error messages use it wherever a float would otherwise be printed with
``repr`` or ``str`` (JSON keeps the full values).
"""

from __future__ import annotations

import math
from numbers import Integral, Real


def num(value, digits: int = 4) -> str:
    """A number for text, rounded to ``digits`` significant digits.

    Integers print in full; floats without trailing zeros (``2.0`` → ``"2"``), in
    positional notation from 1e-4 up to 10**(digits + 2) (``12345.6`` → ``"12350"``) and in
    scientific notation outside (``1.2e+06``). ``inf``, ``-inf`` and ``nan`` print as such;
    anything that is not a real number with ``str``.

    Parameters
    ----------
    value : int, float or numpy scalar
    digits : int
        Significant digits (≥ 1).

    Examples
    --------
    >>> num(12.600000000000001), num(0.01903393521852742), num(6.477211041897502, 3)
    ('12.6', '0.01903', '6.48')
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        return str(value)
    if isinstance(value, Integral):
        return str(int(value))
    x = float(value)
    if not math.isfinite(x):
        return str(x)
    if x == 0.0:
        return "0"
    digits = max(1, int(digits))
    text = f"{x:.{digits}g}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        e = int(exponent)
        if -3 <= e < digits + 2:  # e.g. 12345.6 at 4 digits: print 12350 in full
            return f"{float(text):.0f}" if e >= digits - 1 else text
        if "." in mantissa:
            mantissa = mantissa.rstrip("0").rstrip(".")
        return f"{mantissa}e{'+' if e >= 0 else '-'}{abs(e):02d}"
    return text
