"""Unicycle model of the wheel-foot robot in wheel mode (paper Section 6: body radius r = 0.5 m, Table 1).

The planner's Twist (v, omega) drives a unicycle whose physical limits are part of the simulation: the
commanded speed and turn rate saturate at the robot's maxima and change at most by the acceleration limits
per step, the linear speed by the braking limit while it falls (this is actuator physics, not parameter
clamping). Within one fixed step the velocities are
constant and the pose follows the exact circular arc (straight line when omega = 0).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

_STRAIGHT_OMEGA_RADPS = 1e-9


def wrap_angle(angle_rad: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class RobotLimits:
    """Physical limits of the robot (speeds are magnitudes; reverse driving is allowed up to the same speed)."""

    max_speed_mps: float = 1.0
    max_turn_rate_radps: float = 2.0
    max_accel_mps2: float = 1.0
    max_angular_accel_radps2: float = 4.0
    max_decel_mps2: float = 1.0
    """Braking: the limit while the speed's magnitude falls (``max_accel_mps2`` while it grows)."""

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"robot limit {name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True)
class RobotState:
    """Pose ``(x_m, y_m, yaw_rad)``, body velocities and the tangential acceleration of the last step."""

    x_m: float
    y_m: float
    yaw_rad: float
    v_mps: float = 0.0
    omega_radps: float = 0.0
    accel_mps2: float = 0.0

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m])

    @property
    def pose(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.yaw_rad])

    @property
    def heading_xy(self) -> np.ndarray:
        return np.array([math.cos(self.yaw_rad), math.sin(self.yaw_rad)])

    @property
    def velocity_xy(self) -> np.ndarray:
        """Map-frame velocity (m/s)."""
        return self.v_mps * self.heading_xy

    @property
    def acceleration_xy(self) -> np.ndarray:
        """Map-frame acceleration (m/s^2): tangential ``accel`` plus centripetal ``v * omega``."""
        normal = np.array([-math.sin(self.yaw_rad), math.cos(self.yaw_rad)])
        return self.accel_mps2 * self.heading_xy + self.v_mps * self.omega_radps * normal


def _toward(current: float, target: float, max_change: float) -> float:
    return current + min(max(target - current, -max_change), max_change)


class UnicycleRobot:
    """A disc robot of ``radius_m`` driven by (v, omega) commands with :class:`RobotLimits`."""

    def __init__(self, radius_m: float, limits: RobotLimits, start: RobotState) -> None:
        if not (math.isfinite(radius_m) and radius_m > 0.0):
            raise ValueError(f"robot radius_m must be finite and > 0, got {radius_m!r}")
        self.radius_m = float(radius_m)
        self.limits = limits
        self.state = start

    def step(self, v_cmd_mps: float, omega_cmd_radps: float, dt_s: float) -> RobotState:
        """Apply a command for ``dt_s`` seconds and return the new state."""
        if not (math.isfinite(v_cmd_mps) and math.isfinite(omega_cmd_radps)):
            raise ValueError(f"command must be finite, got v={v_cmd_mps!r}, omega={omega_cmd_radps!r}")
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        limits, state = self.limits, self.state
        v_target = min(max(v_cmd_mps, -limits.max_speed_mps), limits.max_speed_mps)
        omega_target = min(max(omega_cmd_radps, -limits.max_turn_rate_radps), limits.max_turn_rate_radps)
        braking = abs(v_target) < abs(state.v_mps) or v_target * state.v_mps < 0.0
        v = _toward(state.v_mps, v_target, (limits.max_decel_mps2 if braking else limits.max_accel_mps2) * dt_s)
        omega = _toward(state.omega_radps, omega_target, limits.max_angular_accel_radps2 * dt_s)
        x, y, yaw = arc_pose(state.x_m, state.y_m, state.yaw_rad, v, omega, dt_s)
        self.state = replace(state, x_m=x, y_m=y, yaw_rad=yaw, v_mps=v, omega_radps=omega,
                             accel_mps2=(v - state.v_mps) / dt_s)
        return self.state


def arc_pose(x_m: float, y_m: float, yaw_rad: float, v_mps: float, omega_radps: float,
             dt_s: float) -> tuple[float, float, float]:
    """Exact unicycle pose after ``dt_s`` at constant ``v`` and ``omega``."""
    if abs(omega_radps) < _STRAIGHT_OMEGA_RADPS:
        return (x_m + v_mps * dt_s * math.cos(yaw_rad), y_m + v_mps * dt_s * math.sin(yaw_rad), yaw_rad)
    yaw_end = yaw_rad + omega_radps * dt_s
    radius = v_mps / omega_radps
    return (x_m + radius * (math.sin(yaw_end) - math.sin(yaw_rad)),
            y_m - radius * (math.cos(yaw_end) - math.cos(yaw_rad)),
            wrap_angle(yaw_end))
