"""Start-up time of the command line, and the floor under it (issue 11 item 5).

Runs each command in a fresh process ``--repeat`` times, the source trees given with
``--tree`` interleaved (so that the load of a shared machine falls on all alike), and
reports the minimum and the median of wall time and of user CPU time per command and tree.
The floor rows measure what copterlab cannot remove: the interpreter (``python -c pass``),
``import numpy``, ``import numba``, and the first call of a one-line ``cache=True`` numba
function from its cache (numba sets up its CPU target and imports ``scipy.linalg`` then).

    python benchmarks/startup.py --tree /work/main/src --tree src --repeat 5 --json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMANDS = {
    "copterlab --help": ["-m", "copterlab", "--help"],
    "copterlab design": ["-m", "copterlab", "design"],
}

_CACHED_FUNCTION = """
import numba

@numba.njit(cache=True)
def one(x):
    return x + 1

one(1)
"""


def _run(args: list[str], env: dict, cwd: str) -> tuple[float, float]:
    """(wall, user CPU) seconds of one run of ``python ARGS``."""
    start = time.perf_counter()
    process = subprocess.Popen([sys.executable, *args], env=env, cwd=cwd,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"python {' '.join(args)} failed (exit {status})")
    return wall, usage.ru_utime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", default=None,
                        help="src folder to put on PYTHONPATH (repeatable; default: this "
                             "checkout's src)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print JSON")
    args = parser.parse_args()
    trees = args.tree or [str(Path(__file__).resolve().parents[1] / "src")]
    work = tempfile.mkdtemp(prefix="copterlab-startup-")
    floor_file = Path(work) / "cached_one.py"
    floor_file.write_text(_CACHED_FUNCTION)
    base_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    base_env["NUMBA_CACHE_DIR"] = str(Path(work) / "numba-floor")
    floor = {"python -c pass": ["-c", "pass"], "import numpy": ["-c", "import numpy"],
             "import numba": ["-c", "import numba"],
             "numba: first call of a cached function": [str(floor_file)]}
    _run(floor["numba: first call of a cached function"], base_env, work)  # compile once
    jobs = [(name, None, a, base_env) for name, a in floor.items()]
    for tree in trees:
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env["PYTHONPATH"] = tree
        for name, a in COMMANDS.items():
            _run(a, env, work)  # warm the tree's numba cache and the file cache
            jobs.append((name, tree, a, env))
    times: dict = {(name, tree): [] for name, tree, _, _ in jobs}
    for _ in range(args.repeat):
        for name, tree, a, env in jobs:  # interleaved: every job once per round
            times[(name, tree)].append(_run(a, env, work))
    rows = []
    for (name, tree), runs in times.items():
        wall = [w for w, _ in runs]
        user = [u for _, u in runs]
        rows.append({"command": name, "tree": tree, "runs": len(runs),
                     "wall_min_s": round(min(wall), 3),
                     "wall_median_s": round(statistics.median(wall), 3),
                     "user_min_s": round(min(user), 3),
                     "user_median_s": round(statistics.median(user), 3)})
    result = {"load_average": [round(x, 2) for x in os.getloadavg()], "rows": rows}
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"load average {result['load_average']}")
    for r in rows:
        print(f"{r['command']:42s} {r['tree'] or '':28s} wall min {r['wall_min_s']:.3f} s "
              f"(median {r['wall_median_s']:.3f}), user min {r['user_min_s']:.3f} s "
              f"(median {r['user_median_s']:.3f})")


if __name__ == "__main__":
    main()
