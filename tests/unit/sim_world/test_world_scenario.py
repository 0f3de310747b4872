import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from iapf_common.paths import config_dir
from sim_world.geometry import Circle
from sim_world.motion import LinearMotion, StaticMotion
from sim_world.scenario import ScenarioError, load_scenario
from sim_world.site_map import FREE, OCCUPIED, site_map
from sim_world.world import Bounds, MovingObstacle, World, free_space_connected

SCENARIOS = sorted((config_dir("sim_world") / "scenarios").glob("*.yaml"))


def _world_with_moving_disc():
    disc = MovingObstacle("disc", 0.5, LinearMotion([5.0, 0.0], [-1.0, 0.0]))
    return World([Circle([0.0, 5.0], 1.0)], [disc], StaticMotion([9.0, 9.0]), Bounds(-10, 10, -10, 10))


def test_clearance_and_collision_with_static_and_moving_obstacles():
    world = _world_with_moving_disc()
    assert world.clearance([0.0, 2.0], 0.0, 0.5) == pytest.approx(1.5)
    assert world.in_collision([0.0, 4.4], 0.0, 0.5)
    assert not world.in_collision([0.0, 0.0], 0.0, 0.5)       # disc at x = 5 at t = 0
    assert world.in_collision([0.0, 0.0], 5.0, 0.5)           # disc at the origin at t = 5
    assert world.clearance([0.0, 0.0], 4.0, 0.5) == pytest.approx(0.0)
    np.testing.assert_allclose(world.moving_velocities(2.0), [[-1.0, 0.0]])


def test_bounds_walls_are_surfaces():
    world = World([], [], StaticMotion([0.0, 0.0]), Bounds(0, 4, 0, 2, walls=True))
    assert world.clearance([1.0, 1.0], 0.0, 0.5) == pytest.approx(0.5)
    assert world.static_geometry.raycast([1.0, 1.0], [0.0], 10.0)[0] == pytest.approx(3.0)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_scenario_file_loads(path):
    scenario = load_scenario(path)
    assert scenario.name == path.stem
    robot = scenario.make_robot()
    assert robot.radius_m == pytest.approx(0.5)
    assert scenario.world.clearance(robot.state.xy, 0.0, robot.radius_m) > 0.5
    goal = scenario.world.goal_position(0.0)
    assert scenario.world.bounds.contains(goal)[0]
    # Static free space must let a body of r + 0.25 m through (goal_unreachable_5_2 has a 2.4 m gap by design;
    # the others keep >= 3 m corridors, checked with r + 1.0 m).
    inflation = 0.75 if path.stem == "goal_unreachable_5_2" else 1.5
    assert free_space_connected(scenario.world, robot.state.xy, goal, inflation)


def test_arena_and_variants():
    arena = load_scenario(config_dir("sim_world") / "scenarios" / "experiment_arena.yaml")
    assert arena.planner_overrides == {"robot_speed_mps": 0.5}
    assert arena.dt_s == pytest.approx(0.1)
    assert (arena.world.bounds.x_max_m, arena.world.bounds.y_max_m) == (15.5, 25.0)
    np.testing.assert_allclose(arena.world.goal_position(0.0), [5.0, 21.0])
    pedestrian = arena.world.moving_obstacles[0]
    assert np.hypot(*pedestrian.motion.velocity(1.0)) == pytest.approx(0.3)
    variants = [load_scenario(config_dir("sim_world") / "scenarios" / f"arena_variant_{i:02d}.yaml")
                for i in range(1, 11)]
    layouts = set()
    for variant in variants:
        assert variant.robot.start_pose == arena.robot.start_pose
        np.testing.assert_allclose(variant.world.goal_position(0.0), [5.0, 21.0])
        assert variant.planner_overrides == arena.planner_overrides
        layouts.add(tuple(np.round(variant.world.static_geometry.segments.ravel(), 3))
                    + tuple(np.round(variant.world.moving_positions(7.0).ravel(), 3)))
    assert len(layouts) == 10


def _write(tmp_path: Path, document: dict, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(document))
    return path


def _minimal():
    return {"name": "t", "timeout_s": 10.0, "robot": {"start": [0.0, 0.0, 0.0]},
            "world": {"bounds": {"x_m": [-5, 5], "y_m": [-5, 5]}, "goal": {"position": [3.0, 0.0]},
                      "static_obstacles": [{"type": "circle", "center": [0.0, 3.0], "radius_m": 0.5}]}}


