"""Potential fields and forces of the classic APF (Section 3, Eqs 1-8) and the IAPF (Section 4, Eqs 9-12, 19-26).

Every function takes the robot position ``x`` (2,) and obstacle positions ``obstacles`` (M, 2) in metres and is
vectorised over the obstacles; repulsive functions return one force row per obstacle (sum them for Eq 8).
Forces are ``-grad U`` where a potential exists. The paper's printed force equations contain typos; the
readings implemented here (see README.md, "Paper typos"):

* Eq 2 drops the direction: ``F_att = -k_ax (X - X_g)``.
* Eq 10 likewise: outside d0, ``F_att = -d0 k_ax (X - X_g) / rho_g`` (the exact gradient of Eq 9).
* Eq 11 is read as ``U = 1/2 k_rx (1/rho - 1/rho0)^2 rho_g^n`` (Ge & Cui), the only form consistent with
  Eq 12's ``F_rep3``; its exact gradient gives ``F_rep3`` away from the obstacle and
  ``F_rep4 = n/2 k_rx (1/rho - 1/rho0)^2 rho_g^(n-1)`` toward the goal (Figure 5's directions).
  An optional saturated factor ``(min(rho_g, d0)/d0)^n`` replaces ``rho_g^n`` (parameter ``distance_factor``).
* Eqs 19-22: ``U_att(V)``, ``U_att(a)`` have no gradient in X; their force is read as velocity/acceleration
  matching ``k_av (V_g - V) + k_aa (a_g - a)``, added only when the goal moves.
* Eqs 24-26 add ``+1/2 k_rv E_ro`` (toward the obstacle). Read as a push away from a moving obstacle,
  ``-1/2 k_rv s_v w E_ro - 1/2 k_ra s_a w E_ro`` with ``s_v``, ``s_a`` the approach speed and acceleration
  along ``E_ro`` (zero when receding) and ``w`` a proximity weight, 1 within S and 0 at rho0
  (:func:`moving_obstacle_forces`). Pushing along ``E_ro`` sends the robot ahead of an obstacle that comes
  from behind or the side, along its lane. :func:`moving_obstacle_miss_forces` reads the relative-velocity
  term along the miss direction instead: perpendicular to the relative velocity, out of the obstacle's
  path (README, "Moving obstacles").

The per-obstacle rows of Eq 12 (:func:`iapf_repulsive_forces`, every step) are one loop compiled with numba
(``@numba.njit(cache=True)``, the same IEEE operations as the array expressions they replaced, whose per-call
overhead on a few dozen obstacles counted in the closed loop's step).
"""
from __future__ import annotations

import math

import numba
import numpy as np

MIN_DISTANCE_M = 1e-3
"""Distances are clamped here so a robot exactly on an obstacle gets a large finite push, never inf/NaN."""


