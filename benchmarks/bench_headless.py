"""Sim seconds per wall second of the headless closed loop (lidar, UWB and odometry in the loop).

Runs IAPF and APF episodes of experiment_arena and collinear_5_3 through iapf_bringup.headless.run_headless
and prints the real-time factor (sim s / wall s) of each and overall, with the share of wall time spent in
the sensors and in the planner pipeline (share of wall time and mean per sim step), then the cost per call
(microseconds, best of 5 passes) of the components in the loop, measured on 200 free poses of
experiment_arena. Target: >= 200x.
Usage: python benchmarks/bench_headless.py
"""
import time

import numpy as np

from iapf_common.parameters import build

from iapf_common.paths import config_file
from iapf_planner.perception.scan import scan_to_points
from iapf_planner.perception.tracking import ObstacleTracker, cluster_points
from sim_world.scenario import load_scenario
from uwb_lidar_sim.lidar_model import LidarConfig, LidarModel
from uwb_lidar_sim.multilateration import solve_position
from uwb_lidar_sim.uwb_ranging import UwbConfig, UwbRangingModel

from iapf_bringup.headless import load_config, run_headless
from iapf_bringup.evaluation.speed import microseconds_per_call

CASES = (("experiment_arena", "iapf"), ("experiment_arena", "apf"), ("collinear_5_3", "iapf"),
         ("collinear_5_3", "apf"))
COMPONENT_POSES = 200
ANCHORS_ABCD_XY = np.array([[0.0, 0.0], [15.5, 0.0], [0.0, 25.0], [15.5, 25.0]])


def closed_loop() -> None:
    total_sim_s = total_wall_s = 0.0
    for name, algorithm in CASES:
        scenario = load_scenario(config_file(f"scenarios/{name}.yaml", "sim_world"))
        start = time.perf_counter()
        run = run_headless(scenario, algorithm)
        wall_s = time.perf_counter() - start
        sim_s = float(run.result.times_s[-1])
        sensors_s, planner_s = float(np.sum(run.result.sensor_times_s)), float(np.sum(run.result.controller_times_s))
        total_sim_s += sim_s
        total_wall_s += wall_s
        steps = len(run.result.sensor_times_s)
        print(f"{name:18s} {algorithm:4s} {run.result.outcome:13s} sim {sim_s:6.1f} s wall {wall_s:5.2f} s "
              f"-> {sim_s / wall_s:6.1f}x (sensors {sensors_s / wall_s:.0%} {1e6 * sensors_s / steps:4.0f} us/step, "
              f"planner {planner_s / wall_s:.0%} {1e6 * planner_s / steps:4.0f} us/step)")
    print(f"overall: {total_sim_s / total_wall_s:.1f} sim s per wall s (target >= 200)")


def _free_poses(scenario, count: int, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    bounds = scenario.world.bounds
    low, high = (bounds.x_min_m, bounds.y_min_m), (bounds.x_max_m, bounds.y_max_m)
    candidates = rng.uniform(low, high, size=(20 * count, 2))
    free = candidates[scenario.world.static_geometry.distance(candidates) > 0.4][:count]
    return np.column_stack([free, rng.uniform(-np.pi, np.pi, len(free))])


def components() -> None:
    scenario = load_scenario(config_file("scenarios/experiment_arena.yaml", "sim_world"))
    config = load_config(scenario)
    geometry = scenario.world.geometry_at(0.0)
    poses = _free_poses(scenario, COMPONENT_POSES)
    lidar = LidarModel(build(LidarConfig, config.lidar), seed=0)
    meta = lidar.metadata
    scans = [lidar.scan(geometry, pose) for pose in poses]
    points = [scan_to_points(ranges, meta.angle_min_rad, meta.angle_increment_rad, meta.range_min_m,
                             meta.range_max_m, pose) for ranges, pose in zip(scans, poses)]
    uwb_config = build(UwbConfig, config.uwb)
    anchors_abc = ANCHORS_ABCD_XY[:3]
    tag_abc = UwbRangingModel(anchors_abc, uwb_config, seed=0)
    tag_abcd = UwbRangingModel(ANCHORS_ABCD_XY, uwb_config, seed=0)
    ranges_abc = [tag_abc.measure(pose[:2], geometry).ranges_m for pose in poses]
    ranges_abcd = [tag_abcd.measure(pose[:2], geometry).ranges_m for pose in poses]
    planner = config.planner
    tracker = ObstacleTracker(planner["tracker_cluster_distance_m"], planner["tracker_gate_m"],
                              planner["tracker_smoothing"], planner["tracker_max_extent_m"])
    std_m, sigma = uwb_config.range_noise_std_m, uwb_config.outlier_threshold_sigma
    rows = (
        ("Geometry.raycast (360 beams)", geometry.raycast,
         [(pose[:2], pose[2] + lidar.beam_angles_rad, meta.range_max_m) for pose in poses]),
        ("LidarModel.scan", lidar.scan, [(geometry, pose) for pose in poses]),
        ("Geometry.distance (1 point)", geometry.distance, [(pose[:2],) for pose in poses]),
        ("UwbRangingModel.measure (A, B, C)", tag_abc.measure, [(pose[:2], geometry) for pose in poses]),
        ("UwbRangingModel.measure (A-D)", tag_abcd.measure, [(pose[:2], geometry) for pose in poses]),
        ("solve_position (A, B, C)", solve_position,
         [(anchors_abc, ranges, std_m, sigma) for ranges in ranges_abc]),
        ("solve_position (A-D)", solve_position,
         [(ANCHORS_ABCD_XY, ranges, std_m, sigma) for ranges in ranges_abcd]),
        ("cluster_points (arena scan)", cluster_points,
         [(scan_points, planner["tracker_cluster_distance_m"]) for scan_points in points]),
        ("ObstacleTracker.update (arena scan)", tracker.update,
         [(index / 6.0, scan_points) for index, scan_points in enumerate(points)]),
    )
    print(f"components (experiment_arena, {len(poses)} free poses, mean "
          f"{np.mean([len(p) for p in points]):.0f} scan points):")
    for label, function, arguments in rows:
        print(f"  {label:38s} {microseconds_per_call(function, arguments):7.1f} us/call")


def main() -> None:
    closed_loop()
    components()


if __name__ == "__main__":
    main()
