"""Parameters of the sim_world node and of the world generators (schema rows, cross rules)."""
from __future__ import annotations

from dataclasses import replace

from iapf_common.parameters import Derivation, ParameterSpec, at_most, greater_than, parameter_specs
from iapf_common.robot import ROBOT_PREFIX, load_robot_values
from sim_world.odometry import OdometryNoise

ODOMETRY_PREFIX = "odom_"
"""The sim_world parameters of the wheel-odometry noise are ``odom_`` + an :class:`OdometryNoise` field."""

SIM_WORLD_PARAMETERS = [
    ParameterSpec("scenario", "experiment_arena",
                  "Scenario: a name under config/scenarios/ or a path to a scenario file.", live=False),
    ParameterSpec("drive", "joint_commands",
                  "What moves the simulated robot: the kinematics node's /joint_commands wheel speeds (with "
                  "/legs/body_twist in foot mode), or /cmd_vel Twists directly (planner-only runs).",
                  choices=("joint_commands", "cmd_vel"), live=False),
    ParameterSpec("step_s", 0.05, "Simulation time step (s of sim time per step).", 0.001, 0.1, live=False),
    ParameterSpec("real_time_factor", 0.0, "Sim seconds per wall second; 0 runs as fast as the graph keeps up "
                  "(with lockstep).", 0.0, 1000.0, live=False),
    ParameterSpec("lockstep", True, "Hold each step until every node has computed on its data: the clock of a "
                  "step goes out once every simulated sensor has reported sampling it (/sim/sensor_ticks), the next "
                  "step waits for the planner's step and drive command (/iapf/status, then a drive command) when "
                  "the planner steps; the world waits at t = 0 for lockstep_start_nodes (pacing faster than real "
                  "time, reproducible runs; set false when no planner runs).", live=False),
    ParameterSpec("control_period_s", 0.1, "Lockstep: the planner's control period (its steps at k * period from "
                  "t = 0).", 0.01, 1.0, live=False),
    ParameterSpec("lockstep_timeout_s", 10.0, "Wall seconds to wait for a sensor's report or the planner's answer "
                  "at a step before going on (a node starved that long on a loaded machine is rare; a silent "
                  "sensor, planner status or drive command is not waited for again until it comes again, so a "
                  "dead node costs one wait; the robot keeps its last command; a warning is logged).", 0.001,
                  60.0, live=False),
    ParameterSpec("lockstep_start_nodes", ["lidar_sim", "uwb_sim", "iapf_planner", "hybrid_leg_kinematics"],
                  "Lockstep: nodes that must be in the ROS graph before the world leaves t = 0 (with drive "
                  "cmd_vel, leave out hybrid_leg_kinematics; [] = start at once).", live=False),
    ParameterSpec("lockstep_step_topics", ["/scan"],
                  "Lockstep: topics whose samples make the planner step at once (its step on each scan), so the "
                  "next step waits for that step too.", live=False),
    ParameterSpec("planner_failure_end_s", 1.0,
                  "End the episode with outcome goal_failed once the planner's /iapf/status has declared the "
                  "goal failed (its 'failure' field) for this long (s of sim time; a goal a passing pedestrian covers for a moment has not "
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
                  0.1, 100.0, live=False),
    ParameterSpec("obstacles_publish_rate_hz", 10.0, "Rate of /sim/obstacles (moving obstacle markers).",
                  0.1, 100.0, live=False),
    ParameterSpec("map_resolution_m", 0.1, "Cell size of the site map on /map (the static obstacles, as "
                  "map_server would serve them).", 0.02, 1.0, live=False),
    *parameter_specs(OdometryNoise, ODOMETRY_PREFIX),
    ParameterSpec("seed", 0, "Seed of the odometry noise generator.", 0, 2**31 - 1, live=False),
]


SIM_WORLD_RULES = [at_most("step_s", "control_period_s",
                           "lockstep could not hold the clock within one control period")]


def _episode_rows(robot: str, robot_note: str, goal_tolerance_m: float, timeout_s: float):
    """The robot description, its radius, goal tolerance, time step and timeout rows of a benchmark family."""
    radius_m = load_robot_values(robot)[ROBOT_PREFIX + "radius_m"]
    return [ParameterSpec("robot_description", robot, f"The robot the family is made for ({robot_note}): a name "
                          "under config/robots/; the episodes run it, and the world keeps room for its radius."),
            ParameterSpec("robot_radius_m", radius_m, "Body radius the world keeps room for (m).", 0.05, 5.0,
                          derived=Derivation("robot.radius_m of robot_description", lambda values: load_robot_values(
                              values["robot_description"])[ROBOT_PREFIX + "radius_m"])),
            ParameterSpec("goal_tolerance_m", goal_tolerance_m, "Run succeeds when the robot centre is this close to "
                          "the goal (m).", 0.01, 10.0),
            ParameterSpec("dt_s", 0.1, "Episode time step (s).", 0.001, 1.0),
            ParameterSpec("timeout_s", timeout_s, "Episode timeout (s).", 1.0, 1e5)]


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


