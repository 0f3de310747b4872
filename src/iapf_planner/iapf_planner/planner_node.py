"""iapf_planner node: sensor messages -> :class:`~iapf_planner.pipeline.NavigationPipeline` -> ``/cmd_vel``.

Subscribes ``/scan`` (sensor_msgs/LaserScan), ``/uwb/tag0/pose`` (robot, PoseWithCovarianceStamped, map),
``/odom`` (nav_msgs/Odometry: heading, speed), ``/goal_pose`` (geometry_msgs/PoseStamped, may move) and
``/uwb/tag1/pose`` (pedestrian). Never ground truth. Steps the pipeline every ``control_period_s`` of sim
time and at once when a scan arrives, publishing ``/cmd_vel`` (geometry_msgs/Twist), ``/iapf/virtual_goal``
(PointStamped), ``/iapf/markers`` (MarkerArray: ns ``forces`` ids 0 attractive, 1 repulsive, 2 total; ns
``trap``) and ``/iapf/status`` (DiagnosticArray: mode, status, collision_monitor, recoveries, distance to goal,
local minimum, faults, rejected inputs, clock jumps, guidance; see the README's "Safety layer"). With
``guidance_enabled`` also ``/iapf/grid`` (nav_msgs/OccupancyGrid, transient local, ``grid_publish_period_s``)
and ``/iapf/global_path`` (nav_msgs/Path, on every replan); with ``guidance_use_map`` it subscribes ``/map``
(nav_msgs/OccupancyGrid, transient local, frame ``map``) and seeds the grid with it; see GUIDANCE.md.
"""
from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, PoseStamped, PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker, MarkerArray

from iapf_common.frames import yaw_from_quaternion
from iapf_common.node_main import main_for
from iapf_common.node_parameters import declare_and_validate
from iapf_planner.occupancy_grid import GridGeometry, SiteMap
from iapf_planner.params import PLANNER_PARAMETERS, PLANNER_RULES, PlannerParams, with_profile
from iapf_planner.pipeline import NavigationPipeline, PipelineResult, ScanReading

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
GRID_PUBLISH_PERIOD_S = 1.0
FORCE_ARROW_M_PER_UNIT = 1.0 / 400.0  # an arrow of 1 m is the IAPF far-field attraction k_ax * d0 = 400
FORCE_ARROW_MAX_M = 3.0


def seconds(stamp) -> float:
    return Time.from_msg(stamp).nanoseconds * 1e-9


def site_map_from_message(message: OccupancyGrid) -> SiteMap:
    """A ``/map`` message as a :class:`SiteMap`; ValueError when it is not an axis-aligned grid in ``map``."""
    info, origin = message.info, message.info.origin
    if message.header.frame_id != "map":
        raise ValueError(f"frame_id {message.header.frame_id!r}, expected 'map'")
    if abs(origin.orientation.z) > 1e-6 or abs(origin.orientation.x) > 1e-6 or abs(origin.orientation.y) > 1e-6:
        raise ValueError("a rotated map origin is not supported")
    if len(message.data) != info.width * info.height:
        raise ValueError(f"{len(message.data)} cells for {info.width} x {info.height}")
    geometry = GridGeometry(np.array([origin.position.x, origin.position.y]), float(info.resolution), info.width,
                            info.height)
    return SiteMap(geometry, np.asarray(message.data, dtype=np.int16).reshape(info.height, info.width))


