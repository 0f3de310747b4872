"""sim_world node: owns the world, the robot and the sim clock; thin ROS layer over the sim_world core.

Publishes ``/clock``, ``/sim/ground_truth`` (nav_msgs/Odometry, map -> base_link; for sensors, recorder and
evaluation only, never the planner), ``/odom`` (wheel odometry with drift, odom -> base_link), ``/goal_pose``,
``/sim/world_markers`` and ``/map`` (the site map, nav_msgs/OccupancyGrid; both transient local), ``/sim/obstacles``
and ``/sim/events`` (diagnostic_msgs/DiagnosticArray: ``sim_world/collision`` at each new contact, i.e. the step
the body clearance goes below 0, also with ``stop_on_collision:=false``; ``sim_world/episode`` at the end, with
the summary). Moves the robot from the
kinematics node's ``/joint_commands`` (wheel odometry of the drive wheels; ``/legs/body_twist`` when the
wheels are locked in foot mode) or, with ``drive:=cmd_vel``, straight from ``/cmd_vel``. The simulated
footprint and limits are the ``robot.*`` parameters of the robot description (a ``config/robots/*.yaml`` given
to every node; by default the one the scenario is made for).

Pacing: a wall timer steps the world by ``step_s``; ``real_time_factor`` 0 steps as fast as the graph keeps
up. With ``lockstep`` the clock holds whenever the planner's last step (its ``/iapf/status`` stamp) followed
by a drive command is a whole control period old, so the planner never falls behind the world however fast it
runs (a driver without the planner, e.g. teleop, runs with ``lockstep:=false``). It also holds while the
latest sample on a ``lockstep_sensor_topics`` topic (``/scan``, ``/uwb/tag0/ranges``) is older than
``lockstep_sensor_max_age_s``: sensor processes starved of CPU would otherwise fall behind the clock and leave
the planner on a stale pose. Until the planner's first step with all its inputs (no ``faults`` in its status)
the world keeps to real time: sensors that start late do not find the episode half over.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from hybrid_leg_kinematics.geometry import load_robot_geometry
from hybrid_leg_kinematics.joint_names import LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL
from hybrid_leg_kinematics.tricycle import body_twist_from_joint_state
from iapf_common.frames import quaternion_from_yaw
from iapf_common.messages import header_stamp_ns, message_class
from iapf_common.node_main import main_for
from iapf_common.node_parameters import declare_and_validate
from iapf_common.parameters import ParameterError
from iapf_common.robot import ROBOT_PARAMETERS, load_robot_values
from sim_world.markers import shape_primitives
from sim_world.odometry import OdometryNoise, WheelOdometry
from sim_world.params import SIM_WORLD_PARAMETERS, SIM_WORLD_RULES

SIM_WORLD_DEFAULTS = {spec.name: spec.default for spec in SIM_WORLD_PARAMETERS}
from sim_world.runner import episode_outcome
from sim_world.scenario import ScenarioError, load_scenario, resolve_scenario_path, with_robot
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



def planner_has_inputs(message: DiagnosticArray) -> bool:
    """False while the planner's ``/iapf/status`` lists faults (no scan, pose or odometry yet, or stale): its
    steps then only hold the robot. A status without a ``faults`` entry counts as having its inputs."""
    for status in message.status:
        for value in status.values:
            if value.key == "faults":
                return value.value == ""
    return True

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
        self._command = (0.0, 0.0)
        self._command_t_s = -math.inf
        self._planner_t_s = -math.inf
        self._foot_twist = (0.0, 0.0, -math.inf)
        self._tick_wait_started: float | None = None
        self._sensor_stamps_s: dict[str, float] = {}
        self._sensors_not_waited_for: set[str] = set()
        self._sensor_subscriptions: dict[str, object] = {}
        self._path_length_m = 0.0
        self._min_clearance_m = math.inf
        self._collision_steps = 0
        self._in_contact = False
        self._tricycle = load_robot_geometry().tricycle if values["drive"] == "joint_commands" else None
        self._goal_every = max(1, int(round(1.0 / (values["goal_publish_rate_hz"] * values["step_s"]))))
        self._obstacles_every = max(1, int(round(1.0 / (values["obstacles_publish_rate_hz"] * values["step_s"]))))
        self._create_interfaces()
        self._publish_world_markers()
        self._publish_map()
        self._publish_step()
        rtf = values["real_time_factor"]
        self._wall = wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(self._step_period_s(), self._on_timer, clock=wall)
        self.create_timer(min(0.1, values["lockstep_timeout_s"] / 4.0), self._on_lockstep_watchdog, clock=wall)
        self._subscribe_lockstep_sensors()
        self.get_logger().info(f"scenario {self.scenario.name!r}, drive {values['drive']}, "
                               f"step {values['step_s']} s, real_time_factor {rtf or 'max'}")

    def _load_scenario(self, given):
        """Load the scenario named in the given values; the robot description it is made for gives the
        ``robot.*`` defaults (a robot file given to the node, as the launcher does, wins)."""
        name = given.get("scenario", SIM_WORLD_DEFAULTS["scenario"])
        try:
            self.scenario = load_scenario(resolve_scenario_path(name))
            robot_values = load_robot_values(self.scenario.robot_description)
        except (FileNotFoundError, ScenarioError, ParameterError) as error:
            raise ParameterError(f"invalid parameters:\n  scenario: {error}") from error
        return {**robot_values, **given}

    def _create_interfaces(self) -> None:
        self.clock_pub = self.create_publisher(ClockMsg, "/clock", RELIABLE)
        self.truth_pub = self.create_publisher(Odometry, "/sim/ground_truth", RELIABLE)
        self.odom_pub = self.create_publisher(Odometry, "/odom", RELIABLE)
        self.goal_pub = self.create_publisher(PoseStamped, "/goal_pose", RELIABLE)
        self.world_pub = self.create_publisher(MarkerArray, "/sim/world_markers", LATCHED)
        self.map_pub = self.create_publisher(OccupancyGrid, "/map", LATCHED)
        self.obstacles_pub = self.create_publisher(MarkerArray, "/sim/obstacles", RELIABLE)
        self.events_pub = self.create_publisher(DiagnosticArray, "/sim/events", RELIABLE)
        self.create_subscription(DiagnosticArray, "/iapf/status", self._on_planner_status, RELIABLE)
        if self.values["drive"] == "cmd_vel":
            self.create_subscription(Twist, "/cmd_vel", self._on_cmd_vel, RELIABLE)
        else:
            self.create_subscription(JointState, "/joint_commands", self._on_joint_commands, RELIABLE)
            self.create_subscription(TwistStamped, "/legs/body_twist", self._on_body_twist, RELIABLE)

    # Drive inputs -----------------------------------------------------------------------------------------

    def _accept_command(self, v_mps: float, omega_radps: float, t_s: float) -> None:
        if math.isfinite(v_mps) and math.isfinite(omega_radps):
            self._command, self._command_t_s = (v_mps, omega_radps), t_s
            self._resume_unless_holding()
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
        # behind ours; a command stamped before the planner step it answers would hold the lockstep until its
        # wall timeout (seen: a 2 s stall every few seconds in the process graph).
        self._accept_command(v_mps, omega_radps, self.t_s)

    # Lockstep sensors ---------------------------------------------------------------------------------------

    def _subscribe_lockstep_sensors(self) -> None:
        """Subscribe (raw: only the header stamp is read) to every lockstep sensor topic the graph now offers."""
        if not self.values["lockstep"]:
            return
        wanted = set(self.values["lockstep_sensor_topics"]) - set(self._sensor_subscriptions)
        if not wanted:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic not in wanted:
                continue
            try:
                message_type = message_class(types[0])
            except (ImportError, AttributeError, LookupError) as error:
                self.get_logger().warn(f"not waiting for {topic}: {error}")
                self._sensor_subscriptions[topic] = None
                continue
            self._sensor_subscriptions[topic] = self.create_subscription(
                message_type, topic, lambda data, t=topic: self._on_sensor_sample(t, data), RELIABLE, raw=True)

    def _on_sensor_sample(self, topic: str, data: bytes) -> None:
        try:
            t_s = header_stamp_ns(data) * 1e-9
        except ValueError as error:
            self.get_logger().warn(f"{topic}: {error}", throttle_duration_sec=5.0)
            return
        self._sensor_stamps_s[topic] = max(self._sensor_stamps_s.get(topic, -math.inf), t_s)
        self._sensors_not_waited_for.discard(topic)
        self._resume_unless_holding()

    def lagging_sensors(self) -> list[str]:
        """Lockstep sensor topics whose latest sample is older than ``lockstep_sensor_max_age_s`` at the clock
        (a sample is then due: the age limit is at least every sensor's period)."""
        max_age_s = self.values["lockstep_sensor_max_age_s"]
        return [topic for topic, t_s in self._sensor_stamps_s.items()
                if topic not in self._sensors_not_waited_for and self.t_s - t_s > max_age_s + 1e-9]

    # Stepping ---------------------------------------------------------------------------------------------

    def _step_period_s(self) -> float:
        """Wall seconds between steps: ``step_s / real_time_factor``; with factor 0, as fast as possible, except
        that lockstep steps at real time until the planner's first step with all its inputs, so a planner or
        sensor process that takes a few seconds to start (or to compile its kernels) finds the episode near its
        beginning (the clock must move for the timers to fire)."""
        rtf = self.values["real_time_factor"]
        if rtf > 0:
            return self.values["step_s"] / rtf
        planner_started = self._planner_t_s > -math.inf
        return self.values["step_s"] if self.values["lockstep"] and not planner_started else 0.0

    def _on_planner_status(self, message: DiagnosticArray) -> None:
        first = self._planner_t_s == -math.inf
        if first and not planner_has_inputs(message):
            return  # still waiting for its first scan, pose or odometry: the world keeps to real time
        self._planner_t_s = max(self._planner_t_s, stamp_s(message.header.stamp))
        if first and self._step_period_s() != self._timer.timer_period_ns * 1e-9:
            running = not self._timer.is_canceled()
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(self._step_period_s(), self._on_timer, clock=self._wall)
            if not running:
                self._timer.cancel()
        self._resume_unless_holding()

    def _resume_unless_holding(self) -> None:
        if not self._must_hold():
            self._resume()

    def _must_hold(self) -> bool:
        """Lockstep: the planner has not answered within the last control period, or a sensor lags."""
        started = self._planner_t_s > -math.inf
        return self.values["lockstep"] and started and (self._planner_behind() or bool(self.lagging_sensors()))

    def _planner_behind(self) -> bool:
        """Lockstep: the last planner step with a drive command made at or after it is a control period old.

        The planner's timer runs in its own phase (it started whenever its process did), so the sim waits for
        "a step within the last period", not for a step at a fixed tick. A step counts once both its status and
        a command received at or after its sim time have arrived, in either order. Before the planner's first step the
        world runs at real time (see :meth:`_step_period_s`).
        """
        answered_t_s = min(self._planner_t_s, self._command_t_s)
        return self.t_s - answered_t_s >= self.values["control_period_s"] - 1e-9

    def _on_timer(self) -> None:
        if self.outcome is not None:
            self._timer.cancel()
        elif self._must_hold():
            # Park the step timer until the command or sample arrives (or the wall timeout), instead of polling.
            self._timer.cancel()
            self._tick_wait_started = time.monotonic()
        else:
            self.step()

    def _resume(self) -> None:
        if self._timer.is_canceled() and self.outcome is None:
            self._tick_wait_started = None
            self._timer.reset()

    def _on_lockstep_watchdog(self) -> None:
        self._subscribe_lockstep_sensors()
        waited = self._tick_wait_started
        if waited is None:
            return
        # /clock subscribers are best effort (rclpy's TimeSource): repeat the tick in case it was lost.
        self.clock_pub.publish(ClockMsg(clock=stamp(self.t_s)))
        timeout_s = self.values["lockstep_timeout_s"]
        if time.monotonic() - waited < timeout_s:
            return
        lagging = self.lagging_sensors()
        if lagging:
            self._sensors_not_waited_for.update(lagging)
            self.get_logger().warn(f"no new sample on {', '.join(lagging)} at t={self.t_s:.2f} s within "
                                   f"{timeout_s} s wall; not waiting for it until it publishes again")
        if self._planner_behind():
            self.get_logger().warn(f"no drive command for the tick at t={self.t_s:.2f} s within {timeout_s} s "
                                   "wall; stepping on", throttle_duration_sec=5.0)
        self._resume()
        self.step()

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
        outcome, clearance = episode_outcome(self.world, state, self.t_s, self.robot.radius_m,
                                             self.scenario.goal_tolerance_m, self.values["stop_on_collision"])
        self._min_clearance_m = min(self._min_clearance_m, clearance)
        self._collision_steps += int(clearance < 0.0)
        new_contact = clearance < 0.0 and not self._in_contact
        self._in_contact = clearance < 0.0
        if outcome is None and self.t_s >= self.scenario.timeout_s - 1e-9:
            outcome = "timeout"
        self._publish_step()
        if outcome is not None:
            self._end_episode(outcome)
        if new_contact:  # after the episode event when the contact ends the episode: that event stays first
            self._publish_collision(clearance)

    def _publish_step(self) -> None:
        t_s, state = self.t_s, self.robot.state
        self.clock_pub.publish(ClockMsg(clock=stamp(t_s)))
        self.truth_pub.publish(odometry_message(t_s, "map", state.pose, state.v_mps, state.omega_radps))
        self.odom_pub.publish(odometry_message(t_s, "odom", self.odometry.pose, self.odometry.v_mps,
                                               self.odometry.omega_radps))
        if self.steps % self._goal_every == 0:
            goal = PoseStamped()
            goal.header.stamp, goal.header.frame_id = stamp(t_s), "map"
            goal.pose.position.x, goal.pose.position.y = (float(c) for c in self.world.goal_position(t_s))
            goal.pose.orientation.w = 1.0
            self.goal_pub.publish(goal)
        if self.world.moving_obstacles and self.steps % self._obstacles_every == 0:
            self.obstacles_pub.publish(self._moving_markers(t_s))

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

    def _end_episode(self, outcome: str) -> None:
        final_pose = self.robot.state.pose
        self.outcome = outcome
        self.summary = {
            "scenario": self.scenario.name, "outcome": outcome, "reached_goal": outcome == "goal_reached",
            "sim_time_s": round(self.t_s, 6), "path_length_m": round(self._path_length_m, 4),
            "min_clearance_m": round(self._min_clearance_m, 4), "collision_steps": self._collision_steps,
            "final_pose": [round(float(v), 4) for v in final_pose]}
        status = DiagnosticStatus(name="sim_world/episode", message=outcome, hardware_id="sim_world",
                                  level=DiagnosticStatus.OK if outcome == "goal_reached" else DiagnosticStatus.ERROR,
                                  values=[KeyValue(key=k, value=json.dumps(v)) for k, v in self.summary.items()])
        self._publish_events(status)
        self.get_logger().info(f"episode ended: {json.dumps(self.summary)}")
        if self.values["summary_path"]:
            Path(self.values["summary_path"]).write_text(json.dumps(self.summary, indent=2))
        if self.values["shutdown_on_episode_end"]:
            # A moment of wall time first, so the episode event and the last messages reach their subscribers.
            self.create_timer(SHUTDOWN_GRACE_S, self.context.try_shutdown, clock=Clock(clock_type=ClockType.STEADY_TIME))


main = main_for(SimWorldNode)

if __name__ == "__main__":
    main()