def test_minimal_scenario_defaults(tmp_path):
    scenario = load_scenario(_write(tmp_path, _minimal()))
    assert scenario.dt_s == pytest.approx(0.1)
    assert scenario.goal_tolerance_m == pytest.approx(0.3)
    assert scenario.planner_overrides == {}


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(colour="red"), r"s\.yaml: colour: unknown key"),
    (lambda d: d["robot"].update(speed=1.0), r"robot\.speed: unknown key"),
    (lambda d: d.pop("timeout_s"), r"timeout_s: missing required key"),
    (lambda d: d.update(timeout_s="long"), r"timeout_s: expected a number"),
    (lambda d: d["world"]["static_obstacles"][0].update(radius_m=-1.0),
     r"world\.static_obstacles\[0\]\.radius_m: must be > 0"),
    (lambda d: d["world"]["static_obstacles"][0].update(type="blob"),
     r"world\.static_obstacles\[0\]\.type: unknown shape type"),
    (lambda d: d["world"]["goal"].update(position=[1.0]), r"world\.goal\.position: expected a list of 2"),
    (lambda d: d["world"]["goal"].update(motion={"type": "linear"}),
     r"world\.goal\.motion\.velocity_mps: missing required key"),
    (lambda d: d["world"]["goal"].update(motion={"type": "circle", "center": d["world"]["goal"]["position"],
                                                  "speed_mps": 0.3}),
     r"world\.goal\.motion\.center: must differ from the starting position"),
    (lambda d: d["world"]["goal"].update(motion={"type": "spiral"}), r"unknown motion type 'spiral'"),
    (lambda d: d["world"]["bounds"].update(x_m=[5, -5]), r"world\.bounds\.x_m: expected \[min, max\]"),
    (lambda d: d["robot"].update(start=[0.0, 3.0, 0.0]), r"robot\.start: the robot body .* overlaps"),
    (lambda d: d["world"]["goal"].update(position=[30.0, 0.0]), r"world\.goal\.position: goal .* outside"),
    (lambda d: d.update(planner_overrides=[1, 2]), r"planner_overrides: expected a mapping"),
    (lambda d: d.update(dt_s=True), r"dt_s: expected a number"),
])
def test_scenario_errors_name_file_and_key(tmp_path, edit, message):
    document = _minimal()
    edit(document)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(_write(tmp_path, document))


def test_a_circling_goal_is_read_with_its_centre_and_speed(tmp_path):
    document = _minimal()
    goal = document["world"]["goal"]["position"]
    document["world"]["goal"]["motion"] = {"type": "circle", "center": [goal[0] - 1.0, goal[1]], "speed_mps": 0.5}
    world = load_scenario(_write(tmp_path, document)).world
    np.testing.assert_allclose(world.goal_position(0.0), goal)
    np.testing.assert_allclose(world.goal_position(math.pi), [goal[0] - 1.0, goal[1] + 1.0], atol=1e-12)


def test_base_merge_and_group_replacement(tmp_path):
    base = _minimal()
    base["world"]["static_obstacles"] = {"a": [{"type": "circle", "center": [0.0, 3.0], "radius_m": 0.5}],
                                         "b": [{"type": "circle", "center": [0.0, -3.0], "radius_m": 0.5}]}
    _write(tmp_path, base, "base.yaml")
    variant = {"base": "base.yaml", "name": "v",
               "world": {"static_obstacles": {"b": []}, "goal": {"position": [4.0, 1.0]}}}
    scenario = load_scenario(_write(tmp_path, variant, "v.yaml"))
    assert scenario.name == "v"
    assert scenario.timeout_s == pytest.approx(10.0)
    assert len(scenario.world.static_shapes) == 1
    np.testing.assert_allclose(scenario.world.goal_position(0.0), [4.0, 1.0])


def test_base_cycle_and_missing_file(tmp_path):
    _write(tmp_path, {"base": "b.yaml"}, "a.yaml")
    _write(tmp_path, {"base": "a.yaml"}, "b.yaml")
    with pytest.raises(ScenarioError, match="circular"):
        load_scenario(tmp_path / "a.yaml")
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "missing.yaml")


def test_the_site_map_marks_the_cells_a_static_surface_touches():
    world = load_scenario(config_dir("sim_world") / "scenarios" / "u_trap_5_3.yaml").world
    world_map = site_map(world, 0.1)
    bounds = world.bounds
    height, width = world_map.occupancy.shape
    assert (width, height) == (round((bounds.x_max_m - bounds.x_min_m) / 0.1),
                               round((bounds.y_max_m - bounds.y_min_m) / 0.1))
    iy, ix = np.nonzero(world_map.occupancy == OCCUPIED)
    centers = world_map.origin_xy + (np.column_stack([ix, iy]) + 0.5) * 0.1
    assert len(centers) > 50 and np.all(world.static_geometry.distance(centers) <= 0.0708)
    free = np.argwhere(world_map.occupancy == FREE)[::50]
    free_centers = world_map.origin_xy + (free[:, ::-1] + 0.5) * 0.1
    assert np.all(world.static_geometry.distance(free_centers) > 0.0707)


def test_geometry_at_reuses_the_latest_instant_and_moves_the_discs_for_a_new_one():
    world = _world_with_moving_disc()
    first = world.geometry_at(1.0)
    assert world.geometry_at(1.0) is first
    np.testing.assert_allclose(first.circles[-1], [4.0, 0.0, 0.5])
    np.testing.assert_allclose(world.geometry_at(2.5).circles[-1], [2.5, 0.0, 0.5])
    np.testing.assert_allclose(world.geometry_at(1.0).circles[-1], [4.0, 0.0, 0.5])
