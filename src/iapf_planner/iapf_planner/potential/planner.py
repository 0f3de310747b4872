"""The APF / IAPF planner step: obstacle points in, twist out (Sections 3-4 of Tang et al., Sensors 2024).

``algorithm = "apf"``: classic APF, Eqs 1-8 (attraction Eq 2, repulsion Eq 4 summed, Eq 8), no virtual
target, no velocity terms. ``algorithm = "iapf"``: attraction Eq 10 plus the moving-goal terms of Eq 22,
repulsion Eq 12 with the goal-distance factor plus the moving-obstacle terms of Eq 26, local-minimum
detection Eq 17 and the symmetric dynamic virtual target (Section 4.3). Both group the raw obstacle points
within R0 into obstacles the same way (:mod:`iapf_planner.potential.obstacles`) and steer the robot at V_rob along the
resultant force (:mod:`iapf_planner.potential.twist_control`). Eq 17 is evaluated for both and reported.
The regulated speed's nearest static point ahead is one loop compiled with numba (``@numba.njit(cache=True)``):
as array expressions on a few hundred points its numpy calls' overhead counted in the closed loop's step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numba
import numpy as np

from iapf_planner.potential import fields
from iapf_planner.potential.local_minimum import LocalMinimumDetector
from iapf_planner.potential.obstacles import Obstacles, group_obstacles
from iapf_planner.params import PLANNER_PARAMETERS, PLANNER_RULES, PlannerParams
from iapf_planner.potential.threat import influence_ranges, threat_weights, weighted_repulsion
from iapf_planner.potential.twist_control import SpeedRegulation, TwistController
from iapf_planner.potential.virtual_target import VirtualTarget

__all__ = ["PLANNER_PARAMETERS", "PLANNER_RULES", "Planner", "PlannerInput", "PlannerOutput", "PlannerParams"]


@dataclass(frozen=True)
class PlannerInput:
    """One planner step's inputs, map frame, SI units (positions m, velocities m/s, accelerations m/s^2)."""

    t_s: float
    robot_xy: np.ndarray
    robot_yaw_rad: float
    robot_velocity_xy: np.ndarray
    robot_accel_xy: np.ndarray
    goal_xy: np.ndarray
    goal_velocity_xy: np.ndarray
    goal_accel_xy: np.ndarray
    obstacle_points_xy: np.ndarray
    obstacle_velocity_xy: Optional[np.ndarray] = None
    obstacle_accel_xy: Optional[np.ndarray] = None
    mission_goal_xy: Optional[np.ndarray] = None
    """The mission's goal when ``goal_xy`` is an intermediate target (the guidance carrot); the regulated speed
    slows for it. None: ``goal_xy`` is the goal."""


@dataclass(frozen=True)
class PlannerOutput:
    """The twist and what produced it (for markers, status and evaluation)."""

    cmd_v_mps: float
    cmd_omega_radps: float
    mode: str
    target_xy: np.ndarray
    force_att_xy: np.ndarray
    force_rep_xy: np.ndarray
    force_total_xy: np.ndarray
    local_minimum: bool
    trap_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    obstacles_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))


_MOTION_FIELDS = ("robot_velocity_xy", "robot_accel_xy", "goal_velocity_xy", "goal_accel_xy")


def _vector(name: str, value) -> np.ndarray:
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (2,) or not (math.isfinite(array[0]) and math.isfinite(array[1])):
        raise ValueError(f"PlannerInput.{name}: expected 2 finite numbers, got {value!r}")
    return array


def _per_point(name: str, value, count: int) -> np.ndarray:
    """Per-point velocity/acceleration rows; missing means zero, non-finite entries count as zero."""
    if value is None:
        return np.zeros((count, 2))
    array = np.asarray(value, dtype=float)
    if array.shape != (count, 2):
        raise ValueError(f"PlannerInput.{name}: expected shape ({count}, 2) like the points, got {array.shape}")
    return array if np.isfinite(array).all() else np.where(np.isfinite(array), array, 0.0)


@numba.njit(cache=True)
def _nearest_static_ahead_m(offsets, ahead, velocity, moving_speed_mps):
    """Distance (m) of the nearest offset (N, 2) with ``ahead >= 0`` whose velocity is not faster than
    ``moving_speed_mps``; inf when there is none."""
    nearest = math.inf
    for i in range(len(offsets)):
        if ahead[i] >= 0.0 and not math.hypot(velocity[i, 0], velocity[i, 1]) > moving_speed_mps:
            nearest = min(nearest, math.hypot(offsets[i, 0], offsets[i, 1]))
    return nearest


