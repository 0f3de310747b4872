"""Moving obstacles in the safety layer: where they will be, and a twist that gets out of their way.

Not in Tang et al. (Sensors 2024). Eqs 23-26 react to an obstacle's motion through a force; a potential field
gives no guarantee, and a safety layer that only stops (Nav2's collision monitor, the zones and the stopping
bound of :mod:`iapf_planner.safety.collision_monitor`) is no answer to an obstacle that approaches from behind or
the side: a robot that stops in a pedestrian's lane is hit. This is a velocity obstacle (Fiorini & Shiller
1998) for a unicycle that the obstacles do not avoid, evaluated on motion primitives:

* each moving obstacle point (scan points with a tracked or Tag1 velocity, base_link) moves on at its velocity;
  its disc grows by ``velocity_uncertainty_mps`` per second of prediction (a velocity estimated from a few scans
  or UWB fixes is that far off);
* a primitive is a speed and a heading change (up to a half turn either way): the robot turns toward the new
  heading (the planner's heading control: ``heading_gain``, the turn-rate and acceleration limits) while it
  changes to the speed, then holds both; its time to collision is the first instant the disc of ``radius_m``
  (body + margin) reaches a predicted point within ``horizon_s`` (:func:`times_to_collision`). Unlike a twist
  held constant, a primitive can leave a lane sideways and go on straight, which is how a robot slower than a
  pedestrian gets out of its way (running ahead of it only delays the hit);
* the command is kept while its first contact is more than ``takeover_s`` ahead (default the horizon; the
  planner's 3 s, ``evasion_takeover_s``): far conflicts are the planner's (its moving-obstacle term), and an
  evasion that takes over for every contact within the horizon throws a potential field off its course (the
  arena: README.md, "The takeover time"); the escapes are still rolled out over the whole horizon;
* once it takes over, the least costly collision-free primitive is taken, the command itself
  being one: its distance to the command plus ``commitment`` times its distance to the primitive taken at the
  previous step (an evasion that changes its mind every step, or hands back to the planner and takes over again,
  leaves the robot where it was; so an evasion eases back into the command). When every primitive collides, the
  one that comes least deep into the predicted obstacle over the horizon (largest minimum clearance) is taken:
  colliding last would favour running ahead of a faster walker. Its first twist is the command
  (:func:`evasive_twist`). Stopping is a primitive like any other, so the robot stops only where stopping is
  safe;
* static obstacles (the scan points that do not move) enter twice: a primitive's speed is capped by the stopping
  bound along its first arc, and its rollout must also keep the disc of ``static_radius_m`` (body + the stop
  zone's margin) clear of them for the whole horizon. The first alone lets an escape at the platform's top
  speed pass when its first arc is free and its straight continuation runs into a wall: the robot then turned
  toward the wall, was capped, chose again, and dithered in the lane (``arena_variant_09``, hit from behind; and
  the unit tests' walls). The planner's own command is rolled out against the moving points only: near static
  obstacles the planner and the stopping bound answer for it, so the evasion takes over only for a moving
  obstacle.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Optional

import numba
import numpy as np

from iapf_planner.safety.collision_monitor import free_distance_on_arc, stopping_speed_mps


@dataclass(frozen=True)
class EvasionLimits:
    """The robot's disc (body + margin, m), its limits and heading gain, the prediction horizon and step (s),
    and the primitives (``speed_count`` speeds from ``-backup_ratio * max_speed`` to ``max_speed``,
    ``turn_count`` heading changes in [-pi, pi]). ``static_radius_m`` is the disc kept from static points
    (default ``radius_m``)."""

    radius_m: float
    max_speed_mps: float
    max_accel_mps2: float
    max_decel_mps2: float
    max_turn_rate_radps: float
    max_angular_accel_radps2: float
    horizon_s: float
    velocity_uncertainty_mps: float = 0.1
    heading_gain: float = 2.0
    step_s: float = 0.1
    speed_count: int = 7
    turn_count: int = 13
    backup_ratio: float = 0.5
    commitment: float = 0.5
    static_radius_m: Optional[float] = None
    takeover_s: Optional[float] = None

    @property
    def takeover_time_s(self) -> float:
        """The command is kept while its first contact is later than this (default: the horizon)."""
        return self.horizon_s if self.takeover_s is None else self.takeover_s

    @property
    def static_contact_m(self) -> float:
        return self.radius_m if self.static_radius_m is None else self.static_radius_m

    def primitives(self) -> np.ndarray:
        """The (K, 2) primitives ``(speed m/s, heading change rad)``, stopping included (a new array: callers
        cap it in place)."""
        return _primitive_table(self).copy()

    def first_twist(self, primitive) -> tuple[float, float]:
        """The twist a primitive commands now: its speed, the heading control's turn rate."""
        return float(primitive[0]), _clamp(self.heading_gain * float(primitive[1]), self.max_turn_rate_radps)


