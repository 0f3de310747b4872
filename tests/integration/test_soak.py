"""Bounded soak of the in-process graph, recording.

Two runs, because they measure two different things:

* one long episode (10 sim minutes of a robot chasing a goal that walks a 2.5 m loop at 0.5 m/s; the robot,
  limited to 0.3 m/s, settles on an inner circle behind it and never arrives, but drives all the time): the
  graph a robot actually runs. This process's resident memory, sampled during the run, stays
  flat after the warm-up (DDS discovery, type support, the first bag chunks): its slope per sim minute is below
  what keeping one scan message (360 floats, about 3 KB) per scan at 6 Hz would add, about 1 MB per sim
  minute. (Per sim minute, not per wall minute: the same per-message growth reads larger per wall minute the
  faster the graph runs.)
* episode after episode, each with fresh nodes: every episode closes its files and threads, and the memory
  kept between episodes (after ``gc.collect`` and ``malloc_trim``) grows by less than a bound per episode.
  rclpy itself keeps about 60 KB per set of six nodes created and destroyed (measured with bare rclpy nodes
  and publishers, no code of ours), so this bound is per episode, not zero.
"""
import ctypes
import gc
import time

import numpy as np
import psutil
import pytest
from mcap_ros2.reader import read_ros2_messages
from scipy.stats import theilslopes

from iapf_bringup.launch.inprocess import run_in_process

pytestmark = [pytest.mark.ros, pytest.mark.integration]

SAMPLE_PERIOD_S = 0.5
MAX_RSS_SLOPE_MB_PER_SIM_MIN = 0.5
REPEATED_EPISODES = 12
MAX_KEPT_KB_PER_EPISODE = 400.0
PATROL = """
name: soak_patrol
description: the robot chases a goal that walks a loop faster than the robot drives, for ten minutes
timeout_s: 600.0
planner_overrides: {robot_speed_mps: 0.3}
robot: {start: [4.5, 1.25, 0.0]}
world:
  bounds: {x_m: [0.0, 9.0], y_m: [0.0, 7.5], walls: true}
  static_obstacles:
    - {type: circle, center: [0.9, 0.9], radius_m: 0.3}
    - {type: circle, center: [8.1, 6.6], radius_m: 0.3}
  goal:
    position: [7.0, 3.75]
    motion: {type: circle, center: [4.5, 3.75], speed_mps: 0.5}
"""
SHORT_RUN = """
name: soak_run
description: a 5 m run past one post, repeated by the soak test
timeout_s: 60.0
planner_overrides: {robot_speed_mps: 0.5}
robot: {start: [1.0, 3.0, 0.0]}
world:
  bounds: {x_m: [0.0, 9.0], y_m: [0.0, 6.0]}
  static_obstacles:
    - {type: circle, center: [3.5, 1.8], radius_m: 0.3}
  goal: {position: [6.0, 3.0]}
"""


class ResourceSampler:
    """(wall s, RSS MB, open fds, threads, sim s) of this process, at most every ``SAMPLE_PERIOD_S``."""

    def __init__(self) -> None:
        self.process = psutil.Process()
        self.started = time.monotonic()
        self.rows: list[tuple[float, float, int, int]] = []

    def sample(self, nodes) -> None:
        now = time.monotonic() - self.started
        if self.rows and now - self.rows[-1][0] < SAMPLE_PERIOD_S:
            return
        self.rows.append((now, self.process.memory_info().rss / 2**20, self.process.num_fds(),
                          self.process.num_threads(), nodes["sim_world"].t_s))


def released_rss_mb() -> float:
    """Resident memory after freeing what Python and glibc's allocator hold but no longer use."""
    gc.collect()
    ctypes.CDLL("libc.so.6").malloc_trim(0)
    return psutil.Process().memory_info().rss / 2**20


def message_topics(bag_dir, bag_name: str) -> set[str]:
    return {item.channel.topic for item in read_ros2_messages(str(bag_dir / bag_name / f"{bag_name}_0.mcap"))}


def test_ten_minute_recorded_patrol_keeps_memory_flat(tmp_path):
    scenario = tmp_path / "soak_patrol.yaml"
    scenario.write_text(PATROL)
    sampler = ResourceSampler()
    run = run_in_process(str(scenario), record_dir=str(tmp_path / "bags"), bag_name="patrol",
                         wall_timeout_s=900, observe=sampler.sample)
    assert run.summary is not None and run.summary["outcome"] == "timeout", run.summary
    # Driving nearly all the time: 0.3 m/s for 600 s is 180 m (measured headless: 179 m, never within 1.2 m).
    assert run.summary["collision_steps"] == 0 and run.summary["path_length_m"] > 150.0, run.summary

    rows = np.array(sampler.rows)
    late = rows[len(rows) // 3:]
    slope_mb_per_sim_min = theilslopes(late[:, 1], late[:, 4] / 60.0)[0]
    print(f"{len(rows)} samples over {rows[-1, 0]:.0f} s wall, {rows[-1, 4]:.0f} s sim; RSS {rows[0, 1]:.1f} -> "
          f"{rows[-1, 1]:.1f} MB, Theil-Sen slope after warm-up {slope_mb_per_sim_min:.2f} MB per sim minute; fds "
          f"{late[:, 2].min():.0f}..{late[:, 2].max():.0f}, threads {late[:, 3].min():.0f}..{late[:, 3].max():.0f}")
    assert len(late) >= 20
    assert slope_mb_per_sim_min < MAX_RSS_SLOPE_MB_PER_SIM_MIN
    assert late[:, 2].max() <= late[0, 2] + 4 and late[:, 3].max() <= late[0, 3] + 4
    assert {"/clock", "/scan", "/cmd_vel", "/sim/ground_truth"} <= message_topics(tmp_path / "bags", "patrol")


def test_repeated_recorded_episodes_close_files_and_threads_and_keep_little_memory(tmp_path):
    scenario = tmp_path / "soak_run.yaml"
    scenario.write_text(SHORT_RUN)
    process = psutil.Process()
    kept = []
    for index in range(REPEATED_EPISODES):
        run = run_in_process(str(scenario), record_dir=str(tmp_path / "bags"), bag_name=f"episode_{index}",
                             wall_timeout_s=300)
        assert run.summary is not None and run.summary["outcome"] == "goal_reached", run.summary
        assert run.summary["collision_steps"] == 0, run.summary
        kept.append((released_rss_mb(), process.num_fds(), process.num_threads()))
    kept = np.array(kept)[2:]
    kb_per_episode = theilslopes(kept[:, 0] * 1024.0, np.arange(len(kept)))[0]
    print(f"kept RSS {kept[0, 0]:.1f} -> {kept[-1, 0]:.1f} MB, {kb_per_episode:.0f} KB per episode; "
          f"fds {kept[:, 1].min():.0f}..{kept[:, 1].max():.0f}, threads {kept[:, 2].min():.0f}..{kept[:, 2].max():.0f}")
    assert kb_per_episode < MAX_KEPT_KB_PER_EPISODE
    assert np.all(kept[:, 1] == kept[0, 1]) and np.all(kept[:, 2] == kept[0, 2])
    for index in range(REPEATED_EPISODES):
        assert {"/clock", "/scan", "/cmd_vel", "/sim/ground_truth"} <= message_topics(tmp_path / "bags",
                                                                                      f"episode_{index}")
