"""exp, log and acos in plain arithmetic, for numba loops that must vectorise.

numba calls libm's scalar ``exp`` and ``log`` (this numba has no vector math library, no
SVML), and a loop with a call in it does not vectorise. The design search's check loop
computes the fitted propeller's hover speed and torque, x^p with the speed trend's
exponents, for every visited set (:func:`copterlab.design._twins.rotor_for_thrust_trend`);
with these two functions that loop has no call and no branch, and LLVM vectorises it. They
are compiled for inlining, take and return float64, and have no branch (selects only).

They are slower than libm when a loop does not vectorise (a degree-13 polynomial is a long
dependency chain), so only code whose loops vectorise binds them; the search and one-build
evaluation compile the same function with them, so they agree bit for bit.

Accuracy (``tests/test_vector_math.py``, against ``math.exp``, ``math.log`` and
``math.acos``, which are correctly rounded or nearly): :func:`exp` within 2 ulp, :func:`log`
within 3 ulp, :func:`acos` within 2 ulp, far below every model error in copterlab.

- :func:`exp`: Cody-Waite reduction y = k·ln 2 + r with |r| ≤ ln 2 / 2, a degree-13 Taylor
  polynomial of e^r (truncation below 1e-17), and 2^k added into the exponent bits. For
  |y| ≤ 708; beyond, +inf (y > 708, where e^y > 3e307) or 0 (y < −708, where e^y is below
  the normal doubles); NaN gives NaN.
- :func:`log`: x = 2^e·m with m ∈ [√½, √2), ln m = 2·atanh(f), f = (m − 1)/(m + 1),
  |f| ≤ 0.172, by its odd series to f^25 (truncation below 1e-19), plus e·ln 2 in two parts.
  Subnormal x are scaled by 2^54 first. 0 gives −inf, +inf gives +inf, x < 0 and NaN give
  NaN (as libm).
- :func:`acos`: for |x| ≤ ½, π/2 − asin|x|; beyond, 2·asin(sqrt((1 − |x|)/2)) (1 − |x| is
  exact there); asin y = y + y·z·P(z), z = y² ≤ ¼, P the Maclaurin series of (asin y − y)/y³
  to z^23 (truncation below 1e-17); x < 0 by π − acos|x|, π and π/2 in two parts. |x| > 1
  and NaN give NaN.
"""

from __future__ import annotations

import math

import numba
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

_LN2_HI = 6.93147180369123816490e-01
"""ln 2 with its last 32 bits zero, so that k·_LN2_HI is exact for |k| < 2^21."""
_LN2_LO = 1.90821492927058770002e-10
"""ln 2 − _LN2_HI."""
_INV_LN2 = 1.44269504088896338700e00
_SHIFTER = 6755399441055744.0
"""1.5·2^52: adding it to |z| < 2^51 rounds z to an integer held in the low mantissa bits."""
_SQRT_HALF_BITS = 0x3FE6A09E667F3BCD
"""The IEEE-754 bits of √½."""
_EXP_LIMIT = 708.0
_SMALLEST_NORMAL = 2.2250738585072014e-308
_TWO_54 = 18014398509481984.0
_HALF_PI_HI = 1.5707963267948966
_HALF_PI_LO = 6.123233995736766e-17
"""π/2 − _HALF_PI_HI."""
_PI_HI = 3.141592653589793
_PI_LO = 1.2246467991473532e-16
"""π − _PI_HI."""


def _asin_series(terms):
    """The Maclaurin coefficients of (asin y − y)/y³ in z = y²: c_n = (2n)!/(4^n·(n!)²·(2n+1)),
    n = 1 … ``terms``, highest first (for Horner's rule), each the float nearest the exact
    fraction."""
    from fractions import Fraction

    c = [Fraction(math.factorial(2 * n), 4**n * math.factorial(n) ** 2 * (2 * n + 1))
         for n in range(1, terms + 1)]
    return tuple(float(v) for v in reversed(c))


_ASIN_SERIES = _asin_series(24)


