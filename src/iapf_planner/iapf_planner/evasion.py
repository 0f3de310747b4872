"""Moving obstacles in the safety layer: where they will be, and a twist that gets out of their way.

Not in Tang et al. (Sensors 2024). Eqs 23-26 react to an obstacle's motion through a force; a potential field
gives no guarantee, and a safety layer that only stops (Nav2's collision monitor, the zones and the stopping
bound of :mod:`iapf_planner.collision_monitor`) is no answer to an obstacle that approaches from behind or
the side: a robot that stops in a pedestrian's lane is hit. This is a velocity obstacle (Fiorini & Shiller
1998) for a unicycle that the obstacles do not avoid, evaluated by sampling:

* each moving obstacle point (scan points with a tracked or Tag1 velocity, base_link) moves on at its velocity;
* a candidate twist is held over ``horizon_s``: the robot follows it from its current twist within its
  acceleration limits; its time to collision is the first instant the disc of ``radius_m`` (body + margin)
  reaches a predicted point (:func:`times_to_collision`); the disc grows by ``velocity_uncertainty_mps`` per
  second of prediction, as a velocity estimated from a few scans or UWB fixes is that far off (measured: the
  tracker and Tag1 lag a pedestrian's speed by 0.1-0.3 m/s);
* the commanded twist is kept when it has no collision within the horizon; otherwise the candidate of the
  dynamic window (speeds from backing up to the top speed, turn rates both ways) that has none and is closest
  to the command is taken, or, when every candidate collides, the one that collides last
  (:func:`evasive_twist`). Stopping is a candidate like any other, so the robot stops only where stopping is
  safe. Static obstacles keep their stopping bound (the candidate's speed is capped by it along its own arc).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from iapf_planner.collision_monitor import free_distance_m, stopping_speed_mps


@dataclass(frozen=True)
class EvasionLimits:
    """The robot's disc (body + margin, m), its limits, the prediction horizon and step (s), and the candidate
    grid (``speed_count`` speeds from ``-backup_ratio * max_speed`` to ``max_speed``, ``turn_count`` turn rates)."""

    radius_m: float
    max_speed_mps: float
    max_accel_mps2: float
    max_decel_mps2: float
    max_turn_rate_radps: float
    max_angular_accel_radps2: float
    horizon_s: float
    velocity_uncertainty_mps: float = 0.2
    step_s: float = 0.1
    speed_count: int = 9
    turn_count: int = 11
    backup_ratio: float = 0.5

    def candidates(self) -> np.ndarray:
        """The (K, 2) twists ``(v, omega)`` of the dynamic window."""
        speeds = np.linspace(-self.backup_ratio * self.max_speed_mps, self.max_speed_mps, self.speed_count)
        turns = np.linspace(-self.max_turn_rate_radps, self.max_turn_rate_radps, self.turn_count)
        return np.array([(v, w) for v in np.append(speeds, 0.0) for w in np.append(turns, 0.0)])


def times_to_collision(candidates: np.ndarray, v_mps: float, omega_radps: float, points_base: np.ndarray,
                       velocity_base: np.ndarray, limits: EvasionLimits) -> np.ndarray:
    """Time (s) until the robot, following each candidate twist (K, 2) from its current twist, first touches a
    moving point (M, 2) moving at its velocity (M, 2), both in the current base_link; ``inf`` beyond the
    horizon."""
    return _times_to_collision(np.ascontiguousarray(candidates, dtype=float), float(v_mps), float(omega_radps),
                               np.ascontiguousarray(points_base, dtype=float).reshape(-1, 2),
                               np.ascontiguousarray(velocity_base, dtype=float).reshape(-1, 2),
                               limits.radius_m, limits.velocity_uncertainty_mps, limits.max_accel_mps2,
                               limits.max_decel_mps2, limits.max_angular_accel_radps2, limits.horizon_s,
                               limits.step_s)


@numba.njit(cache=True)
def _times_to_collision(candidates, v0, w0, points, velocity, radius, growth, accel, decel, angular_accel, horizon,
                        step):
    result = np.full(len(candidates), np.inf)
    steps = int(math.ceil(horizon / step - 1e-9))
    for k in range(len(candidates)):
        x = y = yaw = 0.0
        v, w = v0, w0
        for n in range(1, steps + 1):
            braking = abs(candidates[k, 0]) < abs(v) or candidates[k, 0] * v < 0.0
            dv = (decel if braking else accel) * step
            v += min(max(candidates[k, 0] - v, -dv), dv)
            dw = angular_accel * step
            w += min(max(candidates[k, 1] - w, -dw), dw)
            yaw += w * step
            x += v * math.cos(yaw) * step
            y += v * math.sin(yaw) * step
            t = n * step
            radius_sq = (radius + growth * t) ** 2
            hit = False
            for j in range(len(points)):
                dx = points[j, 0] + velocity[j, 0] * t - x
                dy = points[j, 1] + velocity[j, 1] * t - y
                if dx * dx + dy * dy < radius_sq:
                    hit = True
                    break
            if hit:
                result[k] = t
                break
    return result


def evasive_twist(v_cmd_mps: float, omega_cmd_radps: float, v_mps: float, omega_radps: float,
                  moving_points_base: np.ndarray, moving_velocity_base: np.ndarray, static_points_base: np.ndarray,
                  limits: EvasionLimits, decel_mps2: float, reaction_time_s: float) -> tuple[float, float, bool]:
    """The commanded twist when it does not collide with a moving point within the horizon, else the closest
    candidate that does not (or the one colliding last); ``True`` when it evaded. Each candidate's speed is
    first capped by the stopping bound on the static points along its own arc."""
    if len(moving_points_base) == 0:
        return v_cmd_mps, omega_cmd_radps, False
    command = np.array([[v_cmd_mps, omega_cmd_radps]])
    if math.isinf(times_to_collision(command, v_mps, omega_radps, moving_points_base, moving_velocity_base,
                                     limits)[0]):
        return v_cmd_mps, omega_cmd_radps, False
    candidates = limits.candidates()
    for row in candidates:
        if row[0]:
            free_m = free_distance_m(static_points_base, limits.radius_m, row[0], row[1])
            row[0] = math.copysign(min(abs(row[0]), stopping_speed_mps(free_m, decel_mps2, reaction_time_s)), row[0])
    ttc = times_to_collision(candidates, v_mps, omega_radps, moving_points_base, moving_velocity_base, limits)
    distance = (np.abs(candidates[:, 0] - v_cmd_mps) / limits.max_speed_mps
                + np.abs(candidates[:, 1] - omega_cmd_radps) / limits.max_turn_rate_radps)
    best = int(np.lexsort((distance, -np.minimum(ttc, limits.horizon_s)))[0])
    return float(candidates[best, 0]), float(candidates[best, 1]), True
