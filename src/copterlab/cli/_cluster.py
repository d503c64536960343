"""The Dask cluster of ``design`` and ``montecarlo`` (``--scheduler`` / ``--workers``): the
options and the search's glue (dashboard link, lost scheduler, interrupt)."""

from typing import Annotated

import typer

SchedulerOption = Annotated[str | None, typer.Option(
    "--scheduler", help="Run on the Dask cluster of this scheduler (tcp://HOST:8786); same "
    "results as in-process.", show_default=False)]
WorkersOption = Annotated[int | None, typer.Option(
    "--workers", help="Run on a local Dask cluster of N worker processes; same results as "
    "in-process.", show_default=False)]


def dashboard(link) -> None:
    """Print the cluster's dashboard link on stderr."""
    typer.echo(f"dask dashboard: {link}" if link else
               "dask dashboard: not served (the scheduler needs bokeh for it)", err=True)


def search_on_cluster(cat, scheduler, workers, resume, progress, **kwargs):
    """:func:`copterlab.design.distributed.search_distributed`, with the dashboard link on
    stderr; an interrupt (exit 130) or a lost scheduler (exit 1) ends the command, the
    finished Parquet parts kept."""
    import logging

    from copterlab.design.distributed import (
        ClusterOptions,
        SchedulerLostError,
        search_distributed,
    )

    for name in ("distributed", "tornado"):  # a lost connection is reported once, below
        logging.getLogger(name).setLevel(logging.CRITICAL)
    parts = kwargs.get("parquet_dir")
    try:
        cluster = ClusterOptions(scheduler=scheduler, workers=workers, on_dashboard=dashboard)
        return search_distributed(cat, cluster=cluster, resume=resume, progress=progress,
                                  **kwargs)
    except KeyboardInterrupt:
        progress.close()
        kept = (f"the finished parts in {parts} are kept: rerun with --resume to compute "
                f"only the rest" if parts is not None else
                "no results (a cluster search reports complete runs; with --out DIR "
                "--parquet the finished parts are kept and --resume continues)")
        typer.echo(f"interrupted: {kept}", err=True)
        raise typer.Exit(130) from None
    except SchedulerLostError as e:
        progress.close()
        typer.echo(str(e), err=True)
        raise typer.Exit(1) from None
