"""One number grammar everywhere, and ids refused (never renumbered) beyond 2^53 (issue 11,
item 13). References: the grammar of copterlab.numbers (docs/catalog.md, "Numbers"), and
2^53 = 9,007,199,254,740,992, the last integer up to which float64 holds every integer."""

import numpy as np
import pytest
from typer.testing import CliRunner

from copterlab.catalog import validate_catalog
from copterlab.cli import app
from copterlab.numbers import (
    MAX_ID,
    NumberError,
    as_real,
    check_id,
    check_seed,
    parse_int,
    parse_real,
)

runner = CliRunner()

NOT_NUMBERS = ["1_0", "٣", "١٫٥", "３", "0x10", "1,5", "", " ", "1e", "e3", "--1", "1.2.3",
               "½", "1 0", "²"]


@pytest.mark.parametrize("text", NOT_NUMBERS)
def test_not_numbers(text):
    with pytest.raises(NumberError, match="is not a number"):
        parse_real(text)


@pytest.mark.parametrize("text, value", [("12", 12.0), (" -0.5 ", -0.5), (".5", 0.5),
                                         ("5.", 5.0), ("1e-3", 1e-3), ("+2.5E+2", 250.0)])
def test_numbers(text, value):
    assert parse_real(text) == value


@pytest.mark.parametrize("text", ["inf", "-Infinity", "nan", "1e999", "-1e309"])
def test_not_finite(text):
    with pytest.raises(NumberError, match="not finite|out of range"):
        parse_real(text)


def test_integers_are_exact():
    assert parse_int("9007199254740993") == 2**53 + 1  # not rounded to ...992
    assert parse_int("32.0") == 32
    with pytest.raises(NumberError, match="not a whole number"):
        parse_int("3.5")
    assert check_id(MAX_ID) == MAX_ID and check_id(np.int64(7)) == 7 and check_id(7.0) == 7
    for bad in (MAX_ID + 1, 2**63, 0, -1):
        with pytest.raises(NumberError, match="out of range"):
            check_id(bad)
    with pytest.raises(NumberError, match="whole number"):
        check_id(True)
    assert check_seed(np.uint64(2**64 - 1)) == 2**64 - 1
    for bad in (-1, 2**64, 1.0):
        with pytest.raises(NumberError):
            check_seed(bad)
    assert as_real(np.float32(1.5)) == 1.5
    with pytest.raises(NumberError, match="finite"):
        as_real(10**400)


@pytest.mark.parametrize("text", ["٣", "1_0", "３"])
def test_catalog_refuses_what_the_grammar_refuses(thesis_copy, text):
    thesis_copy.set("propellers", 12, "mass_kg", text)
    problems = validate_catalog(thesis_copy.path)
    assert len(problems) == 1
    p = problems[0]
    assert (p.file, p.row_id, p.column) == ("propellers.csv", 12, "mass_kg")
    assert p.message == f'value "{text}" is not a number'


def test_catalog_id_above_2_53_is_refused_not_renumbered(thesis_copy):
    header, rows = thesis_copy.read("batteries")
    rows[-1][0] = str(2**53 + 1)
    thesis_copy.write("batteries", header, rows)
    problems = validate_catalog(thesis_copy.path)
    assert len(problems) == 1, problems
    assert problems[0].column == "id"
    assert "\"9007199254740993\" is too large" in problems[0].message


@pytest.mark.parametrize("args, message", [
    (["evaluate", "--battery", "9223372036854775808"], "out of range"),
    (["evaluate", "--battery", "9007199254740993"], "battery id 9007199254740993 is out of "
                                                    "range"),
    (["design", "--rotors", "99999999999999999999"], "must be an integer from 3 to 32"),
    (["design", "--rotors", "٣"], "--rotors must be integers"),
    (["design", "--require", "cost_usd<=1_0"], "limit '1_0' is not a number"),
    (["design", "--require", "cost_usd<=٣"], "limit '٣' is not a number"),
    (["design", "--weights", "4,1,1,4,1,2_0"], "weights must be six numbers"),
])
def test_command_line_numbers_use_the_same_grammar(args, message):
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    assert message in r.output
    assert len(r.output.strip().splitlines()) == 1, r.output
