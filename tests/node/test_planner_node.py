"""iapf_planner in-process: sensor topics in, /cmd_vel and debug topics out; bad input and stale data."""
import json
import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseStamped, PoseWithCovarianceStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import MarkerArray

from iapf_common.lifecycle import start
from iapf_common.node_parameters import FIXED_AT_START_UP
from iapf_common.parameters import ParameterError
from iapf_common.planner_status import FaultCode, GoalFailure, PlannerMode, PlannerStatusFields
from iapf_planner.params import PLANNER_PARAMETERS
from iapf_planner.planner_node import PlannerNode
from sim_world.sim_world_node import stamp

pytestmark = pytest.mark.ros


class World:
    """Publishes what the sensors would for a robot at (0, 0) facing +x, goal (5, 0); records the outputs.

    The planner runs the 'paper' profile (constant V_rob = 0.2 m/s, no stopping bound or evasion) unless the
    overrides name another, so the tests read the node's plumbing from one fixed speed."""

    def __init__(self, ros_context, executor, cli_args=None, **planner_overrides):
        overrides = [Parameter("use_sim_time", value=True)] + [
            Parameter(k, value=v) for k, v in {"profile": "paper", **planner_overrides}.items()]
        self.planner = start(PlannerNode(context=ros_context, parameter_overrides=overrides, cli_args=cli_args))
        self.probe = Node("planner_probe", context=ros_context)
        self.executor = executor
        executor.add_node(self.planner)
        executor.add_node(self.probe)
        self.clock = self.probe.create_publisher(Clock, "/clock", 10)
        self.odom = self.probe.create_publisher(Odometry, "/odom", 10)
        self.tag0 = self.probe.create_publisher(PoseWithCovarianceStamped, "/uwb/tag0/pose", 10)
        self.goal = self.probe.create_publisher(PoseStamped, "/goal_pose", 10)
        self.scan = self.probe.create_publisher(LaserScan, "/scan", qos_profile_sensor_data)
        self.twists, self.statuses, self.targets, self.markers = [], [], [], []
        self.probe.create_subscription(Twist, "/cmd_vel", self.twists.append, 10)
        self.probe.create_subscription(DiagnosticArray, "/iapf/status", self.statuses.append, 10)
        self.probe.create_subscription(PointStamped, "/iapf/virtual_goal", self.targets.append, 10)
        self.probe.create_subscription(MarkerArray, "/iapf/markers", self.markers.append, 10)
        self.t_s = 0.0

    def spin_until(self, condition, timeout_s=20.0):
        """Spin until ``condition()`` holds (a busy machine only makes it take longer)."""
        deadline = time.monotonic() + timeout_s
        while not condition():
            assert time.monotonic() < deadline, "condition not met in time"
            self.executor.spin_once(timeout_sec=0.01)

    def status_stamped(self, t_s, since=0):
        return any(status.header.stamp == stamp(t_s) for status in self.statuses[since:])

    def publish_scan(self, ranges, angle_min=0.0, angle_increment=math.radians(1.0)):
        scan = LaserScan(angle_min=angle_min, angle_max=math.radians(359.0), angle_increment=angle_increment,
                         range_min=0.15, range_max=5.0, ranges=[float(r) for r in ranges])
        scan.header.stamp, scan.header.frame_id = stamp(self.t_s), "laser"
        self.scan.publish(scan)

    def queued(self, kinds):
        """The planner has queued an input of every kind in ``kinds`` stamped at the current time."""
        t_ns = stamp(self.t_s).sec * 1_000_000_000 + stamp(self.t_s).nanosec
        return all(t_ns in self.planner._inputs.pending_ns(kind) for kind in kinds)

    def tick(self, ranges=None, dt_s=0.1, odom=True, fix=True, fix_x=0.0, covariance=0.01, goal_x=5.0,
             **scan_fields):
        """Advance sim time by dt_s as sim_world does: odometry, the UWB fix, the goal and (unless None) a scan
        stamped at the new time first, the /clock tick last; wait for the planner's step at it."""
        self.t_s += dt_s
        if odom:
            message = Odometry()
            message.header.stamp, message.header.frame_id = stamp(self.t_s), "odom"
            message.pose.pose.orientation.w = 1.0
            self.odom.publish(message)
        if fix:
            message = PoseWithCovarianceStamped()
            message.header.stamp, message.header.frame_id = stamp(self.t_s), "map"
            message.pose.pose.position.x = fix_x
            message.pose.covariance[0] = message.pose.covariance[7] = covariance
            self.tag0.publish(message)
        goal = PoseStamped()
        goal.header.stamp, goal.header.frame_id = stamp(self.t_s), "map"
        goal.pose.position.x = goal_x
        self.goal.publish(goal)
        if ranges is not None:
            self.publish_scan(ranges, **scan_fields)
        kinds = ["goal"] + ["odom"] * odom + ["tag0"] * fix + ["scan"] * (ranges is not None)
        self.spin_until(lambda: self.queued(kinds))
        self.publish_clock()

    def publish_clock(self):
        """The /clock tick of the current time; waits for the planner's step at it (every tick of these tests
        is a control instant or follows a scan)."""
        before = len(self.statuses)
        self.clock.publish(Clock(clock=stamp(self.t_s)))
        self.spin_until(lambda: self.status_stamped(self.t_s, before))
        if self.planner.cmd_pub.topic_name == "/cmd_vel":  # every twist before its status (tests pair them)
            self.spin_until(lambda: len(self.twists) == len(self.statuses))

    def last_status(self, key):
        return {kv.key: kv.value for kv in self.statuses[-1].status[0].values}[key]

    def last_fields(self) -> PlannerStatusFields:
        """The typed fields (mode, fault codes, failure) of the latest status."""
        return status_fields(self.statuses[-1])


