"""Cost of the global guidance (occupancy grid + global path + target) against the 0.1 s control period.

A 25 m x 25 m walled area with inner walls (a maze-like U and a long wall), grid at 0.1 m (250 x 250 cells).
The robot drives a scripted line through it at 0.5 m/s; a 360-beam, 5 m lidar scans at 6 Hz (the Delta-1A rate
of config/lidar_sim.yaml) and the guidance steps at 10 Hz with the default replanning policy (period 2 s).
Prints the median/max of one grid update and of one replan, the mean guidance cost per control step as a
fraction of the period (target: within 5 %), and how many replans ran. Usage:
python benchmarks/bench_guidance.py [seconds]
"""
import math
import sys
import time

import numpy as np

from iapf_planner.guidance.global_path import plan_path
from iapf_planner.guidance.global_guidance import GlobalGuidance
from iapf_planner.params import default_params
from sim_world.geometry import Geometry, Wall

CONTROL_PERIOD_S = 0.1
SCAN_PERIOD_S = 1.0 / 6.0
BEAMS = 360
RANGE_MAX_M = 5.0


def area() -> Geometry:
    return Geometry.from_shapes([
        Wall(np.array([[0.0, 0.0], [25.0, 0.0], [25.0, 25.0], [0.0, 25.0], [0.0, 0.0]])),
        Wall(np.array([[8.0, 16.0], [16.0, 16.0], [16.0, 8.0], [8.0, 8.0]])),
        Wall(np.array([[4.0, 20.0], [21.0, 20.0]])),
        Wall(np.array([[20.0, 4.0], [20.0, 14.0]])),
    ])


def main(duration_s: float = 60.0) -> None:
    params = default_params(**{"guidance.grid_origin_x_m": 0.0, "guidance.grid_origin_y_m": 0.0,
                               "guidance.grid_width_m": 25.0, "guidance.grid_height_m": 25.0}).guidance
    guidance = GlobalGuidance(params, robot_radius_m=0.5, safety_m=1.0)
    geometry, goal = area(), np.array([12.0, 12.0])
    angles = np.linspace(-math.pi, math.pi, BEAMS, endpoint=False)
    start, end = np.array([2.0, 2.0]), np.array([18.0, 2.5])
    update_s, step_s, replan_s, per_step_s = [], [], [], []
    next_scan_t = 0.0
    steps = int(duration_s / CONTROL_PERIOD_S)
    for k in range(steps):
        t_s = k * CONTROL_PERIOD_S
        robot = start + (end - start) * (0.5 - 0.5 * math.cos(2.0 * math.pi * t_s / duration_s))
        spent = 0.0
        while next_scan_t <= t_s:
            ranges = geometry.raycast(robot, angles, RANGE_MAX_M)
            began = time.perf_counter()
            guidance.on_scan((*robot, 0.0), ranges, -math.pi, 2 * math.pi / BEAMS, 0.15, RANGE_MAX_M)
            update_s.append(time.perf_counter() - began)
            spent += update_s[-1]
            next_scan_t += SCAN_PERIOD_S
        began = time.perf_counter()
        result = guidance.step(t_s, robot, goal)
        elapsed = time.perf_counter() - began
        (replan_s if result.replan_reason else step_s).append(elapsed)
        per_step_s.append(spent + elapsed)
    layers = guidance.grid.layers()
    began = time.perf_counter()
    for _ in range(10):
        plan_path(layers, np.array([2.0, 2.0]), np.array([23.0, 23.0]), params.unknown_penalty,
                  params.snap_distance_m, guidance._graph)
    corner_plan_s = (time.perf_counter() - began) / 10
    mean_s = float(np.mean(per_step_s))
    print(f"guidance on a 25 m x 25 m grid at 0.1 m ({guidance.grid.geometry.width_cells} x "
          f"{guidance.grid.geometry.height_cells} cells), {duration_s:.0f} s, {steps} control steps")
    print(f"grid update (360 beams): median {np.median(update_s) * 1e3:.2f} ms, max {np.max(update_s) * 1e3:.2f} ms, "
          f"{len(update_s)} scans")
    print(f"step without replan (layers + sight + carrot): median {np.median(step_s) * 1e3:.2f} ms")
    print(f"step with replan: median {np.median(replan_s) * 1e3:.2f} ms, max {np.max(replan_s) * 1e3:.2f} ms, "
          f"{len(replan_s)} replans; corner-to-corner plan {corner_plan_s * 1e3:.2f} ms")
    print(f"mean guidance cost per control step: {mean_s * 1e3:.2f} ms = {mean_s / CONTROL_PERIOD_S:.2%} of the "
          f"period (target <= 5 %); worst step {max(per_step_s) * 1e3:.2f} ms")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 60.0)
