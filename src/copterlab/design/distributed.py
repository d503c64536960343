"""The design search on a Dask cluster (issue 14; docs/distributed.md).

The set space of each rotor count is cut into block ranges of (battery, ESC) blocks in loop
order; every range is one task that runs the search's compiled kernel on a worker
(:func:`copterlab.design.search.search_block_range`) and returns its partial reducers:
counts per check, the best set per objective, the Pareto front, the top k and a sample.
The client merges them as they arrive (:class:`~copterlab.design.search.BlockReducer`;
ties by the linear index, so the order of arrival does not matter). The decision criterion
P needs the maxima over every set, so a second phase ranks each range by P once the first
phase of its rotor count is complete: from the range's Parquet part when the rows were
written, else with the kernel again (as :func:`~copterlab.design.search.search` does when
its row buffer overflows). The result equals the in-process search to the last bit.

With ``parquet_dir`` every range writes ``part-n{n}-b{start}-{stop}.parquet`` (atomically)
and then its reducers as ``.npz`` beside it, the mark that the range is finished; with
``resume=True`` a rerun of the same search skips the finished ranges. Workers hold one
range at a time (a row buffer of 2¹⁸ rows, 36 MB), so memory per worker is bounded
whatever the catalog size; the client holds the merged reducers only.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from copterlab.design.search import (
    BlockReducer,
    BlockResult,
    SearchPlan,
    SearchQuery,
    SearchResult,
    block_ids_unique,
    criterion_from_rows,
    search_block_range,
)
from copterlab.errors import CopterlabError

DEFAULT_TASK_SETS = 1 << 25
"""Sets per task (about 0.3-1 s of one core): the granularity of progress, retries, Parquet
parts and resume. The layout depends on this and the catalog only, never on the workers."""

MIN_TASKS_PER_ROTOR_COUNT = 8
"""At least this many tasks per rotor count (when it has that many blocks), so that small
catalogs still spread over the workers."""

MANIFEST = "search.json"
_PART = re.compile(r"part-n(\d+)-b(\d+)-(\d+)\.(parquet|npz)$")


class SchedulerLostError(CopterlabError):
    """The Dask scheduler went away during a search (the finished parts are kept)."""


def task_ranges(plan: SearchPlan, task_sets: int = DEFAULT_TASK_SETS) -> list[tuple[int, int]]:
    """The block ranges [start, stop) of one rotor count, in loop order."""
    blocks = plan.blocks
    per_task = max(1, int(task_sets) // max(1, plan.block_sets))
    tasks = max(math.ceil(blocks / per_task), min(MIN_TASKS_PER_ROTOR_COUNT, blocks))
    edges = [round(k * blocks / tasks) for k in range(tasks + 1)]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]


def part_name(n: int, start: int, stop: int, suffix: str = "parquet") -> str:
    return f"part-n{n}-b{start:09d}-{stop:09d}.{suffix}"


def fingerprint(plan: SearchPlan, task_sets: int) -> str:
    """A digest of everything that decides a search's parts: the catalog's tables, the
    options and arguments, and the task layout (a resumed run must match it)."""
    import pandas as pd

    h = hashlib.sha256()
    cat = plan.catalog
    for name in ("batteries", "escs", "motors", "propellers"):
        df = cat.table(name)
        h.update(repr((name, list(df.columns), [str(t) for t in df.dtypes])).encode())
        h.update(pd.util.hash_pandas_object(df, index=True).to_numpy().tobytes())
    h.update(repr(sorted((str(k), repr(v)) for k, v in dict(
        cat.measured_propellers).items())).encode())
    h.update(repr((plan.options, plan.rotors, plan.requested_weights,
                   [str(r) for r in plan.requirements], [str(p) for p in plan.pareto],
                   plan.top, plan.top_by, plan.method, plan.sample_rows, plan.seed,
                   int(task_sets))).encode())
    return h.hexdigest()


# ----------------------------------------------------------------------- worker tasks


def _timed(task):
    """The task's thread CPU time and process id, for the benchmark's load-balance figures."""
    def run(*args):
        cpu = time.thread_time()
        res = task(*args)
        res.cpu_seconds = time.thread_time() - cpu
        res.pid = os.getpid()
        return res
    return run


def _phase1(plan: SearchPlan, n: int, start: int, stop: int, folder: str | None):
    """One range, phase 1 (runs on a worker). With a folder: part, then the reducers."""
    return _timed(_phase1_untimed)(plan, n, start, stop, folder)


def _phase1_untimed(plan, n, start, stop, folder):
    if folder is None:
        return search_block_range(plan, n, start, stop)
    from copterlab.io import write_file

    folder = Path(folder)
    res = search_block_range(plan, n, start, stop,
                             parquet_path=folder / part_name(n, start, stop))

    def write(tmp):
        with open(tmp, "wb") as f:
            np.savez(f, **res.to_arrays())

    write_file(folder / part_name(n, start, stop, "npz"), write)  # the finished mark
    return res


def _phase2(plan: SearchPlan, n: int, start: int, stop: int, maxima, part: str | None):
    """One range, phase 2 (P): from its Parquet part when there is one, else the kernel."""
    def run(plan, n, start, stop, maxima, part):
        if part is not None:
            return criterion_from_rows(plan, n, start, stop, part, maxima)
        return search_block_range(plan, n, start, stop, maxima=maxima)
    return _timed(run)(plan, n, start, stop, maxima, part)


def _peak_rss_mb() -> float:
    """This process's peak resident memory [MB]: VmHWM of /proc/self/status (Linux; unlike
    getrusage's ru_maxrss it is not inherited across exec from a spawning parent)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def worker_peak_memory_mb(client) -> dict:
    """Peak resident memory of each worker process [MB]."""
    return client.run(_peak_rss_mb)


