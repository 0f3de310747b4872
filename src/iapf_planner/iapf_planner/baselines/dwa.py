"""Dynamic window approach (DWA), the baseline local planner of the benchmark suite.

Re-implemented from Fox, Burgard and Thrun, "The dynamic window approach to collision avoidance", IEEE
Robotics & Automation Magazine 4(1), 1997, for a unicycle (the wheel mode of the paper's robot):

1. Search space: circular trajectories given by constant ``(v, omega)`` pairs (Fox Section 3.1).
2. Dynamic window ``V_d``: the pairs reachable within one control period from the current velocity under the
   acceleration limits, intersected with the speed limits ``V_s`` (``0 <= v <= v_max``, ``|omega| <=
   omega_max``; no reversing). Sampled on a regular ``v_samples x omega_samples`` grid (Fox Section 3.2).
3. Admissibility ``V_a``: a pair is admissible when the robot can stop before the first collision on its
   trajectory, ``v <= sqrt(2 * dist(v, omega) * a_brake)`` (Fox Eq 14). The trajectory is rolled out over
   ``horizon_s``; a point collides when its body clearance (distance to the nearest obstacle point minus the
   robot radius) is below ``safety_margin_m`` (or below the clearance the robot has now, if smaller, so a
   robot already inside the margin may still leave it); ``dist`` is the arc length up to the last free point.
4. Objective ``G = alpha * heading + beta * clearance + gamma * velocity`` maximised over the admissible
   pairs (Fox Eq 15), each term in [0, 1]:

   * ``heading = 1 - |angle to goal| / pi`` at the pose the robot reaches after one control period at
     ``(v, omega)`` followed by full braking (Fox Section 3.3);
   * ``clearance = min(dist, free_arc_cap_m) / free_arc_cap_m`` with ``dist`` as in 3 and the "large
     constant" of Fox for a trajectory free over the whole horizon taken as ``free_arc_cap_m``;
   * ``velocity = v / v_max``.

   Fox's smoothing of the terms is replaced by these fixed normalisations.

Inputs are those of the APF/IAPF planner (:class:`iapf_planner.potential.planner.PlannerInput`: pose estimate, goal,
obstacle points from the scan); the current velocity is the previous command, as for the APF/IAPF twist
controller (the robot follows its commands within the same acceleration limits). Obstacle points are
treated as static over the horizon, as in the reference. Speed, turn-rate and acceleration limits, robot
radius, control period and goal tolerance come from the planner parameters (:class:`DwaLimits`), so DWA
and APF/IAPF drive under the same limits; the rows of :data:`DWA_PARAMETERS` are DWA's own.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping, Optional

import numpy as np
from scipy.spatial import cKDTree

from iapf_common.parameters import ParameterSpec, at_most, validate
from iapf_planner.params import PlannerParams
from iapf_planner.potential.planner import PlannerInput

DWA_PARAMETERS = [
    ParameterSpec("heading_weight", 0.8, "alpha of the objective: weight of the heading term (Fox Eq 15).",
                  min_value=0.0, max_value=100.0),
    ParameterSpec("clearance_weight", 0.2, "beta of the objective: weight of the clearance term (Fox Eq 15).",
                  min_value=0.0, max_value=100.0),
    ParameterSpec("velocity_weight", 0.2, "gamma of the objective: weight of the forward-velocity term "
                  "(Fox Eq 15).", min_value=0.0, max_value=100.0),
    ParameterSpec("horizon_s", 3.0, "Rollout horizon of each (v, omega) trajectory (s).",
                  min_value=0.1, max_value=20.0),
    ParameterSpec("rollout_step_s", 0.1, "Time step of the trajectory rollout (s).", min_value=0.01,
                  max_value=1.0),
    ParameterSpec("v_samples", 7, "Samples of the linear velocity across the dynamic window.",
                  min_value=2, max_value=101),
    ParameterSpec("omega_samples", 21, "Samples of the turn rate across the dynamic window.",
                  min_value=2, max_value=201),
    ParameterSpec("free_arc_cap_m", 1.0, "Free arc length at and beyond which the clearance term is 1; a "
                  "trajectory free over the whole horizon scores 1 (m).", min_value=0.01, max_value=50.0),
    ParameterSpec("safety_margin_m", 0.1, "Body clearance below which a trajectory point counts as a "
                  "collision (m).", min_value=0.0, max_value=5.0),
]


def _rule_weights_not_all_zero(values: Mapping[str, Any]) -> Optional[str]:
    if values["heading_weight"] + values["clearance_weight"] + values["velocity_weight"] <= 0.0:
        return "heading_weight, clearance_weight and velocity_weight must not all be 0"
    return None


DWA_RULES = [_rule_weights_not_all_zero, at_most("rollout_step_s", "horizon_s")]


@dataclass(frozen=True)
class DwaParams:
    """Validated DWA parameters (names as in :data:`DWA_PARAMETERS`)."""

    heading_weight: float
    clearance_weight: float
    velocity_weight: float
    horizon_s: float
    rollout_step_s: float
    v_samples: int
    omega_samples: int
    free_arc_cap_m: float
    safety_margin_m: float

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> "DwaParams":
        """From ``values`` over the defaults, validated (ParameterError for bad values)."""
        checked = validate(DWA_PARAMETERS, values, DWA_RULES)
        return cls(**{f.name: checked[f.name] for f in fields(cls)})


@dataclass(frozen=True)
class DwaLimits:
    """Robot limits shared with the APF/IAPF planner (m, m/s, rad/s, m/s^2, rad/s^2, s)."""

    max_speed_mps: float
    max_turn_rate_radps: float
    max_accel_mps2: float
    max_angular_accel_radps2: float
    control_period_s: float
    robot_radius_m: float
    goal_tolerance_m: float

    @classmethod
    def from_planner_params(cls, p: PlannerParams) -> "DwaLimits":
        return cls(p.robot_speed_mps, p.max_turn_rate_radps, p.max_linear_accel_mps2, p.max_angular_accel_radps2,
                   p.control_period_s, p.robot_radius_m, p.goal_tolerance_m)


@dataclass(frozen=True)
class DwaOutput:
    """The chosen twist; ``mode`` is "goal" (best admissible pair), "braking" (none admissible: full
    deceleration) or "reached"; ``admissible_count`` of the sampled pairs."""

    cmd_v_mps: float
    cmd_omega_radps: float
    mode: str
    admissible_count: int
    score: float


def dynamic_window(v_mps: float, omega_radps: float, limits: DwaLimits) -> tuple[float, float, float, float]:
    """``(v_min, v_max, omega_min, omega_max)``: V_s intersected with the velocities reachable within one
    control period from ``(v_mps, omega_radps)`` under the acceleration limits (Fox Section 3.2)."""
    dv = limits.max_accel_mps2 * limits.control_period_s
    domega = limits.max_angular_accel_radps2 * limits.control_period_s
    v_low = max(0.0, v_mps - dv)
    v_high = max(v_low, min(limits.max_speed_mps, v_mps + dv))
    omega_low = max(-limits.max_turn_rate_radps, omega_radps - domega)
    omega_high = max(omega_low, min(limits.max_turn_rate_radps, omega_radps + domega))
    return v_low, v_high, omega_low, omega_high


def rollout(pose: np.ndarray, v_mps: np.ndarray, omega_radps: np.ndarray, step_s: float,
            steps: int) -> np.ndarray:
    """``(K, steps, 3)`` poses after 1..steps rollout steps at constant ``(v, omega)`` per sample (midpoint
    heading integration)."""
    k = np.arange(1, steps + 1)
    yaw_mid = pose[2] + omega_radps[:, None] * (k - 0.5) * step_s
    x = pose[0] + np.cumsum(v_mps[:, None] * np.cos(yaw_mid) * step_s, axis=1)
    y = pose[1] + np.cumsum(v_mps[:, None] * np.sin(yaw_mid) * step_s, axis=1)
    yaw = pose[2] + omega_radps[:, None] * k * step_s
    return np.stack([x, y, np.broadcast_to(yaw, x.shape)], axis=2)


def braking_pose(pose: np.ndarray, v_mps: np.ndarray, omega_radps: np.ndarray, limits: DwaLimits) -> np.ndarray:
    """``(K, 3)`` poses after one control period at ``(v, omega)`` and then full braking (both velocities
    decelerated at their acceleration limits; the braking path is taken straight along its mean heading)."""
    period = limits.control_period_s
    after = rollout(pose, v_mps, omega_radps, period, 1)[:, 0]
    turn_rad = omega_radps * np.abs(omega_radps) / (2.0 * limits.max_angular_accel_radps2)
    brake_m = v_mps**2 / (2.0 * limits.max_accel_mps2)
    mid_yaw = after[:, 2] + 0.5 * turn_rad
    return np.column_stack([after[:, 0] + brake_m * np.cos(mid_yaw), after[:, 1] + brake_m * np.sin(mid_yaw),
                            after[:, 2] + turn_rad])


def heading_term(poses: np.ndarray, goal_xy: np.ndarray) -> np.ndarray:
    """``1 - |angle between heading and goal direction| / pi`` at each pose ``(K, 3)``, in [0, 1]."""
    bearing = np.arctan2(goal_xy[1] - poses[:, 1], goal_xy[0] - poses[:, 0])
    error = np.abs(np.angle(np.exp(1j * (bearing - poses[:, 2]))))
    return 1.0 - error / math.pi


def free_arc_m(v_mps: np.ndarray, hit: np.ndarray, step_s: float) -> np.ndarray:
    """``(K,)`` arc length up to the last rollout point before the first hit (``inf`` without a hit)."""
    any_hit = hit.any(axis=1)
    first_hit = np.where(any_hit, hit.argmax(axis=1), 0)
    return np.where(any_hit, np.abs(v_mps) * first_hit * step_s, np.inf)


def admissible(v_mps: np.ndarray, free_arc: np.ndarray, brake_mps2: float) -> np.ndarray:
    """``(K,)`` True where the robot can stop within the free arc (Fox Eq 14: ``v <= sqrt(2 dist a_b)``)."""
    return v_mps**2 <= 2.0 * brake_mps2 * free_arc


def _finite_points(points_xy) -> np.ndarray:
    points = np.asarray(points_xy, dtype=float)
    if points.size == 0:
        return np.zeros((0, 2))
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"obstacle_points_xy: expected shape (N, 2), got {points.shape}")
    return points[np.all(np.isfinite(points), axis=1)]


def _finite_vector(name: str, value) -> np.ndarray:
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (2,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected 2 finite numbers, got {value!r}")
    return array


class DwaPlanner:
    """Stateful DWA (the previous command is the current velocity); :meth:`reset` for a new run.

    :meth:`step` takes a :class:`~iapf_planner.potential.planner.PlannerInput`, so it can stand in for
    :class:`~iapf_planner.potential.planner.Planner` wherever the pipeline calls ``planner.step`` / ``planner.reset``.
    """

    def __init__(self, params: DwaParams, limits: DwaLimits):
        self.params = params
        self.limits = limits
        self._steps = max(1, int(round(params.horizon_s / params.rollout_step_s)))
        self.reset()

    def reset(self) -> None:
        self.v_mps = 0.0
        self.omega_radps = 0.0

    def step(self, inputs: PlannerInput) -> DwaOutput:
        return self.plan(inputs.robot_xy, inputs.robot_yaw_rad, inputs.goal_xy, inputs.obstacle_points_xy)

    def _command(self, v_mps: float, omega_radps: float, mode: str, count: int, score: float) -> DwaOutput:
        self.v_mps, self.omega_radps = float(v_mps), float(omega_radps)
        return DwaOutput(self.v_mps, self.omega_radps, mode, count, score)

    def _braking(self, mode: str, count: int) -> DwaOutput:
        v_low, _, omega_low, omega_high = dynamic_window(self.v_mps, self.omega_radps, self.limits)
        return self._command(v_low, float(np.clip(0.0, omega_low, omega_high)), mode, count, math.nan)

    def plan(self, robot_xy, robot_yaw_rad: float, goal_xy, obstacle_points_xy) -> DwaOutput:
        """One control period: window, samples, rollouts, admissibility, objective; returns the best pair."""
        robot_xy = _finite_vector("robot_xy", robot_xy)
        goal_xy = _finite_vector("goal_xy", goal_xy)
        if not math.isfinite(robot_yaw_rad):
            raise ValueError(f"robot_yaw_rad: must be finite, got {robot_yaw_rad!r}")
        points = _finite_points(obstacle_points_xy)
        p, limits = self.params, self.limits
        if float(np.hypot(*(goal_xy - robot_xy))) <= limits.goal_tolerance_m:
            return self._braking("reached", 0)
        v_low, v_high, omega_low, omega_high = dynamic_window(self.v_mps, self.omega_radps, limits)
        v_grid, omega_grid = np.meshgrid(np.linspace(v_low, v_high, p.v_samples),
                                         np.linspace(omega_low, omega_high, p.omega_samples), indexing="ij")
        v, omega = v_grid.ravel(), omega_grid.ravel()
        pose = np.array([robot_xy[0], robot_xy[1], robot_yaw_rad])
        hit = self._hits(points, rollout(pose, v, omega, p.rollout_step_s, self._steps), robot_xy)
        free_arc = free_arc_m(v, hit, p.rollout_step_s)
        ok = admissible(v, free_arc, limits.max_accel_mps2)
        if not np.any(ok):
            return self._braking("braking", 0)
        score = (p.heading_weight * heading_term(braking_pose(pose, v, omega, limits), goal_xy)
                 + p.clearance_weight * np.minimum(free_arc, p.free_arc_cap_m) / p.free_arc_cap_m
                 + p.velocity_weight * v / limits.max_speed_mps)
        score = np.where(ok, score, -np.inf)
        best = int(np.argmax(score))
        return self._command(v[best], omega[best], "goal", int(np.count_nonzero(ok)), float(score[best]))

    def _hits(self, points: np.ndarray, poses: np.ndarray, robot_xy: np.ndarray) -> np.ndarray:
        """``(K, steps)`` True where a rollout point's body clearance is below the collision threshold: the
        safety margin, or the clearance now when that is smaller."""
        if len(points) == 0:
            return np.zeros(poses.shape[:2], dtype=bool)
        radius = self.limits.robot_radius_m
        tree = cKDTree(points)
        distance_now, _ = tree.query(robot_xy)
        threshold = min(self.params.safety_margin_m, float(distance_now) - radius)
        distance, _ = tree.query(poses[:, :, :2].reshape(-1, 2), distance_upper_bound=radius + max(threshold, 0.0)
                                 + 1e-9)
        return (distance.reshape(poses.shape[:2]) - radius) < threshold
