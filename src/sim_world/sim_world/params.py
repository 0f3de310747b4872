"""Parameters of the sim_world node and of the random world generator (schema rows, cross rules)."""
from __future__ import annotations

from iapf_common.parameters import ParameterSpec

SIM_WORLD_PARAMETERS = [
    ParameterSpec("scenario", "experiment_arena",
                  "Scenario: a name under config/scenarios/ or a path to a scenario file.", read_only=True),
    ParameterSpec("drive", "joint_commands",
                  "What moves the simulated robot: the kinematics node's /joint_commands wheel speeds (with "
                  "/legs/body_twist in foot mode), or /cmd_vel Twists directly (planner-only runs).",
                  choices=("joint_commands", "cmd_vel"), read_only=True),
    ParameterSpec("step_s", 0.05, "Simulation time step (s of sim time per step).", 0.001, 0.1, read_only=True),
    ParameterSpec("real_time_factor", 0.0, "Sim seconds per wall second; 0 runs as fast as the graph keeps up "
                  "(with lockstep).", 0.0, 1000.0),
    ParameterSpec("lockstep", True, "Hold each step until every node has computed on its data: the clock of a "
                  "step goes out once every simulated sensor has reported sampling it (/sim/sensor_ticks), the next "
                  "step waits for the planner's step and drive command (/iapf/status, then a drive command) when "
                  "the planner steps; the world waits at t = 0 for lockstep_start_nodes (pacing faster than real "
                  "time, reproducible runs; set false when no planner runs)."),
    ParameterSpec("control_period_s", 0.1, "Lockstep: the planner's control period (its steps at k * period from "
                  "t = 0).", 0.01, 1.0, read_only=True),
    ParameterSpec("lockstep_timeout_s", 2.0, "Wall seconds to wait for a sensor's report or the planner's answer "
                  "at a step before going on (a silent sensor is not waited for again until it reports; the "
                  "robot keeps its last command; a warning is logged).", 0.001, 60.0),
    ParameterSpec("lockstep_start_nodes", ["lidar_sim", "uwb_sim", "iapf_planner", "hybrid_leg_kinematics"],
                  "Lockstep: nodes that must be in the ROS graph before the world leaves t = 0 (with drive "
                  "cmd_vel, leave out hybrid_leg_kinematics; [] = start at once).", read_only=True),
    ParameterSpec("lockstep_step_topics", ["/scan"],
                  "Lockstep: topics whose samples make the planner step at once (its step on each scan), so the "
                  "next step waits for that step too.", read_only=True),
    ParameterSpec("planner_failure_end_s", 1.0,
                  "End the episode with outcome goal_failed once the planner's /iapf/status has said 'failed: "
                  "...' for this long (s of sim time; a goal a passing pedestrian covers for a moment has not "
                  "failed).", 0.0, 60.0),
    ParameterSpec("command_timeout_s", 0.5, "Sim seconds after which a silent drive input stops the robot.",
                  0.01, 10.0),
    ParameterSpec("stop_on_collision", True,
                  "End the episode at the first collision (else keep going and count every colliding step)."),
    ParameterSpec("shutdown_on_episode_end", False, "Shut the node down when the episode ends (launcher runs)."),
    ParameterSpec("summary_path", "", "Where to write the episode summary as JSON at the end ('' = nowhere)."),
    ParameterSpec("trajectory_path", "", "Where to write the robot's true pose at every step as CSV (t_s, x_m, "
                  "y_m, yaw_rad) at the end ('' = nowhere): two runs compare step by step."),
    ParameterSpec("goal_publish_rate_hz", 10.0, "Rate of /goal_pose (moving goals move between messages).",
                  0.1, 100.0),
    ParameterSpec("obstacles_publish_rate_hz", 10.0, "Rate of /sim/obstacles (moving obstacle markers).",
                  0.1, 100.0),
    ParameterSpec("map_resolution_m", 0.1, "Cell size of the site map on /map (the static obstacles, as "
                  "map_server would serve them).", 0.02, 1.0),
    ParameterSpec("odom_linear_slip_ratio", 0.02, "Wheel odometry: 1-sigma speed error as a fraction of speed.",
                  0.0, 0.5),
    ParameterSpec("odom_angular_slip_ratio", 0.02, "Wheel odometry: 1-sigma turn-rate error as a fraction.",
                  0.0, 0.5),
    ParameterSpec("odom_yaw_rate_bias_radps", 0.0005, "Wheel odometry: constant yaw-rate bias (rad/s).",
                  -0.1, 0.1),
    ParameterSpec("seed", 0, "Seed of the odometry noise generator.", 0, 2**31 - 1),
]