@intrinsic
def _float_bits(typingctx, x):
    """The IEEE-754 bits of a float64, as int64 (a bit cast: no instruction)."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _bits_float(typingctx, bits):
    """The float64 of IEEE-754 bits given as int64 (a bit cast: no instruction)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@numba.njit(inline="always")
def exp(y):
    """e^y (float64; see the module docstring for the accuracy and the ranges)."""
    yc = min(max(y, -_EXP_LIMIT), _EXP_LIMIT)  # NaN passes through min/max as NaN or a limit
    shifted = yc * _INV_LN2 + _SHIFTER  # k = round(y / ln 2) in the low mantissa bits
    k = shifted - _SHIFTER
    r = (yc - k * _LN2_HI) - k * _LN2_LO
    p = 1.0 / 6227020800.0  # 1/13!
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    # p·2^k: add k to the exponent field of p (p ∈ [0.7, 1.42], so no carry out of it)
    value = _bits_float(_float_bits(p) + (_float_bits(shifted) << 52))
    value = math.inf if y > _EXP_LIMIT else value
    value = 0.0 if y < -_EXP_LIMIT else value
    return y if y != y else value


@numba.njit(inline="always")
def log(x):
    """ln x (float64; see the module docstring for the accuracy and the special values)."""
    subnormal = x < _SMALLEST_NORMAL
    xs = x * _TWO_54 if subnormal else x
    bits = _float_bits(xs)
    # x = 2^e·m with m ∈ [√½, √2): e from the bits of x / √½
    e = (bits - _SQRT_HALF_BITS) >> 52
    m = _bits_float(bits - (e << 52))
    f = (m - 1.0) / (m + 1.0)
    s = f * f
    q = 1.0 / 25.0
    q = q * s + 1.0 / 23.0
    q = q * s + 1.0 / 21.0
    q = q * s + 1.0 / 19.0
    q = q * s + 1.0 / 17.0
    q = q * s + 1.0 / 15.0
    q = q * s + 1.0 / 13.0
    q = q * s + 1.0 / 11.0
    q = q * s + 1.0 / 9.0
    q = q * s + 1.0 / 7.0
    q = q * s + 1.0 / 5.0
    q = q * s + 1.0 / 3.0
    ef = _bits_float(_float_bits(_SHIFTER) + e) - _SHIFTER  # float(e), without a conversion
    ef = ef - 54.0 if subnormal else ef
    value = ef * _LN2_HI + (2.0 * f * (1.0 + s * q) + ef * _LN2_LO)
    value = math.inf if x == math.inf else value
    value = -math.inf if x == 0.0 else value
    return math.nan if not x >= 0.0 else value


@numba.njit(inline="always")
def acos(x):
    """arccos x [rad] (float64; see the module docstring for the accuracy)."""
    a = abs(x)
    outer = a > 0.5
    z = 0.5 * (1.0 - a) if outer else a * a
    y = math.sqrt(z) if outer else a
    c = _ASIN_SERIES  # Horner's rule written out: a loop here would stop vectorisation
    p = c[0]
    p = p * z + c[1]
    p = p * z + c[2]
    p = p * z + c[3]
    p = p * z + c[4]
    p = p * z + c[5]
    p = p * z + c[6]
    p = p * z + c[7]
    p = p * z + c[8]
    p = p * z + c[9]
    p = p * z + c[10]
    p = p * z + c[11]
    p = p * z + c[12]
    p = p * z + c[13]
    p = p * z + c[14]
    p = p * z + c[15]
    p = p * z + c[16]
    p = p * z + c[17]
    p = p * z + c[18]
    p = p * z + c[19]
    p = p * z + c[20]
    p = p * z + c[21]
    p = p * z + c[22]
    p = p * z + c[23]
    asin_y = y + y * z * p
    inner_value = (_HALF_PI_HI - asin_y) + _HALF_PI_LO
    value = 2.0 * asin_y if outer else inner_value
    value = (_PI_HI - value) + _PI_LO if x < 0.0 else value
    return value if a <= 1.0 else math.nan
