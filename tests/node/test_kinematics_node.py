"""The kinematics node in-process: /clock, /cmd_vel and parameter changes in, /joint_commands out (sim time,
private context)."""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseArray, Twist
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from iapf_common.lifecycle import start
from hybrid_leg_kinematics.configuration import load_robot_geometry
from hybrid_leg_kinematics.joint_names import AUX_CYLINDERS, MAIN_CYLINDERS
from hybrid_leg_kinematics.kinematics_node import KinematicsNode
from hybrid_leg_kinematics.parallel_leg_ik import ParallelLegIk

pytestmark = pytest.mark.ros
WHEEL_RADIUS_M, HALF_TRACK_M, GUIDE_OFFSET_M = 0.08, 0.28, 0.30
LEGS = ("foot", "wheel")
MAIN_MIN_M, MAIN_STROKE_M, AUX_STROKE_M, HOME_DEPTH_M = 0.40, 0.25, 0.15, 0.48


class Harness:
    def __init__(self, ros_context, executor):
        self.context = ros_context
        self.node = start(KinematicsNode(context=ros_context, parameter_overrides=[
            Parameter("use_sim_time", value=True), Parameter("cmd_vel_timeout_s", value=0.5)]))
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


def set_parameter_remotely(harness, name, value):
    """``ros2 param set``: the node's ~/set_parameters service, called from the probe node."""
    client = harness.probe.create_client(SetParameters, "/hybrid_leg_kinematics/set_parameters")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()]))
    harness.executor.spin_until_future_complete(future, timeout_sec=5.0)
    return future.result().results[0]


def test_body_height_parameter_moves_the_wheel_legs_auxiliary_cylinders_and_refuses_an_unreachable_height(harness):
    result = set_parameter_remotely(harness, "body_height_m", 0.75)
    assert result.successful, result.reason
    harness.advance(2.5, twist=(0.2, 0.0))  # the 2 s ramp, then settled; driving on meanwhile
    positions, velocities = harness.last()
    wheel_aux = [positions[name] + 0.15 for name in AUX_CYLINDERS["wheel"]]
    # contacts 0.75 m below the hip: arch depth 0.48 m + aux length + wheel radius (0.08 drive, 0.05 guide)
    assert wheel_aux == pytest.approx([0.75 - 0.48 - 0.08, 0.75 - 0.48 - 0.08, 0.75 - 0.48 - 0.05], abs=1e-12)
    assert [positions[name] for name in AUX_CYLINDERS["foot"]] == pytest.approx([0.0] * 3, abs=1e-15)  # feet up
    assert velocities["left_drive_wheel"] == pytest.approx(0.2 / WHEEL_RADIUS_M, rel=1e-9)
    for height in (0.70, 0.82):
        refused = set_parameter_remotely(harness, "body_height_m", height)
        assert not refused.successful
        assert f"body_height_m {height}" in refused.reason and "auxiliary lengths" in refused.reason
        assert "the auxiliary stroke holds 0.71..0.8 m" in refused.reason
    assert harness.node.get_parameter("body_height_m").value == 0.75
    harness.advance(1.0, twist=(0.2, 0.0))
    assert [harness.last()[0][name] + 0.15 for name in AUX_CYLINDERS["wheel"]] == pytest.approx(wheel_aux, abs=1e-15)


def test_set_foot_mode_service_locks_the_wheels_and_the_legs_step_in_alternate_support(harness):
    client = harness.probe.create_client(SetBool, "/hybrid_leg_kinematics/set_foot_mode")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(SetBool.Request(data=True))
    harness.executor.spin_until_future_complete(future, timeout_sec=5.0)
    assert future.result().success
    assert harness.node.get_parameter("mode").value == "foot"
    harness.advance(3.0, twist=(0.1, 0.0))  # 2 s lowering the feet, then the gait starts
    positions, velocities = harness.last()
    assert velocities["left_drive_wheel"] == 0.0
    assert positions["foot_aux_cylinder_1"] == pytest.approx(0.785 - 0.48 - 0.02 - 0.15, abs=1e-9)
    first = len(harness.joints)
    harness.advance(6.0, twist=(0.1, 0.0))  # three gait cycles of 2 s
    gait = [dict(zip(msg.name, msg.position)) for msg in harness.joints[first:]]
    assert len(gait) >= 100
    main = np.array([[p[name] for leg in LEGS for name in MAIN_CYLINDERS[leg]] for p in gait])
    assert np.ptp(main, axis=0).min() > 0.005   # every main cylinder moves
    everything = [dict(zip(msg.name, msg.position)) for msg in harness.joints]
    for p in everything:  # extensions within the stroke, all the time
        assert all(-1e-12 <= p[name] <= MAIN_STROKE_M + 1e-12 for leg in LEGS for name in MAIN_CYLINDERS[leg])
        assert all(-1e-12 <= p[name] <= AUX_STROKE_M + 1e-12 for leg in LEGS for name in AUX_CYLINDERS[leg])
        assert p["left_drive_wheel"] == everything[first]["left_drive_wheel"]  # wheels locked
    # Arch frames from the commanded main lengths (FK): the swing leg lifts, the support leg stays on the
    # ground (no lift) and moves back under the advancing hip.
    fk = ParallelLegIk(load_robot_geometry())
    lifts, back = [], []
    for p in gait:
        solved = fk.forward({leg: np.array([p[name] for name in MAIN_CYLINDERS[leg]]) + MAIN_MIN_M for leg in LEGS})
        assert all(result.converged for result in solved.values())
        lifts.append([solved[leg].pose[2, 3] + HOME_DEPTH_M for leg in LEGS])
        back.append([solved[leg].pose[0, 3] for leg in LEGS])
    lifts, back = np.array(lifts), np.array(back)
    assert lifts.max() == pytest.approx(0.04, abs=1e-3) and lifts.min() > -1e-9
    phases = []  # (swing leg, sample indices) of each run with one leg lifted
    for k, row in enumerate(lifts):
        lifted = [i for i in range(2) if row[i] > 0.01]
        if not lifted:
            continue
        assert len(lifted) == 1 and abs(row[1 - lifted[0]]) < 1e-9, row  # the other leg supports
        if phases and phases[-1][0] == lifted[0] and phases[-1][1][-1] == k - 1:
            phases[-1][1].append(k)
        else:
            phases.append((lifted[0], [k]))
    swings = [LEGS[leg] for leg, _ in phases]
    assert len(swings) >= 5 and all(a != b for a, b in zip(swings, swings[1:])), swings
    for leg, samples in phases[1:-1]:  # complete, steady halves: support leg moves back 0.1 m per half
        support_x = back[samples, 1 - leg]
        assert np.all(np.diff(support_x) < 1e-9) and support_x[0] - support_x[-1] > 0.05


class RecordingLogger:
    def __init__(self):
        self.warnings = []

    def warning(self, message, **_):
        self.warnings.append(message)

    def __getattr__(self, name):
        return lambda *args, **kwargs: None


def test_a_held_speed_limit_is_logged_once_not_at_every_command(harness, monkeypatch):
    logger = RecordingLogger()
    monkeypatch.setattr(harness.node, "get_logger", lambda: logger)
    for k in range(20):  # above the 0.8 m/s wheel limit, by another factor each command
        harness.advance(0.05, twist=(1.0 + 0.01 * k, 0.0))
    harness.advance(0.5, twist=(0.2, 0.0))
    harness.advance(0.05, twist=(1.2, 0.0))
    assert len(logger.warnings) == 2 and all("wheel speed limit: command scaled by" in w for w in logger.warnings)