def _step_within_control_period(values):
    if values["step_s"] > values["control_period_s"]:
        return (f"step_s ({values['step_s']}) must not exceed control_period_s ({values['control_period_s']}): "
                "lockstep could not hold the clock within one control period")
    return None


SIM_WORLD_RULES = [_step_within_control_period]

RANDOM_WORLD_PARAMETERS = [
    ParameterSpec("seed", 0, "Seed of the world generator (same seed, same world).", 0, 2**31 - 1),
    ParameterSpec("width_m", 20.0, "Arena extent along x (m).", 6.0, 200.0),
    ParameterSpec("height_m", 20.0, "Arena extent along y (m).", 6.0, 200.0),
    ParameterSpec("clutter_per_100m2", 2.0, "Static clutter (discs and boxes) per 100 m^2 of arena.", 0.0, 50.0),
    ParameterSpec("obstacle_size_min_m", 0.3, "Smallest clutter radius / half box side (m).", 0.05, 5.0),
    ParameterSpec("obstacle_size_max_m", 1.0, "Largest clutter radius / half box side (m).", 0.05, 5.0),
    ParameterSpec("box_fraction", 0.5, "Share of clutter items that are boxes (the rest are discs).", 0.0, 1.0),
    ParameterSpec("trap_count", 1, "U/C-shaped traps, placed across the start-goal line, open to the start.",
                  0, 10),
    ParameterSpec("trap_width_m", 4.0, "Inner width of a trap (m).", 1.0, 20.0),
    ParameterSpec("trap_depth_m", 3.0, "Inner depth of a trap (m).", 1.0, 20.0),
    ParameterSpec("trap_curved", False, "C-shaped traps (arc of columns) instead of U-shaped plates."),
    ParameterSpec("trap_nesting", 1, "Traps nested in each trap (1 = a single trap, 2 = a trap inside a larger "
                  "one, ...), all open toward the start.", 1, 4),
    ParameterSpec("trap_nest_gap_m", 2.0, "Gap between the walls of two nested traps (each outer trap is 2 gaps "
                  "wider and deeper than the one inside it) (m).", 0.5, 10.0),
    ParameterSpec("arena_walls", False, "Solid arena sides (seen by the lidar, a closed hall) instead of a "
                  "limit the robot must not leave."),
    ParameterSpec("pedestrian_count", 1, "Pedestrians walking back and forth across the start-goal line.", 0, 20),
    ParameterSpec("pedestrian_speed_mps", 0.3, "Pedestrian walking speed (paper Section 6.3: 0.3 m/s).", 0.01, 3.0),
    ParameterSpec("pedestrian_radius_m", 0.3, "Pedestrian body radius (m).", 0.05, 2.0),
    ParameterSpec("start_goal_clearance_m", 1.5,
                  "Every obstacle keeps at least this body clearance from the start and the goal (m).", 0.0, 20.0),
    ParameterSpec("robot_radius_m", 0.5, "Robot body radius (paper Table 1: 0.5 m).", 0.05, 5.0),
    ParameterSpec("dt_s", 0.1, "Episode time step (s).", 0.001, 1.0),
    ParameterSpec("timeout_s", 300.0, "Episode timeout (s).", 1.0, 1e5),
    ParameterSpec("max_attempts", 50, "Redraws of an item that violates the start/goal clearance before it is "
                  "dropped.", 1, 10000),
]