def status_fields(status: DiagnosticArray) -> PlannerStatusFields:
    return PlannerStatusFields.from_key_values({kv.key: kv.value for kv in status.status[0].values})


FREE = np.full(360, np.inf)


def test_fresh_sensors_drive_the_robot_toward_the_goal(ros_context, executor):
    world = World(ros_context, executor)
    for _ in range(15):
        world.tick(FREE)
    assert world.twists[-1].linear.x == pytest.approx(0.2, abs=1e-6)
    assert abs(world.twists[-1].angular.z) < 1e-6
    assert world.last_fields() == PlannerStatusFields(PlannerMode.GOAL) and world.last_status("faults") == ""
    assert float(world.last_status("distance_to_goal_m")) == pytest.approx(5.0, abs=0.05)
    assert world.targets[-1].point.x == pytest.approx(5.0)
    forces = [m for m in world.markers[-1].markers if m.ns == "forces"]
    assert [m.id for m in forces] == [0, 1, 2]


@pytest.mark.parametrize("overrides, optional_topics", [
    ({}, set()), ({"guidance.enabled": True, "guidance.use_map": True}, {"/map"})])
def test_the_planner_never_listens_to_ground_truth_or_any_sim_topic(ros_context, executor, overrides,
                                                                   optional_topics):
    world = World(ros_context, executor, **overrides)
    topics = {s.topic_name for s in world.planner.subscriptions}
    assert not any(topic.startswith("/sim/") for topic in topics)
    assert topics - {"/clock", "/parameter_events"} == {
        "/scan", "/odom", "/uwb/tag0/pose", "/uwb/tag1/pose", "/goal_pose"} | optional_topics


