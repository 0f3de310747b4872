"""Wheel odometry with drift: what the robot's encoders report, integrated in the REP-105 ``odom`` frame.

The true body twist (v, omega) is corrupted per step by multiplicative slip noise and a constant yaw-rate
bias, then integrated from the start pose (the odom frame starts aligned with map at the start pose), so
the odometry pose drifts from the ground truth slowly and without bound, as real wheel odometry does.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from iapf_common.parameters import parameter


@dataclass(frozen=True)
class OdometryNoise:
    """Slip noise as a fraction of the speed (1-sigma) and a yaw-rate bias, declared here once: these fields are
    the sim_world parameters ``odom_<field>`` (:data:`sim_world.params.SIM_WORLD_PARAMETERS`)."""

    linear_slip_ratio: float = parameter(0.02, "Wheel odometry: 1-sigma speed error as a fraction of speed.",
                                         min_value=0.0, max_value=0.5, live=False)
    angular_slip_ratio: float = parameter(0.02, "Wheel odometry: 1-sigma turn-rate error as a fraction.",
                                          min_value=0.0, max_value=0.5, live=False)
    yaw_rate_bias_radps: float = parameter(0.0005, "Wheel odometry: constant yaw-rate bias.", min_value=-0.1,
                                           max_value=0.1, unit="rad/s", live=False)


class WheelOdometry:
    """Integrates noisy body twists into an odom-frame pose ``(x_m, y_m, yaw_rad)``."""

    def __init__(self, start_pose, noise: OdometryNoise, seed: int):
        self.pose = np.asarray(start_pose, dtype=float).copy()
        self.v_mps = 0.0
        self.omega_radps = 0.0
        self._noise = noise
        self._rng = np.random.default_rng(seed)

    def step(self, v_mps: float, omega_radps: float, dt_s: float) -> None:
        """Advance by ``dt_s`` with the true twist; the measured twist carries slip noise and bias."""
        slip_v, slip_w = self._rng.normal(0.0, 1.0, 2)
        self.v_mps = v_mps * (1.0 + self._noise.linear_slip_ratio * slip_v)
        self.omega_radps = (omega_radps * (1.0 + self._noise.angular_slip_ratio * slip_w)
                            + self._noise.yaw_rate_bias_radps)
        mid_yaw = self.pose[2] + 0.5 * self.omega_radps * dt_s
        self.pose += (self.v_mps * np.cos(mid_yaw) * dt_s, self.v_mps * np.sin(mid_yaw) * dt_s,
                      self.omega_radps * dt_s)
        self.pose[2] = (self.pose[2] + np.pi) % (2.0 * np.pi) - np.pi