def _size_order(values):
    if values["obstacle_size_min_m"] > values["obstacle_size_max_m"]:
        return "obstacle_size_min_m must not exceed obstacle_size_max_m"
    return None


def _room_for_start_and_goal(values):
    if min(values["width_m"], values["height_m"]) < 4.0 * values["robot_radius_m"] + 2.0:
        return "width_m and height_m must leave room for the start and goal bands (>= 4 robot radii + 2 m)"
    return None


RANDOM_WORLD_RULES = [_size_order, _room_for_start_and_goal]

CORRIDOR_WORLD_PARAMETERS = [
    ParameterSpec("seed", 0, "Seed of the corridor generator (same seed, same corridor).", 0, 2**31 - 1),
    ParameterSpec("length_m", 20.0, "Corridor length along x, end cap to end cap (m).", 6.0, 200.0),
    ParameterSpec("corridor_width_m", 3.0, "Inner width between the two walls (m).", 0.5, 20.0),
    ParameterSpec("bend_count", 2, "Interior waypoints of the centre line (0 = straight corridor).", 0, 20),
    ParameterSpec("bend_offset_max_m", 2.0, "Largest lateral offset of a centre-line waypoint (m).", 0.0, 50.0),
    ParameterSpec("clutter_count", 2, "Boxes jutting out of the walls into the corridor.", 0, 50),
    ParameterSpec("clutter_depth_max_m", 1.0, "Largest depth a box juts into the corridor (m).", 0.05, 10.0),
    ParameterSpec("start_goal_clearance_m", 1.0,
                  "Every box keeps at least this body clearance from the start and the goal (m).", 0.0, 20.0),
    ParameterSpec("robot_radius_m", 0.5, "Robot body radius (paper Table 1: 0.5 m).", 0.05, 5.0),
    ParameterSpec("dt_s", 0.1, "Episode time step (s).", 0.001, 1.0),
    ParameterSpec("timeout_s", 150.0, "Episode timeout (s).", 1.0, 1e5),
    ParameterSpec("max_attempts", 50, "Redraws of a box that violates the start/goal clearance before it is "
                  "dropped.", 1, 10000),
]


def _corridor_fits_robot(values):
    if values["corridor_width_m"] <= 2.0 * values["robot_radius_m"]:
        return "corridor_width_m must exceed the robot diameter (2 * robot_radius_m)"
    return None


CORRIDOR_WORLD_RULES = [_corridor_fits_robot]

CROWD_WORLD_PARAMETERS = [
    ParameterSpec("seed", 0, "Seed of the crowd generator (same seed, same crowd).", 0, 2**31 - 1),
    ParameterSpec("width_m", 16.0, "Area extent along x (m); start near x = 0, goal near x = width.", 6.0, 200.0),
    ParameterSpec("height_m", 12.0, "Area extent along y (m).", 6.0, 200.0),
    ParameterSpec("pedestrian_count", 8, "Pedestrians walking back and forth on random straight paths.", 1, 100),
    ParameterSpec("pedestrian_speed_min_mps", 0.2, "Slowest pedestrian (m/s).", 0.01, 3.0),
    ParameterSpec("pedestrian_speed_max_mps", 0.5, "Fastest pedestrian (m/s).", 0.01, 3.0),
    ParameterSpec("pedestrian_radius_m", 0.3, "Pedestrian body radius (m).", 0.05, 2.0),
    ParameterSpec("path_length_min_m", 3.0, "Shortest pedestrian path (m).", 0.5, 100.0),
    ParameterSpec("path_length_max_m", 8.0, "Longest pedestrian path (m).", 0.5, 100.0),
    ParameterSpec("start_goal_clearance_m", 1.0, "Every pedestrian keeps at least this body clearance from the "
                  "start and the goal over its whole path (m).", 0.0, 20.0),
    ParameterSpec("robot_radius_m", 0.5, "Robot body radius (paper Table 1: 0.5 m).", 0.05, 5.0),
    ParameterSpec("dt_s", 0.1, "Episode time step (s).", 0.001, 1.0),
    ParameterSpec("timeout_s", 150.0, "Episode timeout (s).", 1.0, 1e5),
    ParameterSpec("max_attempts", 50, "Redraws of a pedestrian path that violates the clearance or leaves the "
                  "area before it is dropped.", 1, 10000),
]


