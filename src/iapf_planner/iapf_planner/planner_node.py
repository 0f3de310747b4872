"""iapf_planner node: sensor messages -> :class:`~iapf_planner.pipeline.NavigationPipeline` -> ``/cmd_vel``.

Subscribes ``/scan`` (sensor_msgs/LaserScan), ``/uwb/tag0/pose`` (robot, PoseWithCovarianceStamped, map),
``/odom`` (nav_msgs/Odometry: heading, speed), ``/goal_pose`` (geometry_msgs/PoseStamped, may move) and
``/uwb/tag1/pose`` (pedestrian). Never ground truth. Messages are queued and fed to the pipeline in stamp
order before each step (:mod:`iapf_planner.inputs`). Steps the pipeline every ``control_period_s`` and on each
scan: with ``use_sim_time`` on the ticks of ``/clock`` (the control instants ``k * control_period_s`` from
t = 0, and the next tick after a scan; a scan stamped at the last tick, i.e. late for it, is stepped at once),
otherwise on a timer and at once on each scan. Publishes ``/cmd_vel`` (geometry_msgs/Twist), ``/iapf/virtual_goal
(PointStamped), ``/iapf/markers`` (MarkerArray: ns ``forces`` ids 0 attractive, 1 repulsive, 2 total; ns
``trap``) and ``/iapf/status`` (DiagnosticArray: the typed fields ``mode``, ``fault_codes``, ``failure`` of
:mod:`iapf_common.planner_status`, and status, collision_monitor, recoveries, distance to goal, local minimum,
faults (the messages), rejected inputs, clock jumps, guidance, ``input_stamps``: the stamp of the latest message
of each input topic the step used, ``cmd``: the step's twist ``[v, omega]``; see the README's "Safety layer").
With
``guidance.enabled`` also ``/iapf/grid`` (nav_msgs/OccupancyGrid, transient local, every ``GRID_PUBLISH_PERIOD_S``, 1 s)
and ``/iapf/global_path`` (nav_msgs/Path, on every replan); with ``guidance.use_map`` it subscribes ``/map``
(nav_msgs/OccupancyGrid, transient local, frame ``map``) and seeds the grid with it; see GUIDANCE.md.
A managed node (:mod:`iapf_common.lifecycle`): it steps and publishes only while active; deactivate publishes
a zero Twist first.
"""
from __future__ import annotations

import json
import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, PoseStamped, PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker, MarkerArray

from iapf_common.lifecycle import ManagedNode
from iapf_common.schedule import PeriodicSchedule
from iapf_common.node_main import main_for
from iapf_common.planner_status import PlannerStatusFields
from iapf_planner.guidance.occupancy_grid import SiteMap
from iapf_planner.params import PLANNER_PARAMETERS, PLANNER_RULES, PlannerParams, with_profile
from iapf_planner.inputs import CONVERTERS, InputQueue, site_map_from_message, stamps_s
from iapf_planner.pipeline import NavigationPipeline, PipelineResult

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
GRID_PUBLISH_PERIOD_S = 1.0
FORCE_ARROW_M_PER_UNIT = 1.0 / 400.0  # an arrow of 1 m is the IAPF far-field attraction k_ax * d0 = 400
FORCE_ARROW_MAX_M = 3.0


