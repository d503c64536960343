"""Propeller designations: "10x4.5", "10x4.5x3", "1045", "5045x3" → diameter, pitch, blades.

Rules (also in docs/catalog.md):

* ``D x P`` or ``D x P x B``: diameter and pitch in inches (decimals allowed), B blades.
  The separator may be ``x``, ``X``, ``×`` or ``*``, with or without spaces around it;
  the blade count may carry a ``b``/``B`` suffix ("5x4.5x3b").
* Four digits ``abcd`` (the compact hobby form): pitch = ``cd`` tenths of an inch;
  diameter = ``ab`` inches when ``a`` is 1 ("1045" → 10 × 4.5, "1238" → 12 × 3.8),
  otherwise ``a.b`` inches ("5045" → 5.0 × 4.5, "6030" → 6.0 × 3.0, "2540" → 2.5 × 4.0).
  A leading 0 is rejected. Propellers of 20 in and more must be written ``D x P``.
  The compact form may also carry a blade count: "5045x3" (four digits before an ``x``
  are always the compact form, never a 5045-inch diameter).
* Anything else (three or five digits, units, words) is an error: three digits such as
  "504" are ambiguous (5 × 0.4? 5 × 4?) and rare, so they are not guessed.
"""

import math
import numbers
import re
from dataclasses import dataclass

from copterlab.errors import CatalogError
from copterlab.units import INCH

_SEP = r"\s*[x×*]\s*"
_NUM = r"(\d+(?:\.\d*)?|\.\d+)"
_BLADES = r"(?:" + _SEP + r"(\d+)\s*b?)?"
_DXP = re.compile(r"^" + _NUM + _SEP + _NUM + _BLADES + r"$", re.ASCII)
_COMPACT = re.compile(r"^(\d{4})" + _BLADES + r"$", re.ASCII)
_DIGITS = re.compile(r"^\d+$", re.ASCII)


class DesignationError(CatalogError, ValueError):
    """A propeller designation that cannot be read."""


@dataclass(frozen=True)
class PropellerSize:
    """Size of a propeller read from its designation.

    Attributes
    ----------
    diameter_m : float
        Tip-to-tip diameter D [m].
    pitch_m : float
        Geometric pitch H [m].
    blades : int or None
        Number of blades when the designation gives it ("10x4.5x3"), else None.
    """

    diameter_m: float
    pitch_m: float
    blades: int | None = None

    @property
    def diameter_in(self) -> float:
        """Diameter [in]."""
        return self.diameter_m / INCH

    @property
    def pitch_in(self) -> float:
        """Pitch [in]."""
        return self.pitch_m / INCH


def parse_propeller_designation(text: str) -> PropellerSize:
    """Read a propeller designation such as ``"10x4.5"``, ``"10x4.5x3"`` or ``"1045"``.

    Parameters
    ----------
    text : str
        The designation (see the module docstring for the accepted forms). An ``int``
        (as Excel stores "1045") is accepted too.

    Returns
    -------
    PropellerSize
        Diameter and pitch [m] (1 in = 0.0254 m exactly) and the blade count or None.

    Raises
    ------
    DesignationError
        For anything that is not one of the accepted forms, or a zero size or blade count.
    """
    if isinstance(text, bool) or not isinstance(text, (str, numbers.Integral)):
        raise DesignationError(f"propeller designation {text!r} is not text")
    original = str(int(text)) if isinstance(text, numbers.Integral) else text
    s = original.strip().lower()
    m = _COMPACT.match(s)  # first: "5045x3" is 5.0 x 4.5 with 3 blades, not 5045 x 3
    if m:
        digits, blades_text = m.group(1), m.group(2)
        if digits[0] == "0":
            raise DesignationError(
                f'propeller designation "{original}": a four-digit designation cannot '
                f'start with 0; write diameter x pitch in inches, e.g. "8x4.5"')
        if digits[0] == "1":
            diameter_in = float(int(digits[:2]))
        else:
            diameter_in = int(digits[:2]) / 10.0
        pitch_in = int(digits[2:]) / 10.0
    else:
        m = _DXP.match(s)
        if not m:
            raise DesignationError(_garbage_message(original, s))
        diameter_in, pitch_in = float(m.group(1)), float(m.group(2))
        blades_text = m.group(3)
    blades = int(blades_text) if blades_text is not None else None
    if not (diameter_in > 0 and math.isfinite(diameter_in)):
        raise DesignationError(f'propeller designation "{original}": diameter must be > 0')
    if not (pitch_in > 0 and math.isfinite(pitch_in)):
        raise DesignationError(f'propeller designation "{original}": pitch must be > 0')
    if blades is not None and blades < 1:
        raise DesignationError(f'propeller designation "{original}": blade count must be >= 1')
    return PropellerSize(diameter_in * INCH, pitch_in * INCH, blades)


def _garbage_message(original: str, s: str) -> str:
    hint = 'accepted: "10x4.5", "10x4.5x3" (inches, 3 blades) or four digits "1045", "5045"'
    if _DIGITS.match(s):
        return (f'propeller designation "{original}": {len(s)} digits are ambiguous, only '
                f'the four-digit form is read; {hint}')
    return f'propeller designation "{original}" is not readable; {hint}'


def format_propeller_designation(diameter_m: float, pitch_m: float,
                                 blades: int | None = None) -> str:
    """Designation ``"DxP"`` (or ``"DxPxB"``) in inches, to 0.1 in, for display.

    Parameters
    ----------
    diameter_m, pitch_m : float
        Diameter and pitch [m].
    blades : int, optional
        Blade count; appended when given.
    """
    def fmt(value_m: float) -> str:
        return f"{value_m / INCH:.1f}".removesuffix(".0")

    out = f"{fmt(diameter_m)}x{fmt(pitch_m)}"
    return out if blades is None else f"{out}x{int(blades)}"