def _twist_controller(p: PlannerParams) -> TwistController:
    """The force-to-twist conversion for ``p`` (regulated or constant speed), at rest."""
    regulation = (SpeedRegulation(p.min_regulated_speed_mps, p.proximity_slowdown_m, p.max_lateral_accel_mps2,
                                  p.goal_approach_decel_mps2) if p.speed_mode == "regulated" else None)
    return TwistController(p.robot_speed_mps, p.heading_gain, p.turn_in_place_rad, p.max_turn_rate_radps,
                           p.max_linear_accel_mps2, p.max_angular_accel_radps2, p.control_period_s,
                           p.max_linear_decel_mps2, regulation)


class Planner:
    """Stateful planner; call :meth:`step` at least once per control period, :meth:`reset` for a new run.

    Steps may come more often (a node re-plans at once when a scan arrives): the twist's acceleration
    limits use the time since the previous step, and Eq 17's position history takes one sample per control
    period.
    """

    def __init__(self, params: PlannerParams):
        self.params = params
        p = params
        self._detector = LocalMinimumDetector(p.delta_f, p.delta_p_m, p.local_minimum_window_steps,
                                              p.local_minimum_progress_ratio, p.robot_speed_mps * p.control_period_s)
        self._virtual = VirtualTarget(p.rho0_m, p.S_m, p.obstacle_resolution_m)
        self._controller = _twist_controller(p)
        self._last_step_t_s = None
        self._last_sample_t_s = None

    def reconfigure(self, params: PlannerParams) -> None:
        """Apply a live parameter change in place: the gains, speeds, limits and thresholds take effect at the
        next step; the virtual target, the Eq 17 history and the last command are kept. Only the live
        parameters (see :mod:`iapf_planner.params`) may differ from the current ones."""
        self.params = p = params
        self._detector.set_thresholds(p.delta_f, p.delta_p_m, p.local_minimum_progress_ratio,
                                      p.robot_speed_mps * p.control_period_s)
        last = self._controller
        self._controller = _twist_controller(p)
        self._controller.v_mps, self._controller.omega_radps = last.v_mps, last.omega_radps

    def reset(self) -> None:
        self._detector.reset()
        self._virtual.reset()
        self._controller.reset()
        self._last_step_t_s = None
        self._last_sample_t_s = None

    def _elapsed_s(self, t_s: float) -> float | None:
        """Time since the previous step, within one control period (None on the first step)."""
        if self._last_step_t_s is None:
            return None
        return float(min(max(t_s - self._last_step_t_s, 0.0), self.params.control_period_s))

    def _sample_position(self, t_s: float, robot_xy: np.ndarray) -> None:
        """Feed Eq 17's history once per control period (with 1 % slack for float timing)."""
        due = self._last_sample_t_s is None or t_s - self._last_sample_t_s >= 0.99 * self.params.control_period_s
        if due:
            self._detector.observe(robot_xy)
            self._last_sample_t_s = t_s

    def _obstacles(self, robot_xy: np.ndarray, inputs: PlannerInput) -> Obstacles:
        points = np.asarray(inputs.obstacle_points_xy, dtype=float)
        if points.size == 0:
            return Obstacles.empty()
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError(f"PlannerInput.obstacle_points_xy: expected shape (N, 2), got {points.shape}")
        velocity = _per_point("obstacle_velocity_xy", inputs.obstacle_velocity_xy, len(points))
        accel = _per_point("obstacle_accel_xy", inputs.obstacle_accel_xy, len(points))
        return group_obstacles(robot_xy, points, velocity, accel, self.params.R0_m, self.params.obstacle_resolution_m)

    def _forces(self, motion: dict[str, np.ndarray], robot_xy: np.ndarray, goal_xy: np.ndarray,
                target_xy: np.ndarray, obstacles: Obstacles) -> tuple[np.ndarray, np.ndarray]:
        p = self.params
        if p.algorithm == "apf":
            return (fields.apf_attractive_force(robot_xy, target_xy, p.k_ax),
                    fields.apf_repulsive_forces(robot_xy, obstacles.xy, p.k_rx, p.rho0_m).sum(axis=0))
        force_att = fields.iapf_attractive_force(robot_xy, target_xy, p.k_ax, p.d0_m)
        robot_velocity, robot_accel = motion["robot_velocity_xy"], motion["robot_accel_xy"]
        goal_velocity = motion["goal_velocity_xy"]
        if np.hypot(*goal_velocity) > p.goal_moving_speed_mps and not self._virtual.active:
            force_att = force_att + fields.goal_motion_force(robot_velocity, robot_accel, goal_velocity,
                                                             motion["goal_accel_xy"], p.k_av, p.k_aa)
        saturation_m = p.d0_m if p.distance_factor == "saturated" else None
        influence_m = p.rho0_m
        if p.threat_weighting:
            weights, half_width_m = threat_weights(robot_xy, target_xy, obstacles.xy, p.robot_radius_m, p.S_m)
            influence_m = influence_ranges(weights, half_width_m, p.rho0_m)
        f_rep3, f_rep4 = fields.iapf_repulsive_forces(robot_xy, obstacles.xy, goal_xy, p.k_rx, influence_m, p.n,
                                                      saturation_m)
        if p.threat_weighting:
            f_rep3 = weighted_repulsion(f_rep3, weights, robot_xy, target_xy)
        if p.moving_obstacle_term == "miss":
            f_motion = fields.moving_obstacle_miss_forces(robot_xy, robot_velocity, obstacles.xy,
                                                          obstacles.velocity_xy, p.k_rv, p.S_m, p.evasion_horizon_s,
                                                          p.obstacle_moving_speed_mps)
        else:
            f_motion = fields.moving_obstacle_forces(robot_xy, robot_velocity, robot_accel, obstacles.xy,
                                                     obstacles.velocity_xy, obstacles.accel_xy, p.k_rv, p.k_ra,
                                                     p.rho0_m, p.S_m, p.obstacle_moving_speed_mps)
        return force_att, (f_rep3 + f_rep4 + f_motion).sum(axis=0)

    def _regulation_inputs(self, robot_xy: np.ndarray, goal_xy: np.ndarray,
                           inputs: PlannerInput) -> tuple[float, float]:
        """Body clearance to the nearest static obstacle point ahead (the half plane the robot faces) and the
        distance to the mission goal (m), for the regulated speed (not needed for the constant V_rob). Moving
        points do not count: slowing for a pedestrian beside or behind leaves the robot in its lane (the
        safety layer's evasion handles moving obstacles)."""
        if self.params.speed_mode != "regulated":
            return math.inf, math.inf
        mission_goal = goal_xy if inputs.mission_goal_xy is None else _vector("mission_goal_xy",
                                                                              inputs.mission_goal_xy)
        goal_distance_m = float(np.hypot(*(mission_goal - robot_xy))) - self.params.goal_tolerance_m
        offsets = np.asarray(inputs.obstacle_points_xy, dtype=float).reshape(-1, 2) - robot_xy
        heading = np.array([math.cos(inputs.robot_yaw_rad), math.sin(inputs.robot_yaw_rad)])
        velocity = inputs.obstacle_velocity_xy
        velocity = (np.asarray(velocity, dtype=float).reshape(-1, 2) if velocity is not None
                    and len(velocity) == len(offsets) else np.zeros((len(offsets), 2)))
        nearest_m = _nearest_static_ahead_m(offsets, offsets @ heading, velocity,
                                            float(self.params.obstacle_moving_speed_mps))
        return nearest_m - self.params.robot_radius_m, goal_distance_m

    def step(self, inputs: PlannerInput) -> PlannerOutput:
        """One control period: group obstacles, pick the target, sum the forces, detect Eq 17, steer."""
        p = self.params
        robot_xy = _vector("robot_xy", inputs.robot_xy)
        goal_xy = _vector("goal_xy", inputs.goal_xy)
        if not math.isfinite(inputs.robot_yaw_rad):
            raise ValueError(f"PlannerInput.robot_yaw_rad: must be finite, got {inputs.robot_yaw_rad!r}")
        motion = {name: _vector(name, getattr(inputs, name)) for name in _MOTION_FIELDS}
        dt_s = self._elapsed_s(inputs.t_s)
        self._last_step_t_s = inputs.t_s
        self._sample_position(inputs.t_s, robot_xy)
        obstacles = self._obstacles(robot_xy, inputs)
        iapf = p.algorithm == "iapf"
        target_xy = self._virtual.target(robot_xy, goal_xy, obstacles.xy) if iapf else goal_xy
        force_att, force_rep = self._forces(motion, robot_xy, goal_xy, target_xy, obstacles)
        local_minimum = self._detector.detected(force_att, force_rep)
        if iapf and local_minimum:
            mode_before = self._virtual.mode
            self._virtual.engage(robot_xy, goal_xy, obstacles.xy)
            if self._virtual.mode != mode_before:
                self._detector.reset()
                target_xy = self._virtual.target(robot_xy, goal_xy, obstacles.xy)
                force_att, force_rep = self._forces(motion, robot_xy, goal_xy, target_xy, obstacles)
        force_total = force_att + force_rep
        reached = float(np.hypot(*(robot_xy - goal_xy))) <= p.goal_tolerance_m
        if reached:
            self._virtual.reset()
            cmd_v, cmd_omega = self._controller.stop(dt_s)
        else:
            cmd_v, cmd_omega = self._controller.follow(force_total, float(inputs.robot_yaw_rad), dt_s,
                                                       *self._regulation_inputs(robot_xy, goal_xy, inputs))
        return PlannerOutput(
            cmd_v_mps=cmd_v, cmd_omega_radps=cmd_omega,
            mode="reached" if reached else self._virtual.mode,
            target_xy=np.array(target_xy, dtype=float), force_att_xy=force_att, force_rep_xy=force_rep,
            force_total_xy=force_total, local_minimum=local_minimum, trap_xy=self._virtual.trap_xy,
            obstacles_xy=obstacles.xy)
