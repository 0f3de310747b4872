"""Global guidance: parameters, target selection (goal in sight / carrot), replanning rate, unsolvable, and a
closed-loop check that IAPF + guidance leaves a deep U trap where IAPF alone stays caught.

The closed loop is the paper's MATLAB-style harness of test_planner.py (a holonomic point robot moving
V_rob dt along the resultant force, dt = 0.1 s) with a simulated 360-beam, 5 m lidar (sim_world's ray cast)
feeding both the planner (obstacle points) and the guidance (occupancy grid) every step.
"""
import math

import numpy as np
import pytest

from iapf_common.parameters import ParameterError
from iapf_planner.guidance.global_path import OUTSIDE_GRID, UNSOLVABLE, distance_to_polyline_m, plan_path
from iapf_planner.guidance.global_guidance import DIRECT, PATH, GlobalGuidance, carrot, select_target
from iapf_planner.guidance.occupancy_grid import GridGeometry, GridLayers, SiteMap
from iapf_planner.params import GUIDANCE_PREFIX, GuidanceParams, default_params
from iapf_planner.potential.planner import Planner, PlannerInput
from sim_world.geometry import Geometry, Wall

DT_S = 0.1
RES_M = 0.1


def guidance_params(**overrides):
    """The guidance parameters of the paper profile with ``overrides`` (GuidanceParams field names)."""
    return default_params(**{"profile": "paper", **{GUIDANCE_PREFIX + k: v for k, v in overrides.items()}}).guidance


def layers_with_wall():
    """20 m x 10 m free grid, a lethal wall x in [9.5, 10.5], y in [2, 10] (m)."""
    lethal = np.zeros((100, 200), bool)
    lethal[20:, 95:105] = True
    geometry = GridGeometry(np.zeros(2), RES_M, 200, 100)
    return GridLayers(geometry, lethal, np.ones(lethal.shape), np.zeros(lethal.shape, bool), lethal, 0.0)


def test_defaults_validate_and_rules_reject_inconsistent_values():
    params = guidance_params()
    assert params.enabled is False and params.grid_resolution_m == 0.1
    with pytest.raises(ParameterError, match="guidance.min_replan_interval_s"):
        guidance_params(min_replan_interval_s=5.0, replan_period_s=2.0)
    with pytest.raises(ParameterError, match="guidance.grid_occupied_log_odds"):
        guidance_params(grid_occupied_log_odds=4.0, grid_log_odds_max=3.5)
    with pytest.raises(ParameterError, match="cells"):
        guidance_params(grid_width_m=500.0, grid_height_m=500.0, grid_resolution_m=0.02)
    with pytest.raises(ValueError, match="missing"):
        GuidanceParams.from_values({"guidance.enabled": True})


def test_goal_in_clear_sight_is_the_target():
    grid_layers = layers_with_wall()
    goal = np.array([15.0, 1.0])
    path = plan_path(grid_layers, (2.0, 1.0), goal, 0.0, 0.3)
    target, mode = select_target(grid_layers, np.array([2.0, 1.0]), goal, path, 2.0)
    assert mode == DIRECT and np.array_equal(target, goal)


def test_goal_out_of_sight_gives_a_carrot_lookahead_along_the_path():
    grid_layers = layers_with_wall()
    robot, goal = np.array([5.0, 6.0]), np.array([15.0, 6.0])
    path = plan_path(grid_layers, robot, goal, 0.0, 0.3)
    target, mode = select_target(grid_layers, robot, goal, path, 2.0)
    assert mode == PATH
    _, robot_arc = distance_to_polyline_m(path.points_xy, robot)
    distance, carrot_arc = distance_to_polyline_m(path.points_xy, target)
    assert distance == pytest.approx(0.0, abs=1e-9)
    assert carrot_arc - robot_arc == pytest.approx(2.0, abs=RES_M)
    assert target[1] < 6.0  # heading down toward the wall's open end


def test_carrot_pulled_back_to_what_the_robot_sees():
    grid_layers = layers_with_wall()
    path_xy = np.array([[6.0, 1.0], [11.0, 1.0], [11.0, 6.0]])
    robot = np.array([8.0, 3.5])  # off the path: the wall hides the path beyond x ~ 10.4 from it
    target = carrot(grid_layers, robot, path_xy, 4.0)  # 4 m past (8, 1) would be (11, 2)
    assert 9.5 < target[0] < 10.6 and target[1] == pytest.approx(1.0)


