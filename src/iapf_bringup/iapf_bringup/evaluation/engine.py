"""Where the evaluation tools' work runs: an execution engine maps a picklable function over tasks and yields
``(index, output)`` pairs as the outputs finish, in any order; :func:`parallel_map` puts them back in input
order behind one progress bar, :func:`finished_outputs` hands them over as they come (to log them).

The engines (:func:`open_engine`, the tools' ``--jobs`` and ``--scheduler``):

* :func:`in_this_process`: the tasks one after the other (``--jobs 1``);
* :func:`dask_engine` on Dask distributed: an embedded ``LocalCluster`` (:func:`local_cluster`) of ``--jobs N``
  single-threaded worker processes (the default: one per core), or the cluster of a scheduler started elsewhere with ``dask scheduler`` and ``dask worker
  tcp://HOST:8786`` (``--scheduler tcp://HOST:8786``; its workers need this workspace installed). A task that
  raises is retried (``retries``); a task whose worker died (killed, out of memory) is rescheduled on another
  worker by the scheduler, up to Dask's ``distributed.scheduler.allowed-failures`` (3) times.

Every engine gives the same outputs for the same tasks: an episode is a pure function of its
:class:`~iapf_bringup.evaluation.harness.Episode` (seeded), whichever worker runs it.

Ctrl-C stops the whole batch at once: an embedded cluster's processes never see it (:func:`local_cluster`);
the parent's generator closes, which cancels what still runs and shuts the cluster down, and the parent alone
reports the interruption (one line, exit code 130, :func:`iapf_common.cli.run_command`).
"""
from __future__ import annotations

import contextlib
import logging
import os
import select
import signal
import subprocess
import sys
from typing import Any, Callable, Generator, Iterator, Optional, Sequence

from iapf_common.cli import UsageError

Finished = Generator[tuple[int, Any], None, None]
Engine = Callable[[Callable[[Any], Any], Sequence[Any]], Finished]
"""``engine(function, tasks)``: a generator of ``(index, function(tasks[index]))`` for every task as it
finishes; closing it stops what still runs."""

TASK_RETRIES = 2
"""Retries of a task that raised (a worker that died does not count: the scheduler reschedules its tasks)."""
CONNECT_TIMEOUT_S = 10.0


def in_this_process(function: Callable[[Any], Any], tasks: Sequence[Any]) -> Finished:
    """The tasks one after the other in this process (an :data:`Engine`)."""
    for index, task in enumerate(tasks):
        yield index, function(task)


def dask_engine(scheduler: str, retries: int = TASK_RETRIES) -> Engine:
    """An :data:`Engine` on the Dask cluster whose scheduler is at ``scheduler`` (``tcp://host:port``)."""

    def run(function: Callable[[Any], Any], tasks: Sequence[Any]) -> Finished:
        from distributed import Client, as_completed

        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as error:
            raise UsageError(f"--scheduler {scheduler}: no Dask scheduler answers there within "
                             f"{CONNECT_TIMEOUT_S:g} s ({error})") from error
        with client:
            futures = client.map(function, list(tasks), pure=False, retries=retries)
            index = {future.key: position for position, future in enumerate(futures)}
            try:
                for future in as_completed(futures):
                    yield index[future.key], future.result()
            finally:
                client.cancel(futures)

    return run


@contextlib.contextmanager
def local_cluster(workers: int, start_timeout_s: float = 120.0) -> Iterator[str]:
    """A Dask ``LocalCluster`` of ``workers`` worker processes, its scheduler address yielded, shut down on exit.

    It runs in a process of its own session (:func:`serve_local_cluster`), so a terminal's Ctrl-C, which goes
    to the foreground process group, reaches this process alone: no worker prints a traceback, and the batch
    stops through this process closing the cluster. The cluster ends when this process closes its stdin, or
    dies."""
    server = subprocess.Popen([sys.executable, "-m", __name__, str(workers)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        ready = select.select([server.stdout], [], [], start_timeout_s)[0]
        address = server.stdout.readline().strip() if ready else ""
        if not address.startswith("tcp://"):
            raise RuntimeError(f"the local Dask cluster did not start within {start_timeout_s} s "
                               f"(exit code {server.poll()})")
        yield address
    finally:
        server.stdin.close()
        try:
            server.wait(timeout=30.0)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()


@contextlib.contextmanager
def cluster_engine(workers: int) -> Iterator[Engine]:
    """A :func:`dask_engine` on a :func:`local_cluster` of ``workers`` (one worker too: a Dask run, not this
    process), for as long as the context lasts."""
    with local_cluster(workers) as address:
        yield dask_engine(address)


def serve_local_cluster(workers: int) -> None:
    """Run a LocalCluster of ``workers`` single-threaded worker processes, print its scheduler address, and
    close it when stdin closes (the parent of :func:`local_cluster` is done or gone). The workers' statistical
    profiler (for a dashboard we do not run) is off: it samples the episode's stack every 10 ms and cost a
    worker 30 % of its speed (``benchmarks/bench_engine.py``)."""
    import dask
    from distributed import LocalCluster

    dask.config.set({"distributed.worker.profile.enabled": False})
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        print(cluster.scheduler_address, flush=True)
        sys.stdin.read()


@contextlib.contextmanager
def open_engine(jobs: int = 1, scheduler: Optional[str] = None) -> Iterator[Engine]:
    """The engine of the tools' options for a whole run: the cluster at ``scheduler``, else ``jobs`` workers of
    one :func:`local_cluster` started here and shut down on exit (``jobs`` 1: this process)."""
    if scheduler is not None:
        yield dask_engine(scheduler)
    elif jobs <= 1:
        yield in_this_process
    else:
        with cluster_engine(jobs) as engine:
            yield engine


def add_engine_arguments(parser) -> None:
    """The ``--jobs`` and ``--scheduler`` options (argparse ``parser``); :func:`open_engine` takes them."""
    parser.add_argument("--jobs", type=int, default=len(os.sched_getaffinity(0)), metavar="N",
                        help="episodes at once: N > 1 starts an embedded Dask LocalCluster of N worker "
                             "processes, 1 runs them in this process (default: one worker per core, here "
                             "%(default)s)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the Dask cluster of this scheduler (tcp://HOST:8786, started with `dask "
                             "scheduler` and `dask worker`) instead of on this machine")


def finished_outputs(function: Callable[[Any], Any], tasks: Sequence[Any], engine: Engine = in_this_process,
                     progress: bool = False, label: str = "", done: int = 0) -> Iterator[tuple[int, Any]]:
    """``(index, function(tasks[index]))`` as each finishes on ``engine``, behind a tqdm bar on stderr over
    ``done`` + ``len(tasks)`` (``done``: finished earlier, e.g. in an interrupted run; ``progress`` False, or a
    non-tty: no bar)."""
    from tqdm import tqdm

    with tqdm(total=done + len(tasks), initial=done, desc=label, unit="ep", disable=None if progress else True,
              file=sys.stderr) as bar:
        with contextlib.closing(engine(function, tasks)) as finished:
            for index, output in finished:
                bar.update()
                yield index, output


def parallel_map(function: Callable[[Any], Any], tasks: Sequence[Any], engine: Engine = in_this_process,
                 progress: bool = False, label: str = "") -> list:
    """``[function(task) for task in tasks]`` on ``engine``, in input order, with a progress bar."""
    outputs: list = [None] * len(tasks)
    for index, output in finished_outputs(function, tasks, engine, progress, label):
        outputs[index] = output
    return outputs


if __name__ == "__main__":
    serve_local_cluster(int(sys.argv[1]))
