"""Faults of the process graph: a node SIGKILLed mid-run stops the robot through the watchdogs, its restart
(same command line) resumes the run to the goal; a recorder that cannot create its bag refuses to start, one
that runs out of disk space does not stop the run but exits with code 1.

The robot is watched from this process by :class:`~iapf_bringup.launch.graph_probe.GroundTruthProbe` on the run's
ROS domain (``/sim/ground_truth``, ``/sim/events``, and the planner's fault codes on ``/iapf/status``).
"""
import io
import json
import os
import re
import signal

import pytest

from iapf_bringup.launch.graph_probe import GroundTruthProbe
from iapf_bringup.launch.launch_graph import episode_graph, start, start_node, stop
from iapf_common.dds import DomainClaim, isolated_environment
from iapf_common.planner_status import FaultCode

pytestmark = pytest.mark.integration

STRAIGHT_RUN = """
name: straight_run
description: an 8 m run past one post, for the process fault tests
timeout_s: 120.0
planner_overrides: {robot_speed_mps: 0.5}
robot: {start: [1.0, 3.0, 0.0]}
world:
  bounds: {x_m: [0.0, 11.0], y_m: [0.0, 6.0]}
  static_obstacles:
    - {type: circle, center: [6.0, 1.8], radius_m: 0.3}
  goal: {position: [9.0, 3.0]}
"""
# A dead planner costs one lockstep wait (then the world goes on without it); 0.5 s (default 10 s) keeps it short.
LOCKSTEP_TIMEOUT_S = 0.5
STOPPED_MPS = 1e-3
# Sim time from the kill to a standing robot: the watchdog timeout (kinematics cmd_vel_timeout_s 0.5 s; the
# planner's scan_timeout_s 0.5 s after a scan up to 1/6 s old), braking from 0.5 m/s at 1 m/s^2 (0.5 s), and
# 0.5 s for the watchdogs' 0.1 s timer periods and the probe's lag behind the sim clock at the kill.
STOP_WITHIN_SIM_S = 1.5


def straight_run_file(tmp_path) -> str:
    scenario = tmp_path / "straight_run.yaml"
    scenario.write_text(STRAIGHT_RUN)
    return str(scenario)


@pytest.fixture
def graph_domain():
    claim = DomainClaim()
    yield claim.domain_id
    claim.release()


def first_stop_after(samples, t_s):
    return next(sample for sample in samples if sample.t_s >= t_s and abs(sample.v_mps) < STOPPED_MPS)


@pytest.mark.parametrize("killed", ["iapf_planner", "lidar_sim"])
def test_a_killed_node_stops_the_robot_and_its_restart_resumes_the_run(tmp_path, graph_domain, killed):
    summary_path = tmp_path / "summary.json"
    nodes = {node.name: node for node in episode_graph(
        straight_run_file(tmp_path), summary_path, sim_overrides={"lockstep_timeout_s": LOCKSTEP_TIMEOUT_S,
                                                    "real_time_factor": 2.0})}  # slow enough to kill mid-run
    env = isolated_environment(graph_domain)
    log = io.StringIO()
    with GroundTruthProbe(graph_domain, planner_status=True) as probe:
        seen = probe.observation
        processes = start(list(nodes.values()), env, log)
        try:
            assert seen.wait_until(lambda s: s.latest is not None and s.latest.x_m > 3.0, 90), log.getvalue()
            moving = seen.latest
            assert moving.v_mps > 0.2, moving  # cruising at 0.5 m/s, or 0.3 in the collision monitor's slowdown zone
            os.killpg(processes[killed].pid, signal.SIGKILL)
            processes[killed].wait(10)
            killed_t_s = seen.latest.t_s

            assert seen.wait_until(lambda s: s.stopped_for(0.5), 40), (seen.latest, log.getvalue()[-3000:])
            stopped = first_stop_after(seen.samples, killed_t_s)
            assert stopped.t_s - killed_t_s <= STOP_WITHIN_SIM_S, (killed_t_s, stopped)
            standing = seen.latest
            assert abs(standing.x_m - stopped.x_m) < 0.01 and abs(standing.y_m - stopped.y_m) < 0.01
            outage_sim_rate = (standing.t_s - moving.t_s) / (standing.wall_s - moving.wall_s)
            print(f"{killed} killed at t={killed_t_s:.2f} s, robot stopped at t={stopped.t_s:.2f} s "
                  f"x={stopped.x_m:.2f} m; sim time during the outage: {outage_sim_rate:.2f} s per wall s")

            processes[killed] = start_node(nodes[killed], env, log)
            assert seen.wait_until(lambda s: s.summary is not None, 120), (seen.latest, log.getvalue()[-3000:])
            assert processes["sim_world"].wait(20) == 0
        finally:
            stop(processes)
    output = log.getvalue()
    summary = json.loads(summary_path.read_text())
    assert seen.summary == summary
    assert summary["outcome"] == "goal_reached", output[-4000:]
    assert summary["collision_steps"] == 0 and summary["min_clearance_m"] > 0.0, summary
    resumed = [sample for sample in seen.samples if sample.t_s > standing.t_s]
    assert max(sample.x_m for sample in resumed) > 8.5 and max(sample.v_mps for sample in resumed) > 0.3
    if killed == "lidar_sim":
        assert FaultCode.SCAN_STALE in seen.planner_fault_codes, seen.planner_fault_codes
    if killed == "iapf_planner":
        assert re.search(r"no (planner status|drive command|planner status nor drive command) for the tick at .* "
                         r"stepping on", output), output[-4000:]
    assert {name: process.returncode for name, process in processes.items()} == {name: 0 for name in nodes}


