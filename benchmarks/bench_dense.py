"""Headless real-time factor of IAPF and IAPF + guidance in the dense-clutter family (issue 11).

Runs the headless closed loop (iapf_bringup.headless.run_headless: lidar, UWB and odometry in the loop) of a few
dense-clutter worlds (sim_world.random_worlds.dense_clutter_world: training seeds with the most cylinders and a
sparse one, plus a field drawn at an initial fill of 0.35, not solvable for the robot but a fair load) with the
robot and planner parameters of the scenario's robot description (`compact`) and the derived defaults; the
guided runs get only the guidance grid over the world's bounds (grid_overrides, as the suite sets it). A short
guided run first loads the compiled kernels, so the measured runs do not pay for it.
Prints per run the sim seconds per wall second and per CPU second of the process, the wall time per step of
the sensors (sim side) and of the controller (planner pipeline), and for the guided runs the guidance's share
of the 0.1 s control period (mean over the steps of its grid updates and replanning, wall time: the headless
loop no longer reads a CPU clock around each guidance call, a read cost 20-280 us here) and its longest step; then the same over the whole set, in this one run. CPU seconds count only this process: the
figure the loop reaches with a core to itself, while the wall figure drops with the machine's load.
Targets (issue 11): IAPF + guidance >= 100x real time, guidance within 5 % of the control period.
Then the cost per call of the sim-side queries at free poses in the densest field (best of 5 passes).
Usage: python benchmarks/bench_dense.py [sim seconds per run, default 30]
"""
import sys
import time

import numpy as np

from iapf_common.parameters import build

from iapf_bringup.headless import grid_overrides, load_config, run_headless
from iapf_bringup.evaluation.speed import microseconds_per_call
from sim_world.random_worlds import dense_clutter_world
from uwb_lidar_sim.lidar_model import LidarConfig, LidarModel
from uwb_lidar_sim.params import anchors_xy
from uwb_lidar_sim.multilateration import solve_position
from uwb_lidar_sim.uwb_ranging import UwbConfig, UwbRangingModel

WORLDS = (("dense_163", {"seed": 163}), ("dense_123", {"seed": 123}), ("dense_3", {"seed": 3}),
          ("fill_0.35", {"seed": 0, "fill_min": 0.35, "fill_max": 0.35}))
"""Training seeds 163 and 123 (166 and 161 cylinders, the most of the training split), 3 (31), and a 0.35 fill."""
ALGORITHMS = ("iapf", "iapf_guided")
CONTROL_PERIOD_S = 0.1
WARM_UP_SIM_S = 2.0


def planner_overrides(scenario, algorithm: str) -> dict:
    return grid_overrides(scenario) if algorithm == "iapf_guided" else {}


def timed_run(scenario, algorithm: str, sim_s: float):
    """The run and its wall and CPU seconds."""
    began, began_cpu = time.perf_counter(), time.process_time()
    run = run_headless(scenario, algorithm, planner_overrides(scenario, algorithm), timeout_s=sim_s)
    return run, time.perf_counter() - began, time.process_time() - began_cpu


def share_pct(step_times_s) -> float:
    """Mean of per-step times as a percentage of the control period."""
    return 100.0 * float(np.mean(step_times_s)) / CONTROL_PERIOD_S


