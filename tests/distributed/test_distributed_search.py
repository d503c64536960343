"""The search on a real Dask ``LocalCluster`` of 2 worker processes (issue 14).

Reference: the in-process :func:`copterlab.design.search.search` on the same catalog and
arguments; the distributed result must be identical (counts per check, every pick with its
ids and metrics bit for bit, P, the top 30, the Pareto front: the whole ``--json``
document), also when a worker is killed mid-run, and a resumed Parquet run must equal an
uninterrupted one without recomputing its finished parts.
"""

import os
import signal

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed", reason="needs dask[distributed]")

from copterlab.catalog import load_catalog  # noqa: E402
from copterlab.catalog.synthetic import synthetic_catalog  # noqa: E402
from copterlab.design.distributed import ClusterOptions, search_distributed  # noqa: E402
from copterlab.design.options import DesignOptions  # noqa: E402
from copterlab.design.search import search  # noqa: E402

THESIS = load_catalog()


def _assert_same(got, ref):
    assert got.complete and ref.complete
    for n, r in ref.rotors.items():
        g = got.rotors[n]
        assert g.rejected_by_check == r.rejected_by_check
        assert (g.feasible_sets, g.admissible_sets) == (r.feasible_sets, r.admissible_sets)
        assert {k: None if v is None else v.ids for k, v in g.best.items()} == \
            {k: None if v is None else v.ids for k, v in r.best.items()}
        assert [s.ids for s in g.top] == [s.ids for s in r.top]
        assert [s.ids for s in g.pareto] == [s.ids for s in r.pareto]
    # and every metric, P and count bit for bit (JSON floats round-trip exactly)
    assert got.to_json_dict() == ref.to_json_dict()


@pytest.mark.parametrize("mode", ["thesis", "default"])
def test_thesis_catalog_search_equals_in_process(client, mode):
    options = DesignOptions(mode=mode)
    ref = search(THESIS, rotors=(3, 4, 6), options=options, top=30)
    got = search_distributed(THESIS, rotors=(3, 4, 6), options=options, top=30,
                             cluster=ClusterOptions(client=client))
    _assert_same(got, ref)
    if mode == "thesis":  # the thesis's feasible counts (spec), as in-process
        assert [got.rotors[n].feasible_sets for n in (3, 4, 6)] == [177_530, 135_920, 84_990]
        assert got.rotors[4].best["best_criterion"].ids == (32, 1, 37, 20)


def _parts(folder):
    return pd.concat([pd.read_parquet(p) for p in sorted(folder.glob("part-*.parquet"))],
                     ignore_index=True)


def test_resume_after_an_interrupt_skips_finished_parts_and_equals_an_uninterrupted_run(
        client, tmp_path):
    # 12 ranges per rotor count
    kwargs = dict(rotors=(3, 4), options=DesignOptions(), top=10,
                  cluster=ClusterOptions(client=client, task_size=1 << 18))
    whole = search_distributed(THESIS, parquet_dir=tmp_path / "whole", **kwargs)
    ref = search(THESIS, rotors=(3, 4), options=DesignOptions(), top=10,
                 parquet_path=tmp_path / "ref.parquet")
    _assert_same(whole, ref)
    # the parts together are the in-process file's rows, in loop order
    pd.testing.assert_frame_equal(_parts(tmp_path / "whole"),
                                  pd.read_parquet(tmp_path / "ref.parquet"))

    calls = {"n": 0}

    def stop_after_five(done, total):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt

    folder = tmp_path / "resumed"
    with pytest.raises(KeyboardInterrupt):
        search_distributed(THESIS, parquet_dir=folder, progress=stop_after_five, **kwargs)
    finished = {p.name: p.stat().st_mtime_ns for p in folder.glob("part-*")}
    marks = [name for name in finished if name.endswith(".npz")]
    assert 5 <= len(marks) < 24
    stats = {}
    got = search_distributed(THESIS, parquet_dir=folder, resume=True, stats=stats, **kwargs)
    _assert_same(got, ref)
    assert stats["resumed"] >= len(marks)
    assert stats["resumed"] + stats["computed"] == stats["tasks"] == 24
    # P's phase read the parts: no kernel call for a finished range, and no finished part
    # was written again
    assert stats["criterion_tasks"] == 24
    assert stats["kernel_calls"] == stats["computed"]  # one call per computed range, none
    #                                                   for P (it read the parts)
    assert {p.name: p.stat().st_mtime_ns for p in folder.glob("part-*")
            if p.name in finished} == finished
    pd.testing.assert_frame_equal(_parts(folder), _parts(tmp_path / "whole"))
    # a resume of another search is refused
    from copterlab.errors import CopterlabError

    with pytest.raises(CopterlabError, match="different search"):
        search_distributed(THESIS, parquet_dir=folder, resume=True,
                           **{**kwargs, "top": 5})