class PlannerNode(ManagedNode):
    """The APF / IAPF local planner on ROS topics, a managed node (:mod:`iapf_common.lifecycle`): configure
    validates the parameters and builds the pipeline, publishers and subscriptions; activate starts the
    control steps and the grid timer; deactivate publishes a zero Twist and stops them."""

    def __init__(self, **node_kwargs):
        super().__init__("iapf_planner", **node_kwargs)
        self.pipeline: NavigationPipeline | None = None

    def configure(self) -> None:
        self.values = self.parameter_values(PLANNER_PARAMETERS, PLANNER_RULES, resolve=with_profile)
        self.pipeline = NavigationPipeline(PlannerParams.from_values(self.values))
        self.cmd_pub = self.create_publisher(Twist, "/cmd_vel", RELIABLE)
        self.virtual_goal_pub = self.create_publisher(PointStamped, "/iapf/virtual_goal", RELIABLE)
        self.markers_pub = self.create_publisher(MarkerArray, "/iapf/markers", RELIABLE)
        self.status_pub = self.create_publisher(DiagnosticArray, "/iapf/status", RELIABLE)
        self._inputs = InputQueue()
        self._input_subscriptions = {
            kind: self.create_subscription(message_type, topic, lambda message, k=kind: self._on_input(k, message), qos)
            for kind, message_type, topic, qos in (
                ("scan", LaserScan, "/scan", qos_profile_sensor_data),
                ("tag0", PoseWithCovarianceStamped, "/uwb/tag0/pose", RELIABLE),
                ("tag1", PoseWithCovarianceStamped, "/uwb/tag1/pose", RELIABLE),
                ("odom", Odometry, "/odom", RELIABLE), ("goal", PoseStamped, "/goal_pose", RELIABLE))}
        self._input_topics = {kind: sub.topic_name for kind, sub in self._input_subscriptions.items()}
        self._site_map: SiteMap | None = None
        if self.values["guidance.enabled"] and self.values["guidance.use_map"]:
            self.create_subscription(OccupancyGrid, "/map", self._on_map, LATCHED)
        self.grid_pub = self.create_publisher(OccupancyGrid, "/iapf/grid", LATCHED)
        self.path_pub = self.create_publisher(Path, "/iapf/global_path", LATCHED)
        self.last_result: PipelineResult | None = None
        self.last_step_t_s = math.nan
        self._scan_stamp_s = math.nan  # of the latest accepted scan, reported in the status (latency probes)
        self._reported = None
        self._tick_ns: int | None = None
        self._sim_time = self.get_parameter("use_sim_time").value
        if self._sim_time:
            # After the input subscriptions: an executor serving ready callbacks in creation order hands the
            # tick over after the inputs that came with it.
            self._control = PeriodicSchedule(self.values["control_period_s"])
            self.create_subscription(Clock, "/clock", self._on_clock, RELIABLE)
        self.add_post_set_parameters_callback(self._on_parameters_set)  # last: a failed configure added none

    def activate(self) -> None:
        self.create_timer(GRID_PUBLISH_PERIOD_S, self._publish_grid)
        if not self._sim_time:
            self.create_timer(self.values["control_period_s"], self.control_step)

    def deactivate(self) -> None:
        """Stop the robot: a zero Twist on ``/cmd_vel`` before the steps stop."""
        self.cmd_pub.publish(Twist())

    def cleanup(self) -> None:
        self.remove_post_set_parameters_callback(self._on_parameters_set)
        self.pipeline = None

    def _on_parameters_set(self, parameters) -> None:
        # Runs after declare_and_validate's on-set callback accepted the change (live parameters only: the others
        # are read-only); the pose estimate, the tracks, the goal and the recoveries are kept.
        self.pipeline.reconfigure(PlannerParams.from_values(self.values))
        self.get_logger().info(f"parameters changed ({', '.join(p.name for p in parameters)}): applied in place")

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

    def _on_input(self, kind: str, message) -> None:
        if not self.active:
            return
        reading = CONVERTERS[kind](message)
        self._inputs.add(reading)
        if kind == "scan" and (not self._sim_time or reading.t_ns == self._tick_ns):
            self.control_step(None if not self._sim_time else self._tick_ns * 1e-9)

    def _drain_inputs(self) -> None:
        """Take every input message already delivered: an executor hands over one message per subscription
        and turn, so a burst (a starved process, a replay) would otherwise leave some for after the step."""
        for kind, subscription in self._input_subscriptions.items():
            with subscription.handle:
                while (taken := subscription.handle.take_message(subscription.msg_type, subscription.raw)):
                    self._on_input(kind, taken[0])

    def _on_clock(self, message: Clock) -> None:
        """A tick of the sim clock: step at a control instant, or when a scan came since the last step."""
        if not self.active:
            return
        self._drain_inputs()
        self._tick_ns = tick_ns = message.clock.sec * 1_000_000_000 + message.clock.nanosec
        # A scan counts at the tick of its stamp: sim_world repeats a tick while it waits, and a scan of the next
        # step may already be queued then.
        if self._control.due(tick_ns) or any(t_ns <= tick_ns for t_ns in self._inputs.pending_ns("scan")):
            self.control_step(tick_ns * 1e-9)

    def _apply_inputs(self) -> None:
        for reading, problem in self._inputs.apply(self.pipeline):
            if problem:
                self.get_logger().warn(f"rejecting /scan: {problem}", throttle_duration_sec=2.0)
            else:
                self._scan_stamp_s = reading.t_s

    # Control ----------------------------------------------------------------------------------------------

    def control_step(self, t_s: float | None = None) -> PipelineResult:
        """Feed the queued inputs, step the pipeline at ``t_s`` (default: the node clock's now) and publish the
        twist and the debug topics."""
        t_s = self._now_s() if t_s is None else t_s
        self._apply_inputs()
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
            detail = "; ".join(fault.message for fault in result.faults) if result.faults else result.status
            self.get_logger().info(f"mode {mode}, collision monitor {result.collision_monitor}: {detail}")
            self._reported = reported
        goal = self.pipeline.goal.xy
        distance = (float(np.hypot(*(result.robot_xy - goal))) if goal is not None and result.robot_xy is not None
                    else math.nan)
        pipeline = self.pipeline
        rejected = ", ".join(f"{source} {count}" for source, count in sorted(pipeline.rejections.items()))
        fields = PlannerStatusFields(mode, tuple(fault.code for fault in result.faults), result.failure)
        status = DiagnosticStatus(level=self._level(result), name="iapf_planner", message=result.status,
                                  hardware_id="iapf_planner", values=[
            *(KeyValue(key=key, value=value) for key, value in fields.key_values().items()),
            KeyValue(key="status", value=result.status),
            KeyValue(key="collision_monitor", value=result.collision_monitor),
            KeyValue(key="recoveries", value=str(result.recoveries)),
            KeyValue(key="algorithm", value=self.values["algorithm"]),
            KeyValue(key="distance_to_goal_m", value=f"{distance:.3f}"),
            KeyValue(key="local_minimum", value=str(bool(output is not None and output.local_minimum)).lower()),
            KeyValue(key="faults", value="; ".join(fault.message for fault in result.faults)),
            KeyValue(key="rejected_inputs", value=rejected),
            KeyValue(key="last_rejection", value=pipeline.last_rejection),
            KeyValue(key="clock_jumps", value=str(pipeline.clock_jumps)),
            KeyValue(key="scan_stamp_s", value=f"{self._scan_stamp_s:.9f}"),
            KeyValue(key="input_stamps", value=json.dumps(stamps_s(self._inputs.stamps_ns, self._input_topics))),
            KeyValue(key="cmd", value=json.dumps([float(result.cmd_v_mps), float(result.cmd_omega_radps)])),
            KeyValue(key="guidance", value=result.guidance.mode if result.guidance is not None else "off")])
        array = DiagnosticArray(status=[status])
        array.header.stamp = Time(nanoseconds=int(round(t_s * 1e9))).to_msg()
        self.status_pub.publish(array)

    @staticmethod
    def _level(result: PipelineResult) -> bytes:
        if result.failure is not None:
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


main = main_for(PlannerNode, "iapf_planner", PLANNER_PARAMETERS)

if __name__ == "__main__":
    main()
