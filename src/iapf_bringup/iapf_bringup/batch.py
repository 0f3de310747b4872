"""Episodes in worker processes with a progress bar, for the evaluation and the benchmark suite.

Ctrl-C stops the whole batch at once: the workers ignore SIGINT (the terminal sends it to the whole process
group) and are terminated by the parent, which alone reports the interruption (one line, exit code 130,
:func:`iapf_common.cli.run_command`), instead of every worker printing a traceback.
"""
from __future__ import annotations

import multiprocessing
import signal
import sys
from typing import Callable, Sequence


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def parallel_map(function: Callable, tasks: Sequence, jobs: int, progress: bool, label: str) -> list:
    """``[function(task) for task in tasks]`` in ``jobs`` worker processes (1: in this process), in order,
    with a tqdm bar on stderr (``progress`` False, or a non-tty: none)."""
    from tqdm import tqdm

    outputs = []
    with tqdm(total=len(tasks), desc=label, unit="ep", disable=None if progress else True, file=sys.stderr) as bar:
        if jobs > 1:
            with multiprocessing.Pool(jobs, initializer=_ignore_sigint) as pool:  # terminated on any exit
                for output in pool.imap(function, tasks):
                    outputs.append(output)
                    bar.update()
        else:
            for task in tasks:
                outputs.append(function(task))
                bar.update()
    return outputs
