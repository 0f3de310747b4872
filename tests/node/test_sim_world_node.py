"""sim_world in-process: clock, ground truth, odometry, goal, markers, events; driven by /cmd_vel or joints."""
import json
import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from hybrid_leg_kinematics.joint_names import JOINT_NAMES, LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL
from iapf_common.parameters import ParameterError
from iapf_common.planner_status import FaultCode, GoalFailure, PlannerMode, PlannerStatusFields
from sim_world.sim_world_node import SimWorldNode, stamp

pytestmark = pytest.mark.ros

SCENARIO = """
name: corridor
timeout_s: 20.0
robot: {start: [1.0, 2.0, 0.0]}
world:
  bounds: {x_m: [0.0, 12.0], y_m: [0.0, 4.0]}
  static_obstacles:
    - {type: circle, center: [6.0, 2.0], radius_m: 0.5}
    - {type: box, center: [3.0, 3.5], size_m: [1.0, 0.5]}
  goal: {position: [10.0, 2.0]}
"""


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "corridor.yaml"
    path.write_text(SCENARIO)
    return str(path)


class Harness:
    def __init__(self, ros_context, executor, scenario_file, **overrides):
        values = {"scenario": scenario_file, "drive": "cmd_vel", "lockstep": False, "real_time_factor": 0.0,
                  "odom_linear_slip_ratio": 0.0, "odom_angular_slip_ratio": 0.0, "odom_yaw_rate_bias_radps": 0.0,
                  **overrides}
        self.sim = SimWorldNode(context=ros_context, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        self.probe = Node("sim_probe", context=ros_context)
        self.executor = executor
        executor.add_node(self.sim)
        executor.add_node(self.probe)
        self.clocks, self.truths, self.odoms, self.goals, self.events = [], [], [], [], []
        self.probe.create_subscription(Clock, "/clock", self.clocks.append, 100)
        self.probe.create_subscription(Odometry, "/sim/ground_truth", self.truths.append, 100)
        self.probe.create_subscription(Odometry, "/odom", self.odoms.append, 100)
        self.probe.create_subscription(PoseStamped, "/goal_pose", self.goals.append, 100)
        self.probe.create_subscription(DiagnosticArray, "/sim/events", self.events.append, 10)
        self.cmd = self.probe.create_publisher(Twist, "/cmd_vel", 10)
        self.joints = self.probe.create_publisher(JointState, "/joint_commands", 10)

    def spin_until(self, predicate, wall_s=20.0):
        deadline = time.monotonic() + wall_s
        while not predicate() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()


def test_publishes_clock_truth_odometry_and_goal_in_their_frames(ros_context, executor, scenario_file):
    h = Harness(ros_context, executor, scenario_file)
    assert h.spin_until(lambda: len(h.truths) > 20 and h.goals)
    stamps = [c.clock.sec + c.clock.nanosec * 1e-9 for c in h.clocks]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    assert h.truths[-1].header.frame_id == "map" and h.truths[-1].child_frame_id == "base_link"
    assert h.odoms[-1].header.frame_id == "odom"
    assert h.truths[-1].pose.pose.position.x == pytest.approx(1.0)
    assert h.goals[-1].pose.position.x == pytest.approx(10.0) and h.goals[-1].header.frame_id == "map"


def test_world_markers_are_latched_for_late_subscribers(ros_context, executor, scenario_file):
    h = Harness(ros_context, executor, scenario_file)
    received = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    h.probe.create_subscription(MarkerArray, "/sim/world_markers", received.append, qos)
    assert h.spin_until(lambda: received)
    namespaces = sorted(m.ns for m in received[0].markers)
    assert namespaces == ["static", "static_discs"]


def test_the_site_map_is_latched_on_map_and_matches_the_world(ros_context, executor, scenario_file):
    h = Harness(ros_context, executor, scenario_file, map_resolution_m=0.2)
    maps = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    h.probe.create_subscription(OccupancyGrid, "/map", maps.append, qos)
    # Other sim_world nodes of the test session may have latched their /map (0.1 m) on this domain too.
    ours = lambda: [m for m in maps if abs(m.info.resolution - 0.2) < 1e-6]  # noqa: E731
    assert h.spin_until(ours)
    grid = ours()[0]
    bounds = h.sim.world.bounds
    assert grid.header.frame_id == "map"
    assert (grid.info.origin.position.x, grid.info.origin.position.y) == (bounds.x_min_m, bounds.y_min_m)
    assert grid.info.width == round((bounds.x_max_m - bounds.x_min_m) / 0.2)
    values = np.asarray(grid.data).reshape(grid.info.height, grid.info.width)
    iy, ix = np.nonzero(values == 100)
    centres = np.column_stack([bounds.x_min_m + (ix + 0.5) * 0.2, bounds.y_min_m + (iy + 0.5) * 0.2])
    assert len(centres) > 0 and np.all(h.sim.world.static_geometry.distance(centres) <= 0.1415)
    assert set(np.unique(values)) == {0, 100}


def test_cmd_vel_drives_the_robot_and_a_collision_ends_the_episode(ros_context, executor, scenario_file, tmp_path):
    summary_path = tmp_path / "summary.json"
    h = Harness(ros_context, executor, scenario_file, summary_path=str(summary_path))
    twist = Twist()
    twist.linear.x = 0.5

    def drive():
        h.cmd.publish(twist)
        return h.sim.outcome is not None

    assert h.spin_until(drive) and h.spin_until(lambda: h.events)
    assert h.sim.outcome == "collision"
    summary = json.loads(summary_path.read_text())
    # the disc at x = 6 (radius 0.5) meets the 0.5 m body when the centre passes x = 5
    assert summary["final_pose"][0] == pytest.approx(5.0, abs=0.06) and summary["collision_steps"] == 1
    event = h.events[-1].status[0]
    assert event.message == "collision" and json.loads({kv.key: kv.value for kv in event.values}["reached_goal"]) is False


def test_odometry_without_noise_matches_ground_truth(ros_context, executor, scenario_file):
    h = Harness(ros_context, executor, scenario_file)
    twist = Twist()
    twist.linear.x, twist.angular.z = 0.3, 0.2

    def drive():
        h.cmd.publish(twist)
        return len(h.truths) > 40

    assert h.spin_until(drive)
    odom_by_stamp = {(o.header.stamp.sec, o.header.stamp.nanosec): o.pose.pose for o in h.odoms}
    last = h.truths[-2]
    truth, odom = last.pose.pose, odom_by_stamp[(last.header.stamp.sec, last.header.stamp.nanosec)]
    assert math.hypot(truth.position.x - odom.position.x, truth.position.y - odom.position.y) < 1e-4  # midpoint vs exact arc


def test_joint_commands_drive_the_robot_with_the_wheel_odometry_of_the_drive_wheels(ros_context, executor,
                                                                                      scenario_file):
    h = Harness(ros_context, executor, scenario_file, drive="joint_commands")
    wheel_radius_m = h.sim._tricycle.wheel_radius_m
    command = JointState(name=list(JOINT_NAMES), position=[0.0] * len(JOINT_NAMES),
                         velocity=[0.0] * len(JOINT_NAMES))
    for name in (LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL):
        command.velocity[JOINT_NAMES.index(name)] = 0.4 / wheel_radius_m

    def drive():
        command.header.stamp = stamp(h.sim.t_s)
        h.joints.publish(command)
        return h.sim.t_s >= 2.0

    assert h.spin_until(drive)
    assert h.sim.robot.state.v_mps == pytest.approx(0.4, abs=1e-6)
    assert h.sim.robot.state.omega_radps == pytest.approx(0.0, abs=1e-9)


def test_silent_drive_input_stops_the_robot(ros_context, executor, scenario_file):
    h = Harness(ros_context, executor, scenario_file, command_timeout_s=0.3)
    twist = Twist()
    twist.linear.x = 0.4
    h.spin_until(lambda: (h.cmd.publish(twist), h.sim.t_s >= 1.0)[1])
    assert h.sim.robot.state.v_mps > 0.3
    h.spin_until(lambda: h.sim.t_s >= 3.0)
    stopped_x = h.sim.robot.state.x_m
    h.spin_until(lambda: h.sim.t_s >= 4.0)
    assert h.sim.robot.state.v_mps == 0.0 and h.sim.robot.state.x_m == stopped_x


def test_a_missing_scenario_or_bad_value_refuses_to_start(ros_context, tmp_path):
    with pytest.raises(ParameterError, match="scenario"):
        SimWorldNode(context=ros_context, parameter_overrides=[Parameter("scenario", value="no_such_world")])
    bad = tmp_path / "bad.yaml"
    bad.write_text(SCENARIO.replace("radius_m: 0.5}", "radius_m: -0.5}", 1))
    with pytest.raises(ParameterError, match="radius"):
        SimWorldNode(context=ros_context, parameter_overrides=[Parameter("scenario", value=str(bad))])
    with pytest.raises(ParameterError, match="must not exceed control_period_s"):
        SimWorldNode(context=ros_context, parameter_overrides=[Parameter("step_s", value=0.1),
                                                               Parameter("control_period_s", value=0.05)])


def planner_status(t_s: float, input_stamps: dict, fields: PlannerStatusFields = PlannerStatusFields(
        PlannerMode.GOAL), words: str = "ok") -> DiagnosticArray:
    """A planner status: the typed ``fields`` (the sim reads these) and ``words`` (the human-readable message)."""
    message = DiagnosticArray()
    message.header.stamp = stamp(t_s)
    message.status = [DiagnosticStatus(name="iapf_planner", message=words, values=[
        *(KeyValue(key=key, value=value) for key, value in fields.key_values().items()),
        KeyValue(key="input_stamps", value=json.dumps(input_stamps))])]
    return message


def sensor_report(t_ns: int, node: str, published=()) -> DiagnosticArray:
    message = DiagnosticArray()
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    message.status = [DiagnosticStatus(name=node, values=[KeyValue(key="published", value=" ".join(published)),
                                                          KeyValue(key="subscribers", value="")])]
    return message


def seconds_of(message_stamp) -> float:
    return message_stamp.sec + message_stamp.nanosec * 1e-9


def test_lockstep_holds_t0_for_the_start_nodes_then_each_clock_for_the_sensors_and_each_step_for_the_planner(
        ros_context, executor, scenario_file):
    """The world waits at t = 0 for the named nodes; each step's data go out before its clock, and the clock only
    once the sensor has reported the step; at the planner's steps (every 0.1 s) the next step waits for its
    status and a drive command."""
    h = Harness(ros_context, executor, scenario_file, lockstep=True, lockstep_start_nodes=["fake_planner"],
                lockstep_timeout_s=30.0)
    sensor = h.probe.create_publisher(DiagnosticArray, "/sim/sensor_ticks", 10)
    reported = []

    def report(truth):  # the sensor: reports every ground truth, publishes no sample
        t_ns = truth.header.stamp.sec * 1_000_000_000 + truth.header.stamp.nanosec
        reported.append(t_ns)
        sensor.publish(sensor_report(t_ns, "/sim_probe"))  # a sensor reports under its node name

    h.probe.create_subscription(Odometry, "/sim/ground_truth", report, 100)
    assert h.spin_until(lambda: len(h.truths) >= 5, wall_s=10.0)  # t = 0 republished while it waits
    assert h.sim.t_s == 0.0 and {seconds_of(m.header.stamp) for m in h.truths} == {0.0}
    planner = Node("fake_planner", context=ros_context)
    executor.add_node(planner)
    status = planner.create_publisher(DiagnosticArray, "/iapf/status", 10)
    answered = []

    def answer(clock):  # the planner: a status on the data of the tick and a command, at control instants
        t_s = seconds_of(clock.clock)
        if round(t_s * 1e9) % 100_000_000 == 0 and t_s > 0 and t_s not in answered:
            answered.append(t_s)
            h.cmd.publish(Twist())
            status.publish(planner_status(t_s, {"/odom": t_s, "/scan": None}))

    planner.create_subscription(Clock, "/clock", answer, 10)
    assert h.spin_until(lambda: h.sim.t_s >= 1.0)
    # every clock came after the ground truth of its step and after the sensor's report of it
    truth_stamps = [seconds_of(m.header.stamp) for m in h.truths]
    for clock in h.clocks:
        t_s = seconds_of(clock.clock)
        assert t_s in truth_stamps and round(t_s * 1e9) in reported
    stepped = {seconds_of(m.header.stamp) for m in h.truths}
    assert {round(t, 2) for t in answered} >= {round(0.1 * k, 2) for k in range(1, 10)}
    assert all(round(t, 2) in {round(s, 2) for s in stepped} for t in answered)
    assert h.sim.pacer.misses == 0
    planner.destroy_node()  # the planner stops answering: the world holds at its next step (timeout 30 s)
    assert h.spin_until(lambda: round(h.sim.t_s * 1e9) % 100_000_000 == 0 and h.sim.pacer.phase == "planning")
    held_s = h.sim.t_s
    h.spin_until(lambda: False, wall_s=0.5)
    assert h.sim.t_s == held_s


def test_a_planner_that_declares_the_goal_failed_ends_the_episode(ros_context, executor, scenario_file, tmp_path):
    """After planner_failure_end_s of statuses with a ``failure``: outcome goal_failed, the failure code and the
    planner's words in the summary (not a timeout); a failure that clears sooner does not end it."""
    summary_path = tmp_path / "summary.json"
    h = Harness(ros_context, executor, scenario_file, planner_failure_end_s=0.5, summary_path=str(summary_path))
    status = h.probe.create_publisher(DiagnosticArray, "/iapf/status", 10)
    assert h.spin_until(lambda: status.get_subscription_count() > 0)

    def report(fields, until_s, words):
        while h.sim.t_s < until_s and h.sim.outcome is None:
            status.publish(planner_status(h.sim.t_s, {}, fields, words))
            h.spin_until(lambda t=h.sim.t_s: h.sim.t_s > t or h.sim.outcome is not None)

    blocked = PlannerStatusFields(PlannerMode.FAILED, failure=GoalFailure.GOAL_BLOCKED)
    words = "failed: goal inside an obstacle (12 scan points within 0.5 m of it)"
    report(blocked, until_s=0.3, words=words)
    report(PlannerStatusFields(PlannerMode.GOAL), until_s=1.0, words="ok")
    assert h.sim.outcome is None
    report(PlannerStatusFields(PlannerMode.HOLD, (FaultCode.NO_SCAN,)), until_s=1.5, words="failed?")  # no failure
    assert h.sim.outcome is None
    report(blocked, until_s=3.0, words=words)
    assert h.sim.outcome == "goal_failed"
    summary = json.loads(summary_path.read_text())
    assert summary["outcome"] == "goal_failed" and summary["planner_failure"] == GoalFailure.GOAL_BLOCKED
    assert summary["planner_status"] == words
    assert summary["sim_time_s"] < 2.5


def test_a_sim_shut_down_before_the_episode_ends_writes_an_aborted_summary(ros_context, scenario_file, tmp_path):
    summary_path = tmp_path / "summary.json"
    sim = SimWorldNode(context=ros_context, parameter_overrides=[
        Parameter("scenario", value=scenario_file), Parameter("summary_path", value=str(summary_path))])
    sim.destroy_node()
    assert json.loads(summary_path.read_text())["outcome"] == "aborted"


def test_each_new_contact_publishes_one_collision_event_and_the_episode_goes_on(ros_context, executor, tmp_path):
    """stop_on_collision false: driving straight through the disc at x = 6 (radius 0.5) and a second one at
    x = 8.5 (radius 0.3) gives one sim_world/collision event per contact, at the step the 0.5 m body first
    touches it (x = 5.0, then x = 7.7), not one per colliding step; the run goes on to the goal."""
    path = tmp_path / "two_discs.yaml"
    path.write_text(SCENARIO.replace("  goal:", "    - {type: circle, center: [8.5, 2.0], radius_m: 0.3}\n  goal:"))
    h = Harness(ros_context, executor, str(path), stop_on_collision=False)
    twist = Twist()
    twist.linear.x = 0.5
    assert h.spin_until(lambda: (h.cmd.publish(twist), h.sim.outcome is not None)[1])
    episode = lambda: [s for e in h.events for s in e.status if s.name == "sim_world/episode"]  # noqa: E731
    assert h.spin_until(episode)
    # the robot went on through both discs: 2.0 m + 1.6 m of contact at no more than 0.025 m per step
    assert h.sim.outcome == "goal_reached" and h.sim.summary["collision_steps"] >= 144 - 2
    contacts = [(e, s) for e in h.events for s in e.status if s.name == "sim_world/collision"]
    assert len(contacts) == 2
    for (event, status), contact_x_m in zip(contacts, (5.0, 7.7)):
        assert status.level == DiagnosticStatus.ERROR and status.hardware_id == "sim_world"
        values = {kv.key: json.loads(kv.value) for kv in status.values}
        assert set(values) == {"sim_time_s", "pose", "clearance_m"}
        assert values["sim_time_s"] == pytest.approx(event.header.stamp.sec + event.header.stamp.nanosec * 1e-9)
        x_m, y_m, yaw_rad = values["pose"]
        assert x_m == pytest.approx(contact_x_m, abs=0.03) and (y_m, yaw_rad) == (pytest.approx(2.0), 0.0)
        # the first colliding step: the body overlaps by less than one step of travel (0.5 m/s * 0.05 s)
        assert -0.5 * 0.05 - 1e-9 <= values["clearance_m"] < 0.0
        assert h.sim.world.clearance(np.array([x_m, y_m]), values["sim_time_s"], 0.5) == pytest.approx(
            values["clearance_m"])


def test_a_non_finite_cmd_vel_is_ignored(ros_context, executor, scenario_file):
    """NaN (or inf) twists do not move the robot and the world keeps stepping; a valid twist then drives it."""
    h = Harness(ros_context, executor, scenario_file)
    bad = Twist()
    bad.linear.x, bad.angular.z = math.nan, math.inf
    assert h.spin_until(lambda: (h.cmd.publish(bad), h.sim.t_s >= 2.0)[1])
    assert (h.sim.robot.state.x_m, h.sim.robot.state.y_m) == (1.0, 2.0) and h.sim.robot.state.v_mps == 0.0
    assert h.sim.outcome is None
    good = Twist()
    good.linear.x = 0.4
    resumed_s = h.sim.t_s
    assert h.spin_until(lambda: (h.cmd.publish(good), h.sim.t_s >= resumed_s + 1.0)[1])
    assert h.sim.robot.state.v_mps == pytest.approx(0.4) and h.sim.robot.state.x_m > 1.2


def test_joint_commands_without_the_drive_wheels_are_ignored_with_a_warning(ros_context, executor, scenario_file,
                                                                           capfd):
    """A /joint_commands JointState lacking the drive wheel joints is dropped with a warning: the robot stays
    and the world keeps stepping; a full command then drives it."""
    h = Harness(ros_context, executor, scenario_file, drive="joint_commands")
    others = [n for n in JOINT_NAMES if n not in (LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL)]
    partial = JointState(name=others, position=[0.0] * len(others), velocity=[5.0] * len(others))
    assert h.spin_until(lambda: (h.joints.publish(partial), h.sim.t_s >= 1.0)[1])
    assert (h.sim.robot.state.x_m, h.sim.robot.state.y_m) == (1.0, 2.0) and h.sim.robot.state.v_mps == 0.0
    assert "ignoring /joint_commands: JointState lacks the drive wheel joints" in capfd.readouterr().err
    full = JointState(name=list(JOINT_NAMES), position=[0.0] * len(JOINT_NAMES), velocity=[0.0] * len(JOINT_NAMES))
    for name in (LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL):
        full.velocity[JOINT_NAMES.index(name)] = 0.4 / h.sim._tricycle.wheel_radius_m
    resumed_s = h.sim.t_s

    def drive():
        full.header.stamp = stamp(h.sim.t_s)
        h.joints.publish(full)
        return h.sim.t_s >= resumed_s + 1.0

    assert h.spin_until(drive)
    assert h.sim.robot.state.v_mps == pytest.approx(0.4, abs=1e-6) and h.sim.robot.state.x_m > 1.2


def test_lockstep_holds_t0_while_a_managed_start_node_is_not_active(ros_context, executor, scenario_file):
    """A managed planner is in the graph before its configure subscribes it (and steps only once active): the
    world must not leave t = 0 before the node reports the state active on its get_state service."""
    from rclpy.lifecycle import LifecycleNode

    h = Harness(ros_context, executor, scenario_file, lockstep=True, lockstep_start_nodes=["managed_planner"],
                lockstep_timeout_s=30.0)
    managed = LifecycleNode("managed_planner", context=ros_context)
    executor.add_node(managed)
    assert h.spin_until(lambda: len(h.truths) >= 40, wall_s=60.0)  # about 2 s of wall time at t = 0
    assert h.sim.pacer.phase == "start" and {seconds_of(m.header.stamp) for m in h.truths} == {0.0}
    managed.trigger_configure()
    assert h.spin_until(lambda: len(h.truths) >= 80, wall_s=60.0)
    assert h.sim.pacer.phase == "start"  # configured is not active
    managed.trigger_activate()
    assert h.spin_until(lambda: h.sim.t_s > 0.0, wall_s=60.0)
    managed.destroy_node()
