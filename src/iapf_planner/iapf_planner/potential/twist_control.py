"""Resultant force -> unicycle twist: the robot moves along the resultant force (Section 5, Table 1).

Heading error ``err`` between the force direction and the robot yaw gives ``omega = heading_gain * err``;
the speed is ``V * max(0, cos(err))``, zero when ``|err|`` exceeds the turn-in-place threshold. ``V`` is the
paper's constant V_rob (``speed_mode = constant``), or a regulated speed (:func:`regulated_speed`, the
heuristics of Nav2's regulated pure pursuit in physical form: curvature, obstacle proximity, goal approach).
Turn-rate and linear/angular acceleration limits (the linear one braking at the robot's braking limit) apply
to every command, stopping included.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np


def _clamp(value: float, limit: float) -> float:
    """``value`` limited to ``[-limit, limit]`` (plain floats: ``np.clip`` costs microseconds on a scalar)."""
    return float(min(max(value, -limit), limit))


@dataclass(frozen=True)
class SpeedRegulation:
    """Limits of the regulated speed (Nav2 regulated pure pursuit's heuristics, as physical quantities).

    ``max_lateral_accel_mps2``: curvature, ``v |omega| <= a_lat``; ``proximity_slowdown_m``: below this body
    clearance the speed falls in proportion to the clearance; ``approach_decel_mps2``: the speed allows
    stopping at the goal at this deceleration, ``v <= sqrt(2 a d_goal)``; ``min_speed_mps``: the floor of these
    three (the collision monitor's stopping bound still applies after them).
    """

    min_speed_mps: float
    proximity_slowdown_m: float
    max_lateral_accel_mps2: float
    approach_decel_mps2: float


def regulated_speed(cruise_mps: float, omega_radps: float, clearance_m: float, goal_distance_m: float,
                    regulation: SpeedRegulation) -> float:
    """The cruise speed reduced for the turn rate (curvature), the body clearance and the goal distance, and
    kept at or above the regulation floor (never above ``cruise_mps``)."""
    speed = cruise_mps
    if omega_radps:
        speed = min(speed, regulation.max_lateral_accel_mps2 / abs(omega_radps))
    if clearance_m < regulation.proximity_slowdown_m:
        speed = min(speed, cruise_mps * max(0.0, clearance_m) / regulation.proximity_slowdown_m)
    speed = min(speed, math.sqrt(2.0 * regulation.approach_decel_mps2 * max(0.0, goal_distance_m)))
    return min(cruise_mps, max(speed, regulation.min_speed_mps))


class TwistController:
    """Stateful (last command, for the acceleration limits) force-to-twist conversion; ``regulation`` None
    drives at the constant ``speed_mps`` (the paper)."""

    def __init__(self, speed_mps: float, heading_gain: float, turn_in_place_rad: float, max_turn_rate_radps: float,
                 max_linear_accel_mps2: float, max_angular_accel_radps2: float, period_s: float,
                 max_linear_decel_mps2: Optional[float] = None, regulation: Optional[SpeedRegulation] = None):
        self._speed_mps = speed_mps
        self._heading_gain = heading_gain
        self._turn_in_place_rad = turn_in_place_rad
        self._max_turn_rate_radps = max_turn_rate_radps
        self._max_accel_mps2 = max_linear_accel_mps2
        self._max_decel_mps2 = max_linear_accel_mps2 if max_linear_decel_mps2 is None else max_linear_decel_mps2
        self._max_angular_accel_radps2 = max_angular_accel_radps2
        self._period_s = period_s
        self._regulation = regulation
        self.reset()

    def reset(self) -> None:
        self.v_mps = 0.0
        self.omega_radps = 0.0

    def _limited(self, v_mps: float, omega_radps: float, dt_s: float | None) -> tuple[float, float]:
        dt_s = self._period_s if dt_s is None else dt_s
        braking = abs(v_mps) < abs(self.v_mps) or v_mps * self.v_mps < 0.0
        max_dv = (self._max_decel_mps2 if braking else self._max_accel_mps2) * dt_s
        self.v_mps += _clamp(v_mps - self.v_mps, max_dv)
        self.omega_radps += _clamp(omega_radps - self.omega_radps, self._max_angular_accel_radps2 * dt_s)
        return self.v_mps, self.omega_radps

    def stop(self, dt_s: float | None = None) -> tuple[float, float]:
        """Decelerate toward zero within the limits; ``dt_s`` since the last command (default one period)."""
        return self._limited(0.0, 0.0, dt_s)

    def follow(self, force_xy: np.ndarray, yaw_rad: float, dt_s: float | None = None, clearance_m: float = math.inf,
               goal_distance_m: float = math.inf) -> tuple[float, float]:
        """``(v_mps, omega_radps)`` steering the robot along ``force_xy``; stops for a zero force. The regulated
        speed uses the body clearance (m) and the distance to the goal (m)."""
        force_x, force_y = float(force_xy[0]), float(force_xy[1])
        if not (force_x or force_y):
            return self.stop(dt_s)
        error = math.remainder(math.atan2(force_y, force_x) - yaw_rad, 2.0 * math.pi)
        omega = _clamp(self._heading_gain * error, self._max_turn_rate_radps)
        if abs(error) > self._turn_in_place_rad:
            return self._limited(0.0, omega, dt_s)
        cruise = self._speed_mps
        if self._regulation is not None:
            cruise = regulated_speed(cruise, omega, clearance_m, goal_distance_m, self._regulation)
        return self._limited(cruise * max(0.0, math.cos(error)), omega, dt_s)