# ----------------------------------------------------------------------- the cluster


@contextlib.contextmanager
def cluster_client(scheduler: str | None = None, workers: int | None = None,
                   memory_limit: str | None = None, timeout: str = "10s"):
    """A ``distributed.Client``: to the scheduler at ``scheduler`` (``tcp://HOST:8786``,
    waiting up to ``timeout`` for it), or to a new local cluster of ``workers`` processes
    with one thread each (closed on exit)."""
    try:
        import distributed
    except ImportError:
        raise CopterlabError("the distributed search needs dask.distributed: pip install "
                             "'copterlab[distributed]'") from None
    if (scheduler is None) == (workers is None):
        raise CopterlabError("give either a scheduler address or a number of local workers")
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as e:
            raise CopterlabError(f"cannot reach the Dask scheduler at {scheduler}: "
                                 f"{e}") from None
        try:
            yield client
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=5)
        return
    if not (isinstance(workers, int) and 1 <= workers <= 1024):
        raise CopterlabError(f"workers must be an integer from 1 to 1024, got {workers!r}")
    import logging

    cluster = distributed.LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
        silence_logs=logging.ERROR, memory_limit=memory_limit or "auto")
    try:
        client = distributed.Client(cluster)
        try:
            yield client
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=5)
    finally:
        with contextlib.suppress(Exception):
            cluster.close(timeout=10)


def _has_bokeh() -> bool:
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


def dashboard_link(client) -> str | None:
    """The Dask dashboard's address, or None when the scheduler serves none (its pages need
    bokeh where the scheduler runs)."""
    try:
        services = client.scheduler_info().get("services", {})
        if "dashboard" not in services or not client.run_on_scheduler(_has_bokeh):
            return None
    except Exception:
        return None
    return client.dashboard_link


# ----------------------------------------------------------------------- the search


def _prepare_folder(folder: Path, digest: str, resume: bool, plan, task_sets) -> set:
    """Check or start the Parquet folder; the finished ranges ``{(n, start, stop)}``."""
    from copterlab.io import check_writable, write_json

    check_writable(folder, folder=True)
    manifest = folder / MANIFEST
    parts = [(m, p) for p in folder.iterdir() if (m := _PART.match(p.name))]
    if resume:
        if manifest.exists():
            try:
                old = json.loads(manifest.read_text())
            except (OSError, ValueError) as e:
                raise CopterlabError(f"cannot read {manifest}: {e}") from None
            if old.get("fingerprint") != digest:
                raise CopterlabError(
                    f"{folder} holds the parts of a different search (catalog, options or "
                    f"arguments differ, see {manifest}): run without --resume to start over")
        elif parts:
            raise CopterlabError(f"{folder} holds parts but no {MANIFEST}: cannot tell "
                                 f"whether they belong to this search")
    else:
        for _, p in parts:
            p.unlink(missing_ok=True)
        parts = []
    write_json(manifest, {"fingerprint": digest, "rotors": list(plan.rotors),
                          "task_sets": int(task_sets), "catalog": str(plan.catalog.source),
                          "mode": plan.options.mode})
    names = {p.name for _, p in parts}
    return {(int(m.group(1)), int(m.group(2)), int(m.group(3))) for m, _ in parts
            if m.group(4) == "npz" and part_name(int(m.group(1)), int(m.group(2)),
                                                 int(m.group(3))) in names}


