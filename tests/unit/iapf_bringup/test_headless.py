"""Headless closed loop wiring: sensor messages only, seeded and reproducible, parameters from the config files."""
import shutil

import numpy as np
import pytest
import yaml

from iapf_common.parameters import ParameterError, load_ros_params_file
from iapf_common.paths import config_dir, config_file
from iapf_planner.pipeline import ScanReading
from sim_world.robot import RobotState
from sim_world.runner import run_episode
from sim_world.scenario import load_scenario
from sim_world.world import World

from iapf_bringup import headless
from iapf_bringup.headless import HeadlessSensors, OBSERVATION_KEYS, load_config, run_headless


def scenario(name):
    return load_scenario(config_file(f"scenarios/{name}.yaml", "sim_world"))


def record_observations(name, sim_s):
    """Run ``sim_s`` seconds of ``name`` with IAPF and keep every observation and true state."""
    sc = scenario(name)
    config = load_config(sc)
    sensors = HeadlessSensors(sc, config)
    controller = headless.PipelineController(
        headless.NavigationPipeline(headless.PlannerParams.from_values(config.planner)))
    seen = []

    def spy(world, state, t_s):
        observation = sensors(world, state, t_s)
        seen.append((observation, state))
        return observation

    run_episode(sc, controller, spy, timeout_s=sim_s)
    return seen


def leaves(value):
    if isinstance(value, dict):
        for item in value.values():
            yield from leaves(item)
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from leaves(item)
    else:
        yield value


def test_observation_holds_sensor_messages_only():
    seen = record_observations("experiment_arena", 20.0)
    for observation, _ in seen:
        assert tuple(sorted(observation)) == tuple(sorted(OBSERVATION_KEYS))
        for leaf in leaves(observation):
            assert isinstance(leaf, (float, int, np.ndarray, ScanReading)), type(leaf)
            assert not isinstance(leaf, (RobotState, World))
    odom_errors = [np.hypot(*(obs["odometry"][1] - state.xy)) for obs, state in seen]
    fix_errors = [np.hypot(*(xy - state.xy)) for obs, state in seen for _, xy, _ in obs["tag0_fixes"]]
    assert max(odom_errors) > 1e-3, "odometry must drift from the truth"
    assert 0.02 < float(np.sqrt(np.mean(np.square(fix_errors)))) < 1.0, "UWB fixes must carry noise"
    assert seen[-1][0]["tag1_fixes"], "the arena's pedestrian carries Tag1"


def test_sensor_rates_follow_the_parameter_files():
    seen = record_observations("collinear_5_3", 10.0)
    lidar = load_ros_params_file(config_file("lidar_sim.yaml", "uwb_lidar_sim"), "lidar_sim")
    scans = [scan for obs, _ in seen for scan in obs["scans"]]
    stamps = np.array([scan.t_s for scan in scans])
    expected = np.arange(len(stamps)) / lidar["rate_hz"]
    np.testing.assert_allclose(stamps, expected, atol=1e-9)
    last_call_s = seen[-1][0]["t_s"]
    assert len(scans) == int(np.floor(last_call_s * lidar["rate_hz"] + 1e-9)) + 1
    assert all(scan.ranges_m.shape == (lidar["beam_count"],) for scan in scans)
    assert sum(len(obs["tag0_fixes"]) for obs, _ in seen) >= 0.95 * len(seen)


def test_config_comes_from_the_files_with_scenario_overrides():
    arena = scenario("experiment_arena")
    config = load_config(arena)
    planner_file = load_ros_params_file(config_file("iapf_planner.yaml", "iapf_planner"), "iapf_planner")
    uwb_file = load_ros_params_file(config_file("uwb_sim.yaml", "uwb_lidar_sim"), "uwb_sim")
    assert config.planner["robot_speed_mps"] == arena.planner_overrides["robot_speed_mps"] == 0.5
    assert config.planner["distance_factor"] == planner_file["distance_factor"]
    assert config.uwb["nlos_bias_max_m"] == uwb_file["nlos_bias_max_m"]
    assert load_config(arena, {"algorithm": "apf"}).planner["algorithm"] == "apf"
    seeded = load_config(arena, seed=7)
    assert seeded.lidar["seed"] == seeded.uwb["seed"] == seeded.sim_world["seed"] == 7
    with pytest.raises(ParameterError, match="rho0_m"):
        load_config(arena, {"rho0_m": -1.0})


