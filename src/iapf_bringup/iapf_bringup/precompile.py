"""Compile the numba kernels into their ``__pycache__`` once, at set-up (``make setup`` runs this).

Compiling them all takes about 20 s; without this step the first demo, test run or node start after a fresh
clone spends that time inside its first scans and steps. One short headless episode of the experiment arena
(polygons, walls, a pedestrian, three UWB anchors, the guided planner) and one UWB solve with a spare anchor
call every kernel once; the evasion is called directly: its rollout kernels (the all-colliding fallback's is
rare in a run) and ``evasive_twist`` with a walker head-on (its speed caps). ``tests/unit/iapf_bringup/test_precompile.py`` checks
that runs of every planner in other worlds compile nothing more.

Usage: ``python -m iapf_bringup.precompile``
"""
from __future__ import annotations

import sys
import time

import numpy as np

from iapf_common.paths import config_file
from iapf_planner.safety.evasion import EvasionLimits, evasive_twist, first_contacts, times_to_collision
from sim_world.scenario import load_scenario
from uwb_lidar_sim.multilateration import solve_position

from iapf_bringup.headless import grid_overrides, run_headless

WARM_UP_SIM_S = 3.0


def main() -> int:
    began = time.perf_counter()
    scenario = load_scenario(config_file("scenarios/experiment_arena.yaml", "sim_world"))
    run_headless(scenario, "iapf_guided", grid_overrides(scenario), timeout_s=WARM_UP_SIM_S)
    anchors_xy = np.array([[0.0, 0.0], [15.5, 0.0], [0.0, 25.0], [15.5, 25.0]])
    solve_position(anchors_xy, np.hypot(*(anchors_xy - [5.0, 7.0]).T) + [0.0, 0.0, 0.0, 2.0], 0.1, 3.0)
    limits = EvasionLimits(0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    for rollouts in (first_contacts, times_to_collision):
        rollouts(limits.primitives(), 0.0, 0.0, np.ones((1, 2)), np.zeros((1, 2)), limits)
    evasive_twist(0.5, 0.0, 0.5, 0.0, np.array([[2.0, 0.0]]), np.array([[-1.0, 0.0]]), np.array([[0.0, 0.6]]),
                  limits, 1.0, 0.1)
    print(f"numba kernels compiled and cached in {time.perf_counter() - began:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