def test_stops_at_the_goal_and_reports_it(ros_context, executor):
    world = World(ros_context, executor)
    for _ in range(15):
        world.tick(FREE)
    assert world.twists[-1].linear.x == pytest.approx(0.2, abs=1e-6)
    # the goal comes to the robot's odometry and Tag0 pose (0, 0), 0.05 m off: inside goal_tolerance_m (0.1 m)
    for _ in range(5):
        world.tick(FREE, goal_x=0.05)
    assert world.last_fields() == PlannerStatusFields(PlannerMode.REACHED) and world.last_status("status") == "ok"
    assert world.statuses[-1].status[0].level == DiagnosticStatus.OK
    assert float(world.last_status("distance_to_goal_m")) == pytest.approx(0.05, abs=0.01)
    # the stop ramps at max_linear_accel_mps2 (1.0): 0.2 m/s to 0 within 0.2 s, then every twist is zero
    assert all(t.linear.x == 0.0 and t.angular.z == 0.0 for t in world.twists[-4:])


def test_each_scan_is_stepped_at_its_own_tick_and_its_stamp_reported_in_the_status(ros_context, executor):
    """The latency probe's pairing (benchmarks/bench_graph.py): a status whose scan_stamp_s is a scan's stamp
    follows that scan; a scan ahead of the clock waits for the next tick, one stamped at the last tick (it came
    late) is stepped at once; a rejected scan leaves the last accepted stamp."""
    world = World(ros_context, executor)
    for _ in range(10):
        world.tick(FREE)
    assert float(world.last_status("scan_stamp_s")) == pytest.approx(world.t_s, abs=1e-9)
    steps = len(world.statuses)
    world.t_s += 0.05  # between two control instants: only the scan's own step can report it
    world.publish_scan(FREE)
    world.spin_until(lambda: world.queued(["scan"]))
    assert len(world.statuses) == steps  # the clock has not reached the scan yet
    world.publish_clock()
    assert world.last_status("scan_stamp_s") == f"{world.t_s:.9f}" and len(world.statuses) == steps + 1
    world.publish_scan(FREE)  # a second scan stamped at the last tick: late, stepped at once
    world.spin_until(lambda: len(world.statuses) == steps + 2)
    assert world.statuses[-1].header.stamp == stamp(world.t_s)
    accepted_s = world.t_s
    world.tick(np.full(360, np.nan))
    assert world.last_status("scan_stamp_s") == f"{accepted_s:.9f}"


def test_the_status_reports_the_stamp_of_every_input_the_step_used(ros_context, executor):
    """sim_world's lockstep compares these with what was published (a reading that came too late is a miss)."""
    world = World(ros_context, executor)
    for _ in range(5):
        world.tick(FREE)
    world.tick(None, fix=False)
    stamps = json.loads(world.last_status("input_stamps"))
    before = world.t_s - 0.1
    assert stamps == {"/scan": pytest.approx(before), "/uwb/tag0/pose": pytest.approx(before),
                      "/uwb/tag1/pose": None, "/odom": pytest.approx(world.t_s),
                      "/goal_pose": pytest.approx(world.t_s)}


def test_cmd_vel_can_be_remapped(ros_context, executor):
    world = World(ros_context, executor, cli_args=["--ros-args", "-r", "/cmd_vel:=/cmd_vel_raw"])
    remapped = []
    world.probe.create_subscription(Twist, "/cmd_vel_raw", remapped.append, 10)
    for _ in range(15):
        world.tick(FREE)
    assert world.planner.cmd_pub.topic_name == "/cmd_vel_raw"
    world.spin_until(lambda: len(remapped) >= 15)
    assert len(remapped) >= 15 and remapped[-1].linear.x == pytest.approx(0.2, abs=1e-6)
    assert world.twists == [] and world.last_status("mode") == "goal"


def test_scans_with_only_no_return_beams_keep_the_robot_going(ros_context, executor):
    world = World(ros_context, executor)
    for _ in range(15):
        world.tick(np.where(np.arange(360) % 2, np.inf, np.nan))  # half invalid: within scan_max_invalid_ratio
    assert world.twists[-1].linear.x > 0.1
    assert world.last_fields().fault_codes == () and world.last_status("collision_monitor") == "clear"