def _offsets(x: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectors point -> robot, their lengths (clamped) and unit vectors (zero where undefined)."""
    delta = np.asarray(x, dtype=float)[None, :] - np.asarray(points, dtype=float).reshape(-1, 2)
    raw = np.hypot(delta[:, 0], delta[:, 1])
    unit = np.divide(delta, raw[:, None], out=np.zeros_like(delta), where=raw[:, None] > 0.0)
    return delta, np.maximum(raw, MIN_DISTANCE_M), unit


def _goal_offset(x: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, float]:
    delta = np.asarray(x, dtype=float) - np.asarray(goal, dtype=float)
    return delta, float(np.hypot(delta[0], delta[1]))


def apf_attractive_potential(x: np.ndarray, goal: np.ndarray, k_ax: float) -> float:
    """Eq 1: ``U_att = 1/2 k_ax rho_g^2``."""
    _, rho_g = _goal_offset(x, goal)
    return 0.5 * k_ax * rho_g**2


def apf_attractive_force(x: np.ndarray, goal: np.ndarray, k_ax: float) -> np.ndarray:
    """Eq 2 (direction restored): ``F_att = -k_ax (X - X_g)``."""
    delta, _ = _goal_offset(x, goal)
    return -k_ax * delta


def apf_repulsive_potential(x: np.ndarray, obstacles: np.ndarray, k_rx: float, rho0_m: float) -> float:
    """Eq 3 summed over the obstacles: ``1/2 k_rx (1/rho - 1/rho0)^2`` within rho0, else 0."""
    _, rho, _ = _offsets(x, obstacles)
    inside = rho <= rho0_m
    return float(np.sum(0.5 * k_rx * (1.0 / rho[inside] - 1.0 / rho0_m) ** 2))


def apf_repulsive_forces(x: np.ndarray, obstacles: np.ndarray, k_rx: float, rho0_m: float) -> np.ndarray:
    """Eq 4 per obstacle: ``k_rx (1/rho - 1/rho0) / rho^2 * n_OR`` within rho0 (n_OR: obstacle -> robot)."""
    _, rho, unit = _offsets(x, obstacles)
    magnitude = np.where(rho <= rho0_m, k_rx * (1.0 / rho - 1.0 / rho0_m) / rho**2, 0.0)
    return magnitude[:, None] * unit


def iapf_attractive_potential(x: np.ndarray, goal: np.ndarray, k_ax: float, d0_m: float) -> float:
    """Eq 9: quadratic within d0, conic (linear in rho_g) beyond, continuous with a continuous gradient."""
    _, rho_g = _goal_offset(x, goal)
    if rho_g <= d0_m:
        return 0.5 * k_ax * rho_g**2
    return d0_m * k_ax * rho_g - 0.5 * k_ax * d0_m**2


def iapf_attractive_force(x: np.ndarray, goal: np.ndarray, k_ax: float, d0_m: float) -> np.ndarray:
    """Eq 10 (direction restored): ``-k_ax (X - X_g)`` within d0, ``-d0 k_ax (X - X_g) / rho_g`` beyond."""
    delta, rho_g = _goal_offset(x, goal)
    if rho_g <= d0_m:
        return -k_ax * delta
    return -d0_m * k_ax * delta / rho_g


def goal_distance_factor(rho_g_m: float, n: float, saturation_m: float | None = None) -> tuple[float, float]:
    """The goal-distance factor ``g(rho_g)`` of Eq 11 and its derivative ``dg/drho_g``.

    ``saturation_m`` None: the paper's ``g = rho_g^n``. Otherwise ``g = (min(rho_g, s) / s)^n`` with
    ``s = saturation_m`` (this implementation uses d0): 1 beyond s, so far from the goal the repulsion is
    the classic Eq 3 one, and still vanishing at the goal like ``rho_g^n`` (README, "Distance factor").
    """
    if saturation_m is None:
        return rho_g_m**n, (n * rho_g_m ** (n - 1.0) if rho_g_m > 0.0 else 0.0)
    if rho_g_m >= saturation_m:
        return 1.0, 0.0
    return (rho_g_m / saturation_m) ** n, (n * rho_g_m ** (n - 1.0) / saturation_m**n if rho_g_m > 0.0 else 0.0)


def iapf_repulsive_potential(x: np.ndarray, obstacles: np.ndarray, goal: np.ndarray, k_rx: float,
                             rho0_m: float, n: float, saturation_m: float | None = None) -> float:
    """Eq 11 (Ge & Cui form) summed: ``1/2 k_rx (1/rho - 1/rho0)^2 g(rho_g)`` within rho0, else 0;
    ``g`` from :func:`goal_distance_factor` (``rho_g^n`` by default)."""
    _, rho, _ = _offsets(x, obstacles)
    _, rho_g = _goal_offset(x, goal)
    inside = rho <= rho0_m
    factor, _ = goal_distance_factor(rho_g, n, saturation_m)
    return float(np.sum(0.5 * k_rx * (1.0 / rho[inside] - 1.0 / rho0_m) ** 2)) * factor


def iapf_repulsive_forces(x: np.ndarray, obstacles: np.ndarray, goal: np.ndarray, k_rx: float, rho0_m: float,
                          n: float, saturation_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eq 12 per obstacle, the exact ``-grad`` of :func:`iapf_repulsive_potential`, as ``(F_rep3, F_rep4)``.

    ``F_rep3 = k_rx (1/rho - 1/rho0) / rho^2 * g(rho_g) * n_OR`` (away from the obstacle),
    ``F_rep4 = 1/2 k_rx (1/rho - 1/rho0)^2 * g'(rho_g) * n_RG`` (toward the goal); with the paper's
    ``g = rho_g^n``, ``g' = n rho_g^(n-1)``. ``rho0_m`` is a scalar or one range per obstacle (M,).
    """
    points = np.ascontiguousarray(obstacles, dtype=float).reshape(-1, 2)
    robot = np.asarray(x, dtype=float)
    delta_g, rho_g = _goal_offset(robot, goal)
    factor, slope = goal_distance_factor(rho_g, n, saturation_m)
    unit_rg = -delta_g / rho_g if rho_g > 0.0 else np.zeros(2)
    ranges = np.asarray(rho0_m, dtype=float)
    ranges = np.full(len(points), float(ranges)) if ranges.ndim == 0 else np.ascontiguousarray(ranges)
    return _iapf_repulsion_rows(float(robot[0]), float(robot[1]), points, ranges, float(k_rx), float(factor),
                                float(slope), float(unit_rg[0]), float(unit_rg[1]))


@numba.njit(cache=True)
def _iapf_repulsion_rows(x_m, y_m, points, rho0_m, k_rx, factor, slope, unit_rg_x, unit_rg_y):
    """:func:`iapf_repulsive_forces` per obstacle (rows of ``points``, one range each in ``rho0_m``), with the
    goal-distance factor and slope and the unit vector robot -> goal (zero at the goal) already evaluated."""
    count = len(points)
    f_rep3, f_rep4 = np.empty((count, 2)), np.empty((count, 2))
    for i in range(count):
        dx, dy = x_m - points[i, 0], y_m - points[i, 1]
        raw = math.hypot(dx, dy)
        unit_x, unit_y = (dx / raw, dy / raw) if raw > 0.0 else (0.0, 0.0)
        rho = MIN_DISTANCE_M if raw < MIN_DISTANCE_M else raw
        closeness = 1.0 / rho - 1.0 / rho0_m[i] if rho <= rho0_m[i] else 0.0
        magnitude = k_rx * closeness / (rho * rho) * factor
        f_rep3[i, 0], f_rep3[i, 1] = magnitude * unit_x, magnitude * unit_y
        magnitude = 0.5 * k_rx * (closeness * closeness) * slope
        f_rep4[i, 0], f_rep4[i, 1] = magnitude * unit_rg_x, magnitude * unit_rg_y
    return f_rep3, f_rep4


def goal_motion_force(robot_velocity_xy: np.ndarray, robot_accel_xy: np.ndarray, goal_velocity_xy: np.ndarray,
                      goal_accel_xy: np.ndarray, k_av: float, k_aa: float) -> np.ndarray:
    """Eqs 19-22 (reading): velocity and acceleration matching ``k_av (V_g - V) + k_aa (a_g - a)``.

    The caller adds it only when the goal moves (``|V_g| != 0`` in Eq 22).
    """
    return (k_av * (np.asarray(goal_velocity_xy, float) - np.asarray(robot_velocity_xy, float))
            + k_aa * (np.asarray(goal_accel_xy, float) - np.asarray(robot_accel_xy, float)))


def moving_obstacle_forces(x: np.ndarray, robot_velocity_xy: np.ndarray, robot_accel_xy: np.ndarray,
                           obstacles: np.ndarray, obstacle_velocity_xy: np.ndarray,
                           obstacle_accel_xy: np.ndarray, k_rv: float, k_ra: float, rho0_m: float, s_m: float,
                           moving_speed_mps: float) -> np.ndarray:
    """Eqs 23-26 (reading): push away from each moving obstacle that approaches, per obstacle (M, 2).

    ``F = -(1/2 k_rv max(0, (V - V_obs).E_ro) + 1/2 k_ra max(0, (a - a_obs).E_ro)) w E_ro`` with ``E_ro`` the
    unit vector robot -> obstacle and ``w = clip((rho0 - rho) / (rho0 - S), 0, 1)`` so the term is continuous
    at rho0. Zero for obstacles with ``|V_obs| <= moving_speed_mps`` (the ``|V_obs| = 0`` branch of Eq 26).
    """
    obstacle_speed = np.hypot(obstacle_velocity_xy[:, 0], obstacle_velocity_xy[:, 1])
    moving = obstacle_speed > moving_speed_mps
    if not moving.any():
        return np.zeros((len(obstacle_speed), 2))
    _, rho, unit_or = _offsets(x, obstacles)
    unit_ro = -unit_or
    rel_velocity = np.asarray(robot_velocity_xy, float)[None, :] - np.asarray(obstacle_velocity_xy, float)
    rel_accel = np.asarray(robot_accel_xy, float)[None, :] - np.asarray(obstacle_accel_xy, float)
    approach_speed = np.maximum(0.0, np.einsum("ij,ij->i", rel_velocity, unit_ro))
    approach_accel = np.maximum(0.0, np.einsum("ij,ij->i", rel_accel, unit_ro))
    weight = np.where(moving, np.clip((rho0_m - rho) / (rho0_m - s_m), 0.0, 1.0), 0.0)
    magnitude = 0.5 * (k_rv * approach_speed + k_ra * approach_accel) * weight
    return -magnitude[:, None] * unit_ro


def moving_obstacle_miss_forces(x: np.ndarray, robot_velocity_xy: np.ndarray, obstacles: np.ndarray,
                                obstacle_velocity_xy: np.ndarray, k_rv: float, reach_m: float, horizon_s: float,
                                moving_speed_mps: float) -> np.ndarray:
    """Eqs 23-26's relative-velocity term along the miss direction, per obstacle (M, 2).

    With ``d`` the offset obstacle -> robot and ``w = V - V_obs`` the robot's velocity relative to the obstacle,
    the closest approach comes after ``tau = -(d . w) / |w|^2`` at the miss vector ``m = d + w tau`` (the robot
    seen from the obstacle then). When they approach (``0 < tau < horizon_s``) closer than ``reach_m``, the push
    is ``1/2 k_rv |w| (1 - |m| / reach) (1 - tau / horizon) m / |m|``: sideways to the relative motion, growing
    as the miss shrinks and the encounter nears (on a dead-centre course, to the left of ``w``). Zero for
    obstacles with ``|V_obs| <= moving_speed_mps``.
    """
    obstacle_velocity = np.asarray(obstacle_velocity_xy, float).reshape(-1, 2)
    moving = np.hypot(obstacle_velocity[:, 0], obstacle_velocity[:, 1]) > moving_speed_mps
    forces = np.zeros((len(obstacle_velocity), 2))
    if not moving.any():
        return forces
    offset, _, _ = _offsets(x, obstacles)
    relative = np.asarray(robot_velocity_xy, float)[None, :] - obstacle_velocity
    speed_sq = np.einsum("ij,ij->i", relative, relative)
    tau = np.divide(-np.einsum("ij,ij->i", offset, relative), speed_sq, out=np.zeros(len(speed_sq)),
                    where=speed_sq > 0.0)
    miss = offset + relative * tau[:, None]
    miss_m = np.hypot(miss[:, 0], miss[:, 1])
    active = moving & (speed_sq > 0.0) & (tau > 0.0) & (tau < horizon_s) & (miss_m < reach_m)
    if not active.any():
        return forces
    speed = np.sqrt(speed_sq)
    left_of_relative = np.column_stack([-relative[:, 1], relative[:, 0]]) / np.where(speed > 0.0, speed, 1.0)[:, None]
    direction = np.where((miss_m > 1e-9)[:, None], miss / np.where(miss_m > 1e-9, miss_m, 1.0)[:, None],
                         left_of_relative)
    magnitude = np.where(active, 0.5 * k_rv * speed * (1.0 - miss_m / reach_m) * (1.0 - tau / horizon_s), 0.0)
    return magnitude[:, None] * direction
