import math

import numpy as np
import pytest

from iapf_common.parameters import ParameterError
from sim_world.metrics import episode_metrics, oscillation_count, path_length_m
from sim_world.motion import StaticMotion
from sim_world.random_worlds import random_scenario, random_scenarios
from sim_world.robot import RobotLimits
from sim_world.runner import run_episode
from sim_world.scenario import RobotConfig, Scenario
from sim_world.world import Bounds, World


def _layout(scenario):
    world = scenario.world
    return (world.static_geometry.segments.tobytes(), world.static_geometry.circles.tobytes(),
            world.moving_positions(3.0).tobytes(), scenario.robot.start_pose, world.goal_position(0.0).tobytes())


def test_same_seed_same_world_and_different_seed_differs():
    values = {"clutter_per_100m2": 4.0, "trap_count": 1, "pedestrian_count": 2}
    assert _layout(random_scenario({**values, "seed": 7})) == _layout(random_scenario({**values, "seed": 7}))
    assert _layout(random_scenario({**values, "seed": 7})) != _layout(random_scenario({**values, "seed": 8}))


@pytest.mark.parametrize("curved", [False, True])
def test_start_and_goal_are_free(curved):
    clearance = 1.5
    for scenario in random_scenarios(8, {"clutter_per_100m2": 8.0, "trap_count": 2, "trap_curved": curved,
                                         "pedestrian_count": 2, "start_goal_clearance_m": clearance}):
        world, radius = scenario.world, scenario.robot.radius_m
        ends = np.array([scenario.robot.start_pose[:2], world.goal_position(0.0)])
        assert np.all(world.static_geometry.distance(ends) - radius >= clearance - 1e-9)
        for obstacle in world.moving_obstacles:
            track = obstacle.motion.position(np.linspace(0.0, 200.0, 2001))
            gaps = np.linalg.norm(track[:, None, :] - ends[None, :, :], axis=2) - obstacle.radius_m - radius
            assert gaps.min() >= clearance - 1e-6
        assert len(world.static_shapes) > 0


def test_random_world_rejects_bad_values():
    with pytest.raises(ParameterError, match="obstacle_size_min_m"):
        random_scenario({"obstacle_size_min_m": 2.0, "obstacle_size_max_m": 1.0})
    with pytest.raises(ParameterError, match="unknown"):
        random_scenario({"density": 3.0})


def _empty_scenario(goal=(8.0, 4.0), timeout_s=60.0):
    world = World([], [], StaticMotion(goal), Bounds(-1.0, 10.0, -1.0, 10.0))
    return Scenario("empty", "", world, RobotConfig((0.0, 0.0, 0.0), 0.5, RobotLimits()), 0.1, timeout_s, 0.2, {})


def _gps_sensors(world, state, t_s):
    return {"pose": state.pose, "goal": world.goal_position(t_s)}


def _go_to_goal(observation):
    x, y, yaw = observation["pose"]
    dx, dy = observation["goal"] - np.array([x, y])
    error = math.atan2(math.sin(math.atan2(dy, dx) - yaw), math.cos(math.atan2(dy, dx) - yaw))
    return (0.5 if abs(error) < 0.5 else 0.0), 2.0 * error


def test_runner_reaches_goal_in_empty_world():
    result = run_episode(_empty_scenario(), _go_to_goal, _gps_sensors)
    assert result.outcome == "goal_reached"
    assert np.hypot(*(result.poses[-1, :2] - [8.0, 4.0])) <= 0.2
    metrics = episode_metrics(result)
    straight = math.hypot(8.0, 4.0) - 0.2
    assert straight <= metrics.path_length_m <= straight * 1.1
    assert metrics.time_to_goal_s == pytest.approx(result.times_s[-1])
    assert metrics.success and not metrics.collision
    assert math.isinf(metrics.min_clearance_m)
    assert len(result.commands) == len(result.times_s) - 1 == metrics.steps


def test_observation_is_only_what_the_sensors_give():
    seen = []

    def controller(observation):
        seen.append(dict(observation))
        return 0.0, 0.0

    run_episode(_empty_scenario(timeout_s=0.3), controller, lambda world, state, t_s: {"t_s": t_s})
    assert seen == [{"t_s": 0.0}, {"t_s": 0.1}, {"t_s": pytest.approx(0.2)}]


