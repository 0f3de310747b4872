"""Episodes per second on the evaluation engines (issue 15), measured in one run, as ratios to the serial loop.

The same episodes (the first EPISODES training worlds of the dense-clutter family, IAPF + guidance, whole
episodes) run in this process (the serial loop), then on a Dask LocalCluster of 1 and of 2 worker processes.
Not counted, printed: the cluster's start-up and its workers' warm-up (imports and the numba kernels' cache
load at their first episode, here WARM_UP short episodes), both paid once per run. Then the engine's
per-task overhead: TRIVIAL_TASKS tasks that do nothing, through a 2-worker cluster, per task.
Usage: python benchmarks/bench_engine.py
"""
import os
import time

from iapf_bringup.evaluation.engine import cluster_engine, in_this_process, parallel_map
from iapf_bringup.evaluation.harness import Episode, run_episodes
from iapf_bringup.evaluation.worlds import FAMILIES

EPISODES = 32
WARM_UP = 8
TRIVIAL_TASKS = 400


def nothing(task: int) -> int:
    return task


def episodes_per_s(engine, episodes: list) -> float:
    began = time.perf_counter()
    run_episodes(episodes, engine)
    return len(episodes) / (time.perf_counter() - began)


def on_cluster(workers: int, episodes: list, warm_up: list) -> tuple[float, float, float]:
    """(episodes per wall second, start-up s, warm-up s) on a LocalCluster of ``workers``."""
    began = time.perf_counter()
    with cluster_engine(workers) as engine:
        started = time.perf_counter()
        run_episodes(warm_up, engine)
        warm = time.perf_counter()
        return episodes_per_s(engine, episodes), started - began, warm - started


def overhead_ms_per_task() -> float:
    with cluster_engine(2) as engine:
        parallel_map(nothing, list(range(8)), engine)  # workers warm
        began = time.perf_counter()
        parallel_map(nothing, list(range(TRIVIAL_TASKS)), engine)
        return 1e3 * (time.perf_counter() - began) / TRIVIAL_TASKS


def main() -> None:
    worlds = FAMILIES["dense"].worlds("training", EPISODES)
    episodes = [Episode(name, "iapf_guided") for name in worlds]
    print(f"{len(episodes)} episodes (dense training worlds, IAPF + guidance, whole episodes), "
          f"{os.cpu_count()} cores")
    warm_up = [Episode(name, "iapf_guided", timeout_s=3.0) for name in worlds[:WARM_UP]]
    run_episodes(warm_up, in_this_process)
    serial = episodes_per_s(in_this_process, episodes)
    print(f"serial loop (this process): {serial:.2f} episodes/s ({1.0 / serial:.3f} s per episode)")
    for workers in (1, 2):
        rate, startup_s, warm_up_s = on_cluster(workers, episodes, warm_up)
        print(f"Dask LocalCluster, {workers} worker(s): {rate:.2f} episodes/s = {rate / serial:.2f}x the serial "
              f"loop (cluster start-up {startup_s:.1f} s, workers' warm-up {warm_up_s:.1f} s)")
    print(f"engine overhead: {overhead_ms_per_task():.2f} ms per task ({TRIVIAL_TASKS} empty tasks, 2 workers)")


if __name__ == "__main__":
    main()
