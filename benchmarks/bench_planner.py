"""Cost of one planner step vs the number of obstacle points, IAPF vs APF (paper: 0.1 s sampling time).

Points are a lidar-like ring around the robot (a 360 degree scan of walls at 1.2-2.4 m, so every point is within
R0 and the grouping and both force sums see them all). For each count (90, 180, 360, 720, 1440) prints the
median step time of APF and IAPF, their ratio, and IAPF's share of the 0.1 s control period.
Targets: IAPF on 1440 points within 1 % of the control period and within 3x APF.
Usage: python benchmarks/bench_planner.py [steps]
"""
import sys
import time

import numpy as np

from iapf_planner.params import default_params
from iapf_planner.potential.planner import Planner, PlannerInput

POINT_COUNTS = (90, 180, 360, 720, 1440)
CONTROL_PERIOD_S = 0.1


def ring_points(count: int, rng: np.random.Generator) -> np.ndarray:
    angles = np.linspace(-np.pi, np.pi, count, endpoint=False)
    ranges = 1.8 + 0.6 * np.sin(3.0 * angles) + rng.normal(0.0, 0.01, count)
    return np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])


def median_step_s(algorithm: str, points: np.ndarray, steps: int) -> float:
    planner = Planner(default_params(algorithm=algorithm))
    times = []
    for k in range(steps):
        inputs = PlannerInput(0.1 * k, np.zeros(2), 0.0, np.array([0.2, 0.0]), np.zeros(2), np.array([20.0, 1.0]),
                              np.zeros(2), np.zeros(2), points, np.zeros_like(points), np.zeros_like(points))
        start = time.perf_counter()
        planner.step(inputs)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main(steps: int = 300) -> None:
    rng = np.random.default_rng(0)
    print(f"planner step, median of {steps} steps")
    print(f"{'points':>6} {'APF ms':>8} {'IAPF ms':>8} {'IAPF/APF':>9} {'IAPF/period':>12}")
    for count in POINT_COUNTS:
        points = ring_points(count, rng)
        apf_s, iapf_s = median_step_s("apf", points, steps), median_step_s("iapf", points, steps)
        print(f"{count:>6} {apf_s * 1e3:>8.3f} {iapf_s * 1e3:>8.3f} {iapf_s / apf_s:>9.2f} "
              f"{iapf_s / CONTROL_PERIOD_S:>11.2%}")
    print(f"targets at 1440 points: IAPF/period <= 1 % ({iapf_s / CONTROL_PERIOD_S:.2%}), "
          f"IAPF/APF <= 3 ({iapf_s / apf_s:.2f})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 300)