def test_unsolvable_and_outside_grid_keep_the_goal_and_say_so():
    grid_layers = layers_with_wall()
    enclosed = GridLayers(grid_layers.geometry, np.ones((100, 200), bool), grid_layers.clearance_cost,
                          grid_layers.unknown, grid_layers.occupied, 0.0)
    goal = np.array([15.0, 6.0])
    path = plan_path(enclosed, (5.0, 6.0), goal, 0.0, 0.3)
    assert select_target(enclosed, np.array([5.0, 6.0]), goal, path, 2.0) == (goal, UNSOLVABLE)
    far_goal = np.array([50.0, 6.0])
    path = plan_path(grid_layers, (5.0, 6.0), far_goal, 0.0, 0.3)
    assert select_target(grid_layers, np.array([5.0, 6.0]), far_goal, path, 2.0)[1] == OUTSIDE_GRID


def wall_geometry():
    return Geometry.from_shapes([Wall(np.array([[4.0, -3.0], [4.0, 3.0]]))])


def scan_ranges(geometry, robot_xy, beams=360, max_range_m=5.0):
    return geometry.raycast(robot_xy, np.linspace(-math.pi, math.pi, beams, endpoint=False), max_range_m)


def test_guidance_replans_at_its_low_rate_not_every_step():
    guidance = GlobalGuidance(guidance_params(grid_origin_x_m=-5.0, grid_width_m=20.0, grid_height_m=15.0,
                                              grid_origin_y_m=-7.5), 0.5, 1.0)
    geometry, goal = wall_geometry(), np.array([9.0, 0.0])
    replans, modes = [], []
    for k in range(50):
        robot = np.array([0.01 * k, 0.0])
        guidance.on_scan((*robot, 0.0), scan_ranges(geometry, robot), -math.pi, 2 * math.pi / 360, 0.15, 5.0)
        result = guidance.step(k * DT_S, robot, goal)
        replans.append(result.replan_reason)
        modes.append(result.mode)
    assert [reason for reason in replans if reason] == ["first plan", "periodic", "periodic"]
    assert set(modes) == {PATH} and result.path_xy.shape[1] == 2 and len(result.path_xy) >= 3
    assert result.active and not result.unsolvable


def test_guidance_reports_unsolvable_when_walls_enclose_the_goal():
    guidance = GlobalGuidance(guidance_params(grid_origin_x_m=-5.0, grid_width_m=15.0, grid_height_m=10.0,
                                              grid_origin_y_m=-5.0), 0.5, 1.0)
    ring = Geometry.from_shapes([Wall(np.array([[3.0, -2.0], [7.0, -2.0], [7.0, 2.0], [3.0, 2.0], [3.0, -2.0]]))])
    for viewpoint in ([0.0, 0.0], [9.0, 0.0], [5.0, 4.5], [5.0, -4.5]):
        guidance.on_scan((*viewpoint, 0.0), scan_ranges(ring, np.array(viewpoint), max_range_m=8.0), -math.pi,
                         2 * math.pi / 360, 0.15, 8.0)
    result = guidance.step(0.0, (0.0, 0.0), (5.0, 0.0))
    assert result.unsolvable and not result.active and np.array_equal(result.target_xy, [5.0, 0.0])
    assert "no path" in result.path_reason and result.path_xy.shape == (0, 2)
    with pytest.raises(ValueError, match="goal_xy"):
        guidance.step(0.1, (0.0, 0.0), (math.nan, 0.0))


def deep_u_trap():
    """Open toward the start (x = 3), 7 m deep, 8 m wide, the goal 4 m behind its bottom."""
    return Geometry.from_shapes([Wall(np.array([[3.0, 4.0], [10.0, 4.0], [10.0, -4.0], [3.0, -4.0]]))])


