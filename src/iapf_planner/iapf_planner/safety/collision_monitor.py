"""Stop and slowdown zones on the raw laser scan, independent of the potential field (safety layer).

Not part of Tang et al. (Sensors 2024): the paper's planner keeps the robot away from obstacles only through
the repulsion (Eqs 3-4, 11-12) computed from grouped obstacles, so a gap in the field (a goal next to an
obstacle, where Eq 11's factor vanishes) or an estimation error can drive the body into an obstacle. This is
Nav2's ``collision_monitor`` in its ``stop`` / ``slowdown`` forms: zones around the robot, a zone is active
when at least ``min_points`` raw scan points lie in it; the stop zone zeroes the linear velocity (turning in
place stays allowed, harmless for a round body), the slowdown zone scales it by a ratio.

Zones are sectors of a circle centred on base_link, in the direction of travel (ahead for v >= 0, behind for
v < 0), ``half_angle_rad`` either side of it: radius ``robot_radius + stop_margin`` and ``robot_radius +
slowdown_margin``. Points are the raw ranges in the laser frame moved into base_link by the mount; REP-117
``-inf`` (closer than range_min) counts as a point at range_min, ``+inf`` and NaN as no point.

The stopping bound (Nav2's ``approach`` action in physical form): the free distance ``d`` the disc of radius
``robot_radius + stop_margin`` can travel along the commanded arc (curvature ``omega / v``) before it touches a
point (:func:`free_distance_m`, exact for a circular or straight path), and the speed is limited to the
largest ``v`` that stops within it after a reaction time ``t`` at the braking limit ``a``:
``v t + v^2 / (2 a) <= d`` (:func:`stopping_speed_mps`). The cap holds for the arc commanded now; as the robot
brakes only at ``a`` from the speed it has, the turn is also kept to arcs it can still stop on from its
current speed (:func:`stoppable_turn`).

The frame changes of the points are :mod:`iapf_common.frames`'s (numba-compiled loops); the zones' sector test
and the stopping bound's kernels here are compiled with numba too (``@numba.njit(cache=True)``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from iapf_common.frames import transform_points

from iapf_planner.perception.scan import scan_returns

CLEAR, SLOWDOWN, STOP, APPROACH, EVADE = "clear", "slowdown", "stop", "approach", "evade"


@dataclass(frozen=True)
class StoppingBound:
    """The braking limit (m/s^2) and the reaction time (s) of the stopping bound."""

    decel_mps2: float
    reaction_time_s: float


@dataclass(frozen=True)
class CollisionZones:
    """Zone geometry (m, rad), the activation threshold (points) and the stopping bound (None: off)."""

    robot_radius_m: float
    stop_margin_m: float
    slowdown_margin_m: float
    slowdown_ratio: float
    half_angle_rad: float
    min_points: int
    stopping: StoppingBound | None = None

    @property
    def stop_radius_m(self) -> float:
        return self.robot_radius_m + self.stop_margin_m

    @property
    def slowdown_radius_m(self) -> float:
        return self.robot_radius_m + self.slowdown_margin_m


def raw_scan_points_base(ranges_m: np.ndarray, angle_min_rad: float, angle_increment_rad: float,
                         range_min_m: float, range_max_m: float, laser_mount_xyyaw) -> np.ndarray:
    """base_link points (N, 2) of the scan's returns, ``-inf`` (too close) placed at ``range_min_m``."""
    ranges = np.ascontiguousarray(ranges_m, dtype=float)
    index, distance, _ = scan_returns(ranges, float(range_min_m), float(range_max_m), True)
    bearing = angle_min_rad + angle_increment_rad * index
    local = np.column_stack([distance * np.cos(bearing), distance * np.sin(bearing)])
    return transform_points(laser_mount_xyyaw, local)


def points_in_sector(points_base: np.ndarray, radius_m: float, direction: float, half_angle_rad: float) -> int:
    """How many base_link points lie within ``radius_m`` and ``half_angle_rad`` of ``+x`` (direction +1) or
    ``-x`` (direction -1)."""
    return int(np.count_nonzero(_sector_distances_m(points_base, direction, half_angle_rad) < radius_m))


def _sector_distances_m(points_base: np.ndarray, direction: float, half_angle_rad: float) -> np.ndarray:
    """Distances (m) from base_link of the points within ``half_angle_rad`` of ``+x`` (direction +1) or ``-x``
    (direction -1), so several zone radii can be tested on one pass over the points."""
    return _sector_kernel(np.asarray(points_base, dtype=float).reshape(-1, 2), float(np.sign(direction)),
                          float(half_angle_rad))


@numba.njit(cache=True)
def _sector_kernel(points, sign, half_angle_rad):
    """:func:`_sector_distances_m` with the direction's sign (+1, -1)."""
    distances = np.empty(len(points))
    count = 0
    for i in range(len(points)):
        x, y = points[i, 0] * sign, points[i, 1] * sign
        if abs(math.atan2(y, x)) <= half_angle_rad:
            distances[count] = math.hypot(x, y)
            count += 1
    return distances[:count]


def zone_state(points_base: np.ndarray, zones: CollisionZones, direction: float) -> str:
    """``stop``, ``slowdown`` or ``clear`` for travel in ``direction`` (+1 ahead, -1 backward)."""
    distances_m = _sector_distances_m(points_base, direction, zones.half_angle_rad)
    if np.count_nonzero(distances_m < zones.stop_radius_m) >= zones.min_points:
        return STOP
    if np.count_nonzero(distances_m < zones.slowdown_radius_m) >= zones.min_points:
        return SLOWDOWN
    return CLEAR