class PlannerNode(Node):
    """The APF / IAPF local planner on ROS topics."""

    def __init__(self, **node_kwargs):
        super().__init__("iapf_planner", **node_kwargs)
        self.values = declare_and_validate(self, PLANNER_PARAMETERS, PLANNER_RULES, resolve=with_profile)
        self.pipeline = NavigationPipeline(PlannerParams.from_values(self.values))
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.cmd_pub = self.create_publisher(Twist, "/cmd_vel", RELIABLE)
        self.virtual_goal_pub = self.create_publisher(PointStamped, "/iapf/virtual_goal", RELIABLE)
        self.markers_pub = self.create_publisher(MarkerArray, "/iapf/markers", RELIABLE)
        self.status_pub = self.create_publisher(DiagnosticArray, "/iapf/status", RELIABLE)
        self.create_subscription(LaserScan, "/scan", self._on_scan, qos_profile_sensor_data)
        self.create_subscription(PoseWithCovarianceStamped, "/uwb/tag0/pose", self._on_tag0, RELIABLE)
        self.create_subscription(PoseWithCovarianceStamped, "/uwb/tag1/pose", self._on_tag1, RELIABLE)
        self.create_subscription(Odometry, "/odom", self._on_odom, RELIABLE)
        self.create_subscription(PoseStamped, "/goal_pose", self._on_goal, RELIABLE)
        self._site_map: SiteMap | None = None
        if self.values["guidance_enabled"] and self.values["guidance_use_map"]:
            self.create_subscription(OccupancyGrid, "/map", self._on_map, LATCHED)
        self.grid_pub = self.create_publisher(OccupancyGrid, "/iapf/grid", LATCHED)
        self.path_pub = self.create_publisher(Path, "/iapf/global_path", LATCHED)
        self.create_timer(self.values["control_period_s"], self.control_step)
        self.create_timer(GRID_PUBLISH_PERIOD_S, self._publish_grid)
        self.last_result: PipelineResult | None = None
        self.last_step_t_s = math.nan
        self._scan_stamp_s = math.nan  # of the latest accepted scan, reported in the status (latency probes)
        self._reported = None

    def _on_parameters_set(self, parameters) -> None:
        self.pipeline = NavigationPipeline(PlannerParams.from_values(self.values))
        if self._site_map is not None:
            self.pipeline.on_map(self._site_map)
        self.get_logger().info(f"parameters changed ({', '.join(p.name for p in parameters)}): planner restarted")

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # Inputs -----------------------------------------------------------------------------------------------

    def _on_map(self, message: OccupancyGrid) -> None:
        try:
            site_map = site_map_from_message(message)
        except ValueError as error:
            self.get_logger().error(f"/map rejected, guidance keeps its own grid: {error}")
            return
        problem = self.pipeline.on_map(site_map)
        if problem:
            self.get_logger().warning(problem)
            return
        self._site_map = site_map
        info = message.info
        self.get_logger().info(f"guidance grid seeded from /map ({info.width} x {info.height} cells of "
                               f"{info.resolution:.3f} m)")

    def _on_scan(self, message: LaserScan) -> None:
        scan = ScanReading(seconds(message.header.stamp), np.asarray(message.ranges, dtype=float),
                           message.angle_min, message.angle_increment, message.range_min, message.range_max,
                           message.angle_max)
        problem = self.pipeline.on_scan(scan)
        if problem:
            self.get_logger().warn(f"rejecting /scan: {problem}", throttle_duration_sec=2.0)
        else:
            self._scan_stamp_s = scan.t_s
        self.control_step()

    def _on_tag0(self, message: PoseWithCovarianceStamped) -> None:
        position = message.pose.pose.position
        covariance = np.asarray(message.pose.covariance, dtype=float).reshape(6, 6)[:2, :2]
        self.pipeline.on_tag0_fix(seconds(message.header.stamp), (position.x, position.y), covariance)

    def _on_tag1(self, message: PoseWithCovarianceStamped) -> None:
        position = message.pose.pose.position
        self.pipeline.on_tag1_fix(seconds(message.header.stamp), (position.x, position.y))

    def _on_odom(self, message: Odometry) -> None:
        pose = message.pose.pose
        q = pose.orientation
        self.pipeline.on_odometry(seconds(message.header.stamp), (pose.position.x, pose.position.y),
                                  yaw_from_quaternion(q.x, q.y, q.z, q.w), message.twist.twist.linear.x)

    def _on_goal(self, message: PoseStamped) -> None:
        self.pipeline.on_goal(seconds(message.header.stamp), (message.pose.position.x, message.pose.position.y))

    # Control ----------------------------------------------------------------------------------------------

    def control_step(self) -> PipelineResult:
        """Step the pipeline at the current sim time and publish the twist and the debug topics."""
        t_s = self._now_s()
        result = self.pipeline.step(t_s)
        self.last_result, self.last_step_t_s = result, t_s
        twist = Twist()
        twist.linear.x, twist.angular.z = float(result.cmd_v_mps), float(result.cmd_omega_radps)
        self.cmd_pub.publish(twist)
        self._publish_status(t_s, result)
        if result.output is not None:
            self._publish_debug(result)
        if result.guidance is not None and result.guidance.replan_reason is not None:
            self._publish_path(result.guidance.path_xy)
        return result

    def _publish_grid(self) -> None:
        guidance = self.pipeline.guidance
        if guidance is None:
            return
        data = guidance.grid.message_data()
        grid = OccupancyGrid()
        grid.header.stamp, grid.header.frame_id = self.get_clock().now().to_msg(), "map"
        grid.info.resolution, grid.info.width, grid.info.height = float(data.resolution_m), data.width, data.height
        grid.info.origin.position.x, grid.info.origin.position.y = (float(c) for c in data.origin_xy)
        grid.info.origin.orientation.w = 1.0
        grid.data = data.data.tolist()
        self.grid_pub.publish(grid)

    def _publish_path(self, path_xy) -> None:
        path = Path()
        path.header.stamp, path.header.frame_id = self.get_clock().now().to_msg(), "map"
        for x, y in path_xy:
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x, pose.pose.position.y = float(x), float(y)
            pose.pose.orientation.w = 1.0
            path.poses.append(pose)
        self.path_pub.publish(path)

    def _publish_status(self, t_s: float, result: PipelineResult) -> None:
        output, mode = result.output, result.mode
        reported = (mode, result.status.split(" (")[0], result.collision_monitor)  # counts in brackets vary
        if reported != self._reported:
            detail = "; ".join(result.faults) if result.faults else result.status
            self.get_logger().info(f"mode {mode}, collision monitor {result.collision_monitor}: {detail}")
            self._reported = reported
        goal = self.pipeline.goal.xy
        distance = (float(np.hypot(*(result.robot_xy - goal))) if goal is not None and result.robot_xy is not None
                    else math.nan)
        pipeline = self.pipeline
        rejected = ", ".join(f"{source} {count}" for source, count in sorted(pipeline.rejections.items()))
        status = DiagnosticStatus(level=self._level(result), name="iapf_planner", message=result.status,
                                  hardware_id="iapf_planner", values=[
            KeyValue(key="mode", value=mode),
            KeyValue(key="status", value=result.status),
            KeyValue(key="collision_monitor", value=result.collision_monitor),
            KeyValue(key="recoveries", value=str(result.recoveries)),
            KeyValue(key="algorithm", value=self.values["algorithm"]),
            KeyValue(key="distance_to_goal_m", value=f"{distance:.3f}"),
            KeyValue(key="local_minimum", value=str(bool(output is not None and output.local_minimum)).lower()),
            KeyValue(key="faults", value="; ".join(result.faults)),
            KeyValue(key="rejected_inputs", value=rejected),
            KeyValue(key="last_rejection", value=pipeline.last_rejection),
            KeyValue(key="clock_jumps", value=str(pipeline.clock_jumps)),
            KeyValue(key="scan_stamp_s", value=f"{self._scan_stamp_s:.9f}"),
            KeyValue(key="guidance", value=result.guidance.mode if result.guidance is not None else "off")])
        array = DiagnosticArray(status=[status])
        array.header.stamp = Time(nanoseconds=int(round(t_s * 1e9))).to_msg()
        self.status_pub.publish(array)

    @staticmethod
    def _level(result: PipelineResult) -> bytes:
        if result.status.startswith("failed"):
            return DiagnosticStatus.ERROR
        if result.faults or result.status == "stuck" or result.collision_monitor == "stop":
            return DiagnosticStatus.WARN
        return DiagnosticStatus.OK

    def _publish_debug(self, result: PipelineResult) -> None:
        output, stamp = result.output, self.get_clock().now().to_msg()
        target = PointStamped()
        target.header.stamp, target.header.frame_id = stamp, "map"
        target.point.x, target.point.y = (float(c) for c in output.target_xy)
        self.virtual_goal_pub.publish(target)
        markers = MarkerArray()
        forces = (output.force_att_xy, output.force_rep_xy, output.force_total_xy)
        colors = ((0.1, 0.4, 1.0), (1.0, 0.2, 0.1), (0.1, 0.8, 0.2))
        for marker_id, (force, color) in enumerate(zip(forces, colors)):
            markers.markers.append(self._force_marker(stamp, marker_id, result.robot_xy, force, color))
        trap = Marker(ns="trap", id=0, type=Marker.SPHERE_LIST, action=Marker.ADD)
        trap.header.stamp, trap.header.frame_id = stamp, "map"
        trap.pose.orientation.w = 1.0
        trap.scale.x = trap.scale.y = trap.scale.z = 0.2
        trap.color.r, trap.color.g, trap.color.a = 1.0, 0.6, 1.0
        trap.points = [Point(x=float(x), y=float(y)) for x, y in output.trap_xy]
        markers.markers.append(trap)
        self.markers_pub.publish(markers)

    @staticmethod
    def _force_marker(stamp, marker_id: int, origin_xy, force_xy, color) -> Marker:
        marker = Marker(ns="forces", id=marker_id, type=Marker.ARROW, action=Marker.ADD)
        marker.header.stamp, marker.header.frame_id = stamp, "map"
        marker.pose.orientation.w = 1.0
        marker.scale.x, marker.scale.y, marker.scale.z = 0.05, 0.1, 0.1
        marker.color.r, marker.color.g, marker.color.b = color
        marker.color.a = 1.0
        magnitude = float(np.hypot(*force_xy))
        length = min(FORCE_ARROW_MAX_M, magnitude * FORCE_ARROW_M_PER_UNIT)
        tip = origin_xy + (force_xy / magnitude * length if magnitude > 0 else 0.0)
        marker.points = [Point(x=float(origin_xy[0]), y=float(origin_xy[1])), Point(x=float(tip[0]), y=float(tip[1]))]
        return marker


main = main_for(PlannerNode)

if __name__ == "__main__":
    main()