def run_point_robot(geometry, start, goal, guided, t_max_s):
    """Returns (reached, time, smallest wall distance, guidance modes seen)."""
    params = default_params(profile="paper")
    planner = Planner(params)
    guidance = GlobalGuidance(guidance_params(grid_origin_x_m=-3.0, grid_origin_y_m=-8.0, grid_width_m=20.0,
                                              grid_height_m=16.0), params.robot_radius_m, params.S_m)
    x, goal = np.array(start, float), np.array(goal, float)
    yaw = math.atan2(goal[1] - x[1], goal[0] - x[0])
    beam_angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    clearance, modes = math.inf, set()
    for k in range(int(t_max_s / DT_S)):
        if np.hypot(*(x - goal)) <= params.goal_tolerance_m:
            return True, k * DT_S, clearance, modes
        ranges = geometry.raycast(x, beam_angles + yaw, 5.0)
        seen = np.isfinite(ranges)
        bearings = beam_angles[seen] + yaw
        points = x + ranges[seen, None] * np.column_stack([np.cos(bearings), np.sin(bearings)])
        target = goal
        if guided:
            guidance.on_scan((*x, yaw), ranges, -math.pi, 2 * math.pi / 360, 0.15, 5.0)
            result = guidance.step(k * DT_S, x, goal)
            target = result.target_xy
            modes.add(result.mode)
        out = planner.step(PlannerInput(k * DT_S, x, yaw, np.zeros(2), np.zeros(2), target, np.zeros(2),
                                        np.zeros(2), points))
        force = out.force_total_xy
        x = x + params.robot_speed_mps * DT_S * force / np.hypot(*force)
        yaw = math.atan2(force[1], force[0])
        clearance = min(clearance, float(geometry.distance(x[None, :])[0]))
    return False, t_max_s, clearance, modes


def test_guided_iapf_leaves_a_deep_u_trap_that_plain_iapf_does_not():
    start, goal = (0.0, 0.0), (14.0, 0.0)
    reached, _, _, _ = run_point_robot(deep_u_trap(), start, goal, guided=False, t_max_s=200.0)
    assert not reached
    reached, t_s, clearance, modes = run_point_robot(deep_u_trap(), start, goal, guided=True, t_max_s=200.0)
    assert reached and t_s < 170.0 and clearance > 0.5 and PATH in modes


def wall_site_map(origin_xy=(0.0, 0.0), resolution_m=0.2):
    """A 20 m x 10 m site map (nav_msgs/OccupancyGrid values) with the wall of :func:`layers_with_wall`."""
    geometry = GridGeometry(np.asarray(origin_xy, float), resolution_m, int(20 / resolution_m), int(10 / resolution_m))
    centers = geometry.cell_centers_xy(np.stack(np.meshgrid(np.arange(geometry.width_cells),
                                                            np.arange(geometry.height_cells)), -1).reshape(-1, 2))
    wall = (np.abs(centers[:, 0] - 10.0) <= 0.5) & (centers[:, 1] >= 2.0)
    occupancy = np.where(wall, 100, 0).reshape(geometry.shape)
    occupancy[:, :5] = -1
    return SiteMap(geometry, occupancy)


def test_a_site_map_seeds_the_grid_at_its_own_resolution_and_unknown_stays_unknown():
    guidance = GlobalGuidance(guidance_params(grid_origin_x_m=0.0, grid_origin_y_m=0.0, grid_width_m=20.0,
                                              grid_height_m=10.0), 0.5, 1.0)
    revision = guidance.grid.revision
    guidance.set_map(wall_site_map())
    layers = guidance.grid.layers()
    p = guidance.params
    assert guidance.grid.revision == revision + 1
    cell = lambda x, y: (int(y / RES_M), int(x / RES_M))  # noqa: E731  (row, column) of a point
    assert guidance.grid.log_odds[cell(10.0, 5.0)] == p.grid_log_odds_max and layers.occupied[cell(10.0, 5.0)]
    assert guidance.grid.log_odds[cell(5.0, 5.0)] == p.grid_log_odds_min and not layers.unknown[cell(5.0, 5.0)]
    assert layers.unknown[cell(0.5, 5.0)] and not layers.unknown[cell(1.1, 5.0)]


def test_with_the_site_map_the_first_plan_goes_round_a_wall_no_scan_has_seen():
    guidance = GlobalGuidance(guidance_params(grid_origin_x_m=0.0, grid_origin_y_m=0.0, grid_width_m=20.0,
                                              grid_height_m=10.0), 0.5, 1.0)
    blind = guidance.step(0.0, (5.0, 6.0), (15.0, 6.0))
    assert blind.mode == DIRECT
    guidance.set_map(wall_site_map())
    seeded = guidance.step(0.1, (5.0, 6.0), (15.0, 6.0))
    assert seeded.mode == PATH and seeded.replan_reason == "first plan"
    assert seeded.path_xy[:, 1].min() < 2.0 - 0.5


def test_site_maps_of_the_wrong_shape_or_values_are_rejected():
    geometry = GridGeometry(np.zeros(2), 0.5, 4, 3)
    with pytest.raises(ValueError, match="shape"):
        SiteMap(geometry, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="-1"):
        SiteMap(geometry, np.full((3, 4), 101))
