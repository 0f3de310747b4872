"""Where the evaluation tools' work runs: an execution engine maps a picklable function over tasks and yields
``(index, output)`` pairs as the outputs finish, in any order; :func:`parallel_map` puts them back in input
order behind one progress bar.

:func:`in_this_process` and :func:`process_pool` (``jobs`` worker processes) are the engines here; another
(a cluster scheduler) only has to be a function of the same signature, :data:`Engine`.

Ctrl-C stops the whole batch at once: the pool's workers ignore SIGINT (the terminal sends it to the whole
process group) and are terminated by the parent, which alone reports the interruption (one line, exit code
130, :func:`iapf_common.cli.run_command`), instead of every worker printing a traceback.
"""
from __future__ import annotations

import contextlib
import functools
import multiprocessing
import signal
import sys
from typing import Any, Callable, Generator, Sequence

Finished = Generator[tuple[int, Any], None, None]
Engine = Callable[[Callable[[Any], Any], Sequence[Any]], Finished]
"""``engine(function, tasks)``: a generator of ``(index, function(tasks[index]))`` for every task as it
finishes; closing it stops what still runs."""


def in_this_process(function: Callable[[Any], Any], tasks: Sequence[Any]) -> Finished:
    """The tasks one after the other in this process (an :data:`Engine`)."""
    for index, task in enumerate(tasks):
        yield index, function(task)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _indexed(function: Callable[[Any], Any], item: tuple[int, Any]) -> tuple[int, Any]:
    index, task = item
    return index, function(task)


def process_pool(jobs: int) -> Engine:
    """An :data:`Engine` of ``jobs`` worker processes (1: :func:`in_this_process`)."""
    if jobs <= 1:
        return in_this_process

    def run(function: Callable[[Any], Any], tasks: Sequence[Any]) -> Finished:
        with multiprocessing.Pool(jobs, initializer=_ignore_sigint) as pool:  # terminated on any exit
            yield from pool.imap_unordered(functools.partial(_indexed, function), enumerate(tasks))

    return run


def parallel_map(function: Callable[[Any], Any], tasks: Sequence[Any], engine: Engine = in_this_process,
                 progress: bool = False, label: str = "") -> list:
    """``[function(task) for task in tasks]`` on ``engine``, in input order, with a tqdm bar on stderr
    (``progress`` False, or a non-tty: none)."""
    from tqdm import tqdm

    outputs: list = [None] * len(tasks)
    with tqdm(total=len(tasks), desc=label, unit="ep", disable=None if progress else True, file=sys.stderr) as bar:
        with contextlib.closing(engine(function, tasks)) as finished:
            for index, output in finished:
                outputs[index] = output
                bar.update()
    return outputs
