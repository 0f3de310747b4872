"""The graph as separate processes (like ``ros2 launch``): entry scripts, --ros-args, recording, clean stop."""
import io
import subprocess
import sys

import pytest
from mcap_ros2.reader import read_ros2_messages
from rerun.chunk import RrdReader

from iapf_bringup.launch.launch_graph import run

pytestmark = pytest.mark.integration

def test_process_graph_reaches_the_goal_records_a_readable_bag_and_a_live_rerun_trace(tmp_path, short_run):
    scenario = tmp_path / "short_run.yaml"
    scenario.write_text(short_run)
    log = io.StringIO()
    # At real time, so the recorder (topic discovery every 0.5 s wall) has every topic from the first seconds.
    summary = run(str(scenario), "iapf", record_dir=str(tmp_path / "bags"), bag_name="run", real_time_factor=1.0,
                  wall_timeout_s=240, sink=log, rerun_rrd=str(tmp_path / "live.rrd"))
    output = log.getvalue()
    assert summary["outcome"] == "goal_reached", output[-4000:]
    assert summary["collision_steps"] == 0
    assert summary["node_exit_codes"] == {name: 0 for name in (
        "sim_world", "lidar_sim", "uwb_sim", "iapf_planner", "hybrid_leg_kinematics", "bag_recorder",
        "rerun_bridge")}, output
    bag = tmp_path / "bags" / "run"
    assert (bag / "metadata.yaml").is_file()
    topics = {}
    for item in read_ros2_messages(str(bag / "run_0.mcap")):
        topics[item.channel.topic] = topics.get(item.channel.topic, 0) + 1
    assert {"/clock", "/scan", "/cmd_vel", "/joint_commands", "/odom", "/uwb/tag0/pose"} <= set(topics)
    assert topics["/scan"] >= 6 * 0.5 * summary["sim_time_s"]  # ~6 Hz over the run, some slack
    rows = {}
    for chunk in RrdReader(tmp_path / "live.rrd").stream():  # the live bridge's trace, on the sim-time timeline
        if "sim_time" in chunk.timeline_names:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    # Topic rates: ground truth 20 Hz, scans 6 Hz, planner steps >= 10 Hz; some slack for the bridge's start.
    for entity, rate_hz in (("/world/robot", 20.0), ("/world/scan", 6.0), ("/plots/v", 10.0),
                            ("/world/forces/total", 10.0)):
        assert rows.get(entity, 0) >= 0.5 * rate_hz * summary["sim_time_s"], (entity, rows.get(entity), sorted(rows))


def test_a_node_with_bad_parameters_refuses_to_start_with_exit_code_2(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "iapf_planner.planner_node", "--ros-args", "-p", "S_m:=5.0", "-p", "rho0_m:=2.0"],
        capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "refusing to start" in result.stderr and "S_m" in result.stderr


def test_malformed_params_file_refuses_to_start(tmp_path):
    params = tmp_path / "bad.yaml"
    params.write_text("iapf_planner:\n  ros__parameters:\n    rho0_m: [1, 2\n")
    result = subprocess.run(
        [sys.executable, "-m", "iapf_planner.planner_node", "--ros-args", "--params-file", str(params)],
        capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    assert result.returncode == 2 and "refusing to start" in result.stderr and "bad.yaml" in result.stderr