def private_full_disk_prefix(mount_point) -> list[str]:
    """Run a command in a mount namespace of its own where ``mount_point`` is a 64 KiB tmpfs (a full disk
    after the first few chunks); the host's mounts are untouched."""
    script = 'mount -t tmpfs -o size=64k tmpfs "$0" && exec "$@"'
    return ["unshare", "--mount", "--propagation", "private", "sh", "-c", script, str(mount_point)]


def test_a_recorder_that_cannot_create_its_bag_refuses_to_start(tmp_path, graph_domain):
    """As ``ros2 bag record`` refuses an unusable output: one line and exit code 2, before the episode (the
    launcher checks the directory itself before it starts anything: tests/integration/test_launch_errors.py)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory\n")
    recorder = next(node for node in episode_graph(
        straight_run_file(tmp_path), tmp_path / "summary.json", record_dir=str(blocker / "bags"), bag_name="run")
        if node.name == "bag_recorder")
    log = io.StringIO()
    process = start_node(recorder, isolated_environment(graph_domain), log)
    assert process.wait(60) == 2
    lines = [line for line in log.getvalue().splitlines() if line.startswith("[bag_recorder]")]
    assert any("refusing to start: output_dir, bag_name: cannot record to" in line for line in lines), lines


def test_a_full_disk_loses_messages_the_run_still_reaches_the_goal_and_the_recorder_exits_1(tmp_path,
                                                                                          graph_domain):
    summary_path = tmp_path / "summary.json"
    full_disk = tmp_path / "full_disk"
    full_disk.mkdir()
    nodes = episode_graph(straight_run_file(tmp_path), summary_path, record_dir=str(full_disk), bag_name="run",
                          sim_overrides={"real_time_factor": 2.0})  # the recorder must see the topics mid-run
    env = isolated_environment(graph_domain)
    log = io.StringIO()
    processes = start([node for node in nodes if node.name != "bag_recorder"], env, log)
    recorder = next(node for node in nodes if node.name == "bag_recorder")
    processes["bag_recorder"] = start_node(recorder, env, log, private_full_disk_prefix(full_disk))
    try:
        assert processes["sim_world"].wait(120) == 0, log.getvalue()[-4000:]
        assert processes["bag_recorder"].poll() is None, "the recorder died: " + log.getvalue()[-4000:]
    finally:
        stop(processes)
    output = log.getvalue()
    summary = json.loads(summary_path.read_text())
    assert summary["outcome"] == "goal_reached", output[-4000:]
    assert summary["collision_steps"] == 0, summary
    recorder_lines = [line for line in output.splitlines() if line.startswith("[bag_recorder]")]
    assert any("ERROR" in line and "No space left on device" in line for line in recorder_lines), \
        "\n".join(recorder_lines[-30:])
    assert any("LOST" in line for line in recorder_lines), "\n".join(recorder_lines[-30:])
    assert processes["bag_recorder"].returncode == 1, "\n".join(recorder_lines[-30:])
    assert not any(full_disk.iterdir()), "the full disk was mounted on the host"
