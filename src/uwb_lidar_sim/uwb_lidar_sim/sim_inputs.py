"""ROS side shared by the sensor nodes: the scenario parameter and the latest ``/sim/ground_truth``.

Sensor simulators may read ground truth (the planner never does). The pose at a sample time comes from the
latest ground truth extrapolated by its twist (:func:`uwb_lidar_sim.world_inputs.extrapolate_pose`). A ground
truth with a non-finite pose or twist gives no pose until a finite one arrives (the sensor then skips its sample).
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time

from iapf_common.parameters import ParameterError
from iapf_common.frames import yaw_from_quaternion
from sim_world.scenario import Scenario, ScenarioError, load_scenario, resolve_scenario_path
from uwb_lidar_sim.world_inputs import extrapolate_pose

GROUND_TRUTH_TOPIC = "/sim/ground_truth"


def load_scenario_parameter(name_or_path: str) -> Scenario:
    """The scenario named by the ``scenario`` parameter; a bad name or file is a ParameterError."""
    try:
        return load_scenario(resolve_scenario_path(name_or_path))
    except (FileNotFoundError, ScenarioError) as error:
        raise ParameterError(f"invalid parameters:\n  scenario: {error}") from error


class GroundTruthCache:
    """Keeps the latest robot ground truth and gives the robot pose at a requested sim time."""

    def __init__(self, node: Node, max_age_s: float):
        self.max_age_s = max_age_s
        self._stamp_s: Optional[float] = None
        self._pose = np.zeros(3)
        self._body_velocity_mps = np.zeros(2)
        self._yaw_rate_radps = 0.0
        self._finite = True
        self._logger = node.get_logger()
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(Odometry, GROUND_TRUTH_TOPIC, self._on_ground_truth, qos)

    def _on_ground_truth(self, message: Odometry) -> None:
        pose, twist = message.pose.pose, message.twist.twist
        q = pose.orientation
        self._pose = np.array([pose.position.x, pose.position.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)])
        self._body_velocity_mps = np.array([twist.linear.x, twist.linear.y])
        self._yaw_rate_radps = twist.angular.z
        self._stamp_s = Time.from_msg(message.header.stamp).nanoseconds * 1e-9
        self._finite = bool(np.isfinite(self._pose).all() and np.isfinite(self._body_velocity_mps).all()
                            and np.isfinite(self._yaw_rate_radps))
        if not self._finite:
            self._logger.warn(f"non-finite {GROUND_TRUTH_TOPIC} (pose {self._pose.tolist()}, twist "
                              f"{self._body_velocity_mps.tolist()}, {self._yaw_rate_radps}): no samples until a "
                              "finite one", throttle_duration_sec=5.0)

    def pose_at(self, t_s: float) -> Optional[np.ndarray]:
        """Robot pose ``(x_m, y_m, yaw_rad)`` at ``t_s``; None without ground truth, or when it is too old or
        not finite."""
        if self._stamp_s is None or not self._finite or abs(t_s - self._stamp_s) > self.max_age_s:
            return None
        return extrapolate_pose(self._pose, self._body_velocity_mps, self._yaw_rate_radps, t_s - self._stamp_s)
