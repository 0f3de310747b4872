"""sim_world node: owns the world, the robot and the sim clock; thin ROS layer over the sim_world core.

Publishes ``/clock``, ``/sim/ground_truth`` (nav_msgs/Odometry, map -> base_link; for sensors, recorder and
evaluation only, never the planner), ``/odom`` (wheel odometry with drift, odom -> base_link), ``/goal_pose``,
``/sim/scenario`` (std_msgs/String, the scenario document it runs, transient local: the sensors take their world
from it), ``/sim/world_markers`` and ``/map`` (the site map, nav_msgs/OccupancyGrid; both transient local),
``/sim/obstacles`` and ``/sim/events`` (diagnostic_msgs/DiagnosticArray: ``sim_world/collision`` at each new
contact, i.e. the step the body clearance goes below 0, also with ``stop_on_collision:=false``;
``sim_world/episode`` at the end, with the summary). Moves the robot from the kinematics node's
``/joint_commands`` (wheel odometry of the drive wheels; ``/legs/body_twist`` when the wheels are locked in foot
mode) or, with ``drive:=cmd_vel``, straight from ``/cmd_vel``. The episode ends at the goal, a collision,
leaving the bounds, the timeout, or when the planner has declared the goal failed (the typed ``failure`` field
of its ``/iapf/status``, :mod:`iapf_common.planner_status`) for ``planner_failure_end_s``: outcome
``goal_failed``. Shut down before the end, it writes an ``aborted`` summary. The simulated footprint and limits
are the ``robot.*`` parameters of the robot description (a ``config/robots/*.yaml`` given to every node; by
default the one the scenario is made for).

Pacing: a wall timer steps the world by ``step_s``; ``real_time_factor`` 0 steps as fast as the graph keeps
up. With ``lockstep`` each step's clock goes out once every sensor has reported sampling the step
(``/sim/sensor_ticks``), and the next step waits for the planner's step on those samples and the drive command
that follows; the world waits at t = 0 for ``lockstep_start_nodes``. So a run is the same whatever the
processes' timing (a driver without the planner, e.g. teleop, runs with ``lockstep:=false``). The pure pacer
(:class:`sim_world.lockstep.LockstepPacer`) makes every pacing decision; this node only tells it the events
and does what it answers.
"""
from __future__ import annotations

import json
import math
import time

import yaml
from pathlib import Path

from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from lifecycle_msgs.msg import State as LifecycleStateMsg
from lifecycle_msgs.srv import GetState
from rclpy.client import Client
from rclpy.node import Node, NodeNameNonExistentError
from rclpy.task import Future
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from hybrid_leg_kinematics.configuration import load_robot_geometry
from hybrid_leg_kinematics.joint_names import LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL
from hybrid_leg_kinematics.tricycle import body_twist_from_joint_state
from iapf_common.frames import quaternion_from_yaw
from iapf_common.node_main import main_for
from iapf_common.node_parameters import declare_and_validate
from iapf_common.parameters import ParameterError
from iapf_common.planner_status import GoalFailure, PlannerStatusFields
from iapf_common.robot import ROBOT_PARAMETERS, load_robot_values
from sim_world.markers import shape_primitives
from sim_world.odometry import OdometryNoise, WheelOdometry
from sim_world.params import SIM_WORLD_PARAMETERS, SIM_WORLD_RULES

SIM_WORLD_DEFAULTS = {spec.name: spec.default for spec in SIM_WORLD_PARAMETERS}
from sim_world.runner import episode_outcome
from sim_world.lockstep import LockstepPacer, Pacing, input_stamps_ns, sensor_tick_from_values
from sim_world.scenario import (ScenarioError, load_document, resolve_scenario_path, scenario_from_mapping,
                                with_robot)