@numba.njit(cache=True)
def stopping_speed_mps(free_m: float, decel_mps2: float, reaction_time_s: float) -> float:
    """The largest speed ``v`` that stops within ``free_m`` at ``decel_mps2`` after ``reaction_time_s``
    (``v t + v^2 / (2 a) <= d``); 0 for no free distance."""
    if free_m <= 0.0:
        return 0.0
    t = reaction_time_s
    return decel_mps2 * (math.sqrt(t * t + 2.0 * free_m / decel_mps2) - t)


def free_distance_m(points_base: np.ndarray, radius_m: float, v_mps: float, omega_radps: float) -> float:
    """Path length (m) the disc of ``radius_m`` travels along the arc of the twist (forward for ``v >= 0``,
    backward otherwise) before it touches a base_link point; ``inf`` when it never does. A point inside the disc
    now blocks travel toward it (0) and is ignored when it lies behind the direction of travel."""
    points = np.ascontiguousarray(points_base, dtype=float).reshape(-1, 2)
    direction = -1.0 if v_mps < 0.0 else 1.0
    curvature = omega_radps / v_mps if v_mps else 0.0
    return float(free_distance_on_arc(points, float(radius_m), direction, curvature))


@numba.njit(cache=True)
def free_distance_on_arc(points, radius, direction, curvature):
    """:func:`free_distance_m` with travel along ``direction * x`` on a path of ``curvature`` (1/m, left > 0)."""
    sign = 1.0 if curvature >= 0.0 else -1.0
    kappa = abs(curvature)
    best = np.inf
    for i in range(len(points)):
        x, y = direction * points[i, 0], sign * points[i, 1]
        if x * x + y * y < radius * radius:
            if x > 0.0:
                return 0.0
            continue
        if kappa < 1e-9:
            if abs(y) < radius and x > 0.0:
                best = min(best, x - math.sqrt(radius * radius - y * y))
            continue
        path_radius = 1.0 / kappa
        qx, qy = x, y - path_radius
        rho = math.hypot(qx, qy)
        if abs(rho - path_radius) >= radius:
            continue
        cosine = (rho * rho + path_radius * path_radius - radius * radius) / (2.0 * rho * path_radius)
        half_angle = math.acos(min(1.0, max(-1.0, cosine)))
        start = (math.atan2(qx, -qy) - half_angle) % (2.0 * math.pi)
        best = min(best, start * path_radius)
    return best


TURN_SAMPLES = 9
"""Angular rates tried from the commanded one back to the current one when the commanded arc cannot be stopped
on from the current speed (:func:`stoppable_turn`)."""


def limit_twist(v_mps: float, omega_radps: float, points_base: np.ndarray, zones: CollisionZones,
                current_twist: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float, str]:
    """The twist after the zones and the stopping bound, and the state for its direction of travel (ahead when
    v = 0): ``stop``, ``slowdown``, ``approach`` (the stopping bound lowered the speed or the turn) or ``clear``.
    ``current_twist`` is the robot's twist now (the previous command): the turn is kept to arcs it can still stop
    on from that speed (:func:`stoppable_turn`)."""
    state = zone_state(points_base, zones, -1.0 if v_mps < 0.0 else 1.0)
    if state == STOP:
        return 0.0, omega_radps, state
    if state == SLOWDOWN:
        v_mps *= zones.slowdown_ratio
    if zones.stopping is not None and v_mps:
        limited_omega = stoppable_turn(v_mps, omega_radps, points_base, zones, *current_twist)
        free_m = free_distance_m(points_base, zones.stop_radius_m, v_mps, limited_omega)
        bound = stopping_speed_mps(free_m, zones.stopping.decel_mps2, zones.stopping.reaction_time_s)
        if abs(v_mps) > bound or limited_omega != omega_radps:
            return (math.copysign(min(abs(v_mps), bound), v_mps), limited_omega,
                    APPROACH if state == CLEAR else state)
    return v_mps, omega_radps, state


def stoppable_turn(v_mps: float, omega_radps: float, points_base: np.ndarray, zones: CollisionZones,
                   v_now_mps: float, omega_now_radps: float) -> float:
    """The commanded angular rate, or the one nearest to it (of :data:`TURN_SAMPLES` between it and the current
    one) whose arc the robot can still stop on from its current speed, when the commanded arc is too short for
    that; the commanded rate when none is.

    The stopping bound caps the speed for the arc commanded now, but the robot can only brake at the braking
    limit from the speed it has: at 2 m/s a turn toward a cylinder 0.5 m ahead on the new arc cannot be stopped
    on, however low the cap (issue 11, ``dense_100099``: the planner turned into a cylinder beside the gap the
    robot was crossing). The arcs are taken at the current speed (the path the robot follows while braking
    starts on that curvature).
    """
    if v_now_mps * v_mps <= 0.0:
        return omega_radps
    speed_now = abs(v_now_mps)

    def stoppable(omega: float) -> bool:
        free_m = free_distance_m(points_base, zones.stop_radius_m, v_now_mps, omega)
        return speed_now <= stopping_speed_mps(free_m, zones.stopping.decel_mps2, zones.stopping.reaction_time_s)

    for omega in np.linspace(omega_radps, omega_now_radps, TURN_SAMPLES):   # the command first
        if stoppable(float(omega)):
            return float(omega)
    return omega_radps
