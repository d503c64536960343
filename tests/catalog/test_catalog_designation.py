"""Propeller designations. Reference: 1 in = 0.0254 m exactly (units.INCH); tolerance
1e-12 m (float rounding of one multiplication)."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from copterlab.catalog import (
    CatalogError,
    DesignationError,
    PropellerSize,
    format_propeller_designation,
    parse_propeller_designation,
)

IN = 0.0254  # exact definition of the inch [m]

CASES = [
    # text, diameter [in], pitch [in], blades
    ("1045", 10, 4.5, None),
    ("10x4.5", 10, 4.5, None),
    ("10X4.5", 10, 4.5, None),
    ("10×4.5", 10, 4.5, None),
    ("10 x 4.5", 10, 4.5, None),
    ("10*4.5", 10, 4.5, None),
    ("  10x4.5  ", 10, 4.5, None),
    ("10x4.5x3", 10, 4.5, 3),
    ("10x4.5x3b", 10, 4.5, 3),
    ("5045", 5.0, 4.5, None),
    ("5045x3", 5.0, 4.5, 3),
    ("6030", 6.0, 3.0, None),
    ("9047", 9.0, 4.7, None),
    ("1238", 12, 3.8, None),
    ("1555", 15, 5.5, None),
    ("2540", 2.5, 4.0, None),
    ("3020", 3.0, 2.0, None),
    ("5.1x4.4x3", 5.1, 4.4, 3),
    ("22x6.6", 22, 6.6, None),
    ("10.x4.5", 10, 4.5, None),
    ("3x.5", 3, 0.5, None),
    (1045, 10, 4.5, None),  # Excel stores "1045" as a number
]


@pytest.mark.parametrize(("text", "diameter_in", "pitch_in", "blades"), CASES)
def test_designation_table(text, diameter_in, pitch_in, blades):
    size = parse_propeller_designation(text)
    assert isinstance(size, PropellerSize)
    assert size.diameter_m == pytest.approx(diameter_in * IN, abs=1e-12)
    assert size.pitch_m == pytest.approx(pitch_in * IN, abs=1e-12)
    assert size.blades == blades


def test_1045_in_metres():
    # Issue text: "1045" -> 0.254 m x 0.1143 m within 1e-12 m.
    size = parse_propeller_designation("1045")
    assert abs(size.diameter_m - 0.254) < 1e-12
    assert abs(size.pitch_m - 0.1143) < 1e-12
    assert size.diameter_in == pytest.approx(10, abs=1e-12)
    assert size.pitch_in == pytest.approx(4.5, abs=1e-12)


@pytest.mark.parametrize("text", [
    "", "   ", "abc", "10x", "x4.5", "10x4.5x", "10-4.5", "10x4.5in", "1e1x4", "10x4.5x3x2",
    "504",      # three digits: ambiguous, not guessed
    "10045",    # five digits
    "0845",     # leading zero
    "10x0", "0x4.5", "0000", "1000",  # zero size
    "10x4.5x0",  # zero blades
    "٥٠٤٥",      # non-ASCII digits
])
def test_garbage_is_rejected_with_the_text_in_the_message(text):
    with pytest.raises(DesignationError) as info:
        parse_propeller_designation(text)
    assert f'"{text}"' in str(info.value)
    assert isinstance(info.value, CatalogError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("value", [None, 10.45, True, b"1045"])
def test_non_text_is_rejected(value):
    with pytest.raises(DesignationError, match="not text"):
        parse_propeller_designation(value)


def test_three_digits_message_explains():
    with pytest.raises(DesignationError, match="3 digits are ambiguous"):
        parse_propeller_designation("504")


@pytest.mark.parametrize(("diameter_m", "pitch_m", "blades", "text"), [
    (10 * IN, 4.5 * IN, None, "10x4.5"),
    (6 * IN, 4.5 * IN, 3, "6x4.5x3"),
    (0.12954, 0.11176, 3, "5.1x4.4x3"),  # thesis propeller 1
])
def test_format_round_trips(diameter_m, pitch_m, blades, text):
    assert format_propeller_designation(diameter_m, pitch_m, blades) == text
    size = parse_propeller_designation(text)
    assert size.diameter_m == pytest.approx(diameter_m, abs=1e-12)
    assert size.blades == blades


@given(st.integers(1, 600), st.integers(1, 300), st.sampled_from(["x", "X", "×", " x "]))
def test_any_dxp_on_the_tenth_inch_grid(d_tenths, p_tenths, sep):
    # Closed form: value [in] x 0.0254 m/in; tolerance 1e-12 m.
    text = f"{d_tenths / 10:g}{sep}{p_tenths / 10:g}"
    size = parse_propeller_designation(text)
    assert size.diameter_m == pytest.approx(d_tenths / 10 * IN, abs=1e-12)
    assert size.pitch_m == pytest.approx(p_tenths / 10 * IN, abs=1e-12)


@given(st.integers(1, 9), st.integers(0, 9), st.integers(1, 99))
def test_compact_rule(a, b, pitch_tenths):
    # Documented rule: first digit 1 -> "ab" inches, else "a.b" inches; pitch "cd"/10 in.
    size = parse_propeller_designation(f"{a}{b}{pitch_tenths:02d}")
    expected_in = 10 * a + b if a == 1 else a + b / 10
    assert size.diameter_m == pytest.approx(expected_in * IN, abs=1e-12)
    assert size.pitch_m == pytest.approx(pitch_tenths / 10 * IN, abs=1e-12)
