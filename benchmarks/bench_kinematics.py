"""IK solve time of both legs per control step vs the control period (foot mode gait, warm-started).

Prints the mean, median, p99 and max of one closed-loop Pinocchio IK of both legs
(:func:`iapf_bringup.evaluation.speed.ik_step_times_s`), and their ratio to the 0.1 s control period (paper: 0.1 s
sampling time). Usage: python benchmarks/bench_kinematics.py [steps]
"""
import sys

import numpy as np

from iapf_bringup.evaluation.speed import CONTROL_PERIOD_S, ik_step_times_s


def main(steps: int = 600) -> None:
    times_s = ik_step_times_s(steps)
    print(f"IK both legs per control step over {steps} foot-mode steps: mean {times_s.mean() * 1e3:.3f} ms, "
          f"median {np.median(times_s) * 1e3:.3f} ms, p99 {np.percentile(times_s, 99) * 1e3:.3f} ms, "
          f"max {times_s.max() * 1e3:.3f} ms")
    print(f"ratio to the {CONTROL_PERIOD_S} s control period: mean {times_s.mean() / CONTROL_PERIOD_S:.4f}, "
          f"max {times_s.max() / CONTROL_PERIOD_S:.4f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 600)
