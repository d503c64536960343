"""copterlab.fmt.num: floats in printed text without binary noise (issue 11 item 4)."""

import math

import numpy as np
import pytest

from copterlab.fmt import num


@pytest.mark.parametrize("value, text", [
    (12.600000000000001, "12.6"),        # 3 × 4.2 in binary floating point
    (0.01903393521852742, "0.01903"),    # the Monte-Carlo p50
    (6.477211041897502, "6.477"),
    (2.0, "2"), (0.0, "0"), (-3.25, "-3.25"),
    (4626.16706151241, "4626"), (12345.6, "12350"),
    (1_200_000.0, "1.2e+06"), (1e-5, "1e-05"),
    (7, "7"), (np.int64(9007199254740993), "9007199254740993"),
    (np.float32(1.3), "1.3"), (math.inf, "inf"), (-math.inf, "-inf"),
    (True, "True"), ("x", "x"),
])
def test_num(value, text):
    assert num(value) == text


def test_digits():
    assert num(6.477211041897502, 3) == "6.48"
    assert num(0.01903393521852742, 2) == "0.019"
    assert num(float("nan")) == "nan"