def _load_finished(folder: Path, n: int, start: int, stop: int) -> BlockResult | None:
    path = folder / part_name(n, start, stop, "npz")
    try:
        with np.load(path, allow_pickle=False) as data:
            return BlockResult.from_arrays({k: data[k] for k in data.files})
    except (OSError, ValueError, KeyError):
        return None  # unreadable: computed again


SEARCH_ARGUMENTS = ("weights", "requirements", "pareto", "top", "top_by", "theta_search",
                    "sample_rows", "seed")
"""The keyword arguments of :func:`~copterlab.design.search.search` that
:func:`search_distributed` passes on (through :func:`_search_plan`, the one place that
builds the search's plan)."""


@dataclass(frozen=True)
class ClusterOptions:
    """Where a distributed job runs, and how it is cut into tasks: the one set of cluster
    options of :func:`search_distributed` and
    :func:`copterlab.flight.distributed.monte_carlo_distributed`.

    Attributes
    ----------
    client : distributed.Client or None
        A client of a running cluster, used as is (not closed); else:
    scheduler : str or None
        Address of a running scheduler (``tcp://HOST:8786``); else:
    workers : int or None
        The number of local worker processes (one thread each).
    memory_limit : str or None
        Memory limit of each local worker (Dask's ``memory_limit``, e.g. ``"2GiB"``).
    task_size : int or None
        The work in one task: about this many sets for the search
        (:data:`DEFAULT_TASK_SETS`), this many vehicles for the Monte-Carlo (its
        ``DEFAULT_BATCH``); ``None``: the job's default.
    on_dashboard : callable(link or None), optional
        Called once connected, with the dashboard's address.
    """

    client: object = None
    scheduler: str | None = None
    workers: int | None = None
    memory_limit: str | None = None
    task_size: int | None = None
    on_dashboard: Callable[[str | None], None] | None = None

    @contextlib.contextmanager
    def connect(self):
        """The client (a context manager): :attr:`client` as is, else
        :func:`cluster_client` of the scheduler or local workers; tells
        :attr:`on_dashboard` where the dashboard is."""
        context = (contextlib.nullcontext(self.client) if self.client is not None
                   else cluster_client(self.scheduler, self.workers, self.memory_limit))
        with context as client:
            if self.on_dashboard is not None:
                self.on_dashboard(dashboard_link(client))
            yield client


def _search_plan(catalog, rotors, options, parquet: bool, search_args: dict) -> SearchPlan:
    """The search's plan; ``search_args`` are :data:`SEARCH_ARGUMENTS` (others: TypeError,
    as for a function)."""
    unknown = sorted(set(search_args) - set(SEARCH_ARGUMENTS))
    if unknown:
        raise TypeError(f"search_distributed() got unexpected keyword argument(s) "
                        f"{', '.join(map(repr, unknown))}")
    query = SearchQuery(**{k: v for k, v in search_args.items() if k != "theta_search"})
    return SearchPlan(catalog, rotors, options, query,
                      theta_search=search_args.get("theta_search", "fast"), parquet=parquet)