def _room_for_start_and_goal(values):
    if min(values["width_m"], values["height_m"]) < 4.0 * values["robot_radius_m"] + 2.0:
        return "width_m and height_m must leave room for the start and goal bands (>= 4 robot radii + 2 m)"
    return None


RANDOM_WORLD_RULES = [at_most("obstacle_size_min_m", "obstacle_size_max_m"), _room_for_start_and_goal]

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


CROWD_WORLD_RULES = [at_most("pedestrian_speed_min_mps", "pedestrian_speed_max_mps"),
                     at_most("path_length_min_m", "path_length_max_m"), _room_for_start_and_goal]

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


def _lane_rows(walker: str, angle_max_rad: float, route_margin_m: float, clearance_m: float, clear_time_s: float):
    """The lane rows of a crossing-traffic family (``sim_world.random_worlds.crossing_walkers``)."""
    return [ParameterSpec("crossing_angle_max_rad", angle_max_rad, "Largest angle between a lane and the route's "
                          "normal, drawn uniformly in +-this (0 = every lane perpendicular to the route) (rad).",
                          0.0, 1.4),
            ParameterSpec("lane_route_margin_m", route_margin_m, "Lanes cross the start-goal line between start + "
                          "this and goal - this (m).", 0.0, 100.0),
            ParameterSpec("start_clearance_m", clearance_m, f"No {walker} comes closer than this body clearance to "
                          "the robot's start disc during the first start_clear_time_s (redrawn otherwise) (m).",
                          0.0, 20.0),
            ParameterSpec("start_clear_time_s", clear_time_s, "How long the start stays clear (s).", 0.0, 1000.0),
            ParameterSpec("max_attempts", 50, f"Redraws of a {walker} that comes too close to the start before it "
                          "is dropped.", 1, 10000)]



def _distance_band(name: str, defaults_m: tuple[float, float], what: str):
    """``<name>_min_m`` and ``<name>_max_m`` rows: the band a distance (``what``) is drawn in, 0.1-50 m."""
    return [ParameterSpec(f"{name}_{end}_m", default, f"{word} {what}; drawn uniformly in the band (m).", 0.1, 50.0)
            for end, default, word in zip(("min", "max"), defaults_m, ("Shortest", "Longest"))]


DENSE_CLUTTER_PARAMETERS = [
    ParameterSpec("seed", 0, "Seed of the dense-clutter generator (same seed, same world); it draws the fill "
                  "share, the smoothing passes, the cells and the start and goal.", 0, 2**31 - 1),
    ParameterSpec("cell_size_m", 0.15, "Side of a field cell = cylinder diameter (BARN: 0.15 m) (m).", 0.05, 2.0),
    ParameterSpec("cells_along", 30, "Field cells along the route (+x) (BARN: 30).", 4, 200),
    ParameterSpec("cells_across", 30, "Field cells across the route (y), side wall to side wall (BARN: 30).",
                  4, 200),
    ParameterSpec("fill_min", 0.10, "Smallest initial random fill share of the cellular automaton (each cell "
                  "occupied with this probability before smoothing; BARN's fill percent).", 0.0, 1.0),
    ParameterSpec("fill_max", 0.30, "Largest initial random fill share; a world's share is drawn uniformly "
                  "between fill_min and fill_max (none of 93 worlds drawn above 0.30 kept a 2 r + 0.15 m "
                  "passage).", 0.0, 1.0),
    ParameterSpec("smoothing_passes_min", 2, "Fewest smoothing passes of the automaton (BARN: 2).", 0, 20),
    ParameterSpec("smoothing_passes_max", 4, "Most smoothing passes; a world's count is drawn uniformly between "
                  "the two, ends included (BARN: 4).", 0, 20),
    ParameterSpec("birth_neighbours", 5, "Smoothing rule: a cell becomes occupied when at least this many of its "
                  "8 neighbours are (BARN: more than 4).", 1, 8),
    ParameterSpec("survival_neighbours", 2, "Smoothing rule: a cell becomes free when fewer than this many of its "
                  "8 neighbours are occupied (BARN: fewer than 2); in between it keeps its state.", 0, 8),
    ParameterSpec("cylinder_radius_m", 0.075, "Radius of the cylinder standing in every occupied cell with a free "
                  "neighbour (m).", 0.01, 1.0),
    *_distance_band("start_distance", (2.0, 3.0), "distance from the start to the field's entry edge"),
    *_distance_band("goal_distance", (3.0, 4.0), "distance from the field's exit edge to the goal"),
    ParameterSpec("lateral_offset_max_m", 1.0, "Largest offset of the start and of the goal (each drawn) from the "
                  "field's centre line (m).", 0.0, 50.0),
    ParameterSpec("end_wall_margin_m", 1.0, "Distance from the start to the hall's back wall and from the goal to "
                  "its front wall (m).", 0.1, 50.0),
    ParameterSpec("clearance_margin_m", 0.075, "Solvability: a world is kept when the robot disc grown by this "
                  "margin has a path, i.e. passages of at least 2 (robot_radius_m + margin) between surfaces "
                  "(0.075 m: 2 r + 0.15 m, issue 11's narrow-passage target) (m).", 0.0, 5.0),
    ParameterSpec("solvability_resolution_m", 0.025, "Grid of the solvability check (m); cells whose centre keeps "
                  "robot_radius_m + clearance_margin_m - half a cell from every surface are free, so a passage of "
                  "2 (r + margin) is always found and one narrower than 2 (r + margin) - resolution never.",
                  0.005, 0.5),
    *_episode_rows("compact", "issue 11's small robot: 0.3 m, 2 m/s", 1.0, 100.0),
]