def test_changed_parameter_file_changes_the_sensor(tmp_path, monkeypatch):
    copy = tmp_path / "config"
    shutil.copytree(config_dir("uwb_lidar_sim"), copy)
    lidar_file = copy / "lidar_sim.yaml"
    document = yaml.safe_load(lidar_file.read_text())
    document["lidar_sim"]["ros__parameters"]["beam_count"] = 90
    lidar_file.write_text(yaml.safe_dump(document))
    monkeypatch.setenv("IAPF_CONFIG_DIR", str(copy))
    seen = record_observations("collinear_5_3", 1.0)
    assert {scan.ranges_m.shape for obs, _ in seen for scan in obs["scans"]} == {(90,)}


def test_same_seed_same_trajectory_other_seed_other_trajectory():
    sc = scenario("collinear_5_3")
    first = run_headless(sc, "iapf", timeout_s=15.0)
    again = run_headless(sc, "iapf", timeout_s=15.0)
    other = run_headless(sc, "iapf", timeout_s=15.0, seed=3)
    np.testing.assert_array_equal(first.result.poses, again.result.poses)
    np.testing.assert_array_equal(first.estimates_xy, again.estimates_xy)
    assert np.max(np.abs(first.result.poses - other.result.poses)) > 1e-4


def test_pose_errors_compare_the_estimate_with_the_truth():
    run = run_headless(scenario("collinear_5_3"), "apf", timeout_s=10.0)
    errors = run.pose_errors_m()
    assert errors.shape == (len(run.result.commands),)
    assert np.all(np.isfinite(errors)) and 0.0 < float(np.max(errors)) < 0.5


def test_control_period_must_match_the_sim_step():
    with pytest.raises(ValueError, match="control_period_s"):
        run_headless(scenario("collinear_5_3"), "iapf", planner_overrides={"control_period_s": 0.05})


def test_iapf_guided_is_the_iapf_with_guidance_and_its_cost_is_timed():
    sc = scenario("u_trap_5_3")
    plain = run_headless(sc, "iapf", timeout_s=8.0)
    guided = run_headless(sc, "iapf_guided", timeout_s=8.0)
    assert plain.config.planner["guidance.enabled"] is False and plain.config.planner["algorithm"] == "iapf"
    assert guided.config.planner["guidance.enabled"] is True and guided.config.planner["algorithm"] == "iapf"
    assert plain.guidance_modes == () and plain.replans == 0 and len(plain.guidance_times_s) == 0
    steps = len(guided.result.commands)
    assert len(guided.guidance_modes) == steps and len(guided.guidance_times_s) == steps
    assert np.all(guided.guidance_times_s >= 0.0) and guided.guidance_times_s.sum() > 0.0
    assert set(guided.guidance_modes) <= {"held", "direct", "path", "unsolvable", "outside_grid"}
    assert guided.guidance_modes[-1] in ("direct", "path")
    # 8 s: the first plan, periodic replans every 2 s and event replans (at least 0.5 s apart)
    assert 4 <= guided.replans <= 1 + 8.0 / 0.5
    assert np.all(guided.guidance_times_s >= 0.0) and 0.0 < guided.guidance_times_s.sum() < np.sum(
        guided.result.controller_times_s)
    assert guided.global_path_xy.ndim == 2 and guided.global_path_xy.shape[1] == 2


def test_an_unknown_local_planner_is_refused():
    with pytest.raises(ValueError, match="iapf_guided"):
        run_headless(scenario("collinear_5_3"), "iapf+guidance", timeout_s=1.0)