def search_distributed(
    catalog,
    rotors=(3, 4, 6),
    options=None,
    *,
    cluster: ClusterOptions | None = None,
    parquet_dir=None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    stats: dict | None = None,
    **search_args,
) -> SearchResult:
    """:func:`copterlab.design.search.search` on a Dask cluster: the same result.

    Parameters
    ----------
    catalog, rotors, options
        As :func:`~copterlab.design.search.search`; the result is identical to its result
        (counts, picks, P, top k, Pareto front, ids and every metric bit for bit).
    cluster : ClusterOptions
        A client, a scheduler's address or a number of local workers (and their memory
        limit); the sets per task (``task_size``, default :data:`DEFAULT_TASK_SETS`); the
        dashboard callback.
    parquet_dir : path, optional
        Folder for one Parquet part per task (``part-n{n}-b{start}-{stop}.parquet``, the
        in-process file's columns; together the same rows as its single file) and the
        manifest ``search.json``. Without ``resume`` the folder's old parts are removed.
    resume : bool
        Keep the finished parts of an earlier run of the same search and compute only the
        rest (the manifest must match: same catalog, options, arguments and layout).
    progress : callable(done_sets, total_sets), optional
        Called as tasks finish (both phases; P's phase from the parts costs no kernel).
    stats : dict, optional
        Filled with ``tasks`` (block ranges per phase and rotor count, summed),
        ``resumed`` (ranges taken from finished parts), ``computed`` (phase-1 ranges run),
        ``criterion_tasks``, ``kernel_calls`` (kernel calls of both phases) and
        ``task_cpu_seconds`` (worker process id → thread CPU time of its tasks [s]).
    **search_args
        ``weights``, ``requirements``, ``pareto``, ``top``, ``top_by``, ``theta_search``,
        ``sample_rows``, ``seed`` (:data:`SEARCH_ARGUMENTS`), as
        :func:`~copterlab.design.search.search`. The sample (``sample_rows``, ``seed``) is
        drawn per task (seeded by the task's first block), so it is a different uniform
        sample from the in-process one.

    Raises
    ------
    SchedulerLostError
        The scheduler went away; the finished parts stay in ``parquet_dir``.
    KeyboardInterrupt
        Ctrl-C: the tasks are cancelled; the finished parts stay (rerun with resume).
    """
    started = time.perf_counter()
    cluster = ClusterOptions() if cluster is None else cluster
    task_sets = DEFAULT_TASK_SETS if cluster.task_size is None else cluster.task_size
    plan = _search_plan(catalog, rotors, options, parquet_dir is not None, search_args)
    if resume and parquet_dir is None:
        raise CopterlabError("resume needs a Parquet folder (its parts are what is resumed)")
    folder = Path(parquet_dir) if parquet_dir is not None else None
    finished: set = set()
    if folder is not None:
        finished = _prepare_folder(folder, fingerprint(plan, task_sets), resume, plan,
                                   task_sets)
    run = _ClusterSearch(plan, folder, task_ranges(plan, task_sets), progress, stats)
    with cluster.connect() as client:
        try:
            run.run(client, finished)
        except KeyboardInterrupt:
            with contextlib.suppress(Exception):
                client.cancel(run.submitted)
            raise
        except CopterlabError:
            raise
        except Exception as e:
            _raise_lost(e, folder)
    return run.result(time.perf_counter() - started)


