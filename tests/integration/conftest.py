"""Integration-test fixtures: the short scenario several process-graph tests run, and two "hosts" (network
namespaces joined by a veth pair) for the tests that split work across machines."""
import os
import subprocess

import pytest

SENSOR_ADDRESS, ROBOT_ADDRESS, PREFIX_LENGTH = "10.200.1.1", "10.200.1.2", 24

SHORT_RUN = """
name: short_run
description: a 6 m run past one post, for the process-graph tests
timeout_s: 60.0
planner_overrides: {robot_speed_mps: 0.5}
robot: {start: [1.0, 3.0, 0.0]}
world:
  bounds: {x_m: [0.0, 10.0], y_m: [0.0, 6.0]}
  static_obstacles:
    - {type: circle, center: [4.0, 2.2], radius_m: 0.3}
  goal: {position: [7.0, 3.0]}
"""


@pytest.fixture
def short_run():
    """The text of a 6 m run past one post: start (1, 3), goal (7, 3), 0.5 m/s, 60 s timeout."""
    return SHORT_RUN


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
        self.sensor_address, self.robot_address = SENSOR_ADDRESS, ROBOT_ADDRESS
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
