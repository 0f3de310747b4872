"""Parameters of the APF / IAPF planner node, declared once (typed fields), with their cross-parameter rules.

Table 1 of Tang et al. (Sensors 2024): rho0 = 2 m, k_ax = k_av = k_aa = 200, k_rx = k_rv = k_ra = 1000,
d0 = 2 m, n = 2, R0 = 2.5 m, S = 1 m, robot radius 0.5 m, V_rob = 0.2 m/s, delta_f = 0.02, delta_p = 0.01 m.
The remaining rows (control, grouping, tracking, safety layer, guidance) are choices of this implementation.

The robot description (``robot.*``, :mod:`iapf_common.robot`) comes first; the field geometry, the gains,
the command limits and the safety-layer distances are derived from it unless set (README, "Parameters from
the robot"): the paper's field scaled to the robot, so the wheel-foot robot (radius 0.5 m) gets Table 1's
geometry. A profile (``profile``) is a parameter file of values that replace the derived ones:
``config/profiles/paper.yaml`` pins Table 1 and the paper's constant V_rob.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Optional

from iapf_common.parameters import (Derivation, ParameterError, at_most, build, greater_than, group,
                                    less_than, load_ros_params_file, parameter, parameter_specs, proportional,
                                    same_as, validate)
from iapf_common.suggest import did_you_mean
from iapf_common.paths import config_dir
from iapf_common.robot import RobotDescription, ROBOT_PREFIX

PAPER_SAFETY_M = 1.0
"""Table 1's S: the length the paper's field is drawn in; gains scale with ``(S_m / PAPER_SAFETY_M)``."""
PROFILES = ("robot", "paper")


def _gain(table_1_value: float, power: int) -> Derivation:
    """Table 1's gain scaled so the force ratios of the field stay those of Table 1 at the robot's size: with
    every length times L = S / 1 m, a force ~ k / length^p stays in proportion to the attraction (k_ax d0 ~ L)
    when k grows as L^(p + 1)."""
    return Derivation(f"{table_1_value:g} x (S_m / 1 m)^{power}",
                      lambda values: table_1_value * (values["S_m"] / PAPER_SAFETY_M) ** power)


GUIDANCE_PREFIX = "guidance."
"""The namespace of the global guidance's parameters (as ``robot.`` is the robot description's)."""


@dataclass(frozen=True)
class GuidanceParams:
    """Global guidance (Section 7's IAPF + A* hybrid, GUIDANCE.md): the occupancy grid, the path, the carrot."""

    enabled: bool = parameter(False, "Global guidance (Section 7's IAPF + A* hybrid): attract the IAPF "
                                       "to a carrot on a global path over an occupancy grid of the scans when the "
                                       "goal is out of clear sight. Off = the paper's IAPF alone.", live=False)
    use_map: bool = parameter(False, "Seed the guidance grid with the site map on /map "
                                       "(nav_msgs/OccupancyGrid, as Nav2's static layer) when one arrives; the "
                                       "scans keep updating it. Off = the grid is built from the scans alone, "
                                       "unknown space optimistic.", live=False)
    grid_origin_x_m: float = parameter(-5.0, "Occupancy grid: x of its lower-left corner in map.",
                                       min_value=-1e4, max_value=1e4, unit="m", live=False)
    grid_origin_y_m: float = parameter(-5.0, "Occupancy grid: y of its lower-left corner in map.",
                                       min_value=-1e4, max_value=1e4, unit="m", live=False)
    grid_width_m: float = parameter(30.0, "Occupancy grid: extent along x.", min_value=1.0, max_value=500.0,
                                    unit="m", live=False)
    grid_height_m: float = parameter(35.0, "Occupancy grid: extent along y.", min_value=1.0, max_value=500.0,
                                     unit="m", live=False)
    grid_resolution_m: float = parameter(0.1, "Occupancy grid: cell size.", min_value=0.02, max_value=1.0,
                                         unit="m", derived=proportional("S_m", 0.1), live=False)
    grid_log_odds_hit: float = parameter(0.85, "Log-odds added to the cell of a lidar return.",
                                         min_value=0.01, max_value=10.0, live=False)
    grid_log_odds_miss: float = parameter(-0.4, "Log-odds added to each cell a beam crosses before its return.",
                                          min_value=-10.0, max_value=-0.01, live=False)
    grid_log_odds_min: float = parameter(-2.0, "Lower clamp of the log-odds (bounds how long a freed cell takes "
                                         "to read occupied again).", min_value=-20.0, max_value=-0.01, live=False)
    grid_log_odds_max: float = parameter(3.5, "Upper clamp of the log-odds (bounds how long a moving obstacle's "
                                         "trace takes to clear).", min_value=0.01, max_value=20.0, live=False)
    grid_occupied_log_odds: float = parameter(0.6, "A cell is occupied above this log-odds.", min_value=0.01,
                                              max_value=20.0, live=False)
    clearance_penalty: float = parameter(10.0, "Extra cost factor of a cell at the robot radius from "
                                                  "an obstacle, falling linearly to 0 at robot radius + S_m.",
                                                  min_value=0.0, max_value=100.0, live=False)
    unknown_penalty: float = parameter(0.2, "Extra cost factor of an unknown cell (unknown space is "
                                                "traversable, a little dearer than known free space).",
                                                min_value=0.0, max_value=100.0)
    lookahead_m: float = parameter(2.0, "Carrot distance along the global path ahead of the robot's "
                                            "nearest path point.", min_value=0.05, max_value=20.0, unit="m",
                                            derived=proportional("S_m", 2.0))
    replan_period_s: float = parameter(2.0, "Replan at least this often.", min_value=0.1,
                                                max_value=60.0, unit="s")
    min_replan_interval_s: float = parameter(0.5, "No event-triggered replan (path blocked, goal moved, "
                                                      "robot off the path) sooner than this after the previous "
                                                      "one.", min_value=0.0, max_value=60.0, unit="s")
    goal_shift_m: float = parameter(0.5, "Replan when the goal moved this far from the planned one.",
                                             min_value=0.01, max_value=100.0, unit="m",
                                             derived=proportional("S_m", 0.5))
    path_deviation_m: float = parameter(1.5, "Replan when the robot is this far from the path.",
                                                 min_value=0.05, max_value=100.0, unit="m",
                                                 derived=proportional("S_m", 1.5))
    snap_distance_m: float = parameter(0.6, "A start or goal in a lethal cell is moved to the nearest "
                                                "free cell within this distance.", min_value=0.0,
                                                max_value=10.0, unit="m", derived=proportional("S_m", 0.6))

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> "GuidanceParams":
        """Pick the ``guidance.*`` values from validated planner values."""
        return build(cls, values, GUIDANCE_PREFIX)


@dataclass(frozen=True)
class PlannerParams:
    """The planner node's parameters as typed attributes; ``robot`` is the robot description."""

    robot: RobotDescription = group(RobotDescription, ROBOT_PREFIX)
    profile: str = parameter("robot", "Where the defaults come from: 'robot' = derived from the robot "
                             "description (README, 'Parameters from the robot'), 'paper' = Table 1 and the paper's "
                             "constant V_rob (config/profiles/paper.yaml). Values set explicitly win over both.",
                             choices=PROFILES, live=False)
    algorithm: str = parameter("iapf", "Planner: 'apf' = classic APF (Eqs 1-8), 'iapf' = improved APF "
                               "(Eqs 9-12, 17, 19-26 and the symmetric dynamic virtual target).",
                               choices=("apf", "iapf"), live=False)
    control_period_s: float = parameter(0.1, "Planner step period (the paper's sampling time).", min_value=0.01,
                                        max_value=1.0, unit="s", live=False)
    S_m: float = parameter(1.0, "Minimum safe collision distance S: radius of the safety circle for the virtual "
                           "target tangents, and the clearance that releases the virtual target (Table 1).",
                           min_value=0.01, max_value=20.0, unit="m",
                           derived=proportional(ROBOT_PREFIX + "radius_m", 2.0), live=False)
    rho0_m: float = parameter(2.0, "Influence range rho0 of an obstacle's repulsive field (Table 1).",
                              min_value=0.02, max_value=40.0, unit="m", derived=proportional("S_m", 2.0), live=False)
    R0_m: float = parameter(2.5, "Detection range R0: only obstacles closer than this are considered (Step 1 of "
                            "Section 4.3, Table 1).", min_value=0.03, max_value=50.0, unit="m",
                            derived=proportional("rho0_m", 1.25))
    d0_m: float = parameter(2.0, "Goal distance d0 beyond which the IAPF attraction has constant magnitude "
                            "(Eqs 9-10, Table 1).", min_value=0.01, max_value=100.0, unit="m",
                            derived=same_as("rho0_m"))
    k_ax: float = parameter(200.0, "Attractive gain on position k_ax (Table 1).", min_value=0.0, max_value=1e6)
    k_av: float = parameter(200.0, "Attractive gain on relative velocity to a moving goal k_av (Table 1).",
                            min_value=0.0, max_value=1e6, derived=_gain(200.0, 1))
    k_aa: float = parameter(200.0, "Attractive gain on relative acceleration to a moving goal k_aa (Table 1).",
                            min_value=0.0, max_value=1e6, derived=_gain(200.0, 1))
    k_rx: float = parameter(1000.0, "Repulsive gain on position k_rx (Table 1).", min_value=0.0, max_value=1e7,
                            derived=_gain(1000.0, 4))
    k_rv: float = parameter(1000.0, "Repulsive gain on the approach speed of a moving obstacle k_rv (Table 1).",
                            min_value=0.0, max_value=1e7, derived=_gain(1000.0, 1))
    k_ra: float = parameter(1000.0, "Repulsive gain on the approach acceleration of a moving obstacle k_ra "
                            "(Table 1).", min_value=0.0, max_value=1e7, derived=_gain(1000.0, 1))
    n: float = parameter(2.0, "Exponent n of the goal-distance factor rho_g^n of the IAPF repulsion (Eq 11, "
                         "Table 1).", min_value=0.0, max_value=10.0)
    distance_factor: str = parameter("saturated", "Goal-distance factor of the IAPF repulsion: 'power' = the "
                                     "paper's rho_g^n (Eq 11), 'saturated' = (min(rho_g, d0)/d0)^n (classic "
                                     "repulsion beyond d0, vanishing at the goal).", choices=("power", "saturated"))
    threat_weighting: bool = parameter(True, "Narrow passages (threat.py): an obstacle beside the path to the "
                                       "attraction target, farther from it than the passage allows (at most S), "
                                       "repels only sideways; an obstacle on the path repels in full. Off = Eq 12 "
                                       "summed over every obstacle (the paper).")
    speed_mode: str = parameter("regulated", "Linear speed: 'constant' = the paper's V_rob along the resultant "
                                "force (times cos of the heading error); 'regulated' = up to robot_speed_mps, "
                                "slowed by obstacle proximity, curvature and the goal approach (Nav2 regulated "
                                "pure pursuit).", choices=("constant", "regulated"))
    robot_speed_mps: float = parameter(0.2, "Robot speed V_rob (Table 1): the speed along the resultant force "
                                       "('constant'), or the cruise speed the regulation starts from "
                                       "('regulated').", min_value=0.01, max_value=20.0, unit="m/s",
                                       derived=same_as(ROBOT_PREFIX + "max_speed_mps"))
    min_regulated_speed_mps: float = parameter(0.1, "Regulated speed: floor of the proximity, curvature and "
                                               "approach regulation (the collision monitor's stopping bound "
                                               "still applies).", min_value=0.0, max_value=20.0, unit="m/s",
                                               derived=proportional("robot_speed_mps", 0.1))
    proximity_slowdown_m: float = parameter(0.5, "Regulated speed: body clearance (surface distance minus the "
                                            "radius) below which the speed falls in proportion to it.",
                                            min_value=0.0, max_value=20.0, unit="m",
                                            derived=proportional("S_m", 0.5))
    max_lateral_accel_mps2: float = parameter(1.0, "Regulated speed: curvature limit, v * |omega| at most this.",
                                              min_value=0.01, max_value=50.0, unit="m/s^2",
                                              derived=same_as(ROBOT_PREFIX + "max_accel_mps2"))
    goal_approach_decel_mps2: float = parameter(0.5, "Regulated speed: near the goal the speed allows stopping "
                                                "at it at this deceleration, v <= sqrt(2 a d_goal).",
                                                min_value=0.01, max_value=50.0, unit="m/s^2",
                                                derived=proportional(ROBOT_PREFIX + "max_decel_mps2", 0.5))
    delta_f: float = parameter(0.02, "Eq 17 force threshold, relative: local minimum when "
                               "|F_att + F_rep| <= delta_f * |F_att| (Table 1).", min_value=0.0, max_value=1.0)
    delta_p_m: float = parameter(0.01, "Eq 17 position threshold: local minimum when |P_i - P_(i-2)| <= delta_p "
                                 "(Table 1).", min_value=0.0, max_value=1.0, unit="m")
    local_minimum_window_steps: int = parameter(30, "Window (in moving control periods) of the added "
                                                "no-progress test of Eq 17 that catches oscillations longer than "
                                                "two periods.", min_value=3, max_value=1000, live=False)
    local_minimum_progress_ratio: float = parameter(0.25, "No-progress test: local minimum when the net "
                                                    "displacement over the window is below this fraction of the "
                                                    "distance V_rob could cover.", min_value=0.0, max_value=1.0)
    goal_tolerance_m: float = parameter(0.1, "Goal reached when the fused robot centre is this close to the goal "
                                        "(leave room inside a mission's tolerance for the pose error: "
                                        "~0.1-0.25 m under UWB NLOS).", min_value=0.01, max_value=5.0, unit="m",
                                        derived=proportional("S_m", 0.1))
    goal_moving_speed_mps: float = parameter(0.02, "Goal speed above which the goal counts as moving "
                                             "(|V_g| != 0 in Eq 22).", min_value=0.0, max_value=5.0, unit="m/s")
    obstacle_moving_speed_mps: float = parameter(0.05, "Obstacle speed above which an obstacle counts as moving "
                                                 "(|V_obs| != 0 in Eq 26).", min_value=0.0, max_value=5.0,
                                                 unit="m/s")
    obstacle_resolution_m: float = parameter(0.5, "Voxel size grouping raw obstacle points into obstacles, so "
                                             "the repulsion does not grow with scan density.", min_value=0.01,
                                             max_value=5.0, unit="m", derived=proportional("S_m", 0.5), live=False)
    heading_gain: float = parameter(2.0, "Proportional gain from heading error (rad) to turn rate (rad/s).",
                                    min_value=0.01, max_value=50.0, unit="1/s")
    turn_in_place_rad: float = parameter(1.0, "Heading error above which the robot turns in place (v = 0).",
                                         min_value=0.05, max_value=math.pi, unit="rad")
    max_turn_rate_radps: float = parameter(1.5, "Turn-rate limit of the commanded twist.", min_value=0.01,
                                           max_value=50.0, unit="rad/s",
                                           derived=same_as(ROBOT_PREFIX + "max_turn_rate_radps"))
    max_linear_accel_mps2: float = parameter(1.0, "Linear acceleration limit of the commanded twist.",
                                             min_value=0.01, max_value=50.0, unit="m/s^2",
                                             derived=same_as(ROBOT_PREFIX + "max_accel_mps2"))
    max_linear_decel_mps2: float = parameter(1.0, "Linear deceleration limit of the commanded twist (braking).",
                                             min_value=0.01, max_value=50.0, unit="m/s^2",
                                             derived=same_as(ROBOT_PREFIX + "max_decel_mps2"))
    max_angular_accel_radps2: float = parameter(6.0, "Angular acceleration limit of the commanded twist.",
                                                min_value=0.01, max_value=500.0, unit="rad/s^2",
                                                derived=same_as(ROBOT_PREFIX + "max_angular_accel_radps2"))
    tracker_cluster_distance_m: float = parameter(0.3, "Tracker: points closer than this belong to one "
                                                  "cluster.", min_value=0.01, max_value=5.0, unit="m", live=False)
    tracker_gate_m: float = parameter(0.5, "Tracker: largest centroid jump accepted between two scans.",
                                      min_value=0.01, max_value=10.0, unit="m", live=False)
    tracker_smoothing: float = parameter(0.5, "Tracker: exponential smoothing weight of the newest finite "
                                         "difference (1 = no smoothing).", min_value=0.01, max_value=1.0, live=False)
    tracker_max_extent_m: float = parameter(1.2, "Tracker: clusters wider than this are walls, kept static.",
                                            min_value=0.05, max_value=20.0, unit="m", live=False)
    tracker_confirm_scans: int = parameter(4, "Tracker: a cluster moves only once its centroid went one way "
                                           "over this many scans (0 = every matched cluster reports its "
                                           "velocity); static clusters whose visible part changes otherwise "
                                           "read as moving in clutter.", min_value=0, max_value=100, live=False)
    tracker_confirm_speed_mps: float = parameter(0.1, "Tracker confirmation: net speed over the window at least "
                                                 "this.", min_value=0.0, max_value=10.0, unit="m/s", live=False)
    tracker_confirm_straightness: float = parameter(0.6, "Tracker confirmation: net displacement over the window "
                                                    "at least this fraction of the path of the centroid.",
                                                    min_value=0.0, max_value=1.0, live=False)
    tracker_free_tolerance_m: float = parameter(0.05, "Tracker confirmation: a point lies in space a scan saw free "
                                                "when it is short of that scan's returns in its bearing by more "
                                                "than this (plus tracker_free_tolerance_per_m per metre of "
                                                "range).", min_value=0.0, max_value=1.0, unit="m", live=False)
    tracker_free_tolerance_per_m: float = parameter(0.02, "Tracker confirmation: growth of the free-space "
                                                    "tolerance with range (range noise grows with it).",
                                                    min_value=0.0, max_value=0.5, unit="m/m", live=False)
    tracker_free_fraction: float = parameter(0.2, "Tracker confirmation: a cluster moves only when at least this "
                                             "fraction of its points lies in space the scan at the window's start "
                                             "saw free, or of the old points around it in space the newest scan "
                                             "sees free; occlusion in clutter moves a static cluster's visible "
                                             "part, hence its centroid, but leaves no such evidence.",
                                             min_value=0.0, max_value=1.0, live=False)
    tracking_frame: str = parameter("odom", "Frame the tracker differences the scan points in: 'odom' (wheel "
                                    "odometry: drifts slowly, never jumps) or 'map' (the fused pose, which every UWB "
                                    "fix corrects: static clusters then seem to move).", choices=("odom", "map"),
                                    live=False)
    tag_radius_m: float = parameter(0.5, "Points within this distance of the UWB Tag1 take the tag's velocity "
                                    "and acceleration.", min_value=0.01, max_value=5.0, unit="m")
    laser_x_m: float = parameter(0.0, "Laser mount in base_link: x (the lidar_sim mount_x_m).", min_value=-5.0,
                                 max_value=5.0, unit="m", live=False)
    laser_y_m: float = parameter(0.0, "Laser mount in base_link: y.", min_value=-5.0, max_value=5.0, unit="m",
                                 live=False)
    laser_yaw_rad: float = parameter(0.0, "Laser mount in base_link: yaw.", min_value=-math.pi,
                                     max_value=math.pi, unit="rad", live=False)
    scan_timeout_s: float = parameter(0.5, "Watchdog: a scan older than this (sim time) stops the robot.",
                                      min_value=0.01, max_value=10.0, unit="s")
    pose_timeout_s: float = parameter(0.5, "Watchdog: a UWB Tag0 fix older than this stops the robot.",
                                      min_value=0.01, max_value=10.0, unit="s")
    odom_timeout_s: float = parameter(0.5, "Watchdog: odometry older than this stops the robot.", min_value=0.01,
                                      max_value=10.0, unit="s")
    odom_drift_mps: float = parameter(0.02, "Pose fusion: rate at which wheel odometry may drift from the UWB "
                                      "frame (process noise of the map->odom offset).", min_value=1e-4,
                                      max_value=1.0, unit="m/s", live=False)
    odom_heading_drift_radps: float = parameter(0.005, "Pose fusion: rate at which the odometry heading may "
                                                "drift (yaw-rate bias, slip in turns); process noise of the "
                                                "map->odom rotation.", min_value=1e-5, max_value=1.0,
                                                unit="rad/s", live=False)
    motion_smoothing_s: float = parameter(0.3, "Time constant smoothing the goal's and Tag1's velocity and "
                                          "acceleration estimates and the robot's acceleration.", min_value=0.0,
                                          max_value=10.0, unit="s", live=False)
    scan_max_invalid_ratio: float = parameter(0.5, "Safety: a scan with more than this fraction of NaN beams "
                                              "(REP-117: invalid measurement) is rejected and holds the robot "
                                              "until a valid scan.", min_value=0.0, max_value=1.0)
    collision_monitor_enabled: bool = parameter(True, "Safety: stop/slowdown zones and the stopping bound on "
                                                "the raw scan after the planner's twist (Nav2 collision_monitor "
                                                "semantics).")
    stop_zone_margin_m: float = parameter(0.1, "Collision monitor: stop zone radius = robot.radius_m + this; "
                                          "v = 0 (turning in place allowed) while the zone holds zone_min_points "
                                          "raw scan points. Also the margin kept by the stopping bound.",
                                          min_value=0.0, max_value=2.0, unit="m",
                                          derived=proportional("S_m", 0.1))
    slowdown_zone_margin_m: float = parameter(0.3, "Collision monitor: slowdown zone radius = robot.radius_m + "
                                              "this; v scaled by slowdown_ratio while the zone holds "
                                              "zone_min_points points.", min_value=0.0, max_value=5.0, unit="m",
                                              derived=proportional("S_m", 0.3))
    slowdown_ratio: float = parameter(0.5, "Collision monitor: speed factor inside the slowdown zone.",
                                      min_value=0.0, max_value=1.0)
    zone_half_angle_rad: float = parameter(math.pi / 2.0, "Collision monitor: the zones are sectors this wide "
                                           "either side of the direction of travel (pi/2: the half disc ahead, "
                                           "or behind when backing).", min_value=0.1, max_value=math.pi,
                                           unit="rad")
    zone_min_points: int = parameter(3, "Collision monitor and goal check: points needed to activate a zone or "
                                     "to call the goal occupied.", min_value=1, max_value=1000)
    stopping_bound_enabled: bool = parameter(True, "Collision monitor: never drive faster than the robot can "
                                             "stop (at robot.max_decel_mps2, after stopping_reaction_time_s) "
                                             "within the free distance ahead along the commanded arc.")
    stopping_reaction_time_s: float = parameter(0.3, "Stopping bound: time from an obstacle's appearance to the "
                                                "start of braking (scan age + one control period).",
                                                min_value=0.0, max_value=5.0, unit="s")
    moving_obstacle_term: str = parameter("miss", "Eqs 23-26's moving-obstacle repulsion: 'approach' = a push "
                                          "away along the line from the obstacle, in proportion to the approach "
                                          "speed and acceleration; 'miss' = a push along the miss direction, "
                                          "sideways to the relative velocity, for obstacles on a course closer "
                                          "than S within evasion_horizon_s (fields.py, README 'Moving "
                                          "obstacles').", choices=("approach", "miss"))
    evasion_enabled: bool = parameter(True, "Safety: when the commanded twist would meet a moving obstacle "
                                      "(tracked or Tag1 scan points moving on at their velocity) within "
                                      "evasion_takeover_s, take the closest motion primitive that does not within "
                                      "evasion_horizon_s, so the robot never stops in a moving obstacle's lane "
                                      "(evasion.py).")
    evasion_max_speed_mps: float = parameter(0.2, "Evasion: top speed of the evasion's motion primitives, at "
                                             "most robot.max_speed_mps: an evasion is a safety manoeuvre, and a "
                                             "robot held to its cruise speed cannot leave the lane of a faster "
                                             "walker (README 'Moving obstacles').", min_value=0.01,
                                             max_value=20.0, unit="m/s",
                                             derived=same_as(ROBOT_PREFIX + "max_speed_mps"))
    evasion_horizon_s: float = parameter(5.0, "Evasion: prediction horizon of the time to collision.",
                                         min_value=0.2, max_value=20.0, unit="s")
    evasion_takeover_s: float = parameter(3.0, "Evasion: the evasion takes over from the planner only when the "
                                          "commanded twist meets a moving obstacle within this time; its escapes "
                                          "are still rolled out over evasion_horizon_s (README 'Moving "
                                          "obstacles: the takeover time').", min_value=0.1, max_value=20.0,
                                          unit="s")
    evasion_margin_m: float = parameter(0.2, "Evasion: clearance kept from a moving obstacle's predicted "
                                        "points, beyond the body radius.", min_value=0.0, max_value=5.0,
                                        unit="m", derived=proportional("S_m", 0.2))
    evasion_velocity_uncertainty_mps: float = parameter(0.2, "Evasion: the predicted obstacle grows by this "
                                                        "much per second of prediction (the error of a tracked "
                                                        "or Tag1 velocity).", min_value=0.0, max_value=5.0,
                                                        unit="m/s")
    evasion_moving_speed_mps: float = parameter(0.15, "Evasion: scan points faster than this count as moving "
                                                "(above the tracker's noise on static clusters).", min_value=0.0,
                                                max_value=5.0, unit="m/s")
    progress_checker_enabled: bool = parameter(True, "Safety: no-progress detection, bounded recoveries, then "
                                               "failure (Nav2 progress checker semantics).")
    required_movement_radius_m: float = parameter(0.5, "Progress checker: distance the robot must move from its "
                                                  "baseline within movement_time_allowance_s.", min_value=0.01,
                                                  max_value=10.0, unit="m", derived=proportional("S_m", 0.5))
    movement_time_allowance_s: float = parameter(30.0, "Progress checker: time allowed to move "
                                                 "required_movement_radius_m before the robot counts as stuck.",
                                                 min_value=0.5, max_value=600.0, unit="s")
    required_approach_m: float = parameter(0.5, "Unreachable-goal check: how much closer than its best distance "
                                           "the robot must come to a goal (that stays within this of where it "
                                           "was) within approach_time_allowance_s.", min_value=0.01,
                                           max_value=10.0, unit="m", derived=proportional("S_m", 0.5))
    approach_time_allowance_s: float = parameter(150.0, "Unreachable-goal check: time allowed for an approach of "
                                                 "required_approach_m before the goal fails as unreachable (a "
                                                 "robot circling a walled-in goal keeps moving, so the movement "
                                                 "check alone never fails it).", min_value=1.0, max_value=3600.0,
                                                 unit="s")
    max_recoveries: int = parameter(3, "Recoveries (back off, planner reset) tried for one goal before it fails "
                                    "and the robot stops.", min_value=0, max_value=100)
    backoff_distance_m: float = parameter(0.3, "Recovery: distance driven straight backward when the rear sector "
                                          "is clear (0 = planner reset only).", min_value=0.0, max_value=2.0,
                                          unit="m", derived=proportional("S_m", 0.3))
    backoff_speed_mps: float = parameter(0.1, "Recovery: backward speed.", min_value=0.01, max_value=1.0,
                                         unit="m/s")
    guidance: GuidanceParams = group(GuidanceParams, GUIDANCE_PREFIX)
    """The global guidance rows, named ``guidance.<field>`` (``guidance.enabled``, ``guidance.grid_width_m``, ...), see
    GUIDANCE.md."""

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> "PlannerParams":
        """Build from the dict returned by :func:`planner_values` (or ``validate(PLANNER_PARAMETERS, ...)``)."""
        return build(cls, values)

    @property
    def robot_radius_m(self) -> float:
        """The footprint radius (``robot.radius_m``), Table 1's r."""
        return self.robot.radius_m


PLANNER_PARAMETERS = parameter_specs(PlannerParams)


def _rule_progress_reachable(values: Mapping[str, Any]) -> Optional[str]:
    """``required_movement_radius_m`` must be below ``robot_speed_mps * movement_time_allowance_s``."""
    reach_m = values["robot_speed_mps"] * values["movement_time_allowance_s"]
    if values["required_movement_radius_m"] >= reach_m:
        return (f"required_movement_radius_m ({values['required_movement_radius_m']}) must be below "
                f"robot_speed_mps * movement_time_allowance_s ({reach_m:.3f} m): the robot could never progress")
    return None


def _rule_grid_size(values: Mapping[str, Any]) -> Optional[str]:
    """The occupancy grid must have at most 4e6 cells."""
    cells = math.ceil(values["guidance.grid_width_m"] / values["guidance.grid_resolution_m"]) * math.ceil(
        values["guidance.grid_height_m"] / values["guidance.grid_resolution_m"])
    if cells > 4_000_000:
        return f"the occupancy grid would have {cells} cells (limit 4e6): enlarge guidance.grid_resolution_m or shrink it"
    return None


def _rule_lookahead_spans_cells(values: Mapping[str, Any]) -> Optional[str]:
    """``guidance.lookahead_m`` must be at least two grid cells."""
    if values["guidance.lookahead_m"] < 2.0 * values["guidance.grid_resolution_m"]:
        return (f"guidance.lookahead_m ({values['guidance.lookahead_m']}) must be at least two cells "
                f"(2 x guidance.grid_resolution_m = {2.0 * values['guidance.grid_resolution_m']})")
    return None


GUIDANCE_RULES = [
    less_than("guidance.grid_occupied_log_odds", "guidance.grid_log_odds_max", "no cell could ever read occupied"),
    at_most("guidance.min_replan_interval_s", "guidance.replan_period_s"),
    _rule_lookahead_spans_cells,
    _rule_grid_size,
]

PLANNER_RULES = [
    greater_than("R0_m", "rho0_m", "paper: R0 > rho0"),
    less_than("S_m", "rho0_m", "paper: S < rho0"),
    less_than(ROBOT_PREFIX + "radius_m", "S_m", "the safety circle must hold the body"),
    at_most("obstacle_resolution_m", "S_m", "a coarser grid could hide a gap narrower than the safety distance"),
    less_than("goal_tolerance_m", "S_m"),
    at_most("stop_zone_margin_m", "slowdown_zone_margin_m",
            "the slowdown zone contains the stop zone"),
    at_most("robot_speed_mps", ROBOT_PREFIX + "max_speed_mps", "the robot cannot drive faster than its top speed"),
    at_most("min_regulated_speed_mps", "robot_speed_mps"),
    at_most("evasion_max_speed_mps", ROBOT_PREFIX + "max_speed_mps",
            "the evasion cannot drive faster than the robot's top speed"),
    at_most("evasion_takeover_s", "evasion_horizon_s", "a contact beyond the horizon is never predicted"),
    _rule_progress_reachable,
    *GUIDANCE_RULES,
]


def profile_values(name: str) -> dict[str, Any]:
    """The values a profile sets (``config/profiles/<name>.yaml``, node ``iapf_planner``); none for 'robot'."""
    if name == "robot":
        return {}
    if name not in PROFILES:
        raise ParameterError(f"invalid parameters:\n  profile: {name!r} is not one of {list(PROFILES)}"
                             f"{did_you_mean(str(name), PROFILES)}")
    return load_ros_params_file(config_dir("iapf_planner") / "profiles" / f"{name}.yaml", "iapf_planner")


def with_profile(values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` over the values of the profile they name (default 'robot'): explicit settings win."""
    return {**profile_values(values.get("profile", "robot")), **values}


def planner_values(values: Mapping[str, Any]) -> dict[str, Any]:
    """The complete, validated planner values for the given ones (profile applied, the rest derived from the
    robot description); ParameterError listing every problem."""
    return validate(PLANNER_PARAMETERS, with_profile(values), PLANNER_RULES)


def default_params(**overrides: Any) -> PlannerParams:
    """Validated parameters for ``overrides`` (profile and derivations applied; convenience for tests and
    headless tools)."""
    return PlannerParams.from_values(planner_values(overrides))
