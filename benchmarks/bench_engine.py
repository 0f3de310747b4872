"""Episodes per second on the evaluation engines (issue 15), measured in one run, as ratios to the serial loop.

The same episodes (the first EPISODES training worlds of the dense-clutter family, IAPF + guidance, whole
episodes) run in this process (the serial loop), then on a Dask LocalCluster of 1 and of 2 worker processes
(cluster start-up not counted: it is paid once per run, and printed). Then the engine's
per-task overhead: TRIVIAL_TASKS tasks that do nothing, through a 2-worker cluster, per task.
Usage: python benchmarks/bench_engine.py
"""
import os
import time

from iapf_bringup.evaluation.engine import open_engine, parallel_map
from iapf_bringup.evaluation.harness import Episode, run_episodes
from iapf_bringup.evaluation.worlds import FAMILIES

EPISODES = 16
TRIVIAL_TASKS = 400


def nothing(task: int) -> int:
    return task


def episodes_per_s(jobs: int, episodes: list) -> tuple[float, float]:
    """(episodes per wall second, cluster start-up s) on ``jobs`` workers."""
    began = time.perf_counter()
    with open_engine(jobs) as engine:
        started = time.perf_counter()
        run_episodes(episodes, engine)
        return len(episodes) / (time.perf_counter() - started), started - began


def overhead_ms_per_task() -> float:
    with open_engine(2) as engine:
        parallel_map(nothing, list(range(8)), engine)  # workers warm
        began = time.perf_counter()
        parallel_map(nothing, list(range(TRIVIAL_TASKS)), engine)
        return 1e3 * (time.perf_counter() - began) / TRIVIAL_TASKS


def main() -> None:
    worlds = FAMILIES["dense"].worlds("training", EPISODES)
    episodes = [Episode(name, "iapf_guided") for name in worlds]
    print(f"{len(episodes)} episodes (dense training worlds, IAPF + guidance, whole episodes), "
          f"{os.cpu_count()} cores")
    serial, _ = episodes_per_s(1, episodes)
    print(f"serial loop (this process): {serial:.2f} episodes/s ({1.0 / serial:.2f} s per episode)")
    for jobs in (1, 2):
        rate, startup_s = episodes_per_s(jobs, episodes)
        print(f"Dask LocalCluster, {jobs} worker(s): {rate:.2f} episodes/s = {rate / serial:.2f}x the serial loop "
              f"(cluster start-up {startup_s:.1f} s)")
    print(f"engine overhead: {overhead_ms_per_task():.2f} ms per task ({TRIVIAL_TASKS} empty tasks, 2 workers)")


if __name__ == "__main__":
    main()
