"""Parameters of the APF / IAPF planner (paper Table 1 defaults) and their cross-parameter rules.

Table 1 of Tang et al. (Sensors 2024): rho0 = 2 m, k_ax = k_av = k_aa = 200, k_rx = k_rv = k_ra = 1000,
d0 = 2 m, n = 2, R0 = 2.5 m, S = 1 m, robot radius 0.5 m, V_rob = 0.2 m/s, delta_f = 0.02, delta_p = 0.01 m.
The remaining rows (control, grouping, tracking, local-minimum window) are choices of this implementation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping, Optional

from iapf_common.parameters import ParameterSpec, validate
from iapf_planner.guidance import GUIDANCE_PARAMETERS, GUIDANCE_RULES, GuidanceParams

PLANNER_PARAMETERS = [
    ParameterSpec("algorithm", "iapf", "Planner: 'apf' = classic APF (Eqs 1-8), 'iapf' = improved APF "
                  "(Eqs 9-12, 17, 19-26 and the symmetric dynamic virtual target).", choices=("apf", "iapf")),
    ParameterSpec("control_period_s", 0.1, "Planner step period (the paper's sampling time).",
                  min_value=0.01, max_value=1.0),
    ParameterSpec("rho0_m", 2.0, "Influence range rho0 of an obstacle's repulsive field (Table 1).",
                  min_value=0.1, max_value=20.0),
    ParameterSpec("k_ax", 200.0, "Attractive gain on position k_ax (Table 1).", min_value=0.0, max_value=1e6),
    ParameterSpec("k_av", 200.0, "Attractive gain on relative velocity to a moving goal k_av (Table 1).",
                  min_value=0.0, max_value=1e6),
    ParameterSpec("k_aa", 200.0, "Attractive gain on relative acceleration to a moving goal k_aa (Table 1).",
                  min_value=0.0, max_value=1e6),
    ParameterSpec("k_rx", 1000.0, "Repulsive gain on position k_rx (Table 1).", min_value=0.0, max_value=1e7),
    ParameterSpec("k_rv", 1000.0, "Repulsive gain on the approach speed of a moving obstacle k_rv (Table 1).",
                  min_value=0.0, max_value=1e7),
    ParameterSpec("k_ra", 1000.0, "Repulsive gain on the approach acceleration of a moving obstacle k_ra "
                  "(Table 1).", min_value=0.0, max_value=1e7),
    ParameterSpec("d0_m", 2.0, "Goal distance d0 beyond which the IAPF attraction has constant magnitude "
                  "(Eqs 9-10, Table 1).", min_value=0.01, max_value=100.0),
    ParameterSpec("n", 2.0, "Exponent n of the goal-distance factor rho_g^n of the IAPF repulsion (Eq 11, "
                  "Table 1).", min_value=0.0, max_value=10.0),
    ParameterSpec("distance_factor", "saturated", "Goal-distance factor of the IAPF repulsion: 'power' = the "
                  "paper's rho_g^n (Eq 11), 'saturated' = (min(rho_g, d0)/d0)^n (classic repulsion beyond d0, "
                  "vanishing at the goal).", choices=("power", "saturated")),
    ParameterSpec("R0_m", 2.5, "Detection range R0: only obstacles closer than this are considered (Step 1 of "
                  "Section 4.3, Table 1).", min_value=0.1, max_value=50.0),
    ParameterSpec("S_m", 1.0, "Minimum safe collision distance S: radius of the safety circle for the virtual "
                  "target tangents, and the clearance that releases the virtual target (Table 1).",
                  min_value=0.01, max_value=20.0),
    ParameterSpec("robot_radius_m", 0.5, "Robot body radius r (Table 1).", min_value=0.01, max_value=10.0),
    ParameterSpec("robot_speed_mps", 0.2, "Robot speed V_rob along the resultant force (Table 1).",
                  min_value=0.01, max_value=5.0),
    ParameterSpec("delta_f", 0.02, "Eq 17 force threshold, relative: local minimum when "
                  "|F_att + F_rep| <= delta_f * |F_att| (Table 1).", min_value=0.0, max_value=1.0),
    ParameterSpec("delta_p_m", 0.01, "Eq 17 position threshold: local minimum when |P_i - P_(i-2)| <= delta_p "
                  "(Table 1).", min_value=0.0, max_value=1.0),
    ParameterSpec("local_minimum_window_steps", 30, "Window (in moving control periods) of the added "
                  "no-progress test of Eq 17 that catches oscillations longer than two periods.",
                  min_value=3, max_value=1000),
    ParameterSpec("local_minimum_progress_ratio", 0.25, "No-progress test: local minimum when the net "
                  "displacement over the window is below this fraction of the distance V_rob could cover.",
                  min_value=0.0, max_value=1.0),
    ParameterSpec("goal_tolerance_m", 0.1, "Goal reached when the fused robot centre is this close to the goal "
                  "(leave room inside a mission's tolerance for the pose error: ~0.1-0.25 m under UWB NLOS).",
                  min_value=0.01, max_value=5.0),
    ParameterSpec("goal_moving_speed_mps", 0.02, "Goal speed above which the goal counts as moving "
                  "(|V_g| != 0 in Eq 22).", min_value=0.0, max_value=5.0),
    ParameterSpec("obstacle_moving_speed_mps", 0.05, "Obstacle speed above which an obstacle counts as moving "
                  "(|V_obs| != 0 in Eq 26).", min_value=0.0, max_value=5.0),
    ParameterSpec("obstacle_resolution_m", 0.5, "Voxel size grouping raw obstacle points into obstacles, so the "
                  "repulsion does not grow with scan density.", min_value=0.05, max_value=5.0),
    ParameterSpec("heading_gain", 2.0, "Proportional gain from heading error (rad) to turn rate (rad/s).",
                  min_value=0.01, max_value=50.0),
    ParameterSpec("turn_in_place_rad", 1.0, "Heading error above which the robot turns in place (v = 0).",
                  min_value=0.05, max_value=math.pi),
    ParameterSpec("max_turn_rate_radps", 1.5, "Turn-rate limit of the commanded twist.",
                  min_value=0.01, max_value=20.0),
    ParameterSpec("max_linear_accel_mps2", 1.0, "Linear acceleration limit of the commanded twist.",
                  min_value=0.01, max_value=50.0),
    ParameterSpec("max_angular_accel_radps2", 6.0, "Angular acceleration limit of the commanded twist.",
                  min_value=0.01, max_value=200.0),
    ParameterSpec("tracker_cluster_distance_m", 0.3, "Tracker: points closer than this belong to one cluster.",
                  min_value=0.01, max_value=5.0),
    ParameterSpec("tracker_gate_m", 0.5, "Tracker: largest centroid jump accepted between two scans.",
                  min_value=0.01, max_value=10.0),
    ParameterSpec("tracker_smoothing", 0.5, "Tracker: exponential smoothing weight of the newest finite "
                  "difference (1 = no smoothing).", min_value=0.01, max_value=1.0),
    ParameterSpec("tracker_max_extent_m", 1.2, "Tracker: clusters wider than this are walls, kept static.",
                  min_value=0.05, max_value=20.0),
    ParameterSpec("tag_radius_m", 0.5, "Points within this distance of the UWB Tag1 take the tag's velocity and acceleration.",
                  min_value=0.01, max_value=5.0),
    ParameterSpec("laser_x_m", 0.0, "Laser mount in base_link: x (the lidar_sim mount_x_m).",
                  min_value=-5.0, max_value=5.0),
    ParameterSpec("laser_y_m", 0.0, "Laser mount in base_link: y.", min_value=-5.0, max_value=5.0),
    ParameterSpec("laser_yaw_rad", 0.0, "Laser mount in base_link: yaw.", min_value=-math.pi, max_value=math.pi),
    ParameterSpec("scan_timeout_s", 0.5, "Watchdog: a scan older than this (sim time) stops the robot.",
                  min_value=0.01, max_value=10.0),
    ParameterSpec("pose_timeout_s", 0.5, "Watchdog: a UWB Tag0 fix older than this stops the robot.",
                  min_value=0.01, max_value=10.0),
    ParameterSpec("odom_timeout_s", 0.5, "Watchdog: odometry older than this stops the robot.",
                  min_value=0.01, max_value=10.0),
    ParameterSpec("odom_drift_mps", 0.02, "Pose fusion: rate at which wheel odometry may drift from the UWB frame "
                  "(process noise of the map->odom offset).", min_value=1e-4, max_value=1.0),
    ParameterSpec("odom_heading_drift_radps", 0.005, "Pose fusion: rate at which the odometry heading may drift "
                  "(yaw-rate bias, slip in turns); process noise of the map->odom rotation.",
                  min_value=1e-5, max_value=1.0),
    ParameterSpec("motion_smoothing_s", 0.3, "Time constant smoothing the goal's and Tag1's velocity and "
                  "acceleration estimates and the robot's acceleration.", min_value=0.0, max_value=10.0),
    ParameterSpec("scan_max_invalid_ratio", 0.5, "Safety: a scan with more than this fraction of NaN beams "
                  "(REP-117: invalid measurement) is rejected and holds the robot until a valid scan.",
                  min_value=0.0, max_value=1.0),
    ParameterSpec("collision_monitor_enabled", True, "Safety: stop/slowdown zones on the raw scan after the "
                  "planner's twist (Nav2 collision_monitor semantics)."),
    ParameterSpec("stop_zone_margin_m", 0.1, "Collision monitor: stop zone radius = robot_radius_m + this; "
                  "v = 0 (turning in place allowed) while the zone holds zone_min_points raw scan points.",
                  min_value=0.0, max_value=2.0),
    ParameterSpec("slowdown_zone_margin_m", 0.3, "Collision monitor: slowdown zone radius = robot_radius_m + "
                  "this; v scaled by slowdown_ratio while the zone holds zone_min_points points.",
                  min_value=0.0, max_value=5.0),
    ParameterSpec("slowdown_ratio", 0.5, "Collision monitor: speed factor inside the slowdown zone.",
                  min_value=0.0, max_value=1.0),
    ParameterSpec("zone_half_angle_rad", math.pi / 2.0, "Collision monitor: the zones are sectors this wide "
                  "either side of the direction of travel (pi/2: the half disc ahead, or behind when backing).",
                  min_value=0.1, max_value=math.pi),
    ParameterSpec("zone_min_points", 3, "Collision monitor and goal check: points needed to activate a zone "
                  "or to call the goal occupied.", min_value=1, max_value=1000),
    ParameterSpec("progress_checker_enabled", True, "Safety: no-progress detection, bounded recoveries, then "
                  "failure (Nav2 progress checker semantics)."),
    ParameterSpec("required_movement_radius_m", 0.5, "Progress checker: distance the robot must move from "
                  "its baseline within movement_time_allowance_s.", min_value=0.01, max_value=10.0),
    ParameterSpec("movement_time_allowance_s", 30.0, "Progress checker: time allowed to move "
                  "required_movement_radius_m before the robot counts as stuck.", min_value=0.5, max_value=600.0),
    ParameterSpec("required_approach_m", 0.5, "Unreachable-goal check: how much closer than its best distance "
                  "the robot must come to a goal (that stays within this of where it was) within "
                  "approach_time_allowance_s.", min_value=0.01, max_value=10.0),
    ParameterSpec("approach_time_allowance_s", 150.0, "Unreachable-goal check: time allowed for an approach of "
                  "required_approach_m before the goal fails as unreachable (a robot circling a walled-in goal "
                  "keeps moving, so the movement check alone never fails it).", min_value=1.0, max_value=3600.0),
    ParameterSpec("max_recoveries", 3, "Recoveries (back off, planner reset) tried for one goal before it "
                  "fails and the robot stops.", min_value=0, max_value=100),
    ParameterSpec("backoff_distance_m", 0.3, "Recovery: distance driven straight backward when the rear "
                  "sector is clear (0 = planner reset only).", min_value=0.0, max_value=2.0),
    ParameterSpec("backoff_speed_mps", 0.1, "Recovery: backward speed.", min_value=0.01, max_value=1.0),
    *GUIDANCE_PARAMETERS,
]


def _rule_detection_beyond_influence(values: Mapping[str, Any]) -> Optional[str]:
    if values["R0_m"] <= values["rho0_m"]:
        return f"R0_m ({values['R0_m']}) must be greater than rho0_m ({values['rho0_m']}) (paper: R0 > rho0)"
    return None


def _rule_safety_inside_influence(values: Mapping[str, Any]) -> Optional[str]:
    if values["S_m"] >= values["rho0_m"]:
        return f"S_m ({values['S_m']}) must be smaller than rho0_m ({values['rho0_m']}) (paper: S < rho0)"
    return None


def _rule_body_inside_safety(values: Mapping[str, Any]) -> Optional[str]:
    if values["robot_radius_m"] >= values["S_m"]:
        return f"robot_radius_m ({values['robot_radius_m']}) must be smaller than S_m ({values['S_m']})"
    return None


def _rule_resolution_below_safety(values: Mapping[str, Any]) -> Optional[str]:
    if values["obstacle_resolution_m"] > values["S_m"]:
        return (f"obstacle_resolution_m ({values['obstacle_resolution_m']}) must not exceed S_m ({values['S_m']}): "
                "a coarser grid could hide a gap narrower than the safety distance")
    return None


def _rule_goal_tolerance_below_safety(values: Mapping[str, Any]) -> Optional[str]:
    if values["goal_tolerance_m"] >= values["S_m"]:
        return f"goal_tolerance_m ({values['goal_tolerance_m']}) must be smaller than S_m ({values['S_m']})"
    return None


def _rule_slowdown_zone_beyond_stop_zone(values: Mapping[str, Any]) -> Optional[str]:
    if values["slowdown_zone_margin_m"] < values["stop_zone_margin_m"]:
        return (f"slowdown_zone_margin_m ({values['slowdown_zone_margin_m']}) must not be smaller than "
                f"stop_zone_margin_m ({values['stop_zone_margin_m']}): the slowdown zone contains the stop zone")
    return None


def _rule_progress_reachable(values: Mapping[str, Any]) -> Optional[str]:
    reach_m = values["robot_speed_mps"] * values["movement_time_allowance_s"]
    if values["required_movement_radius_m"] >= reach_m:
        return (f"required_movement_radius_m ({values['required_movement_radius_m']}) must be below "
                f"robot_speed_mps * movement_time_allowance_s ({reach_m:.3f} m): the robot could never progress")
    return None


PLANNER_RULES = [
    _rule_detection_beyond_influence,
    _rule_safety_inside_influence,
    _rule_body_inside_safety,
    _rule_resolution_below_safety,
    _rule_goal_tolerance_below_safety,
    _rule_slowdown_zone_beyond_stop_zone,
    _rule_progress_reachable,
    *GUIDANCE_RULES,
]


@dataclass(frozen=True)
class PlannerParams:
    """The validated planner parameters as typed attributes (names as in :data:`PLANNER_PARAMETERS`)."""

    algorithm: str
    control_period_s: float
    rho0_m: float
    k_ax: float
    k_av: float
    k_aa: float
    k_rx: float
    k_rv: float
    k_ra: float
    d0_m: float
    n: float
    distance_factor: str
    R0_m: float
    S_m: float
    robot_radius_m: float
    robot_speed_mps: float
    delta_f: float
    delta_p_m: float
    local_minimum_window_steps: int
    local_minimum_progress_ratio: float
    goal_tolerance_m: float
    goal_moving_speed_mps: float
    obstacle_moving_speed_mps: float
    obstacle_resolution_m: float
    heading_gain: float
    turn_in_place_rad: float
    max_turn_rate_radps: float
    max_linear_accel_mps2: float
    max_angular_accel_radps2: float
    tracker_cluster_distance_m: float
    tracker_gate_m: float
    tracker_smoothing: float
    tracker_max_extent_m: float
    tag_radius_m: float
    laser_x_m: float
    laser_y_m: float
    laser_yaw_rad: float
    scan_timeout_s: float
    pose_timeout_s: float
    odom_timeout_s: float
    odom_drift_mps: float
    odom_heading_drift_radps: float
    motion_smoothing_s: float
    scan_max_invalid_ratio: float
    collision_monitor_enabled: bool
    stop_zone_margin_m: float
    slowdown_zone_margin_m: float
    slowdown_ratio: float
    zone_half_angle_rad: float
    zone_min_points: int
    progress_checker_enabled: bool
    required_movement_radius_m: float
    movement_time_allowance_s: float
    required_approach_m: float
    approach_time_allowance_s: float
    max_recoveries: int
    backoff_distance_m: float
    backoff_speed_mps: float
    guidance: GuidanceParams
    """The global guidance rows (``guidance_enabled``, ``grid_*``, ``guidance_*``), see GUIDANCE.md."""

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> "PlannerParams":
        """Build from the dict returned by ``validate(PLANNER_PARAMETERS, ..., PLANNER_RULES)``."""
        names = [f.name for f in fields(cls) if f.name != "guidance"]
        missing = [name for name in names if name not in values]
        if missing:
            raise ValueError(f"PlannerParams.from_values: missing {missing}; pass the validated dict")
        return cls(**{name: values[name] for name in names}, guidance=GuidanceParams.from_values(values))


def default_params(**overrides: Any) -> PlannerParams:
    """Validated Table 1 defaults with ``overrides`` applied (convenience for tests and headless tools)."""
    return PlannerParams.from_values(validate(PLANNER_PARAMETERS, overrides, PLANNER_RULES))
