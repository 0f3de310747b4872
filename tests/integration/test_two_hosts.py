"""The graph split across two "hosts": two network namespaces made by the test, joined by a veth pair.

sim_world, lidar_sim and uwb_sim (and the ground-truth probe) run in the sensor namespace at 10.200.1.1;
iapf_planner and hybrid_leg_kinematics in the robot namespace at 10.200.1.2, talking DDS over UDP (subnet
discovery plus the other side as static peer). The run progresses; the link cut stops the robot through the
watchdogs (sim_world's stale-command stop); the link restored, the run resumes and reaches the goal.
Needs root (``ip netns``); without it the test fails and says so.
"""
import io
import re
import subprocess
import sys
import threading

import pytest

from iapf_bringup.launch.graph_probe import RunObservation, follow_probe_output
from iapf_bringup.launch.launch_graph import episode_graph, start, stop
from iapf_common.dds import DomainClaim, network_environment

pytestmark = pytest.mark.integration

SENSOR_NODES = ("sim_world", "lidar_sim", "uwb_sim")
ROBOT_NODES = ("iapf_planner", "hybrid_leg_kinematics")
SHORT_RUN = """
name: two_hosts_run
description: a 6 m run past one post, the graph split over two network namespaces
timeout_s: 90.0
planner_overrides: {robot_speed_mps: 0.5}
robot: {start: [1.0, 3.0, 0.0]}
world:
  bounds: {x_m: [0.0, 10.0], y_m: [0.0, 6.0]}
  static_obstacles:
    - {type: circle, center: [5.0, 1.8], radius_m: 0.3}
  goal: {position: [7.0, 3.0]}
"""
LOCKSTEP_TIMEOUT_S = 0.5
# sim_world's command_timeout_s (0.5 s) after the last /joint_commands, braking from 0.5 m/s at 1 m/s^2, slack.
STOP_WITHIN_SIM_S = 1.5


@pytest.fixture
def graph_domain():
    claim = DomainClaim()
    yield claim.domain_id
    claim.release()


def start_probe(hosts, env: dict, observation: RunObservation) -> subprocess.Popen:
    probe = subprocess.Popen(
        [*hosts.exec_prefix(hosts.sensor), sys.executable, "-m", "iapf_bringup.launch.graph_probe",
         "--domain-id", env["ROS_DOMAIN_ID"]],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    threading.Thread(target=follow_probe_output, args=(probe.stdout, observation), daemon=True).start()
    return probe


def test_graph_over_two_hosts_stops_when_the_link_is_cut_and_resumes_when_restored(tmp_path, hosts, graph_domain):
    scenario = tmp_path / "two_hosts_run.yaml"
    scenario.write_text(SHORT_RUN)
    summary_path = tmp_path / "summary.json"
    # Paced at twice real time so the link is cut mid-run (lockstep alone finishes the run in about a second).
    nodes = episode_graph(str(scenario), summary_path, sim_overrides={"lockstep_timeout_s": LOCKSTEP_TIMEOUT_S,
                                                                       "real_time_factor": 2.0})
    assert sorted(node.name for node in nodes) == sorted(SENSOR_NODES + ROBOT_NODES)
    sensor_env = network_environment(graph_domain, [hosts.robot_address])
    robot_env = network_environment(graph_domain, [hosts.sensor_address])
    log = io.StringIO()
    seen = RunObservation()
    processes = {"graph_probe": start_probe(hosts, sensor_env, seen)}
    try:
        processes.update(start([n for n in nodes if n.name in SENSOR_NODES], sensor_env, log,
                               hosts.exec_prefix(hosts.sensor)))
        processes.update(start([n for n in nodes if n.name in ROBOT_NODES], robot_env, log,
                               hosts.exec_prefix(hosts.robot)))
        assert seen.wait_until(lambda s: s.latest is not None and s.latest.x_m > 2.5, 60), log.getvalue()[-4000:]
        moving = seen.latest
        assert moving.v_mps > 0.3, moving

        hosts.set_robot_link("down")
        cut_t_s = seen.latest.t_s
        assert seen.wait_until(lambda s: s.stopped_for(0.5), 30), (seen.latest, log.getvalue()[-3000:])
        stopped = next(s for s in seen.samples if s.t_s >= cut_t_s and abs(s.v_mps) < 1e-3)
        assert stopped.t_s - cut_t_s <= STOP_WITHIN_SIM_S, (cut_t_s, stopped)
        standing = seen.latest
        assert abs(standing.x_m - stopped.x_m) < 0.01
        print(f"link cut at t={cut_t_s:.2f} s (x={moving.x_m:.2f} m), robot stopped at t={stopped.t_s:.2f} s, "
              f"standing at t={standing.t_s:.2f} s")

        hosts.set_robot_link("up")
        assert seen.wait_until(lambda s: s.summary is not None, 60), (seen.latest, log.getvalue()[-3000:])
        assert processes["sim_world"].wait(20) == 0
    finally:
        stop(processes)
    summary = seen.summary
    assert summary["outcome"] == "goal_reached", log.getvalue()[-4000:]
    assert summary["collision_steps"] == 0 and summary["min_clearance_m"] > 0.0, summary
    resumed = [s for s in seen.samples if s.t_s > standing.t_s]
    assert max(s.v_mps for s in resumed) > 0.3 and max(s.x_m for s in resumed) > 6.5
    output = log.getvalue()
    assert re.search(r"no (planner status|drive command|planner status nor drive command) for the tick at .* "
                     r"stepping on", output), output[-4000:]