@pytest.mark.parametrize("scan, reason", [
    (dict(ranges=np.full(360, np.nan)), "NaN"),
    (dict(ranges=np.array([])), "non-empty"),
    (dict(ranges=np.full(7, 3.0)), "disagree"),
    (dict(ranges=FREE, angle_increment=-math.radians(1.0)), "disagree"),
    (dict(ranges=FREE, angle_min=math.nan), "finite"),
])
def test_malformed_scans_stop_the_robot_at_once_and_are_reported(ros_context, executor, scan, reason):
    world = World(ros_context, executor)
    for _ in range(15):
        world.tick(FREE)
    assert world.twists[-1].linear.x > 0.1
    for _ in range(3):
        world.tick(**scan)
    assert world.twists[-1].linear.x == 0.0 and world.twists[-1].angular.z == 0.0
    assert world.last_fields() == PlannerStatusFields(PlannerMode.HOLD, (FaultCode.SCAN_REJECTED,))
    assert reason in world.last_status("last_rejection") and world.last_status("rejected_inputs") == "scan 3"
    for _ in range(3):
        world.tick(FREE)
    assert world.twists[-1].linear.x > 0.0 and world.last_fields().fault_codes == ()


def test_too_close_returns_trigger_the_stop_zone_but_the_robot_may_turn(ros_context, executor):
    world = World(ros_context, executor)
    for _ in range(10):
        world.tick(FREE)
    ranges = np.where(np.arange(360) % 2, np.inf, -np.inf)  # REP-117 -inf: something closer than range_min
    for _ in range(3):
        world.tick(ranges)
    assert world.last_status("collision_monitor") == "stop" and world.twists[-1].linear.x == 0.0
    assert world.statuses[-1].status[0].level == DiagnosticStatus.WARN


def test_an_obstacle_ahead_turns_the_robot_away(ros_context, executor):
    world = World(ros_context, executor)
    ranges = FREE.copy()
    ranges[[358, 359, 0, 1, 2]] = 1.5  # a post 1.5 m ahead
    ranges[[3, 4]] = 1.52
    for _ in range(10):
        world.tick(ranges)
    force_rep = [m for m in world.markers[-1].markers if m.ns == "forces" and m.id == 1][0]
    assert force_rep.points[1].x < force_rep.points[0].x  # repulsion points back, away from the post