def test_a_worker_killed_during_a_1e8_set_search_gives_the_in_process_answer(client):
    catalog = synthetic_catalog(1e8, 3, seed=3)
    options = DesignOptions(mode="thesis")
    kwargs = dict(rotors=(3, 4, 6), options=options, top=30)
    ref = search(catalog, **kwargs)
    assert sum(r.total_sets for r in ref.rotors.values()) >= 9e7
    killed = {}

    def kill_one(done, total):
        if killed:
            return
        busy = {w: t for w, t in client.processing().items() if t}
        if not busy:
            return
        victim = sorted(busy)[0]
        pids = client.run(os.getpid, workers=[victim])
        killed["pid"] = pids[victim]
        killed["address"] = victim
        os.kill(killed["pid"], signal.SIGKILL)  # mid-task: its tasks are lost

    stats = {}
    got = search_distributed(catalog, cluster=ClusterOptions(client=client, task_size=1 << 23),
                             progress=kill_one, stats=stats, **kwargs)
    assert killed, "no worker was busy when the first task finished"
    assert killed["address"] not in client.scheduler_info()["workers"]
    _assert_same(got, ref)
    assert stats["computed"] == stats["tasks"]


def test_a_lost_scheduler_ends_with_a_clear_message_and_keeps_the_finished_parts(
        client, tmp_path):
    # a scheduler of its own (in this process) that is closed after three tasks: the error
    # names the kept parts, and a resume on another cluster completes the same search
    import contextlib
    import logging

    from copterlab.design.distributed import SchedulerLostError

    lonely = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                      dashboard_address=":0", silence_logs=logging.CRITICAL)
    own = distributed.Client(lonely)
    calls = {"n": 0}

    def close_scheduler(done, total):
        calls["n"] += 1
        if calls["n"] == 3:
            lonely.sync(lonely.scheduler.close)

    kwargs = dict(rotors=(4,), options=DesignOptions(), parquet_dir=tmp_path / "parts")
    try:
        with pytest.raises(SchedulerLostError, match=r"lost the Dask scheduler during the "
                           r"search .*finished parts in .* are kept: rerun with --resume") as e:
            search_distributed(THESIS, cluster=ClusterOptions(client=own, task_size=1 << 17),
                               progress=close_scheduler, **kwargs)
        assert "\n" not in str(e.value)  # one line on stderr
    finally:
        with contextlib.suppress(Exception):
            own.close(timeout=2)
        with contextlib.suppress(Exception):
            lonely.close(timeout=2)
    assert len(list((tmp_path / "parts").glob("part-*.npz"))) >= 3
    stats = {}
    got = search_distributed(THESIS, cluster=ClusterOptions(client=client, task_size=1 << 17),
                             resume=True, stats=stats, **kwargs)
    assert stats["resumed"] >= 3
    _assert_same(got, search(THESIS, rotors=(4,), options=DesignOptions()))


def test_only_the_search_arguments_pass_through_to_the_plan():
    # **search_args reach SearchPlan in one place; anything else is a TypeError at once,
    # before a cluster is started (no client, no cluster options given)
    with pytest.raises(TypeError, match="'threads'"):
        search_distributed(THESIS, rotors=(4,), threads=2)
    with pytest.raises(TypeError, match="'parquet'"):
        search_distributed(THESIS, rotors=(4,), parquet=True)