def closed_loop(sim_s: float) -> None:
    warm_up = dense_clutter_world(dict(WORLDS[-1][1])).scenario
    timed_run(warm_up, "iapf_guided", WARM_UP_SIM_S)
    totals = {algorithm: np.zeros(3) for algorithm in ALGORITHMS}
    guidance_s = []
    for name, values in WORLDS:
        scenario = dense_clutter_world(values).scenario
        for algorithm in ALGORITHMS:
            run, wall_s, cpu_s = timed_run(scenario, algorithm, sim_s)
            result = run.result
            run_sim_s = float(result.times_s[-1])
            totals[algorithm] += (run_sim_s, wall_s, cpu_s)
            line = (f"{name:10s} {len(scenario.world.static_shapes):3d} cyl {algorithm:11s} {result.outcome:12s} "
                    f"sim {run_sim_s:5.1f} s wall {wall_s:5.2f} s -> {run_sim_s / wall_s:6.1f}x "
                    f"(cpu {run_sim_s / cpu_s:6.1f}x) | sensors {1e3 * np.mean(result.sensor_times_s):5.2f} ms/step, "
                    f"controller {1e3 * np.mean(result.controller_times_s):5.2f} ms/step")
            if len(run.guidance_times_s):
                guidance_s.append(run.guidance_times_s)
                line += (f", guidance {share_pct(run.guidance_times_s):4.2f} % of the period (max "
                         f"{1e3 * np.max(run.guidance_times_s):5.1f} ms)")
            print(line, flush=True)
    rates = {algorithm: (sim / wall, sim / cpu) for algorithm, (sim, wall, cpu) in totals.items()}
    print(f"overall: IAPF {rates['iapf'][0]:.1f}x (cpu {rates['iapf'][1]:.1f}x), IAPF + guidance "
          f"{rates['iapf_guided'][0]:.1f}x (cpu {rates['iapf_guided'][1]:.1f}x) real time (guided / IAPF "
          f"{rates['iapf_guided'][0] / rates['iapf'][0]:.2f}, cpu {rates['iapf_guided'][1] / rates['iapf'][1]:.2f}; "
          f"target >= 100x); guidance {share_pct(np.concatenate(guidance_s)):.2f} % of the control period "
          f"(target <= 5 %)")


def components(count: int = 200) -> None:
    scenario = dense_clutter_world(dict(WORLDS[-1][1])).scenario
    config = load_config(scenario)
    geometry = scenario.world.geometry_at(0.0)
    rng = np.random.default_rng(3)
    bounds = scenario.world.bounds
    candidates = rng.uniform((bounds.x_min_m, bounds.y_min_m), (bounds.x_max_m, bounds.y_max_m), (20 * count, 2))
    free = candidates[geometry.distance(candidates) > 0.3][:count]
    poses = np.column_stack([free, rng.uniform(-np.pi, np.pi, len(free))])
    lidar = LidarModel(build(LidarConfig, config.lidar), seed=0)
    anchors = anchors_xy(config.uwb)
    uwb_config = build(UwbConfig, config.uwb)
    tag = UwbRangingModel(anchors, uwb_config, seed=0)
    ranges = [tag.measure(pose[:2], geometry).ranges_m for pose in poses]
    rows = (("Geometry.raycast (360 beams, 5 m)", geometry.raycast,
             [(pose[:2], pose[2] + lidar.beam_angles_rad, 5.0) for pose in poses]),
            ("LidarModel.scan", lidar.scan, [(geometry, pose) for pose in poses]),
            ("Geometry.distance (1 point)", geometry.distance, [(pose[:2],) for pose in poses]),
            ("Geometry.blocked_pairs (the anchors' sights)", geometry.blocked_pairs,
             [(anchors, np.repeat(pose[None, :2], len(anchors), axis=0)) for pose in poses]),
            ("UwbRangingModel.measure", tag.measure, [(pose[:2], geometry) for pose in poses]),
            ("solve_position", solve_position,
             [(anchors, reading, uwb_config.range_noise_std_m, uwb_config.outlier_threshold_sigma)
              for reading in ranges]))
    print(f"components ({WORLDS[-1][0]}: {len(geometry.circles)} cylinders, {len(poses)} free poses):")
    for label, function, arguments in rows:
        print(f"  {label:45s} {microseconds_per_call(function, arguments):7.1f} us/call")


def main() -> None:
    closed_loop(float(sys.argv[1]) if len(sys.argv) > 1 else 30.0)
    components()


if __name__ == "__main__":
    main()
