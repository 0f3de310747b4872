"""The graph split across two "hosts": two network namespaces made by the test, joined by a veth pair.

sim_world, lidar_sim and uwb_sim (and the ground-truth probe) run in the sensor namespace at 10.200.1.1;
iapf_planner and hybrid_leg_kinematics in the robot namespace at 10.200.1.2, talking DDS over UDP (subnet
discovery plus the other side as static peer). The run progresses; the link cut stops the robot through the
watchdogs (sim_world's stale-command stop); the link restored, the run resumes and reaches the goal.
Needs root (``ip netns``); without it the test fails and says so.
"""
import io
import os
import re
import subprocess
import sys
import threading

import pytest

from iapf_bringup.launch.graph_probe import RunObservation, follow_probe_output
from iapf_bringup.launch.launch_graph import episode_graph, start, stop
from iapf_common.dds import DomainClaim, network_environment

pytestmark = pytest.mark.integration

SENSOR_ADDRESS, ROBOT_ADDRESS, PREFIX_LENGTH = "10.200.1.1", "10.200.1.2", 24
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


def ip(*args: str) -> None:
    result = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)
    if result.returncode != 0:
        pytest.fail(f"`ip {' '.join(args)}` failed ({result.returncode}): {result.stderr.strip()}; this test "
                    f"needs root and network namespaces (ip netns, veth) to split the graph over two hosts")


class TwoHosts:
    """Two namespaces ``sensor`` and ``robot`` joined by a veth pair; deleting the namespaces deletes the pair."""

    def __init__(self) -> None:
        tag = str(os.getpid())
        self.sensor, self.robot = f"iapf_sensor_{tag}", f"iapf_robot_{tag}"
        self.sensor_link, self.robot_link = f"iapfs{tag}", f"iapfr{tag}"
        self.created: list[str] = []

    def create(self) -> None:
        for namespace in (self.sensor, self.robot):
            ip("netns", "add", namespace)
            self.created.append(namespace)
        ip("link", "add", self.sensor_link, "netns", self.sensor, "type", "veth",
           "peer", "name", self.robot_link, "netns", self.robot)
        for namespace, link, address in ((self.sensor, self.sensor_link, SENSOR_ADDRESS),
                                         (self.robot, self.robot_link, ROBOT_ADDRESS)):
            ip("-n", namespace, "addr", "add", f"{address}/{PREFIX_LENGTH}", "dev", link)
            ip("-n", namespace, "link", "set", "lo", "up")
            ip("-n", namespace, "link", "set", link, "up")

    def set_robot_link(self, state: str) -> None:
        ip("-n", self.robot, "link", "set", self.robot_link, state)

    def delete(self) -> None:
        for namespace in self.created:
            subprocess.run(["ip", "netns", "del", namespace], capture_output=True, timeout=10)

    @staticmethod
    def exec_prefix(namespace: str) -> list[str]:
        return ["ip", "netns", "exec", namespace]


@pytest.fixture
def hosts():
    two_hosts = TwoHosts()
    try:
        two_hosts.create()
        yield two_hosts
    finally:
        two_hosts.delete()


@pytest.fixture
def graph_domain():
    claim = DomainClaim()
    yield claim.domain_id
    claim.release()


def start_probe(hosts: TwoHosts, env: dict, observation: RunObservation) -> subprocess.Popen:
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
    sensor_env = network_environment(graph_domain, [ROBOT_ADDRESS])
    robot_env = network_environment(graph_domain, [SENSOR_ADDRESS])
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
    assert re.search(r"no (planner status|drive command) for the tick at .* stepping on", output), output[-4000:]