def test_runner_collision_stop_and_continue():
    from sim_world.geometry import Wall
    world = World([Wall([[3.0, -2.0], [3.0, 2.0]])], [], StaticMotion([6.0, 0.0]), Bounds(-1, 10, -3, 3))
    scenario = Scenario("wall", "", world, RobotConfig((0.0, 0.0, 0.0), 0.5, RobotLimits()), 0.1, 30.0, 0.2, {})
    stopped = run_episode(scenario, lambda obs: (1.0, 0.0), lambda w, s, t: {})
    assert stopped.outcome == "collision"
    assert stopped.clearances_m[-1] < 0.0 <= stopped.clearances_m[-2]
    assert stopped.poses[-1, 0] == pytest.approx(2.5, abs=0.11)
    kept = run_episode(scenario, lambda obs: (1.0, 0.0), lambda w, s, t: {}, stop_on_collision=False)
    assert kept.collided and kept.collision_steps >= 5
    assert kept.outcome in ("goal_reached", "out_of_bounds")


def test_runner_timeout_and_bad_command():
    result = run_episode(_empty_scenario(timeout_s=1.0), lambda obs: (0.0, 0.0), lambda w, s, t: {})
    assert result.outcome == "timeout"
    assert result.times_s[-1] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="non-finite"):
        run_episode(_empty_scenario(), lambda obs: (float("nan"), 0.0), lambda w, s, t: {})


def test_path_length_and_oscillation_on_synthetic_data():
    assert path_length_m(np.array([[0, 0], [3, 4], [3, 5]])) == pytest.approx(6.0)
    assert path_length_m(np.zeros((1, 2))) == 0.0
    omega = np.array([0.5, 0.4, -0.5, 0.05, -0.6, 0.7, -0.02, 0.8, -0.9])
    assert oscillation_count(omega, 0.1) == 3    # signs +,+,-,-,+,+,- among |w| > 0.1
    assert oscillation_count(np.sin(np.linspace(0, 6 * math.pi, 601)), 0.1) == 5
    assert oscillation_count(np.full(10, 0.05), 0.1) == 0


def _contact_result(pose, v_mps, clearance_m=-0.01):
    """A two-instant episode ending in a contact at ``pose`` with forward speed ``v_mps``."""
    from sim_world.runner import EpisodeResult
    return EpisodeResult("contact", "collision", np.array([0.0, 1.0]), np.array([pose, pose], float),
                         np.array([[v_mps, 0.0], [v_mps, 0.0]]), np.zeros((2, 2)), np.array([1.0, clearance_m]),
                         np.zeros((1, 2)), np.zeros(1), np.zeros(1), int(clearance_m < 0.0), 0.5, 0.2)


@pytest.mark.parametrize("pose, v_mps, expected", [((0.0, 0.0, 0.0), 0.5, "toward"),     # walker ahead
                                                   ((0.0, 0.0, math.pi), 0.5, "away"),  # walker behind
                                                   ((0.0, 0.0, 0.0), 0.01, "stopped")])
def test_contact_kind_splits_collisions_by_the_robots_motion(pose, v_mps, expected):
    from sim_world.metrics import contact_kind
    from sim_world.motion import LinearMotion
    from sim_world.world import MovingObstacle
    walker = MovingObstacle("walker", 0.3, LinearMotion(np.array([0.79, 0.0]), np.zeros(2)))
    world = World([], [walker], StaticMotion(np.array([9.0, 0.0])), Bounds(-10.0, 10.0, -10.0, 10.0))
    assert contact_kind(_contact_result(pose, v_mps), world) == expected
    assert contact_kind(_contact_result(pose, v_mps, clearance_m=0.2), world) == ""   # no collision
    from sim_world.geometry import Circle
    wall = World([Circle(np.array([0.0, 0.7]), 0.25)], [walker], StaticMotion(np.array([9.0, 0.0])),
                 Bounds(-10.0, 10.0, -10.0, 10.0))
    assert contact_kind(_contact_result(pose, v_mps), wall) == "static"
