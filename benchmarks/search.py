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

``--workers 1,2``: the same search in-process and then with
:func:`copterlab.design.distributed.search_distributed` on a local Dask cluster of each
worker count (processes, one thread each): sets/s, the speed-up over one worker, the
overhead per task (wall × workers − the in-process wall, over the tasks) and the peak
memory of each worker process. The cluster is started and its kernels loaded before the
timing (one warm-up search on a small catalog). ``--packs K`` expands the catalog's
batteries into 1..K parallel packs (``copterlab.catalog.packs``) first, e.g.
``--synthetic-sets 2.5e9 --packs 4 --workers 2`` for 10¹⁰ sets.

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

from copterlab.catalog import load_catalog
from copterlab.catalog.synthetic import synthetic_catalog
from copterlab.design.options import DesignOptions, SearchExecution
from copterlab.design.search import CRITERION_BUFFER_ROWS, search


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def _cluster_benchmark(args, rotors, options) -> dict:
    """In-process, then on local clusters of each worker count (see the module docstring)."""
    from copterlab.catalog.packs import parallel_packs
    from copterlab.design.distributed import (
        DEFAULT_TASK_SETS,
        ClusterOptions,
        cluster_client,
        search_distributed,
        task_ranges,
        worker_peak_memory_mb,
    )
    from copterlab.design.search import SearchPlan

    if args.synthetic_sets:
        catalog = synthetic_catalog(args.synthetic_sets / args.packs, len(rotors), args.seed)
    else:
        catalog = load_catalog(args.catalog)
    if args.packs > 1:
        catalog = parallel_packs(catalog, args.packs)
    task_sets = int(args.task_sets) or DEFAULT_TASK_SETS
    tasks = len(task_ranges(SearchPlan(catalog, rotors, options), task_sets)) * len(rotors)
    # warm-up catalog of the same kind (the same kernel specialisation), small
    small = synthetic_catalog(1e4, 1, args.seed) if args.synthetic_sets else catalog
    if args.packs > 1 and args.synthetic_sets:
        small = parallel_packs(small, args.packs)
    out = {"catalog": catalog.source, "rotors": rotors, "mode": args.mode,
           "task_sets": task_sets, "tasks_per_phase": tasks, "runs": []}
    sets = None
    base = None
    if not args.skip_in_process:
        search(small, rotors=rotors[:1], options=options, pareto=None)  # JIT, caches
        wall = time.perf_counter()
        result = search(catalog, rotors=rotors, options=options)
        base = time.perf_counter() - wall
        sets = sum(r.evaluated_sets for r in result.rotors.values())
        out["runs"].append({"workers": 0, "seconds": base, "sets_per_second": sets / base,
                            "peak_rss_mb": _peak_rss_mb()})
    one = None
    for workers in [int(w) for w in args.workers.split(",") if w.strip()]:
        with cluster_client(workers=workers) as client:
            search_distributed(small, rotors=rotors[:1], options=options,
                               cluster=ClusterOptions(client=client))
            stats = {}
            wall = time.perf_counter()
            got = search_distributed(catalog, rotors=rotors, options=options, stats=stats,
                                     cluster=ClusterOptions(client=client, task_size=task_sets))
            wall = time.perf_counter() - wall
            memory = worker_peak_memory_mb(client)
        sets = sum(r.evaluated_sets for r in got.rotors.values())
        if base is not None:
            assert got.to_json_dict() == result.to_json_dict(), "differs from in-process"
        one = wall if workers == 1 else one
        cpu = stats["task_cpu_seconds"]
        run = {"workers": workers, "seconds": wall, "sets_per_second": sets / wall,
               "tasks": stats["computed"] + stats["criterion_tasks"],
               # thread CPU of the tasks per worker, and the speed-up the load balance
               # allows over one worker (total / busiest worker) on an idle machine
               "task_cpu_seconds_per_worker": sorted(cpu.values()),
               "balance_bound_speedup": sum(cpu.values()) / max(cpu.values()),
               "peak_rss_mb_per_worker": sorted(memory.values()),
               "speedup_over_one_worker": None if one is None else one / wall}
        if base is not None:
            run["overhead_per_task_s"] = (wall * workers - base) / run["tasks"]
            run["identical_to_in_process"] = True
        out["runs"].append(run)
    out["sets"] = sets
    out["load_average_1min"] = os.getloadavg()[0]
    return out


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
    parser.add_argument("--workers", default="",
                        help="comma-separated local Dask worker counts, e.g. 1,2")
    parser.add_argument("--packs", type=int, default=1,
                        help="batteries in 1..K parallel packs (multiplies the sets by K)")
    parser.add_argument("--task-sets", type=float, default=0,
                        help="sets per Dask task (default: the library's)")
    parser.add_argument("--skip-in-process", action="store_true",
                        help="with --workers: do not time the in-process search")
    args = parser.parse_args(argv)
    rotors = [int(t) for t in args.rotors.split(",")]
    options = DesignOptions(mode=args.mode,
                            propeller_coefficients=args.propeller_coefficients)

    if args.workers:
        out = _cluster_benchmark(args, rotors, options)
    elif args.synthetic_sets:
        catalog = synthetic_catalog(args.synthetic_sets, len(rotors), args.seed)
        # compile/load the kernel on a small catalog first (not timed)
        search(synthetic_catalog(1e4, 1, args.seed), rotors=rotors[:1], options=options,
               pareto=None)
        rss_before = _peak_rss_mb()
        wall, cpu = time.perf_counter(), time.thread_time()
        result = search(catalog, rotors=rotors, options=options,
                        execution=SearchExecution(threads=args.threads))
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
        execution = SearchExecution(threads=args.threads)
        search(catalog, rotors=rotors, options=options, pareto=None,
               execution=execution)  # warm: JIT, caches
        best_wall, best_cpu = math.inf, math.inf
        for _ in range(args.repeats):
            wall, cpu = time.perf_counter(), time.thread_time()
            result = search(catalog, rotors=rotors, options=options, pareto=None,
                            execution=execution)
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
