"""The kinematics node in-process: /clock and /cmd_vel in, /joint_commands out (sim time, private context)."""
import math

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseArray, Twist
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from hybrid_leg_kinematics.kinematics_node import KinematicsNode

pytestmark = pytest.mark.ros
WHEEL_RADIUS_M, HALF_TRACK_M, GUIDE_OFFSET_M = 0.08, 0.28, 0.30


class Harness:
    def __init__(self, ros_context, executor):
        self.context = ros_context
        self.node = KinematicsNode(context=ros_context, parameter_overrides=[
            Parameter("use_sim_time", value=True), Parameter("cmd_vel_timeout_s", value=0.5)])
        self.probe = Node("kinematics_probe", context=ros_context)
        self.clock_pub = self.probe.create_publisher(Clock, "/clock", 10)
        self.cmd_pub = self.probe.create_publisher(Twist, "/cmd_vel", 10)
        self.joints, self.poses = [], []
        self.probe.create_subscription(JointState, "/joint_commands", self.joints.append, 10)
        self.probe.create_subscription(PoseArray, "/legs/poses", self.poses.append, 10)
        self.executor = executor
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self.t_s = 0.0

    def advance(self, duration_s, twist=None, dt_s=0.05):
        """Step sim time, sending ``twist`` (v, omega) each tick when given."""
        for _ in range(int(round(duration_s / dt_s))):
            self.t_s += dt_s
            sec = int(self.t_s)
            self.clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=int(round((self.t_s - sec) * 1e9)))))
            if twist is not None:
                msg = Twist()
                msg.linear.x, msg.angular.z = twist
                self.cmd_pub.publish(msg)
            for _ in range(4):
                self.executor.spin_once(timeout_sec=0.005)

    def last(self):
        msg = self.joints[-1]
        return dict(zip(msg.name, msg.position)), dict(zip(msg.name, msg.velocity))


@pytest.fixture()
def harness(ros_context, executor):
    h = Harness(ros_context, executor)
    h.advance(0.3)
    return h


def test_straight_twist_gives_v_over_r_on_both_drive_wheels(harness):
    harness.advance(1.0, twist=(0.4, 0.0))
    positions, velocities = harness.last()
    assert len(harness.joints[-1].name) == 22
    assert velocities["left_drive_wheel"] == pytest.approx(0.4 / WHEEL_RADIUS_M, rel=1e-6)
    assert velocities["right_drive_wheel"] == pytest.approx(0.4 / WHEEL_RADIUS_M, rel=1e-6)
    assert positions["guide_wheel_steering"] == pytest.approx(0.0, abs=1e-12)
    assert 0.0 <= positions["foot_main_cylinder_1"] <= 0.25
    assert len(harness.poses[-1].poses) == 3


def test_in_place_turn_gives_opposite_wheel_speeds_and_left_steering(harness):
    harness.advance(1.0, twist=(0.0, 0.5))
    positions, velocities = harness.last()
    assert velocities["right_drive_wheel"] == pytest.approx(0.5 * HALF_TRACK_M / WHEEL_RADIUS_M, rel=1e-6)
    assert velocities["left_drive_wheel"] == pytest.approx(-velocities["right_drive_wheel"], rel=1e-9)
    assert positions["guide_wheel_steering"] == pytest.approx(math.pi / 2)


def test_right_turn_steers_negative(harness):
    harness.advance(1.0, twist=(0.3, -0.4))
    positions, _ = harness.last()
    assert positions["guide_wheel_steering"] == pytest.approx(math.atan2(-0.4 * GUIDE_OFFSET_M, 0.3), abs=1e-9)


def test_stale_cmd_vel_stops_the_wheels(harness):
    harness.advance(1.0, twist=(0.4, 0.2))
    assert harness.last()[1]["left_drive_wheel"] != 0.0
    harness.advance(1.0)
    _, velocities = harness.last()
    assert velocities["left_drive_wheel"] == 0.0 and velocities["right_drive_wheel"] == 0.0


def test_set_foot_mode_service_switches_the_mode_and_locks_the_wheels(harness):
    client = harness.probe.create_client(SetBool, "/hybrid_leg_kinematics/set_foot_mode")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(SetBool.Request(data=True))
    harness.executor.spin_until_future_complete(future, timeout_sec=5.0)
    assert future.result().success
    assert harness.node.get_parameter("mode").value == "foot"
    harness.advance(3.0, twist=(0.1, 0.0))
    positions, velocities = harness.last()
    assert velocities["left_drive_wheel"] == 0.0
    assert positions["foot_aux_cylinder_1"] == pytest.approx(0.785 - 0.48 - 0.02 - 0.15, abs=1e-9)
