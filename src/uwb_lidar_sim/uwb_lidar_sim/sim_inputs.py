"""ROS side shared by the sensor nodes: the world of the running sim, sampling on its ground truth, tick reports.

Sensor simulators may read ground truth (the planner never does). :class:`SensorDriver`:

* takes the world from sim_world's ``/sim/scenario`` (std_msgs/String, transient local: the scenario document
  the sim runs) when the node's ``scenario`` parameter is empty, so hand-started sensors scan the sim's world;
  a ``scenario`` parameter names the node's own, and a sim running another one stops the node (exit code 2,
  one line naming both) instead of simulating a second world;
* samples, while the (managed) node is active, at ``rate_hz`` on the ground truth of each sim step
  (``/sim/ground_truth``): a sample is due at the first step at or after each instant ``k / rate_hz`` from t = 0 (:class:`iapf_common.schedule.PeriodicSchedule`),
  stamped with that step and taken at its true pose, so samples do not depend on when the process runs
  (a ground truth with a non-finite pose or twist gives no sample of the robot, with a warning);
* reports every step it processed on ``/sim/sensor_ticks`` (diagnostic_msgs/DiagnosticArray, header stamp =
  the step; status name = the node; values ``published`` = the topics published at the step and
  ``subscribers`` = ``topic=count`` of readers matched with each sample publisher, ``period_ns`` = the
  sampling period), which sim_world's lockstep waits for at the steps a sample is due (:mod:`sim_world.lockstep`).
"""
from __future__ import annotations

from typing import Callable, Optional, Sequence

import numpy as np
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from iapf_common.frames import yaw_from_quaternion
from iapf_common.lifecycle import ManagedNode
from iapf_common.parameters import ParameterError
from iapf_common.schedule import PeriodicSchedule
from sim_world.scenario import (Scenario, ScenarioError, load_document, load_scenario, resolve_scenario_path,
                                scenario_from_mapping)
from sim_world.world import World

GROUND_TRUTH_TOPIC = "/sim/ground_truth"
SCENARIO_TOPIC = "/sim/scenario"
TICKS_TOPIC = "/sim/sensor_ticks"
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

Sample = Callable[[World, float, object, Optional[np.ndarray]], Sequence[str]]
"""``sample(world, t_s, stamp, robot_pose) -> topics published``: one sample of the sensor at a sim step
(``robot_pose`` None: the ground truth was not finite, nothing of the robot can be sampled)."""


def load_scenario_parameter(name_or_path: str) -> Scenario:
    """The scenario named by the ``scenario`` parameter; a bad name or file is a ParameterError."""
    try:
        return load_scenario(resolve_scenario_path(name_or_path))
    except (FileNotFoundError, ScenarioError) as error:
        raise ParameterError(f"invalid parameters:\n  scenario: {error}") from error


class SensorDriver:
    """Runs a sensor node's ``sample`` on sim_world's ground truth (module docstring)."""

    def __init__(self, node: ManagedNode, scenario: str, rate_hz: float, sample: Sample, publishers: Sequence,
                 on_world: Callable[[World], None] = lambda world: None):
        self._node = node
        self._sample = sample
        self._publishers = list(publishers)
        self._on_world = on_world
        self._schedule = PeriodicSchedule(1.0 / rate_hz)
        self._own_document = None
        self.world: Optional[World] = None
        if scenario:
            self._own_document = self._document(scenario)
            self._use(load_scenario_parameter(scenario))
        self._ticks = node.create_publisher(DiagnosticArray, TICKS_TOPIC, RELIABLE)
        node.create_subscription(String, SCENARIO_TOPIC, self._on_scenario, LATCHED)
        node.create_subscription(Odometry, GROUND_TRUTH_TOPIC, self._on_ground_truth, RELIABLE)

    @staticmethod
    def _document(scenario: str) -> dict:
        try:
            return load_document(resolve_scenario_path(scenario))
        except (FileNotFoundError, ScenarioError) as error:
            raise ParameterError(f"invalid parameters:\n  scenario: {error}") from error

    def _use(self, scenario: Scenario) -> None:
        self.world = scenario.world
        self._on_world(scenario.world)

    def _on_scenario(self, message: String) -> None:
        document = yaml.safe_load(message.data)
        if self._own_document is not None:
            if document != self._own_document:
                raise ParameterError(f"scenario: this node simulates {self._own_document.get('name')!r}, but "
                                     f"sim_world runs {document.get('name')!r} ({SCENARIO_TOPIC}): leave "
                                     "'scenario' empty to take the sim's world")
            return
        try:
            scenario = scenario_from_mapping(document, source=SCENARIO_TOPIC)
        except ScenarioError as error:
            raise ParameterError(f"{SCENARIO_TOPIC}: {error}") from error
        if self.world is None:
            self._node.get_logger().info(f"world from {SCENARIO_TOPIC}: scenario {scenario.name!r}")
        self._use(scenario)

    def _on_ground_truth(self, message: Odometry) -> None:
        if not self._node.active:
            return
        if self.world is None:
            self._node.get_logger().info(f"waiting for the world on {SCENARIO_TOPIC} (is sim_world running?)",
                                         throttle_duration_sec=5.0)
            return
        stamp = message.header.stamp
        t_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        published: Sequence[str] = ()
        if self._schedule.due(t_ns):
            pose = ground_truth_pose(message)
            if pose is None:
                self._node.get_logger().warn(f"non-finite {GROUND_TRUTH_TOPIC} at t={t_ns * 1e-9:.2f} s: no sample "
                                             "of the robot", throttle_duration_sec=5.0)
            published = self._sample(self.world, t_ns * 1e-9, stamp, pose)
        self._report(stamp, published)

    def _report(self, stamp, published: Sequence[str]) -> None:
        subscribers = " ".join(f"{p.topic_name}={p.get_subscription_count()}" for p in self._publishers)
        status = DiagnosticStatus(name=self._node.get_fully_qualified_name(), hardware_id="sim_sensor", values=[
            KeyValue(key="published", value=" ".join(sorted(set(published)))),
            KeyValue(key="subscribers", value=subscribers),
            KeyValue(key="period_ns", value=str(self._schedule.period_ns))])
        report = DiagnosticArray(status=[status])
        report.header.stamp = stamp
        self._ticks.publish(report)


def ground_truth_pose(message: Odometry) -> Optional[np.ndarray]:
    """``(x_m, y_m, yaw_rad)`` of a ground truth, or None when its pose or twist is not finite."""
    pose, twist = message.pose.pose, message.twist.twist
    q = pose.orientation
    values = np.array([pose.position.x, pose.position.y, yaw_from_quaternion(q.x, q.y, q.z, q.w),
                       twist.linear.x, twist.linear.y, twist.angular.z])
    return values[:3] if np.isfinite(values).all() else None
