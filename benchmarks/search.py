"""Throughput of the design search (``copterlab.design.search.search``).

Default: the thesis catalog for 3, 4 and 6 rotors (8,823,600 sets, every metric including
the flight-distance angle search, P and the 13 picks), warm (the JIT compiled and loaded
before timing), best of ``--repeats`` runs, single-threaded. No Pareto front is computed
(``pareto=None``; ``copterlab design`` computes one by default, payload vs cost, which adds
about 0.01 s on the thesis catalog).

``--synthetic-sets 1e9``: a seeded synthetic catalog of about that many sets over the rotor
counts (thesis parts resampled with ±25 % log-normal jitter, so physically plausible), run
once; reports time, counts and the peak resident memory of the process.

``--catalog market``: the built-in market catalog of real parts (88,032,516 sets over
n = 3, 4, 6; target ≤ 1 s warm on one thread); ``--catalog thesis`` or any folder works too.

``--catalog DIR --propeller-coefficients auto``: any catalog folder, e.g. one with measured
propeller tables (``measured_propellers.csv``); table propellers take the exact table roots
and the linear θ scan, so expect them to cost far more per set than the formula's.

``--json`` prints one JSON object ``{"sets", "seconds", "sets_per_second", ...}``.
``thread_cpu_seconds`` is the CPU time of the calling thread only: with ``--threads 2`` it
leaves out the second thread's work, so compare it between single-threaded runs only.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time

import numpy as np
import pandas as pd

from copterlab.catalog import Catalog, load_catalog
from copterlab.design.options import DesignOptions
from copterlab.design.search import CRITERION_BUFFER_ROWS, search


def synthetic_catalog(total_sets: float, rotor_counts: int, seed: int = 0) -> Catalog:
    """A catalog of about ``total_sets`` sets over ``rotor_counts`` rotor counts.

    Each table has about (total_sets / rotor_counts)^(1/4) rows drawn from the thesis table
    with every numeric column scaled by a log-normal factor (σ = 0.25); integer columns
    (blades) keep their value. Ids are 1..rows.
    """
    thesis = load_catalog()
    rng = np.random.default_rng(seed)
    per_n = total_sets / rotor_counts
    side = max(2, round(per_n ** 0.25))
    sizes = [side, side, side, max(2, round(per_n / side**3))]
    tables = []
    for df, size in zip((thesis.batteries, thesis.escs, thesis.motors, thesis.propellers), sizes,
                        strict=True):
        rows = df.iloc[rng.integers(0, len(df), size)].reset_index(drop=True)
        for col in rows.columns:
            if col in ("blades", "note") or not pd.api.types.is_numeric_dtype(rows[col]):
                continue
            rows[col] = rows[col].to_numpy(float) * np.exp(rng.normal(0.0, 0.25, size))
        rows.index = pd.RangeIndex(1, size + 1, name="id")
        tables.append(rows)
    b, e, m, p = tables
    return Catalog(propellers=p, motors=m, escs=e, batteries=b,
                   source=f"synthetic (seed {seed}, {len(b)}×{len(e)}×{len(m)}×{len(p)})")


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=7, help="timed runs (best is kept)")
    parser.add_argument("--rotors", default="3,4,6")
    parser.add_argument("--mode", default="thesis", choices=("thesis", "default"))
    parser.add_argument("--synthetic-sets", type=float, default=0.0,
                        help="run once on a synthetic catalog of about this many sets")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--catalog", default=None,
                        help="catalog folder, or thesis (default) or market")
    parser.add_argument("--propeller-coefficients", default="formula",
                        choices=("formula", "fitted", "measured", "auto"))
    parser.add_argument("--threads", type=int, default=1, choices=(1, 2),
                        help="2: the bonus two-thread mode (the target is single-threaded)")
    args = parser.parse_args(argv)
    rotors = [int(t) for t in args.rotors.split(",")]
    options = DesignOptions(mode=args.mode,
                            propeller_coefficients=args.propeller_coefficients)

    if args.synthetic_sets:
        catalog = synthetic_catalog(args.synthetic_sets, len(rotors), args.seed)
        # compile/load the kernel on a small catalog first (not timed)
        search(synthetic_catalog(1e4, 1, args.seed), rotors=rotors[:1], options=options,
               pareto=None)
        rss_before = _peak_rss_mb()
        wall, cpu = time.perf_counter(), time.thread_time()
        result = search(catalog, rotors=rotors, options=options, threads=args.threads)
        wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
        sets = sum(r.evaluated_sets for r in result.rotors.values())
        out = {
            "catalog": catalog.source, "sets": sets, "seconds": wall,
            "sets_per_second": sets / wall, "thread_cpu_seconds": cpu,
            "feasible_sets": {str(n): r.feasible_sets for n, r in result.rotors.items()},
            "second_pass_for_P": any(r.feasible_sets > CRITERION_BUFFER_ROWS
                                     for r in result.rotors.values()),
            "peak_rss_mb": _peak_rss_mb(), "peak_rss_mb_before_search": rss_before,
            "load_average_1min": os.getloadavg()[0],
        }
    else:
        catalog = load_catalog(args.catalog)
        search(catalog, rotors=rotors, options=options, pareto=None,
               threads=args.threads)  # warm: JIT, caches
        best_wall, best_cpu = math.inf, math.inf
        for _ in range(args.repeats):
            wall, cpu = time.perf_counter(), time.thread_time()
            result = search(catalog, rotors=rotors, options=options, pareto=None,
                            threads=args.threads)
            best_wall = min(best_wall, time.perf_counter() - wall)
            best_cpu = min(best_cpu, time.thread_time() - cpu)
        sets = sum(r.evaluated_sets for r in result.rotors.values())
        out = {
            "catalog": args.catalog or "thesis", "rotors": rotors, "mode": args.mode,
            "propeller_coefficients": args.propeller_coefficients,
            "coefficient_sources": result.coefficient_sources, "sets": sets,
            "seconds": best_wall, "sets_per_second": sets / best_wall,
            "thread_cpu_seconds": best_cpu, "repeats": args.repeats, "threads": args.threads,
            "pareto_front": False,
            "feasible_sets": {str(n): r.feasible_sets for n, r in result.rotors.items()},
            "load_average_1min": os.getloadavg()[0],
        }
    if args.json:
        print(json.dumps(out))
    else:
        for key, value in out.items():
            print(f"{key:28s} {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