def _cylinders_fit_cells(values):
    if 2.0 * values["cylinder_radius_m"] > values["cell_size_m"]:
        return "cylinder_radius_m must not exceed half of cell_size_m (cylinders of two cells must not overlap)"
    return None


def _offsets_fit_hall(values):
    half_width_m = 0.5 * values["cells_across"] * values["cell_size_m"]
    if values["lateral_offset_max_m"] + values["robot_radius_m"] >= half_width_m:
        return ("lateral_offset_max_m + robot_radius_m must stay below half the field width "
                "(cells_across * cell_size_m / 2): the start and goal must lie between the side walls")
    return None


DENSE_CLUTTER_RULES = [at_most("fill_min", "fill_max"), at_most("smoothing_passes_min", "smoothing_passes_max"),
                       at_most("start_distance_min_m", "start_distance_max_m"),
                       at_most("goal_distance_min_m", "goal_distance_max_m"),
                       at_most("survival_neighbours", "birth_neighbours",
                               "a cell born by the rule must not be freed by it"),
                       _cylinders_fit_cells,
                       greater_than("start_distance_min_m", "robot_radius_m",
                                    "the robot must start clear of the field"),
                       _offsets_fit_hall,
                       greater_than("end_wall_margin_m", "robot_radius_m",
                                    "the robot must start clear of the back wall")]


def _with_defaults(specs, **defaults):
    """The rows of ``specs`` named in ``defaults``, each with that default."""
    by_name = {spec.name: spec for spec in specs}
    return [replace(by_name[name], default=value) for name, value in defaults.items()]


CROSSING_WORLD_PARAMETERS = [
    ParameterSpec("seed", 0, "Seed of the crossing-traffic generator (same seed, same lanes and phases).",
                  0, 2**31 - 1),
    ParameterSpec("width_m", 24.0, "Field extent along the route (x) (m).", 6.0, 200.0),
    ParameterSpec("route_margin_m", 2.0, "Start at (route_margin_m, height / 2), goal at (width - route_margin_m, "
                  "height / 2) (issue 12: (2, 12) to (22, 12)) (m).", 0.5, 100.0),
    ParameterSpec("pedestrian_count", 8, "Pedestrians walking back and forth on lanes across the route.", 1, 100),
    *_with_defaults(CROWD_WORLD_PARAMETERS, height_m=24.0, pedestrian_radius_m=0.3, pedestrian_speed_min_mps=0.2,
                    pedestrian_speed_max_mps=0.5),
    *_lane_rows("pedestrian", 0.7853981633974483, 1.0, 0.5, 10.0),
    *_episode_rows("wheel_foot", "the paper's robot, Table 1: 0.5 m", 0.3, 150.0),
]


def _route_inside_field(values):
    if 2.0 * values["route_margin_m"] + 2.0 * values["lane_route_margin_m"] >= values["width_m"]:
        return "2 route_margin_m + 2 lane_route_margin_m must stay below width_m (no room for lanes on the route)"
    if values["route_margin_m"] <= values["robot_radius_m"]:
        return "route_margin_m must exceed robot_radius_m (start and goal inside the field)"
    return None


CROSSING_WORLD_RULES = [at_most("pedestrian_speed_min_mps", "pedestrian_speed_max_mps"), _route_inside_field]

DENSE_MOVING_PARAMETERS = DENSE_CLUTTER_PARAMETERS + [
    ParameterSpec("moving_count", 6, "Moving cylinders walking back and forth across the route (before, in and "
                  "beyond the field; they pass through the static cylinders).", 0, 100),
    ParameterSpec("moving_radius_m", 0.15, "Radius of a moving cylinder (m).", 0.01, 2.0),
    ParameterSpec("reference_speed_mps", 1.0, "Speed the moving cylinders' speed band is relative to: the cruise "
                  "a 2 m/s robot can hold through 0.75 m passages (a BARN score of 0.4 needs 0.8 m/s along the "
                  "shortest path) (m/s).", 0.01, 20.0),
    ParameterSpec("moving_speed_min_ratio", 0.4, "Slowest moving cylinder over reference_speed_mps (the crossing "
                  "family's slow band: 0.2 m/s over its 0.5 m/s robot).", 0.01, 10.0),
    ParameterSpec("moving_speed_max_ratio", 1.0, "Fastest moving cylinder over reference_speed_mps (slow band: up "
                  "to the reference speed; the fast band goes to 1.8).", 0.01, 10.0),
    *_lane_rows("moving cylinder", 0.5235987755982988, 0.5, 0.3, 5.0),
]

DENSE_MOVING_RULES = DENSE_CLUTTER_RULES + [at_most("moving_speed_min_ratio", "moving_speed_max_ratio")]
