"""The worked examples of docs/contributing.md: adding a metric and adding a feasibility check,
each by its two documented edits.

The test reads the edits from the page (file, anchor line, inserted code), applies all four
to one copy of the source tree (one kernel compilation for both), and runs a search and
one-build evaluations in a fresh interpreter on that copy.

References:

- the metric, P_h = U_b·I_b (hover): the battery's catalog voltage and the set's own hover
  current (hover_power_w / hover_current_a = U_b to 1e-15 relative), for the search's pick
  and its evaluation alike; search and evaluation agree to 1e-12 (the search-vs-evaluate
  contract of docs/search.md being 1e-9);
- the check, ω_h ≤ 0.8·ω_max: the hover speed in closed form from eq 3.5,
  ω_h = 2π·sqrt(m·g/(n·ρ·C_T·D⁴)) with the set's mass m and its propeller's C_T, against
  0.8 × the motor's catalog maximum speed. On the 36 sets of the small catalog, the sets the
  search counts under the new check are exactly those that pass every earlier check and
  exceed that limit (no set lies within 1e-9 of it, so rounding cannot decide), and
  evaluation reports the check for exactly the sets over the limit.
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "contributing.md"
EDIT = re.compile(r"In `(src/[^`]+)`, [^\n]*?after the `([^`]+)` line:\n\n```python\n(.*?)```",
                  re.S)
SECTIONS = ("## Adding a metric (worked example)", "## Adding a feasibility check (worked example)")

PROGRAM = r"""
import itertools, json
from copterlab.catalog import Catalog, load_catalog
from copterlab.design._layout import CHECK_NAMES
from copterlab.design.evaluate import evaluate_build, propeller_coefficients
from copterlab.design.options import DesignOptions
from copterlab.design.search import METRIC_UNITS, search

t = load_catalog()
ids = {"batteries": [9, 32], "escs": [1, 6], "motors": [17, 37, 41], "propellers": [3, 19, 20]}
cat = Catalog(propellers=t.propellers.loc[ids["propellers"]], motors=t.motors.loc[ids["motors"]],
              escs=t.escs.loc[ids["escs"]], batteries=t.batteries.loc[ids["batteries"]],
              source="subset")
out = {"check_names": list(CHECK_NAMES)}
# the metric example (default mode)
res = search(cat, rotors=[4], pareto=None, top=3).rotors[4]
pick = res.best["max_hover_endurance"]
build = evaluate_build(cat, *pick.ids, 4)
out["metric"] = {"unit": METRIC_UNITS["hover_power_w"], "search": pick.metrics,
                 "evaluate": build.metrics_dict(),
                 "voltage": float(t.batteries.loc[pick.ids[0], "voltage_v"]),
                 "top": [s.metrics["hover_power_w"] for s in res.top]}
# the check example (thesis mode)
opts = DesignOptions.thesis()
res = search(cat, rotors=[4], options=opts, pareto=None).rotors[4]
packed = propeller_coefficients(cat, opts)
ct = dict(zip(packed.ids.tolist(), packed.thrust_coeff[:, 0].tolist()))
sets = []
for b, e, m, p in itertools.product(*(ids[k] for k in ("batteries", "escs", "motors",
                                                        "propellers"))):
    r = evaluate_build(cat, b, e, m, p, 4, options=opts)
    sets.append({"ids": [b, e, m, p], "failed": [c.name for c in r.failed_checks],
                 "messages": [c.message for c in r.failed_checks],
                 "mass_kg": r.metrics_dict()["mass_kg"], "ct": ct[p],
                 "diameter_m": float(t.propellers.loc[p, "diameter_m"]),
                 "max_speed_rpm": float(t.motors.loc[m, "max_speed_rpm"])})
out["check"] = {"rejected": res.rejected_by_check, "feasible": res.feasible_sets,
                "rho": opts.air_density_kg_m3, "g": opts.gravity_m_s2, "sets": sets}
