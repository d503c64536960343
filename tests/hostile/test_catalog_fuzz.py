"""Catalog fuzz (issue 11, "Done when"): seeded random mutations of the thesis catalog's
CSV files — hostile cells (huge, tiny, non-finite, non-ASCII digits, separators, garbage,
long text), dropped and duplicated columns and ids, ragged rows, broken headers — never give
a traceback, always give exit code 0 or 2, and never write NaN or infinity: the catalog's
JSON report is strict JSON, and every catalog that loads evaluates the builds of its mutated
rows to finite numbers (or a one-line CopterlabError). 300 cases, a fixed seed; the whole
file takes a few seconds."""

import json
import math
import random
import shutil
import warnings

import pytest
from typer.testing import CliRunner

from copterlab.catalog import (
    TABLES,
    CatalogError,
    inspect_catalog,
    load_catalog,
    thesis_catalog_dir,
)
from copterlab.cli import app
from copterlab.cli.catalog import _write_json as write_catalog_json
from copterlab.design.evaluate import evaluate_build
from copterlab.errors import CopterlabError

CASES = 300
SEED = 20261219
CLI_EVERY = 30

HOSTILE_CELLS = [
    "1.7e308", "-1.7e308", "1e308", "5e-324", "1e-300", "0", "-0", "-1", "1e999", "inf",
    "-inf", "nan", "NaN", "", " ", "٣", "１２", "1_0", "1,5", "0x10", "1e", "abc", "🙂",
    "9007199254740993", "9223372036854775808", "99999999999999999999", "3.5", "2.0",
    "'; DROP TABLE", '"quoted"', "x" * 5000, "1e-10", "1e10", "12 ", "\t7", "+4", ".5",
]


def _strict(text: str):
    def refuse(name):
        raise AssertionError(f"non-finite {name} written")

    return json.loads(text, parse_constant=refuse)


def _mutate(rng: random.Random, folder) -> list[tuple[str, int]]:
    """Apply 1-3 mutations; returns (table, row id) of the rows touched."""
    touched = []
    for _ in range(rng.randint(1, 3)):
        table = rng.choice(TABLES)
        path = folder / f"{table}.csv"
        lines = path.read_text(encoding="utf-8").splitlines()
        if not lines:
            continue
        header = lines[0].split(",")
        kind = rng.random()
        if kind < 0.7 and len(lines) > 1:  # one hostile cell
            i = rng.randrange(1, len(lines))
            cells = lines[i].split(",")
            j = rng.randrange(len(cells))
            value = rng.choice(HOSTILE_CELLS)
            cells[j] = f'"{value}"' if ("," in value or '"' in value) else value
            lines[i] = ",".join(cells)
            if cells[0].isdigit():
                touched.append((table, int(cells[0])))
        elif kind < 0.78:  # drop a column
            j = rng.randrange(len(header))
            lines = [",".join(c for k, c in enumerate(line.split(",")) if k != j)
                     for line in lines]
        elif kind < 0.84:  # duplicate a row (duplicate id)
            lines.append(rng.choice(lines[1:]))
        elif kind < 0.9:  # ragged row
            i = rng.randrange(1, len(lines))
            lines[i] += rng.choice([",1", ",,", ",x,y"]) if rng.random() < 0.5 else ""
            lines[i] = lines[i] if rng.random() < 0.5 else lines[i].rsplit(",", 1)[0]
        elif kind < 0.95:  # header damage
            j = rng.randrange(len(header))
            header[j] = rng.choice(["", header[(j + 1) % len(header)], header[j].upper(),
                                    header[j] + "x", " " + header[j]])
            lines[0] = ",".join(header)
        else:  # whole-file damage
            lines = rng.choice([[], lines[:1], ["\ufeff" + lines[0], *lines[1:]],
                                [lines[0].replace(",", ";"), *lines[1:]]])
        path.write_text("\n".join(lines) + ("\n" if lines else ""), encoding="utf-8")
    return touched


def _builds(catalog, touched):
    """Builds that use the mutated rows (thesis ids elsewhere, first row if gone)."""
    base = {"batteries": 32, "escs": 1, "motors": 37, "propellers": 20}
    for table in TABLES:
        ids = getattr(catalog, table).index
        if base[table] not in ids:
            base[table] = int(ids[0])
    builds = []
    for table, row_id in touched or [("batteries", base["batteries"])]:
        ids = dict(base)
        if row_id in getattr(catalog, table).index:
            ids[table] = row_id
        builds.append((ids["batteries"], ids["escs"], ids["motors"], ids["propellers"]))
    return builds


def test_catalog_fuzz(tmp_path):
    rng = random.Random(SEED)
    runner = CliRunner()
    outcomes = {"loads": 0, "refused": 0, "builds": 0}
    for case in range(CASES):
        folder = tmp_path / f"c{case}"
        shutil.copytree(thesis_catalog_dir(), folder)
        touched = _mutate(rng, folder)
        out = tmp_path / f"c{case}.json"
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no stray RuntimeWarning either
            if case % CLI_EVERY == 0:  # the command itself (0.4 s: its tables)
                r = runner.invoke(app, ["catalog", str(folder), "--json", str(out)])
                assert r.exit_code in (0, 2), (case, r.output)
                assert r.exception is None or isinstance(r.exception, SystemExit), \
                    (case, repr(r.exception))
                assert "Traceback" not in r.output
                ok = r.exit_code == 0
            else:  # what the command runs, without printing the tables
                inspection = inspect_catalog(folder)
                write_catalog_json(out, inspection)
                ok = inspection.ok
        doc = _strict(out.read_text(encoding="utf-8"))
        assert doc["ok"] == ok
        for p in doc["problems"]:  # every problem is located in a file and says what
            assert p["file"] and p["message"] and "\n" not in p["message"], (case, p)
        try:
            catalog = load_catalog(folder)
        except CatalogError:
            assert not doc["ok"], case
            outcomes["refused"] += 1
            continue
        assert doc["ok"], case
        outcomes["loads"] += 1
        for build in _builds(catalog, touched):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error")
                    perf = evaluate_build(catalog, *build, 4)
            except CopterlabError as e:
                assert "\n" not in str(e)
                continue
            text = json.dumps(perf.to_dict(), allow_nan=True)
            _strict(text)
            outcomes["builds"] += 1
        shutil.rmtree(folder)
    # the mutations exercise both outcomes (a check of the fuzz itself)
    assert outcomes["loads"] > 20 and outcomes["refused"] > 150, outcomes


@pytest.mark.parametrize("value", ["1.7e308", "1e308", "5e-324"])
@pytest.mark.parametrize("column", ["cost_usd", "capacity_mah"])
def test_finite_but_huge_values_are_refused_with_their_range(thesis_copy, value, column):
    from copterlab.catalog import validate_catalog

    thesis_copy.set("batteries", 7, column, value)
    problems = validate_catalog(thesis_copy.path)
    assert len(problems) == 1
    p = problems[0]
    assert (p.file, p.row_id, p.column) == ("batteries.csv", 7, column)
    assert "is outside the plausible range" in p.message
    assert math.isfinite(float(value))
