"""The Dask distributed client of a study (`pmeds-ros sweep`, `pmeds-ros design --grid`):
to an existing scheduler (`--scheduler ADDRESS` or `--scheduler-file FILE`), or to an
embedded local cluster of worker processes on loopback, one thread each (a sweep case's
graph is processes of its own; a design plate is a numpy computation)."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from contextlib import contextmanager

from distributed import Client, LocalCluster

from pmeds_ros.commands.argument_types import at_least, nonempty, path


def add_cluster_arguments(parser: argparse.ArgumentParser, default_workers: int) -> None:
    parser.add_argument(
        "--scheduler",
        type=nonempty,
        default=None,
        metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (`dask scheduler` on one host, `dask worker "
        "ADDRESS` on the others; README, 'Running on a cluster'); default: an embedded local cluster of --workers",
    )
    parser.add_argument(
        "--scheduler-file", type=path, default=None, help="the scheduler's file (`dask scheduler --scheduler-file`)"
    )
    parser.add_argument(
        "--workers",
        type=at_least(1),
        default=default_workers,
        help="with the embedded cluster: worker processes, one task each at a time (default: the machine's cores, "
        "%(default)s)",
    )


@contextmanager
def study_client(args: argparse.Namespace) -> Iterator[tuple[Client, str]]:
    """(client, where its work runs, in words); the embedded cluster is closed on exit.
    Raises ValueError for contradictory options, OSError / TimeoutError when the scheduler
    cannot be reached."""
    if args.scheduler is not None and args.scheduler_file is not None:
        raise ValueError("give --scheduler or --scheduler-file, not both")
    if args.scheduler is not None or args.scheduler_file is not None:
        if args.scheduler_file is not None:
            client = Client(scheduler_file=str(args.scheduler_file), timeout=30)
        else:
            client = Client(args.scheduler, timeout=30)
        info = client.scheduler_info()
        with client:
            yield client, f"the cluster at {info['address']} ({len(info['workers'])} workers now)"
        return
    if args.workers < 1:
        raise ValueError("--workers must be >= 1")
    with (
        LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client, f"an embedded local cluster of {args.workers} workers"