print(json.dumps(out))
"""


def _edits(section: str):
    text = DOC.read_text(encoding="utf-8")
    start = text.index(section)
    end = text.find("\n## ", start + len(section))
    edits = EDIT.findall(text[start:end if end >= 0 else len(text)])
    assert len(edits) == 2, f"docs/contributing.md, {section!r}: the example must have two edits"
    return edits


@pytest.fixture(scope="module")
def examples(tmp_path_factory):
    """Both examples applied to one copy of the tree; the program's output on it."""
    tmp = tmp_path_factory.mktemp("contributing")
    src = tmp / "src"
    shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("__pycache__"))
    for section in SECTIONS:
        for path, anchor, code in _edits(section):
            target = tmp / path
            text = target.read_text(encoding="utf-8")
            line = next((x for x in text.splitlines(keepends=True) if x.strip() == anchor),
                        None)
            assert line is not None and text.count(line) == 1, f"{path}: anchor {anchor!r}"
            target.write_text(text.replace(line, line + code), encoding="utf-8")
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(tmp / "numba"))
    run = subprocess.run([sys.executable, "-c", PROGRAM], capture_output=True, text=True,
                         env=env, cwd=tmp, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_worked_example_adds_a_metric(examples):
    out = examples["metric"]
    assert out["unit"] == "W"
    for side in ("search", "evaluate"):
        m = out[side]
        assert m["hover_power_w"] / m["hover_current_a"] == pytest.approx(out["voltage"],
                                                                          rel=1e-15), side
    assert out["search"]["hover_power_w"] == pytest.approx(out["evaluate"]["hover_power_w"],
                                                           rel=1e-12)
    assert len(out["top"]) == 3 and all(p > 0 for p in out["top"])


def test_worked_example_adds_a_check(examples):
    out = examples["check"]
    names = examples["check_names"]
    new = names.index("hover_speed_margin")
    assert names[new - 1] == "full_throttle_battery_current"  # appended to the "set" checks
    rpm = 2.0 * math.pi / 60.0
    expected, over_limit = [], []
    for s in out["sets"]:
        thrust = s["mass_kg"] * out["g"] / 4  # hover, n = 4
        w_h = 2.0 * math.pi * math.sqrt(thrust / (out["rho"] * s["ct"] * s["diameter_m"] ** 4))
        limit = 0.8 * s["max_speed_rpm"] * rpm
        assert abs(w_h / limit - 1.0) > 1e-9, s["ids"]  # no set on the limit
        over = w_h > limit
        # evaluation reports the new check for exactly the sets over the limit
        assert ("hover_speed_margin" in s["failed"]) == over, s["ids"]
        earlier = [f for f in s["failed"] if names.index(f) < new]
        if over:
            over_limit.append(s["ids"])
            if not earlier:
                expected.append(s["ids"])
                message = s["messages"][s["failed"].index("hover_speed_margin")]
                assert message.startswith("hover speed margin: "), message
    # the search counts a set under its first failing check: the new one for exactly these
    assert out["rejected"]["hover_speed_margin"] == len(expected)
    # on this catalog: two feasible sets lose their 20 % headroom (motor 17, propeller 3 on
    # battery 9), and the two that exceed ω_max itself stay counted under hover_speed
    assert sorted(expected) == [[9, 1, 17, 3], [9, 6, 17, 3]]
    assert len(over_limit) == 4 and out["rejected"]["hover_speed"] == 2
    assert sum(out["rejected"].values()) + out["feasible"] == len(out["sets"])


def test_the_examples_are_not_in_the_tree():
    # each example adds a new name: it must not exist already (else the test proves nothing)
    from copterlab.design._layout import CHECK_NAMES, METRIC_NAMES

    assert "hover_power_w" not in METRIC_NAMES
    assert "hover_speed_margin" not in CHECK_NAMES
    assert all(anchor in (ROOT / path).read_text(encoding="utf-8")
               for section in SECTIONS for path, anchor, _ in _edits(section))