@functools.cache
def _primitive_table(limits: EvasionLimits) -> np.ndarray:
    speeds = np.append(np.linspace(-limits.backup_ratio * limits.max_speed_mps, limits.max_speed_mps,
                                   limits.speed_count), 0.0)
    turns = np.append(np.linspace(-math.pi, math.pi, limits.turn_count), 0.0)
    return np.array([(v, turn) for v in speeds for turn in turns])


def _clamp(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


_NO_POINTS = np.zeros((0, 2))


def _rollout_arguments(primitives, v_mps, omega_radps, points_base, velocity_base, still_points_base,
                       limits: EvasionLimits) -> tuple:
    """The rollout kernels' arguments: contiguous float arrays (the moving points, then the still ones at zero
    velocity and zero growth; each point's contact distance) and the limits as numbers."""
    moving = np.asarray(points_base, dtype=float).reshape(-1, 2)
    still = np.asarray(still_points_base, dtype=float).reshape(-1, 2)
    points = np.ascontiguousarray(np.vstack([moving, still]))
    velocity = np.ascontiguousarray(np.vstack([np.asarray(velocity_base, dtype=float).reshape(-1, 2),
                                               np.zeros_like(still)]))
    radius = np.concatenate([np.full(len(moving), limits.radius_m), np.full(len(still), limits.static_contact_m)])
    growth = np.concatenate([np.full(len(moving), limits.velocity_uncertainty_mps), np.zeros(len(still))])
    return (np.ascontiguousarray(primitives, dtype=float), float(v_mps), float(omega_radps), points, velocity,
            radius, growth, limits.max_accel_mps2, limits.max_decel_mps2, limits.max_turn_rate_radps,
            limits.max_angular_accel_radps2, limits.heading_gain, limits.horizon_s, limits.step_s)


def times_to_collision(primitives: np.ndarray, v_mps: float, omega_radps: float, points_base: np.ndarray,
                       velocity_base: np.ndarray, limits: EvasionLimits,
                       still_points_base: np.ndarray = _NO_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Time (s) until the robot, following each primitive (K, 2) from its current twist, first touches a
    moving point (M, 2) moving at its velocity (M, 2) or a still point (S, 2), all in the current base_link
    (``inf`` beyond the horizon), and its smallest clearance (m, negative inside) from the grown discs over the
    horizon."""
    return _times_to_collision(*_rollout_arguments(primitives, v_mps, omega_radps, points_base, velocity_base,
                                                   still_points_base, limits))


def first_contacts(primitives: np.ndarray, v_mps: float, omega_radps: float, points_base: np.ndarray,
                   velocity_base: np.ndarray, limits: EvasionLimits, still_points_base: np.ndarray = _NO_POINTS,
                   until_free: bool = False) -> np.ndarray:
    """The times to collision of :func:`times_to_collision` alone, each rollout ending at its first contact;
    ``until_free``: the primitives after the first collision-free one are not rolled out (NaN)."""
    return _first_contacts(*_rollout_arguments(primitives, v_mps, omega_radps, points_base, velocity_base,
                                               still_points_base, limits), until_free)


@numba.njit(cache=True)
def _advance(target_v, target_yaw, v, w, x, y, yaw, accel, decel, turn_rate, angular_accel, heading_gain, step):
    """One step of a primitive's rollout: the new speed, turn rate, position and heading."""
    braking = abs(target_v) < abs(v) or target_v * v < 0.0
    dv = (decel if braking else accel) * step
    v += min(max(target_v - v, -dv), dv)
    wanted = min(max(heading_gain * (target_yaw - yaw), -turn_rate), turn_rate)
    dw = angular_accel * step
    w += min(max(wanted - w, -dw), dw)
    yaw += w * step
    return v, w, x + v * math.cos(yaw) * step, y + v * math.sin(yaw) * step, yaw


@numba.njit(cache=True)
def _squared_distance(points, velocity, j, t, x, y):
    """Squared distance from ``(x, y)`` to point ``j`` moved on at its velocity for ``t`` s."""
    dx = points[j, 0] + velocity[j, 0] * t - x
    dy = points[j, 1] + velocity[j, 1] * t - y
    return dx * dx + dy * dy


@numba.njit(cache=True)
def _closing_speeds(velocity, growth):
    """Per point, how fast (m/s) its gap to the robot can shrink apart from the robot's own speed: its speed plus
    the growth of its disc."""
    speeds = np.empty(len(velocity))
    for j in range(len(velocity)):
        speeds[j] = math.hypot(velocity[j, 0], velocity[j, 1]) + growth[j]
    return speeds


@numba.njit(cache=True)
def _next_look(n, margin_m, closing_m, steps):
    """The next step at which a point ``margin_m`` above the threshold that matters must be looked at again, its
    gap shrinking by at most ``closing_m`` per step (never, beyond ``steps``, when it cannot shrink)."""
    if closing_m <= 0.0:
        return steps + 1
    return n + max(1, int(0.999 * margin_m / closing_m))


@numba.njit(cache=True)
def _first_contacts(primitives, v0, w0, points, velocity, radius, growth, accel, decel, turn_rate, angular_accel,
                    heading_gain, horizon, step, until_free):
    """:func:`_times_to_collision`'s times, with conservative advancement: per step the gap to a point shrinks by
    at most ``(top robot speed of the primitive + point speed + its growth) * step``, so a point at gap ``g`` is
    not looked at again for ``g`` over that many steps (a lower bound, so the same contacts are found)."""
    result = np.full(len(primitives), np.inf)
    steps = int(math.ceil(horizon / step - 1e-9))
    point_speed = _closing_speeds(velocity, growth)
    next_look = np.empty(len(points), dtype=np.int64)
    for k in range(len(primitives)):
        target_v, target_yaw = primitives[k, 0], primitives[k, 1]
        top_speed = max(abs(v0), abs(target_v))
        x = y = yaw = 0.0
        v, w = v0, w0
        next_look[:] = 1
        for n in range(1, steps + 1):
            v, w, x, y, yaw = _advance(target_v, target_yaw, v, w, x, y, yaw, accel, decel, turn_rate,
                                       angular_accel, heading_gain, step)
            t = n * step
            for j in range(len(points)):
                if next_look[j] > n:
                    continue
                gap = math.sqrt(_squared_distance(points, velocity, j, t, x, y)) - (radius[j] + growth[j] * t)
                if gap < 0.0:
                    result[k] = t
                    break
                next_look[j] = _next_look(n, gap, (top_speed + point_speed[j]) * step, steps)
            if result[k] < np.inf:
                break
        if until_free and result[k] == np.inf:
            result[k + 1:] = np.nan
            break
    return result


@numba.njit(cache=True)
def _times_to_collision(primitives, v0, w0, points, velocity, radius, growth, accel, decel, turn_rate,
                        angular_accel, heading_gain, horizon, step):
    """Each primitive's first contact and smallest gap over the horizon, with the bound of
    :func:`_first_contacts` against the smallest gap found so far: a point at gap ``g`` cannot come below the
    running minimum ``m`` for ``(g - m)`` over its closing distance per step, so it is not looked at again
    before (the minimum only falls, and the first contact is the first step the minimum is negative)."""
    result = np.full(len(primitives), np.inf)
    clearance = np.full(len(primitives), np.inf)
    steps = int(math.ceil(horizon / step - 1e-9))
    point_speed = _closing_speeds(velocity, growth)
    next_look = np.empty(len(points), dtype=np.int64)
    for k in range(len(primitives)):
        target_v, target_yaw = primitives[k, 0], primitives[k, 1]
        top_speed = max(abs(v0), abs(target_v))
        x = y = yaw = 0.0
        v, w = v0, w0
        next_look[:] = 1
        for n in range(1, steps + 1):
            v, w, x, y, yaw = _advance(target_v, target_yaw, v, w, x, y, yaw, accel, decel, turn_rate,
                                       angular_accel, heading_gain, step)
            t = n * step
            for j in range(len(points)):
                if next_look[j] > n:
                    continue
                gap = math.sqrt(_squared_distance(points, velocity, j, t, x, y)) - (radius[j] + growth[j] * t)
                clearance[k] = min(clearance[k], gap)
                next_look[j] = _next_look(n, gap - clearance[k], (top_speed + point_speed[j]) * step, steps)
            if clearance[k] < 0.0 and result[k] == np.inf:
                result[k] = t
    return result, clearance


def _command_primitive(v_cmd_mps: float, omega_cmd_radps: float, limits: EvasionLimits) -> np.ndarray:
    """The primitive that continues a twist: its speed and the heading change its turn rate asks for."""
    return np.array([v_cmd_mps, omega_cmd_radps / limits.heading_gain])


def evasive_twist(v_cmd_mps: float, omega_cmd_radps: float, v_mps: float, omega_radps: float,
                  moving_points_base: np.ndarray, moving_velocity_base: np.ndarray, static_points_base: np.ndarray,
                  limits: EvasionLimits, decel_mps2: float, reaction_time_s: float) -> tuple[float, float, bool]:
    """The commanded twist when it does not collide with a moving point within the takeover time, else the first
    twist of the best primitive (module docstring); ``True`` when it evaded. ``(v_mps, omega_radps)`` is the
    robot's twist now (the previous command). The evasive primitives are capped by the stopping bound against
    every point where it is now (a tracker's velocity on a static cluster can be wrong: in clutter, occlusion
    moves a cluster's centroid) and rolled out against the static points too; the command only against the
    moving ones (the planner and the stopping bound answer for it near static obstacles)."""
    if len(moving_points_base) == 0:
        return v_cmd_mps, omega_cmd_radps, False
    command = _command_primitive(v_cmd_mps, omega_cmd_radps, limits)
    moving = (v_mps, omega_radps, moving_points_base, moving_velocity_base, limits)
    if first_contacts(command[None], *moving)[0] > limits.takeover_time_s:
        return v_cmd_mps, omega_cmd_radps, False
    primitives = limits.primitives()
    _cap_speeds(primitives, *_nearest_first(np.vstack([static_points_base, moving_points_base])), limits.radius_m,
                limits.heading_gain, limits.max_turn_rate_radps, decel_mps2, reaction_time_s)
    previous = _command_primitive(v_mps, omega_radps, limits)
    cost = _distance(limits, primitives, command) + limits.commitment * _distance(limits, primitives, previous)
    cheapest_first = np.argsort(cost, kind="stable")   # the first free one of these is the cheapest free one
    free = np.flatnonzero(np.isinf(first_contacts(primitives[cheapest_first], *moving, static_points_base,
                                                  until_free=True)))
    if len(free):
        return (*limits.first_twist(primitives[cheapest_first[free[0]]]), True)
    candidates = np.vstack([command, primitives])
    clearance_m = times_to_collision(candidates, *moving, static_points_base)[1]
    return (*limits.first_twist(candidates[int(np.argmax(clearance_m))]), True)


def _nearest_first(points_base) -> tuple[np.ndarray, np.ndarray]:
    """The points (N, 2) sorted by distance from the origin, and their squared distances."""
    points = np.ascontiguousarray(points_base, dtype=float).reshape(-1, 2)
    squared = np.einsum("ij,ij->i", points, points)
    order = np.argsort(squared, kind="stable")
    return np.ascontiguousarray(points[order]), squared[order]


@numba.njit(cache=True)
def _cap_speeds(primitives, points, squared_distances, radius_m, heading_gain, max_turn_rate, decel_mps2,
                reaction_time_s):
    """Each moving primitive's speed capped, in place, by the stopping bound along the arc of its first twist
    (:func:`~iapf_planner.safety.collision_monitor.free_distance_m` to the static ``points``, nearest first, with their
    ``squared_distances``: :func:`_nearest_first`). Only the points nearer than the disc plus the primitive's
    stopping distance can cap it (the free distance to a point is at least its distance less the radius), so a
    prefix is searched; a small margin keeps the rounding of the bound out of the cut."""
    for k in range(len(primitives)):
        v = primitives[k, 0]
        if v == 0.0:
            continue
        reach_m = radius_m + 1.01 * (abs(v) * reaction_time_s + v * v / (2.0 * decel_mps2)) + 1e-3
        near = np.searchsorted(squared_distances, reach_m * reach_m, side="right")
        omega = min(max(heading_gain * primitives[k, 1], -max_turn_rate), max_turn_rate)
        free_m = free_distance_on_arc(points[:near], radius_m, -1.0 if v < 0.0 else 1.0, omega / v)
        primitives[k, 0] = math.copysign(min(abs(v), stopping_speed_mps(free_m, decel_mps2, reaction_time_s)), v)


def _distance(limits: EvasionLimits, primitives: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Distance of each primitive from a reference primitive, speed over the top speed, heading over pi."""
    return (np.abs(primitives[:, 0] - reference[0]) / limits.max_speed_mps
            + np.abs(primitives[:, 1] - reference[1]) / math.pi)
