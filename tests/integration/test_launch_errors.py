"""What a new user or a hostile tester does to the tools, as processes: each ordinary input error is one line
naming the problem and exit code 2, before anything starts; Ctrl-C is one line and 130; a recording that cannot
start stops the launch before the episode; a node that dies is reported at once and ends the episode (exit
code 4), unless it is respawned; a planner that declares the goal failed ends the episode with that outcome
(exit code 5), not with a timeout. The exit codes: iapf_common.cli, README "Exit codes"."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import psutil
import pytest

from iapf_bringup.bags.recorder import BagWriter
from iapf_common.paths import config_dir
from iapf_common.planner_status import GoalFailure

pytestmark = pytest.mark.integration

BIN = Path(sys.executable).parent
def command(*args, cwd, timeout_s=120, env=None):
    return subprocess.run([str(BIN / args[0]), *args[1:]], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout_s, env=env)


def assert_one_line_error(result, code, *fragments):
    lines = result.stderr.strip().splitlines()
    assert result.returncode == code, (result.returncode, result.stdout[-2000:], result.stderr[-2000:])
    assert "Traceback" not in result.stderr and len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


@pytest.fixture
def scenarios(tmp_path, short_run):
    """Scenario files: the short run, one with a key typo, one starting inside the post, one whose goal is."""
    files = {"short": short_run, "typo": short_run.replace("timeout_s:", "timeout:"),
             "inside": short_run.replace("start: [1.0, 3.0, 0.0]", "start: [4.0, 2.4, 0.0]"),
             "goal_inside": short_run.replace("{type: circle, center: [4.0, 2.2], radius_m: 0.3}",
                                              "{type: circle, center: [7.0, 3.0], radius_m: 0.4}")}
    for name, text in files.items():
        (tmp_path / f"{name}.yaml").write_text(text)
    return {name: str(tmp_path / f"{name}.yaml") for name in files}


def test_launch_graph_input_errors_are_one_line_and_exit_code_2_before_anything_starts(tmp_path, scenarios):
    (tmp_path / "bags" / "taken").mkdir(parents=True)
    (tmp_path / "typo_params.yaml").write_text("iapf_planer:\n  ros__parameters:\n    robot_speed_mps: 0.4\n")
    cases = [
        (["--scenario", "u_trap"], ["scenario 'u_trap'", "did you mean 'u_trap_5_3'?"]),
        (["--scenario", scenarios["typo"]], ["timeout: unknown key", "did you mean 'timeout_s'?"]),
        (["--scenario", scenarios["inside"]], ["robot.start", "overlaps an obstacle"]),
        (["--scenario", scenarios["short"], "--real-time-factor", "-3"], ["real_time_factor", "below the minimum"]),
        (["--scenario", scenarios["short"], "--record-dir", "/proc/bags", "--bag-name", "x"],
         ["--record-dir /proc/bags: cannot write there"]),
        (["--scenario", scenarios["short"], "--record-dir", str(tmp_path / "bags"), "--bag-name", "taken"],
         ["exists: choose another --bag-name"]),
        (["--scenario", scenarios["short"], "--params-file", str(tmp_path / "typo_params.yaml")],
         ["section 'iapf_planer' matches no node", "did you mean 'iapf_planner'?"]),
        (["--scenario", scenarios["short"], "--respawn", "lidar"], ["--respawn lidar", "did you mean 'lidar_sim'?"]),
    ]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda case: command("launch_graph", *case[0], "--no-progress", cwd=tmp_path), cases))
    for (args, fragments), result in zip(cases, results):
        assert_one_line_error(result, 2, "launch_graph: error: ", *fragments)
        assert "nodes on ROS_DOMAIN_ID" not in result.stdout, args  # nothing was started


def test_a_node_params_file_without_its_section_refuses_to_start(tmp_path):
    params = tmp_path / "planner.yaml"
    params.write_text("iapf_planer:\n  ros__parameters:\n    robot_speed_mps: 0.4\n")
    result = command("iapf_planner", "--ros-args", "--params-file", str(params), cwd=tmp_path, timeout_s=60)
    assert result.returncode == 2
    assert "refusing to start: parameter file" in result.stderr and "no section for node /iapf_planner" in result.stderr
    assert "did you mean 'iapf_planer'?" in result.stderr
    result = command("iapf_planner", "--ros-args", "-p", "robot_speed_mp:=0.4", cwd=tmp_path, timeout_s=60)
    assert result.returncode == 2 and "robot_speed_mp: unknown parameter (did you mean 'robot_speed_mps'?)" in \
        result.stderr


def test_evaluate_benchmark_suite_and_bag_tools_input_errors_are_one_line_and_exit_code_2(tmp_path):
    config = tmp_path / "config"
    shutil.copytree(config_dir("sim_world"), config)
    bad = (config / "scenarios" / "u_trap_5_3.yaml").read_text()
    (config / "scenarios" / "typo_world.yaml").write_text(bad.replace("timeout_s:", "timout_s:"))
    env = {**os.environ, "IAPF_CONFIG_DIR": str(config)}
    assert_one_line_error(command("evaluate", "--scenarios", "u_trap", cwd=tmp_path), 2,
                          "evaluate: error: --scenarios u_trap: no such scenario (did you mean 'u_trap_5_3'?)")
    assert_one_line_error(command("evaluate", "--scenarios", "typo_world", cwd=tmp_path, env=env), 2,
                          "timout_s: unknown key (did you mean 'timeout_s'?)")
    assert_one_line_error(command("evaluate", "--scenarios", "u_trap_5_3", "--set", "robot_speed_mp=0.4",
                                  cwd=tmp_path), 2,
                          "robot_speed_mp: unknown parameter (did you mean 'robot_speed_mps'?)")
    assert_one_line_error(command("evaluate", "--scenarios", "u_trap_5_3", "--out", "/proc/results",
                                  cwd=tmp_path), 2, "--out /proc/results: cannot write there")
    assert_one_line_error(command("benchmark_suite", "--quick", "--docs-dir", "/proc/docs", cwd=tmp_path), 2,
                          "--docs-dir /proc/docs: cannot write there")
    writer = BagWriter(tmp_path / "bag")
    writer.write("/cmd_vel", "geometry_msgs/msg/Twist", bytes(52), 1_000_000_000)
    writer.close()
    assert_one_line_error(command("bag_to_rrd", str(tmp_path / "bag"), "-o", "/proc/x.rrd", "--no-progress",
                                  cwd=tmp_path), 2, "bag_to_rrd: error: -o /proc/x.rrd: cannot write there")
    assert_one_line_error(command("bag_recover", str(tmp_path / "bag"), "-o", str(tmp_path / "bag"),
                                  cwd=tmp_path), 2, "exists (a bag is never overwritten)")
    assert_one_line_error(command("bag_replan", str(tmp_path / "bag"), cwd=tmp_path), 2,
                          "holds no /iapf/status")
    assert command("bag_to_rrd", str(tmp_path / "missing"), cwd=tmp_path).returncode == 1  # the bag: 1


def summary_of(stdout: str) -> dict:
    """The summary launch_graph prints last (indented JSON)."""
    return json.loads(stdout[stdout.rindex('{\n  "scenario"'):])


def node_process(launcher: psutil.Process, module: str) -> psutil.Process:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        for child in launcher.children(recursive=True):
            try:
                if module in " ".join(child.cmdline()):
                    return child
            except psutil.NoSuchProcess:
                continue
        time.sleep(0.1)
    raise AssertionError(f"no {module} process")


def default_sigint():
    """In the child: SIGINT raises KeyboardInterrupt, as for a terminal's foreground job, even when the tests run
    as a background job of a non-interactive shell (which starts them, and so the children, ignoring SIGINT)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_launch(scenario, *args, cwd):
    """launch_graph at twice real time (slow enough to act mid-run) and a way to wait for a line of its output."""
    process = subprocess.Popen([str(BIN / "launch_graph"), "--scenario", scenario, "--no-record", "--no-progress",
                                "--real-time-factor", "2", *args], cwd=cwd, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    lines = []

    def wait_for(text, timeout_s=120):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            line = process.stdout.readline()
            lines.append(line)
            if text in line:
                return
        raise AssertionError(f"no {text!r} in {''.join(lines)[-3000:]}")
    return process, lines, wait_for


def test_ctrl_c_stops_the_launch_cleanly_with_exit_code_130(tmp_path, scenarios):
    # At a quarter of real time the 12 s run takes 48 s of wall time: a test starved by a loaded machine still
    # signals the launch while it runs, not after the run has ended.
    process, lines, wait_for = start_launch(scenarios["short"], "--real-time-factor", "0.25", cwd=tmp_path)
    wait_for("the episode starts")
    nodes = psutil.Process(process.pid).children(recursive=True)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, (out[-2000:], err[-2000:])
    assert err.strip().splitlines()[-1] == "launch_graph: interrupted" and "Traceback" not in err
    assert not any(node.is_running() and node.status() != psutil.STATUS_ZOMBIE for node in nodes)


def test_ctrl_c_stops_evaluate_and_its_workers_with_one_line_and_exit_code_130(tmp_path):
    """Ctrl-C in a terminal signals the whole process group: the parent and its workers."""
    process = subprocess.Popen([str(BIN / "evaluate"), "--jobs", "2", "--no-progress", "--out", str(tmp_path / "out")],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True, preexec_fn=default_sigint)
    evaluate = psutil.Process(process.pid)
    deadline = time.monotonic() + 120
    while len(evaluate.children(recursive=True)) < 2:  # the worker processes are up: episodes are running
        assert time.monotonic() < deadline and process.poll() is None, "no workers"
        time.sleep(0.1)
    workers = evaluate.children(recursive=True)
    os.killpg(process.pid, signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 130, (out[-2000:], err[-2000:])
    assert err.strip().splitlines() == ["evaluate: interrupted"], err
    assert not any(worker.is_running() and worker.status() != psutil.STATUS_ZOMBIE for worker in workers)


def test_a_killed_required_node_is_reported_at_once_and_ends_the_episode_with_exit_code_4(tmp_path, scenarios):
    process, lines, wait_for = start_launch(scenarios["short"], cwd=tmp_path)
    wait_for("mode goal")
    node_process(psutil.Process(process.pid), "uwb_lidar_sim.lidar_node").kill()
    wait_for("launch_graph: lidar_sim exited (exit code -9, SIGKILL)", timeout_s=30)
    out, err = process.communicate(timeout=60)
    summary = summary_of(out)
    assert process.returncode == 4, (out[-2000:], err[-2000:])
    assert summary["outcome"] == "node_failed: lidar_sim (exit code -9, SIGKILL)" and summary["exit_code"] == 4
    assert summary["sim_time_s"] < 30.0, summary  # not left to the 60 s timeout
    assert summary["node_exit_codes"]["lidar_sim"] == -9


def test_a_respawned_node_is_started_again_and_the_run_reaches_the_goal(tmp_path, scenarios):
    process, lines, wait_for = start_launch(scenarios["short"], "--respawn", "lidar_sim", "--respawn-delay", "0.5",
                                            cwd=tmp_path)
    wait_for("mode goal")
    node_process(psutil.Process(process.pid), "uwb_lidar_sim.lidar_node").kill()
    wait_for("launch_graph: lidar_sim exited (exit code -9, SIGKILL)", timeout_s=30)
    out, err = process.communicate(timeout=240)
    summary = summary_of(out)
    assert "respawning it" in "".join(lines)
    assert process.returncode == 0 and summary["outcome"] == "goal_reached", (out[-3000:], err[-2000:])


def test_a_goal_the_planner_declares_failed_ends_the_episode_with_exit_code_5(tmp_path, scenarios):
    result = command("launch_graph", "--scenario", scenarios["goal_inside"], "--no-record", "--no-progress",
                     cwd=tmp_path, timeout_s=240)
    summary = summary_of(result.stdout)
    assert result.returncode == 5, (result.stdout[-3000:], result.stderr[-2000:])
    assert summary["outcome"] == "goal_failed" and summary["exit_code"] == 5
    assert summary["planner_failure"] == GoalFailure.GOAL_BLOCKED and summary["sim_time_s"] < 60.0