class _ClusterSearch:
    """The two phases of one cluster search: submits the block ranges, merges the partial
    reducers as they arrive, and starts a rotor count's P phase once its first phase is
    complete (module doc)."""

    def __init__(self, plan: SearchPlan, folder: Path | None, ranges: list, progress,
                 stats: dict | None):
        self.plan, self.folder, self.ranges, self.progress = plan, folder, ranges, progress
        self.from_parts = folder is not None and block_ids_unique(plan)
        self.per_n = plan.blocks * plan.block_sets
        self.done, self.total = 0, self.per_n * len(plan.rotors)
        counters = {"tasks": len(ranges) * len(plan.rotors), "resumed": 0, "computed": 0,
                    "criterion_tasks": 0, "kernel_calls": 0, "task_cpu_seconds": {}}
        if stats is not None:
            stats.clear()
            stats.update(counters)
            counters = stats
        self.counters = counters
        self.reducers = {n: BlockReducer(plan, n) for n in plan.rotors}
        self.waiting = {n: 0 for n in plan.rotors}
        self.criterion_waiting = {n: 0 for n in plan.rotors}
        self.submitted: list = []
        self.client = self.plan_future = self.tasks = None

    def report(self, sets: int) -> None:
        self.done += sets
        if self.progress is not None:
            self.progress(self.done, self.total)

    def _sets(self, part) -> int:
        return (part.stop - part.start) * self.plan.block_sets

    def run(self, client, finished: set) -> None:
        """Both phases on ``client``; ``finished`` ranges are read from their parts."""
        from distributed import as_completed

        plan, folder = self.plan, self.folder
        self.client = client
        self.plan_future = client.scatter(plan, broadcast=True, hash=False)
        phase1_done = []
        for n in plan.rotors:
            for start, stop in self.ranges:
                part = (_load_finished(folder, n, start, stop)
                        if (n, start, stop) in finished else None)
                if part is not None:
                    phase1_done.append(part)
                    continue
                self.submitted.append(client.submit(
                    _phase1, self.plan_future, n, start, stop,
                    None if folder is None else str(folder), pure=False,
                    key=f"copterlab-search-n{n}-b{start}-{stop}-{os.urandom(4).hex()}"))
                self.waiting[n] += 1
        self.tasks = as_completed(self.submitted, with_results=True)
        for part in phase1_done:
            self.counters["resumed"] += 1
            self.reducers[part.rotors].add(part)
            self.report(self._sets(part))
        for n in plan.rotors:
            if self.waiting[n] == 0:
                self.phase2(n)
        for future, part in self.tasks:
            future.release()
            if isinstance(part, BaseException):  # a cancelled future (scheduler lost)
                raise part
            self.take(part)

    def phase2(self, n: int) -> None:
        """Submit rotor count n's P phase (when its search needs P)."""
        reducer = self.reducers[n]
        if not reducer.needs_criterion:
            return
        maxima = reducer.criterion_maxima()
        if not self.from_parts:
            self.total += self.per_n
        for start, stop in self.ranges:
            part = (str(self.folder / part_name(n, start, stop)) if self.from_parts
                    else None)
            future = self.client.submit(
                _phase2, self.plan_future, n, start, stop, maxima, part, pure=False,
                key=f"copterlab-criterion-n{n}-b{start}-{stop}-{os.urandom(4).hex()}")
            self.submitted.append(future)
            self.tasks.add(future)
            self.criterion_waiting[n] += 1

    def take(self, part) -> None:
        """Merge one finished task's partial reducers."""
        counters = self.counters
        n = part.rotors
        counters["kernel_calls"] += int(part.visited)
        cpu = counters["task_cpu_seconds"]
        cpu[part.pid] = cpu.get(part.pid, 0.0) + part.cpu_seconds
        if part.counts is not None:
            counters["computed"] += 1
            self.reducers[n].add(part)
            self.waiting[n] -= 1
            self.report(self._sets(part))
            if self.waiting[n] == 0:
                self.phase2(n)
        else:
            counters["criterion_tasks"] += 1
            self.reducers[n].add_criterion(part)
            self.criterion_waiting[n] -= 1
            if not self.from_parts:
                self.report(self._sets(part))

    def result(self, seconds: float) -> SearchResult:
        plan = self.plan
        rotor_results = {n: self.reducers[n].result() for n in plan.rotors}
        return SearchResult(
            mode=plan.options.mode, options=plan.options, rotors=rotor_results, complete=True,
            weights=plan.weights, requested_weights=plan.requested_weights,
            requirements=plan.requirements, pareto_objectives=plan.pareto,
            top_by=plan.top_by if plan.top else None, parquet_path=self.folder,
            seconds=seconds,
            coefficient_sources={str(k): int(v) for k, v in zip(
                *np.unique(plan.prep.coefficients.source, return_counts=True), strict=True)})


def _raise_lost(error: Exception, folder: Path | None):
    """Turn the errors of a lost scheduler or of dying workers into one clear message."""
    from concurrent.futures import CancelledError

    from distributed.comm.core import CommClosedError
    from distributed.scheduler import KilledWorker

    kept = ""
    if folder is not None:
        count = sum(1 for p in folder.glob("part-*.npz"))
        kept = (f"; the {count} finished parts in {folder} are kept: rerun with --resume "
                f"to compute only the rest")
    text = " ".join(str(error).split())  # one line: Dask's messages hold newlines
    if isinstance(error, KilledWorker):
        raise CopterlabError(f"a search task killed its workers repeatedly ({text}); out of "
                             f"memory? give the workers more memory{kept}") from None
    if isinstance(error, CancelledError | CommClosedError | OSError | TimeoutError):
        raise SchedulerLostError(f"lost the Dask scheduler during the search "
                                 f"({type(error).__name__}: {text}){kept}") from None
    raise error
