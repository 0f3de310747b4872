"""Difficulty distribution of the dense-clutter family (issue 11): the training and held-out worlds of
sim_world.random_worlds.DENSE_CLUTTER_SPLITS with their sim_world.random_worlds.dense_clutter_difficulty figures,
as percentiles and text histograms, and the share of the drawn seeds that were solvable. Not a speed benchmark
(run_all.py runs bench_*.py only); about 2 minutes on one core.

Usage: python benchmarks/dense_family.py
"""
import time

import numpy as np

from sim_world.random_worlds import (DENSE_CLUTTER_SPLITS, dense_clutter_difficulty, dense_clutter_split,
                                     dense_clutter_world)

FIGURES = {"initial_fill": (0.10, 0.15, 0.20, 0.25, 0.30), "fill_pct": (0, 4, 8, 12, 16, 20, 30),
           "cylinder_count": (0, 40, 80, 120, 160, 250), "shortest_path_m": (9, 10, 11, 12, 13, 15),
           "path_ratio": (1.0, 1.02, 1.05, 1.1, 1.2, 1.4), "narrowest_gap_m": (0.74, 0.8, 0.9, 1.0, 1.2, 1.5, 2.0, 5.0),
           "mean_clearance_m": (0.3, 0.45, 0.6, 0.8, 1.0, 2.0)}
PERCENTILES = (0, 10, 25, 50, 75, 90, 100)


def main() -> None:
    began = time.perf_counter()
    worlds = []
    for split in DENSE_CLUTTER_SPLITS:
        seeds = dense_clutter_split(split)
        print(f"{split}: {len(seeds)} solvable seeds of {seeds[-1] - DENSE_CLUTTER_SPLITS[split][0] + 1} drawn "
              f"({DENSE_CLUTTER_SPLITS[split][0]}..{seeds[-1]})")
        worlds += [dense_clutter_difficulty(dense_clutter_world({"seed": seed})) for seed in seeds]
    print(f"\n{len(worlds)} worlds; percentiles {PERCENTILES}")
    for name, edges in FIGURES.items():
        values = np.array([getattr(world, name) for world in worlds], dtype=float)
        print(f"{name:17s} " + " ".join(f"{v:7.3f}" for v in np.percentile(values, PERCENTILES)))
    for name, edges in FIGURES.items():
        values = np.array([getattr(world, name) for world in worlds], dtype=float)
        counts, _ = np.histogram(values, bins=edges)
        print(f"\n{name}")
        for low, high, count in zip(edges, edges[1:], counts):
            print(f"  {low:6.2f} .. {high:6.2f} | {'#' * int(round(count / 4)):<50s} {count}")
    print(f"\n{time.perf_counter() - began:.0f} s")


if __name__ == "__main__":
    main()