from sim_world.site_map import site_map

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
SHUTDOWN_GRACE_S = 0.5
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def stamp(t_s: float) -> TimeMsg:
    """A builtin_interfaces/Time for ``t_s`` seconds of sim time (exact in integer nanoseconds)."""
    nanoseconds = int(round(t_s * 1e9))
    return TimeMsg(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def stamp_s(message_stamp: TimeMsg) -> float:
    return message_stamp.sec + message_stamp.nanosec * 1e-9


def odometry_message(t_s: float, frame: str, pose, v_mps: float, omega_radps: float) -> Odometry:
    message = Odometry()
    message.header.stamp = stamp(t_s)
    message.header.frame_id = frame
    message.child_frame_id = "base_link"
    message.pose.pose.position.x, message.pose.pose.position.y = float(pose[0]), float(pose[1])
    q = message.pose.pose.orientation
    q.x, q.y, q.z, q.w = quaternion_from_yaw(float(pose[2]))
    message.twist.twist.linear.x, message.twist.twist.angular.z = float(v_mps), float(omega_radps)
    return message



SCENARIO_TOPIC = "/sim/scenario"
TICKS_TOPIC = "/sim/sensor_ticks"
WATCHDOG_PERIOD_S = 0.1
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"


def stamp_ns(message_stamp: TimeMsg) -> int:
    return message_stamp.sec * 1_000_000_000 + message_stamp.nanosec


def status_values(message: DiagnosticArray) -> dict[str, str]:
    """The key/values of the first status of a DiagnosticArray (empty when it has none)."""
    return {value.key: value.value for value in message.status[0].values} if message.status else {}


def _fqn(name: str, namespace: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


class LifecycleStates:
    """Which managed nodes are active, asked through their ``<node>/get_state`` service (lifecycle_msgs), as
    Nav2's lifecycle manager asks its servers; a node that offers no such service is not managed."""

    def __init__(self, node: Node):
        self._node = node
        self._clients: dict[str, Client] = {}
        self._answers: dict[str, Future] = {}
        self._active: set[str] = set()

    def active(self, name: str) -> bool:
        """Whether the node ``name`` (fully qualified) is active or not managed; asks again when not yet."""
        if name in self._active:
            return True
        if name not in self._clients:
            if not self._offers_get_state(name):
                return True
            self._clients[name] = self._node.create_client(GetState, f"{name}/get_state")
        answer = self._answers.get(name)
        if answer is not None and answer.done():
            result = answer.result()
            if result is not None and result.current_state.id == LifecycleStateMsg.PRIMARY_STATE_ACTIVE:
                self._active.add(name)
                return True
        if (answer is None or answer.done()) and self._clients[name].service_is_ready():
            self._answers[name] = self._clients[name].call_async(GetState.Request())
        return False

    def _offers_get_state(self, name: str) -> bool:
        namespace, _, base = name.rpartition("/")
        try:
            services = self._node.get_service_names_and_types_by_node(base, namespace or "/")
        except NodeNameNonExistentError:
            return False
        return any(service == f"{name}/get_state" for service, _ in services)


class NodeGraph:
    """The ROS graph seen from ``node`` with its step publishers ``own`` and the lifecycle states it has
    asked, as the lockstep pacer asks it (:class:`sim_world.lockstep.LockstepGraph`)."""

    def __init__(self, node: Node, own: tuple, lifecycle: LifecycleStates):
        self._node, self._own, self._lifecycle = node, own, lifecycle

    def node_active(self, name: str) -> bool:
        return self._lifecycle.active(name)

    def tick_publishers(self) -> list[str]:
        return [_fqn(info.node_name, info.node_namespace)
                for info in self._node.get_publishers_info_by_topic(TICKS_TOPIC)
                if info.node_name != UNKNOWN_NODE]  # an endpoint seen before its node's name

    def node_names(self) -> list[str]:
        return [_fqn(name, namespace) for name, namespace in self._node.get_node_names_and_namespaces()]

    def own_publishers_matched(self) -> bool:
        return all(p.get_subscription_count() >= self._node.count_subscribers(p.topic_name) for p in self._own)

    def subscriber_count(self, topic: str) -> int:
        return self._node.count_subscribers(topic)


class SimWorldNode(Node):
    """The simulated world and robot of one scenario episode."""

    def __init__(self, **node_kwargs):
        super().__init__("sim_world", **node_kwargs)
        self.values = values = declare_and_validate(self, SIM_WORLD_PARAMETERS + ROBOT_PARAMETERS, SIM_WORLD_RULES,
                                                    resolve=self._load_scenario)
        try:
            self.scenario = with_robot(self.scenario, values)
        except ScenarioError as error:
            raise ParameterError(f"invalid parameters:\n  robot: {error}") from error
        self.world = self.scenario.world
        self.robot = self.scenario.make_robot()
        self.odometry = WheelOdometry(self.robot.state.pose, OdometryNoise(
            values["odom_linear_slip_ratio"], values["odom_angular_slip_ratio"], values["odom_yaw_rate_bias_radps"]),
            values["seed"])
        self.t_s = 0.0
        self.steps = 0
        self.outcome: str | None = None
        self.summary: dict | None = None
        self._lifecycle = LifecycleStates(self)
        self.pacer = (LockstepPacer(values["control_period_s"], values["lockstep_timeout_s"],
                                    values["lockstep_step_topics"], values["lockstep_start_nodes"])
                      if values["lockstep"] else None)
        self._command = (0.0, 0.0)
        self._command_t_s = -math.inf
        self._foot_twist = (0.0, 0.0, -math.inf)
        self._planner_status = ""
        self._planner_failure: GoalFailure | None = None
        self._planner_failed_since_s: float | None = None
        self._trajectory: list[tuple[float, ...]] = [(0.0, *map(float, self.robot.state.pose))]
        self._path_length_m = 0.0
        self._min_clearance_m = math.inf
        self._collision_steps = 0
        self._in_contact = False
        self._tricycle = load_robot_geometry().tricycle if values["drive"] == "joint_commands" else None
        self._goal_every = max(1, int(round(1.0 / (values["goal_publish_rate_hz"] * values["step_s"]))))
        self._obstacles_every = max(1, int(round(1.0 / (values["obstacles_publish_rate_hz"] * values["step_s"]))))
        self._create_interfaces()
        self.scenario_pub.publish(String(data=yaml.safe_dump(self.scenario_document, sort_keys=True)))
        self._publish_world_markers()
        self._publish_map()
        self._publish_step(with_clock=True)
        rtf = values["real_time_factor"]
        self._wall = wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(values["step_s"] / rtf if rtf > 0 else 0.0, self._on_timer, clock=wall)
        self.create_timer(min(WATCHDOG_PERIOD_S, values["lockstep_timeout_s"] / 4.0), self._on_watchdog, clock=wall)
        self.get_logger().info(f"scenario {self.scenario.name!r}, drive {values['drive']}, "
                               f"step {values['step_s']} s, real_time_factor {rtf or 'max'}"
                               + (f"; waiting at t = 0 for {', '.join(values['lockstep_start_nodes'])}"
                                  if self.pacer is not None and values["lockstep_start_nodes"] else ""))

    def _load_scenario(self, given):
        """Load the scenario named in the given values; the robot description it is made for gives the
        ``robot.*`` defaults (a robot file given to the node, as the launcher does, wins)."""
        name = given.get("scenario", SIM_WORLD_DEFAULTS["scenario"])
        try:
            self.scenario_document = load_document(resolve_scenario_path(name))
            self.scenario = scenario_from_mapping(self.scenario_document, name)
            robot_values = load_robot_values(self.scenario.robot_description)
        except (FileNotFoundError, ScenarioError, ParameterError) as error:
            raise ParameterError(f"invalid parameters:\n  scenario: {error}") from error
        return {**robot_values, **given}

    def _create_interfaces(self) -> None:
        self.clock_pub = self.create_publisher(ClockMsg, "/clock", RELIABLE)
        self.truth_pub = self.create_publisher(Odometry, "/sim/ground_truth", RELIABLE)
        self.odom_pub = self.create_publisher(Odometry, "/odom", RELIABLE)
        self.goal_pub = self.create_publisher(PoseStamped, "/goal_pose", RELIABLE)
        self.scenario_pub = self.create_publisher(String, SCENARIO_TOPIC, LATCHED)
        self.world_pub = self.create_publisher(MarkerArray, "/sim/world_markers", LATCHED)
        self.map_pub = self.create_publisher(OccupancyGrid, "/map", LATCHED)
        self.obstacles_pub = self.create_publisher(MarkerArray, "/sim/obstacles", RELIABLE)
        self.events_pub = self.create_publisher(DiagnosticArray, "/sim/events", RELIABLE)
        self.create_subscription(DiagnosticArray, "/iapf/status", self._on_planner_status, RELIABLE)
        self.create_subscription(DiagnosticArray, TICKS_TOPIC, self._on_sensor_tick, RELIABLE)
        if self.values["drive"] == "cmd_vel":
            self.create_subscription(Twist, "/cmd_vel", self._on_cmd_vel, RELIABLE)
        else:
            self.create_subscription(JointState, "/joint_commands", self._on_joint_commands, RELIABLE)
            self.create_subscription(TwistStamped, "/legs/body_twist", self._on_body_twist, RELIABLE)

    # Drive inputs -----------------------------------------------------------------------------------------

    def _accept_command(self, v_mps: float, omega_radps: float, t_s: float) -> None:
        if math.isfinite(v_mps) and math.isfinite(omega_radps):
            self._command, self._command_t_s = (v_mps, omega_radps), t_s
            if self.pacer is not None:
                self._pace(self.pacer.on_drive_command(self._wall_s()))
        else:
            self.get_logger().warn(f"ignoring a non-finite drive command ({v_mps}, {omega_radps})")

    def _on_cmd_vel(self, message: Twist) -> None:
        self._accept_command(message.linear.x, message.angular.z, self.t_s)

    def _on_body_twist(self, message: TwistStamped) -> None:
        self._foot_twist = (message.twist.linear.x, message.twist.angular.z, stamp_s(message.header.stamp))

    def _on_joint_commands(self, message: JointState) -> None:
        try:
            v_mps, omega_radps = body_twist_from_joint_state(message.name, message.velocity, self._tricycle)
        except ValueError as error:
            self.get_logger().warn(f"ignoring /joint_commands: {error}")
            return
        wheels = dict(zip(message.name, message.velocity))
        locked = wheels[LEFT_DRIVE_WHEEL] == 0.0 and wheels[RIGHT_DRIVE_WHEEL] == 0.0
        if locked and abs(self._foot_twist[2] - stamp_s(message.header.stamp)) <= self.values["command_timeout_s"]:
            v_mps, omega_radps = self._foot_twist[:2]
        # The receipt time, not the stamp: the kinematics process stamps with its own clock, which can be a step
        # behind ours.
        self._accept_command(v_mps, omega_radps, self.t_s)

    # Planner and sensors ------------------------------------------------------------------------------------

    def _on_planner_status(self, message: DiagnosticArray) -> None:
        if not message.status or self.outcome is not None:
            return
        t_ns, values = stamp_ns(message.header.stamp), status_values(message)
        try:
            failure = PlannerStatusFields.from_key_values(values).failure
        except ValueError as error:
            self.get_logger().warn(f"/iapf/status: {error}; taken as no goal failure", throttle_duration_sec=5.0)
            failure = None
        self._note_planner_status(t_ns * 1e-9, message.status[0].message, failure)
        if self.pacer is not None and self.outcome is None:
            self._pace(self.pacer.on_planner_status(t_ns, input_stamps_ns(values), self._wall_s()))

    def _note_planner_status(self, t_s: float, status: str, failure: GoalFailure | None) -> None:
        """End the episode as ``goal_failed`` once the planner has declared the goal failed for
        planner_failure_end_s."""
        self._planner_status, self._planner_failure = status, failure
        if failure is None:
            self._planner_failed_since_s = None
            return
        if self._planner_failed_since_s is None:
            self._planner_failed_since_s = t_s
            self.get_logger().warn(f"the planner declared the goal failed at t={t_s:.2f} s: {status}")
        if t_s - self._planner_failed_since_s >= self.values["planner_failure_end_s"] - 1e-9:
            self._end_episode("goal_failed")

    def _on_sensor_tick(self, message: DiagnosticArray) -> None:
        if message.status and self.pacer is not None:
            tick = sensor_tick_from_values(message.status[0].name, stamp_ns(message.header.stamp),
                                           status_values(message))
            self._pace(self.pacer.on_sensor_tick(tick, self._wall_s()))

    # Stepping ---------------------------------------------------------------------------------------------

    def _wall_s(self) -> float:
        return time.monotonic()

    def _on_timer(self) -> None:
        if self.outcome is not None:
            self._timer.cancel()
            return
        pacing = Pacing(step_due=True) if self.pacer is None else self.pacer.on_timer(self._wall_s())
        self._log_notes(pacing)
        if pacing.step_due:
            self.step()
        else:
            self._timer.cancel()  # parked until the step is due (no polling)

    def _pace(self, pacing: Pacing) -> None:
        """Do what the lockstep pacer answered (:class:`sim_world.lockstep.Pacing`)."""
        if pacing.republish_start:  # late joiners get t = 0 too
            self._publish_step(with_clock=True)
        if pacing.started:
            self.get_logger().info("every lockstep node is up: the episode starts")
        if pacing.publish_clock:
            self.clock_pub.publish(ClockMsg(clock=stamp(self.t_s)))
        if pacing.step_due and self._timer.is_canceled() and self.outcome is None:
            self._timer.reset()
        self._log_notes(pacing)
        if pacing.waiting_for:
            self.get_logger().info(f"waiting at t = 0 for {', '.join(pacing.waiting_for)}",
                                   throttle_duration_sec=5.0)

    def _log_notes(self, pacing: Pacing) -> None:
        for note in pacing.notes:
            self.get_logger().warn(note)

    def _on_watchdog(self) -> None:
        if self.pacer is not None and self.outcome is None:
            graph = NodeGraph(self, (self.clock_pub, self.truth_pub, self.odom_pub, self.goal_pub), self._lifecycle)
            self._pace(self.pacer.on_watchdog(graph, self._wall_s()))

    def step(self) -> None:
        """Advance the world by one ``step_s``, publish, and check the episode's end."""
        dt_s = self.values["step_s"]
        fresh = self.t_s - self._command_t_s <= self.values["command_timeout_s"]
        v_mps, omega_radps = self._command if fresh else (0.0, 0.0)
        previous_xy = self.robot.state.xy
        state = self.robot.step(v_mps, omega_radps, dt_s)
        self.odometry.step(state.v_mps, state.omega_radps, dt_s)
        self.steps += 1
        self.t_s = self.steps * dt_s
        self._path_length_m += math.hypot(*(state.xy - previous_xy))
        self._trajectory.append((self.t_s, *map(float, state.pose)))
        outcome, clearance = episode_outcome(self.world, state, self.t_s, self.robot.radius_m,
                                             self.scenario.goal_tolerance_m, self.values["stop_on_collision"])
        self._min_clearance_m = min(self._min_clearance_m, clearance)
        self._collision_steps += int(clearance < 0.0)
        new_contact = clearance < 0.0 and not self._in_contact
        self._in_contact = clearance < 0.0
        if outcome is None and self.t_s >= self.scenario.timeout_s - 1e-9:
            outcome = "timeout"
        topics = self._publish_step(with_clock=self.pacer is None or outcome is not None)
        if outcome is not None:
            self._end_episode(outcome)
        elif self.pacer is not None:
            self._pace(self.pacer.on_world_published(int(round(self.t_s * 1e9)), topics, self._wall_s()))
        if new_contact:  # after the episode event when the contact ends the episode: that event stays first
            self._publish_collision(clearance)

    def _publish_step(self, with_clock: bool) -> list[str]:
        """The world at the current step (the clock last, when ``with_clock``); the planner inputs published."""
        t_s, state = self.t_s, self.robot.state
        self.truth_pub.publish(odometry_message(t_s, "map", state.pose, state.v_mps, state.omega_radps))
        self.odom_pub.publish(odometry_message(t_s, "odom", self.odometry.pose, self.odometry.v_mps,
                                               self.odometry.omega_radps))
        topics = [self.odom_pub.topic_name]
        if self.steps % self._goal_every == 0:
            goal = PoseStamped()
            goal.header.stamp, goal.header.frame_id = stamp(t_s), "map"
            goal.pose.position.x, goal.pose.position.y = (float(c) for c in self.world.goal_position(t_s))
            goal.pose.orientation.w = 1.0
            self.goal_pub.publish(goal)
            topics.append(self.goal_pub.topic_name)
        if self.world.moving_obstacles and self.steps % self._obstacles_every == 0:
            self.obstacles_pub.publish(self._moving_markers(t_s))
        if with_clock:
            self.clock_pub.publish(ClockMsg(clock=stamp(t_s)))
        return topics

    # Markers and events -----------------------------------------------------------------------------------

    def _marker(self, t_s: float, namespace: str, marker_id: int, kind: int) -> Marker:
        marker = Marker(ns=namespace, id=marker_id, type=kind, action=Marker.ADD)
        marker.header.stamp, marker.header.frame_id = stamp(t_s), "map"
        marker.pose.orientation.w = 1.0
        marker.color.r = marker.color.g = marker.color.b = 0.5
        marker.color.a = 1.0
        return marker

    def _disc_marker(self, t_s: float, namespace: str, marker_id: int, x_m: float, y_m: float, radius_m: float):
        marker = self._marker(t_s, namespace, marker_id, Marker.CYLINDER)
        marker.pose.position.x, marker.pose.position.y = float(x_m), float(y_m)
        marker.scale.x = marker.scale.y = 2.0 * float(radius_m)
        marker.scale.z = 1.0
        return marker

    def _publish_map(self) -> None:
        world_map = site_map(self.world, self.values["map_resolution_m"])
        message = OccupancyGrid()
        message.header.stamp, message.header.frame_id = stamp(0.0), "map"
        height, width = world_map.occupancy.shape
        message.info.resolution, message.info.width, message.info.height = world_map.resolution_m, width, height
        message.info.origin.position.x, message.info.origin.position.y = (float(v) for v in world_map.origin_xy)
        message.info.origin.orientation.w = 1.0
        message.data = world_map.occupancy.ravel().tolist()
        self.map_pub.publish(message)

    def _publish_world_markers(self) -> None:
        polylines, discs = shape_primitives(self.world.static_shapes)
        markers = MarkerArray()
        for index, line in enumerate(polylines):
            marker = self._marker(0.0, "static", index, Marker.LINE_STRIP)
            marker.scale.x = 0.05
            marker.points = [Point(x=float(x), y=float(y)) for x, y in line]
            markers.markers.append(marker)
        markers.markers += [self._disc_marker(0.0, "static_discs", index, *disc) for index, disc in enumerate(discs)]
        self.world_pub.publish(markers)

    def _moving_markers(self, t_s: float) -> MarkerArray:
        positions = self.world.moving_positions(t_s)
        return MarkerArray(markers=[
            self._disc_marker(t_s, "moving", index, *positions[index], obstacle.radius_m)
            for index, obstacle in enumerate(self.world.moving_obstacles)])

    def _publish_events(self, status: DiagnosticStatus) -> None:
        events = DiagnosticArray(status=[status])
        events.header.stamp = stamp(self.t_s)
        self.events_pub.publish(events)

    def _publish_collision(self, clearance_m: float) -> None:
        """A ``sim_world/collision`` event: sim time, robot pose ``[x, y, yaw]`` and the (negative) clearance."""
        pose = [float(v) for v in self.robot.state.pose]
        values = {"sim_time_s": round(self.t_s, 6), "pose": pose, "clearance_m": float(clearance_m)}
        self._publish_events(DiagnosticStatus(
            name="sim_world/collision", level=DiagnosticStatus.ERROR, hardware_id="sim_world",
            message=f"collision at ({pose[0]:.3f}, {pose[1]:.3f}), clearance {clearance_m:.3f} m",
            values=[KeyValue(key=k, value=json.dumps(v)) for k, v in values.items()]))
        self.get_logger().warn(f"collision at t={self.t_s:.2f} s: {json.dumps(values)}")

    def _summary(self, outcome: str) -> dict:
        final_pose = self.robot.state.pose
        summary = {
            "scenario": self.scenario.name, "outcome": outcome, "reached_goal": outcome == "goal_reached",
            "sim_time_s": round(self.t_s, 6), "path_length_m": round(self._path_length_m, 4),
            "min_clearance_m": round(self._min_clearance_m, 4), "collision_steps": self._collision_steps,
            "final_pose": [round(float(v), 4) for v in final_pose], "planner_status": self._planner_status,
            "planner_failure": self._planner_failure}
        if self.pacer is not None:
            summary["lockstep_misses"] = self.pacer.misses
            summary["lockstep_timeouts"] = self.pacer.timeouts
        return summary

    def _write_summary(self) -> None:
        if self.values["summary_path"]:
            Path(self.values["summary_path"]).write_text(json.dumps(self.summary, indent=2))
        if self.values["trajectory_path"]:
            rows = "".join(",".join(repr(value) for value in row) + "\n" for row in self._trajectory)
            Path(self.values["trajectory_path"]).write_text("t_s,x_m,y_m,yaw_rad\n" + rows)

    def _end_episode(self, outcome: str) -> None:
        self.outcome = outcome
        self.summary = self._summary(outcome)
        status = DiagnosticStatus(name="sim_world/episode", message=outcome, hardware_id="sim_world",
                                  level=DiagnosticStatus.OK if outcome == "goal_reached" else DiagnosticStatus.ERROR,
                                  values=[KeyValue(key=k, value=json.dumps(v)) for k, v in self.summary.items()])
        self._publish_events(status)
        self.get_logger().info(f"episode ended: {json.dumps(self.summary)}")
        self._write_summary()
        if self.values["shutdown_on_episode_end"]:
            # A moment of wall time first, so the episode event and the last messages reach their subscribers.
            self.create_timer(SHUTDOWN_GRACE_S, self.context.try_shutdown, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def destroy_node(self) -> None:
        """Shut down before the episode ended (Ctrl-C, the launcher stopping the graph): an ``aborted`` summary."""
        if self.outcome is None:
            self.outcome, self.summary = "aborted", self._summary("aborted")
            self._write_summary()
        super().destroy_node()


main = main_for(SimWorldNode, "sim_world", SIM_WORLD_PARAMETERS)

if __name__ == "__main__":
    main()
