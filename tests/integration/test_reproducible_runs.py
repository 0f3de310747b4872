"""The same scenario, seeds and parameters twice give the same run: in-process and as processes.

sim_world's lockstep (sim_world.lockstep) makes every node compute on exactly the data of each step, so how
the processes are scheduled no longer leaks into the outcome: both runs end the same way at the same sim
time, and the robot's true pose is the same at every step (compared to 1e-9 m: float noise; measured
identical). A run that had a lockstep miss (a sample that reached the planner after its step) would say so
in its summary; none may occur here. A wait that timed out (a node starved for ``lockstep_timeout_s`` of wall
time: with the 2 s timeout of before, at least 3 of 20 process-graph runs of this scenario with busy loops on
both cores, the kinematics node's answer to the first moving command in the one examined; the timeout is 10 s
now) is a step out of lockstep, and the summary counts it (``lockstep_timeouts``): such a run is not a
lockstep run and is run again, up to :data:`ATTEMPTS` times, until two runs were in lockstep throughout.
A node paused (SIGSTOP) for longer than the old 2 s timeout, within the 10 s one, holds the world and changes
nothing: the run is the unpaused run.
"""
import io
import json
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from iapf_bringup.launch.graph_probe import GroundTruthProbe
from iapf_bringup.launch.inprocess import run_in_process
from iapf_bringup.launch.launch_graph import episode_graph, run, start, stop
from iapf_common.dds import DomainClaim, isolated_environment

pytestmark = [pytest.mark.ros, pytest.mark.integration]

# The short run with a pedestrian crossing the path: the planner's moving-obstacle terms and the tracker take part.
PEDESTRIAN = """  moving_obstacles:
    - name: pedestrian
      radius_m: 0.3
      position: [5.5, 5.5]
      motion: {type: back_and_forth, to: [5.5, 0.5], speed_mps: 0.3}
"""
SUMMARY_KEYS = ("outcome", "sim_time_s", "path_length_m", "min_clearance_m", "collision_steps", "final_pose")
ATTEMPTS = 4
"""Runs tried to get two lockstep runs (no wait timed out) of each kind."""
PAUSE_S = 3.0
"""Wall seconds a node is paused: longer than the 2 s lockstep timeout this test once failed with, well within
sim_world's lockstep_timeout_s (10 s)."""


@pytest.fixture
def scenario(tmp_path, short_run):
    path = tmp_path / "crossing_run.yaml"
    path.write_text(short_run.replace("  goal:", PEDESTRIAN + "  goal:"))
    return str(path)


def assert_same_trajectory(first: dict, second: dict):
    """Two {sim time: (x, y)} tracks: the same steps, the same positions within float noise."""
    assert sorted(first) == sorted(second)
    a, b = (np.array([track[t] for t in sorted(track)]) for track in (first, second))
    assert np.max(np.abs(a - b)) <= 1e-9, np.max(np.abs(a - b))


def lockstep_runs(run_once) -> list[tuple[dict, dict]]:
    """Two runs of ``run_once() -> (summary, track)`` in which no lockstep wait timed out (at most ATTEMPTS
    tries); every run must have had no lockstep miss."""
    runs, summaries = [], []
    for _ in range(ATTEMPTS):
        summary, track = run_once()
        summaries.append(summary)
        assert summary["lockstep_misses"] == 0, summary
        if summary["lockstep_timeouts"] == 0:
            runs.append((summary, track))
        if len(runs) == 2:
            return runs
    pytest.fail(f"fewer than two of {ATTEMPTS} runs kept the lockstep (waits timed out): {summaries}")


def in_process_track(scenario: str) -> tuple[dict, dict]:
    track = {}

    def observe(nodes):
        sim = nodes["sim_world"]
        track[round(sim.t_s, 9)] = tuple(sim.robot.state.xy)

    result = run_in_process(scenario, observe=observe, wall_timeout_s=240)
    assert result.summary is not None, "no episode end within the wall timeout"
    return result.summary, track


def test_an_in_process_graph_run_twice_gives_the_same_outcome_and_trajectory(scenario):
    (first_summary, first), (second_summary, second) = lockstep_runs(lambda: in_process_track(scenario))
    assert first_summary["outcome"] == "goal_reached", first_summary
    assert {k: first_summary[k] for k in SUMMARY_KEYS} == {k: second_summary[k] for k in SUMMARY_KEYS}
    assert_same_trajectory(first, second)


def process_track(scenario: str, tmp_path, name: str) -> tuple[dict, dict]:
    trajectory = tmp_path / f"{name}.csv"
    summary = run(scenario, record_dir=None, wall_timeout_s=300, sink=io.StringIO(), trajectory=str(trajectory))
    rows = np.loadtxt(trajectory, delimiter=",", skiprows=1)
    return summary, {round(t, 9): (x, y) for t, x, y, _ in rows}


def test_a_process_graph_run_twice_gives_the_same_outcome_and_trajectory(scenario, tmp_path):
    names = iter(range(ATTEMPTS))
    (first_summary, first), (second_summary, second) = lockstep_runs(
        lambda: process_track(scenario, tmp_path, f"run_{next(names)}"))
    assert first_summary["exit_code"] == 0 and second_summary["exit_code"] == 0, (first_summary, second_summary)
    assert {k: first_summary[k] for k in SUMMARY_KEYS} == {k: second_summary[k] for k in SUMMARY_KEYS}
    assert len(first) == round(first_summary["sim_time_s"] / 0.05) + 1
    assert_same_trajectory(first, second)


UNPAUSED: dict[str, dict] = {}
"""The unpaused run's summary by scenario text (one for every paused node)."""


def unpaused_summary(scenario: str) -> dict:
    text = Path(scenario).read_text()
    if text not in UNPAUSED:
        summary = run(scenario, record_dir=None, wall_timeout_s=300, sink=io.StringIO())
        assert summary["lockstep_timeouts"] == 0 and summary["outcome"] == "goal_reached", summary
        UNPAUSED[text] = summary
    return UNPAUSED[text]


@pytest.mark.parametrize("paused", ["hybrid_leg_kinematics", "lidar_sim"])
def test_a_node_paused_mid_run_holds_the_world_and_changes_nothing(scenario, tmp_path, paused):
    """The kinematics node answers the planner's steps (the planning wait), the lidar reports its samples (the
    sensing wait): either paused for PAUSE_S while the robot drives, the world waits for it, and the run is the
    same as without the pause."""
    reference = unpaused_summary(scenario)
    summary_path = tmp_path / "summary.json"
    claim = DomainClaim()
    log = io.StringIO()
    try:
        with GroundTruthProbe(claim.domain_id) as probe:
            processes = start(episode_graph(scenario, summary_path), isolated_environment(claim.domain_id), log)
            try:
                seen = probe.observation
                assert seen.wait_until(lambda s: s.latest is not None and s.latest.x_m > 2.0, 120), log.getvalue()
                os.killpg(processes[paused].pid, signal.SIGSTOP)
                time.sleep(PAUSE_S)  # the fault's length, not a wait for a condition
                os.killpg(processes[paused].pid, signal.SIGCONT)
                assert seen.wait_until(lambda s: s.summary is not None, 120), log.getvalue()[-3000:]
                assert processes["sim_world"].wait(20) == 0
            finally:
                stop(processes)
    finally:
        claim.release()
    summary = json.loads(summary_path.read_text())
    assert summary["lockstep_timeouts"] == 0 and summary["lockstep_misses"] == 0, (summary, log.getvalue()[-3000:])
    assert {k: summary[k] for k in SUMMARY_KEYS} == {k: reference[k] for k in SUMMARY_KEYS}
