"""``uwb_sim`` node: UWB ranging and fixes of Tag0 (robot) and Tag1 (pedestrian), paper Sections 6.1-6.3.

Driven by sim_world (:class:`~uwb_lidar_sim.sim_inputs.SensorDriver`): the world of ``/sim/scenario`` (or the
``scenario`` parameter, which must then be the sim's); on the ground truth of each sim step at which a round
is due (instants ``k / rate_hz`` from t = 0), for each tag: ranges to every anchor from the tag's true
position (robot: the ground truth; pedestrian: its scripted motion) and the world at the step, published as
one ``sensor_msgs/Range`` per anchor on ``/uwb/tag<k>/ranges`` (frame ``uwb_anchor_<name>``), then the
multilateration fix as ``geometry_msgs/PoseWithCovarianceStamped`` on ``/uwb/tag<k>/pose`` (frame ``map``).
A tag without a fix (fewer than 3 valid ranges) gets ranges but no pose. Every step is reported on
``/sim/sensor_ticks`` for sim_world's lockstep.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from sensor_msgs.msg import Range

from iapf_common.lifecycle import ManagedNode
from iapf_common.node_main import main_for
from iapf_common.parameters import ParameterError, build
from uwb_lidar_sim.params import UWB_PARAMETERS, UWB_RULES, anchors_xy
from uwb_lidar_sim.sim_inputs import SensorDriver
from uwb_lidar_sim.multilateration import PositionFix, solve_position
from uwb_lidar_sim.uwb_ranging import UwbConfig, UwbRangingModel
from uwb_lidar_sim.world_inputs import pedestrian_index

UNKNOWN_VARIANCE = 1.0e6
"""Variance given to z, roll, pitch and yaw, which UWB ranging in the plane does not observe."""


def pose_message(fix: PositionFix, stamp, frame_id: str) -> PoseWithCovarianceStamped:
    """A fix as a pose with its 2x2 covariance in the x/y block of the 6x6 row-major covariance."""
    message = PoseWithCovarianceStamped()
    message.header.stamp = stamp
    message.header.frame_id = frame_id
    message.pose.pose.position.x = float(fix.position_xy[0])
    message.pose.pose.position.y = float(fix.position_xy[1])
    message.pose.pose.orientation.w = 1.0
    covariance = np.diag([0.0, 0.0] + [UNKNOWN_VARIANCE] * 4)
    covariance[:2, :2] = fix.covariance_xy
    message.pose.covariance = covariance.ravel().tolist()
    return message


class UwbSimNode(ManagedNode):
    """The simulated UWB tags, a managed node (:mod:`iapf_common.lifecycle`): configure validates the
    parameters and builds the ranging models, publishers and the driver (the scenario); it ranges while active."""

    def __init__(self, **node_kwargs):
        super().__init__("uwb_sim", **node_kwargs)
        self._tags: list[UwbRangingModel] = []

    def configure(self) -> None:
        values = self.parameter_values(UWB_PARAMETERS, UWB_RULES)
        self._pedestrian_name = values["pedestrian_name"]
        self._pedestrian: Optional[int] = None
        self._anchor_names = list(values["anchor_names"])
        self._anchors_xy = anchors_xy(values)
        config = build(UwbConfig, values)
        self._config = config
        self._tags = [UwbRangingModel(self._anchors_xy, config, seed=[values["seed"], tag]) for tag in (0, 1)]
        self._pedestrian_clearance_m = values["pedestrian_clearance_m"]
        self._frame_id = values["frame_id"]
        self._range_publishers = [self.create_publisher(Range, f"/uwb/tag{tag}/ranges", 10) for tag in (0, 1)]
        self._pose_publishers = [self.create_publisher(PoseWithCovarianceStamped, f"/uwb/tag{tag}/pose", 10)
                                 for tag in (0, 1)]
        self.driver = SensorDriver(self, values["scenario"], values["rate_hz"], self._sample,
                                   self._range_publishers + self._pose_publishers, self._find_pedestrian)

    def cleanup(self) -> None:
        self._tags, self.driver = [], None

    def _find_pedestrian(self, world) -> None:
        try:
            self._pedestrian = pedestrian_index([o.name for o in world.moving_obstacles], self._pedestrian_name)
        except ValueError as error:
            raise ParameterError(f"invalid parameters:\n  pedestrian_name: {error}") from error
        if self._pedestrian is None:
            self.get_logger().info("scenario has no moving obstacle: no Tag1")

    def _sample(self, world, t_s: float, stamp, robot_pose) -> list[str]:
        geometry = world.geometry_at(t_s)
        published = [] if robot_pose is None else self._publish_tag(0, robot_pose[:2], 0.0, geometry, stamp)
        if self._pedestrian is not None:
            obstacle = world.moving_obstacles[self._pedestrian]
            published += self._publish_tag(1, obstacle.motion.position(t_s),
                                           obstacle.radius_m + self._pedestrian_clearance_m, geometry, stamp)
        return published

    def _publish_tag(self, tag: int, tag_xy: np.ndarray, clearance_m: float, geometry, stamp) -> list[str]:
        measurement = self._tags[tag].measure(tag_xy, geometry, tag_clearance_m=clearance_m)
        for name, range_m in zip(self._anchor_names, measurement.ranges_m):
            self._range_publishers[tag].publish(self._range_message(name, float(range_m), stamp))
        fix = solve_position(self._anchors_xy, measurement.ranges_m, self._config.range_noise_std_m,
                             self._config.outlier_threshold_sigma)
        if not fix.ok:
            self.get_logger().warn(f"tag{tag}: no fix ({fix.status})", throttle_duration_sec=5.0)
            return [self._range_publishers[tag].topic_name]
        self._pose_publishers[tag].publish(pose_message(fix, stamp, self._frame_id))
        return [self._range_publishers[tag].topic_name, self._pose_publishers[tag].topic_name]

    def _range_message(self, anchor_name: str, range_m: float, stamp) -> Range:
        message = Range()
        message.header.stamp = stamp
        message.header.frame_id = f"uwb_anchor_{anchor_name}"
        message.field_of_view = 2.0 * math.pi
        message.min_range = 0.0
        message.max_range = self._config.range_max_m
        message.range = range_m
        return message


main = main_for(UwbSimNode, "uwb_sim", UWB_PARAMETERS)

if __name__ == "__main__":
    main()