def _speed_order(values):
    if values["pedestrian_speed_min_mps"] > values["pedestrian_speed_max_mps"]:
        return "pedestrian_speed_min_mps must not exceed pedestrian_speed_max_mps"
    return None


def _path_length_order(values):
    if values["path_length_min_m"] > values["path_length_max_m"]:
        return "path_length_min_m must not exceed path_length_max_m"
    return None


CROWD_WORLD_RULES = [_speed_order, _path_length_order, _room_for_start_and_goal]

MAZE_WORLD_PARAMETERS = [
    ParameterSpec("seed", 0, "Seed of the maze generator (same seed, same maze).", 0, 2**31 - 1),
    ParameterSpec("cells_x", 5, "Maze cells along x; the start is in cell (0, 0).", 2, 30),
    ParameterSpec("cells_y", 5, "Maze cells along y; the goal is in cell (cells_x - 1, cells_y - 1).", 2, 30),
    ParameterSpec("cell_size_m", 3.0, "Side of a maze cell = corridor width (3 m = 2 x (robot radius + the "
                  "paper's safe distance S = 1 m)) (m).", 0.5, 20.0),
    ParameterSpec("extra_openings", 0.1, "Share of the interior walls left by the depth-first maze that are "
                  "removed as well (0 = a perfect maze, one route; more = loops).", 0.0, 1.0),
    ParameterSpec("robot_radius_m", 0.5, "Robot body radius (paper Table 1: 0.5 m).", 0.05, 5.0),
    ParameterSpec("dt_s", 0.1, "Episode time step (s).", 0.001, 1.0),
    ParameterSpec("timeout_s", 300.0, "Episode timeout (s).", 1.0, 1e5),
]


def _cells_fit_robot(values):
    if values["cell_size_m"] <= 2.0 * values["robot_radius_m"]:
        return "cell_size_m must exceed the robot diameter (2 * robot_radius_m)"
    return None


MAZE_WORLD_RULES = [_cells_fit_robot]

DEAD_END_WORLD_PARAMETERS = [
    ParameterSpec("seed", 0, "Seed of the dead-end generator (same seed, same layout).", 0, 2**31 - 1),
    ParameterSpec("length_cells", 6, "Cells of the main corridor from the start to its dead end; the goal is in "
                  "the cell behind the end wall.", 3, 30),
    ParameterSpec("cell_size_m", 3.0, "Side of a cell = corridor width (m).", 0.5, 20.0),
    ParameterSpec("detour_offset_max_cells", 2, "Largest sideways offset (cells) of the parallel corridor that "
                  "leads round the end wall to the goal.", 1, 10),
    ParameterSpec("stub_count", 3, "Side dead ends branching off the main corridor.", 0, 30),
    ParameterSpec("stub_length_max_cells", 2, "Longest side dead end (cells).", 1, 10),
    ParameterSpec("robot_radius_m", 0.5, "Robot body radius (paper Table 1: 0.5 m).", 0.05, 5.0),
    ParameterSpec("dt_s", 0.1, "Episode time step (s).", 0.001, 1.0),
    ParameterSpec("timeout_s", 300.0, "Episode timeout (s).", 1.0, 1e5),
]

DEAD_END_WORLD_RULES = [_cells_fit_robot]