def seconds_of(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def first_zero_after(world, t_s):
    """Sim time of the first published zero twist after ``t_s`` (from the status stamps that follow each twist)."""
    for twist, status in zip(world.twists, world.statuses):
        stamp_s = seconds_of(status.header.stamp)
        if stamp_s > t_s and twist.linear.x == 0.0 and twist.angular.z == 0.0:
            return stamp_s
    return math.inf


@pytest.mark.parametrize("stale, kwargs, timeout_s", [
    ("scan", dict(ranges=None), 0.5), ("pose", dict(ranges=FREE, fix=False), 0.5),
    ("odom", dict(ranges=FREE, odom=False), 0.3)])
def test_a_stale_input_zeroes_the_twist_within_one_control_period(ros_context, executor, stale, kwargs,
                                                                   timeout_s):
    world = World(ros_context, executor, scan_timeout_s=0.5, pose_timeout_s=0.5, odom_timeout_s=0.3,
                  max_linear_accel_mps2=0.1)
    for _ in range(30):
        world.tick(FREE)
    assert world.twists[-1].linear.x == pytest.approx(0.2)
    last_fresh_s = world.t_s
    before = len(world.twists)
    for _ in range(10):
        world.tick(**kwargs)
    delay_s = first_zero_after(world, last_fresh_s) - last_fresh_s
    assert timeout_s - 1e-6 < delay_s <= timeout_s + 0.1 + 1e-6
    # the zero is immediate: every twist before it still had full speed (an acceleration ramp would not)
    assert all(t.linear.x == pytest.approx(0.2) for t in world.twists[before:] if t.linear.x != 0.0)
    assert world.last_fields() == PlannerStatusFields(PlannerMode.HOLD, (FaultCode(f"{stale}_stale"),))
    for _ in range(5):
        world.tick(FREE)
    assert world.twists[-1].linear.x > 0.0 and world.last_fields().fault_codes == ()


def test_a_clock_jumping_back_clears_the_history_and_resumes_on_fresh_data(ros_context, executor):
    world = World(ros_context, executor)
    for _ in range(30):
        world.tick(FREE)
    assert world.twists[-1].linear.x > 0.1
    world.t_s = 0.5
    world.tick(FREE)
    assert world.twists[-1].linear.x == 0.0 and world.planner.pipeline.clock_jumps == 1
    assert world.last_status("clock_jumps") == "1"
    for _ in range(10):
        world.tick(FREE)
    assert world.twists[-1].linear.x > 0.1 and world.last_fields().fault_codes == ()


def test_a_clock_jumping_forward_holds_on_stale_inputs_and_resumes_on_fresh_data(ros_context, executor):
    world = World(ros_context, executor)
    for _ in range(30):
        world.tick(FREE)
    assert world.twists[-1].linear.x == pytest.approx(0.2, abs=1e-6)
    last_fresh_s, before = world.t_s, len(world.statuses)
    world.tick(dt_s=5.0, ranges=None, odom=False, fix=False)  # only /clock (and the goal) jump 5 s ahead
    world.tick(ranges=None, odom=False, fix=False)
    after_jump = [(twist, status) for twist, status in zip(world.twists[before:], world.statuses[before:])
                  if seconds_of(status.header.stamp) > last_fresh_s + 4.0]
    assert after_jump
    for twist, status in after_jump:  # the first step after the jump already holds
        assert twist.linear.x == 0.0 and twist.angular.z == 0.0
        assert status_fields(status) == PlannerStatusFields(PlannerMode.HOLD, (
            FaultCode.SCAN_STALE, FaultCode.POSE_STALE, FaultCode.ODOM_STALE))
    assert world.last_status("clock_jumps") == "0"
    assert world.statuses[-1].status[0].level == DiagnosticStatus.WARN
    for _ in range(5):
        world.tick(FREE)
    assert world.last_fields() == PlannerStatusFields(PlannerMode.GOAL)
    assert world.twists[-1].linear.x == pytest.approx(0.2, abs=1e-6)


@pytest.mark.parametrize("kwargs, source", [
    (dict(fix_x=math.nan), "tag0"), (dict(covariance=math.nan), "tag0"), (dict(covariance=0.0), "tag0"),
    (dict(goal_x=math.inf), "goal")])
def test_nan_poses_covariances_and_goals_are_dropped_and_reported(ros_context, executor, kwargs, source):
    world = World(ros_context, executor)
    for _ in range(10):
        world.tick(FREE)
    for _ in range(3):
        world.tick(FREE, **kwargs)
    assert world.last_status("rejected_inputs") == f"{source} 3"
    assert world.last_status("last_rejection").startswith(source)
    assert world.twists[-1].linear.x > 0.1  # fresh enough: keeps going on the last good data
    assert float(world.last_status("distance_to_goal_m")) == pytest.approx(5.0, abs=0.05)
    for _ in range(5):
        world.tick(FREE, **kwargs)
    if source == "tag0":
        assert FaultCode.POSE_STALE in world.last_fields().fault_codes and world.twists[-1].linear.x == 0.0


def test_a_goal_inside_an_obstacle_is_reported_failed_and_the_robot_stops(ros_context, executor):
    world = World(ros_context, executor)
    ranges = FREE.copy()
    ranges[[358, 359, 0, 1, 2]] = 2.1  # a wall 2.1 m ahead, goal 2.0 m ahead
    for _ in range(5):
        world.tick(ranges, goal_x=2.0)
    assert world.last_fields() == PlannerStatusFields(PlannerMode.FAILED, failure=GoalFailure.GOAL_BLOCKED)
    assert world.last_status("status").startswith("failed: ")  # and the words for people
    assert world.statuses[-1].status[0].level == DiagnosticStatus.ERROR
    assert world.twists[-1].linear.x == 0.0 and world.twists[-1].angular.z == 0.0


def test_invalid_parameters_refuse_to_start(ros_context):
    with pytest.raises(ParameterError, match="S_m"):
        start(PlannerNode(context=ros_context, parameter_overrides=[Parameter("S_m", value=3.0),
                                                                    Parameter("rho0_m", value=2.0)]))


def test_descriptors_carry_the_declared_ranges_and_live_flags(ros_context, executor):
    world = World(ros_context, executor)
    for spec in PLANNER_PARAMETERS:
        described = world.planner.describe_parameter(spec.name)
        assert described.read_only is not spec.live, spec.name
        if spec.min_value is None or spec.kind not in (int, float):
            assert not described.floating_point_range and not described.integer_range, spec.name
            continue
        ranges = described.floating_point_range if spec.kind is float else described.integer_range
        assert len(ranges) == 1, spec.name
        assert (ranges[0].from_value, ranges[0].to_value, ranges[0].step) == (spec.min_value, spec.max_value, 0)
    assert len(world.planner.describe_parameter("zone_min_points").integer_range) == 1


def test_a_live_change_is_applied_in_place_keeping_pose_and_tracking(ros_context, executor):
    world = World(ros_context, executor)
    for _ in range(15):
        world.tick(FREE)
    pipeline = world.planner.pipeline
    pose, tracker, planner = pipeline.pose, pipeline.tracker, pipeline.planner
    estimate_xy = pose.estimate().xy.copy()
    result = world.planner.set_parameters([Parameter("robot_speed_mps", value=0.1)])[0]
    assert result.successful
    assert world.planner.pipeline is pipeline and pipeline.params.robot_speed_mps == 0.1
    assert pipeline.pose is pose and pipeline.tracker is tracker and pipeline.planner is planner
    np.testing.assert_array_equal(pose.estimate().xy, estimate_xy)
    world.tick(FREE)  # a rebuilt pipeline would hold here: no pose, scan or odometry yet
    assert world.last_status("faults") == "" and world.last_status("mode") == "goal"
    assert 0.1 <= world.twists[-1].linear.x < 0.2  # braking from 0.2 m/s within the deceleration limit
    for _ in range(10):
        world.tick(FREE)
    assert world.twists[-1].linear.x == pytest.approx(0.1, abs=1e-6)


def test_a_parameter_that_cannot_change_live_is_refused_with_the_reason(ros_context, executor):
    world = World(ros_context, executor)
    for name, value in (("algorithm", "apf"), ("guidance.grid_resolution_m", 0.2), ("control_period_s", 0.2)):
        refused = world.planner.set_parameters([Parameter(name, value=value)])[0]
        assert not refused.successful and "read-only" in refused.reason and name in refused.reason
        assert FIXED_AT_START_UP == world.planner.describe_parameter(name).additional_constraints
    assert world.planner.get_parameter("algorithm").value == "iapf"
    assert world.planner.pipeline.params.algorithm == "iapf"


def test_an_out_of_range_or_rule_breaking_change_is_refused(ros_context, executor):
    world = World(ros_context, executor)
    out_of_range = world.planner.set_parameters([Parameter("robot_speed_mps", value=50.0)])[0]
    assert not out_of_range.successful and "robot_speed_mps out of range" in out_of_range.reason
    wrong_type = world.planner.set_parameters([Parameter("zone_min_points", value=2.5)])[0]
    assert not wrong_type.successful
    breaks_rule = world.planner.set_parameters([Parameter("R0_m", value=1.0)])[0]
    assert not breaks_rule.successful and "R0_m (1.0) must be greater than rho0_m" in breaks_rule.reason
    assert world.planner.pipeline.params.robot_speed_mps == 0.2 and world.planner.pipeline.params.R0_m == 2.5
