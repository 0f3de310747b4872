"""lidar_sim in-process: /sim/ground_truth in, /scan and its step reports out (length, ranges to a wall, stamps,
frame)."""
import math
import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from iapf_common.lifecycle import start
from iapf_common.parameters import ParameterError
from uwb_lidar_sim.lidar_node import LidarSimNode

pytestmark = pytest.mark.ros

SCENARIO = """
name: lidar_wall
timeout_s: 10.0
robot: {start: [3.0, 12.0, 0.0]}
world:
  bounds: {x_m: [0.0, 15.5], y_m: [0.0, 25.0]}
  static_obstacles:
    - {type: wall, points: [[5.0, 0.0], [5.0, 25.0]]}
  moving_obstacles:
    - {name: cart, radius_m: 0.5, position: [3.0, 17.0], motion: {type: linear, velocity_mps: [0.0, -1.0]}}
  goal: {position: [1.0, 1.0]}
"""


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "lidar_wall.yaml"
    path.write_text(SCENARIO)
    return str(path)


def time_msg(t_s):
    seconds = int(math.floor(t_s))
    return seconds, int(round((t_s - seconds) * 1e9))


def ground_truth(t_s, x_m, y_m, yaw_rad):
    message = Odometry()
    message.header.stamp.sec, message.header.stamp.nanosec = time_msg(t_s)
    message.header.frame_id, message.child_frame_id = "map", "base_link"
    message.pose.pose.position.x, message.pose.pose.position.y = x_m, y_m
    message.pose.pose.orientation.z, message.pose.pose.orientation.w = math.sin(yaw_rad / 2), math.cos(yaw_rad / 2)
    return message


def make_lidar(ros_context, **overrides):
    parameters = [Parameter("use_sim_time", value=True)] + [Parameter(k, value=v) for k, v in overrides.items()]
    return start(LidarSimNode(context=ros_context, parameter_overrides=parameters))


class Sim:
    """Publishes /sim/ground_truth (and /clock) steps as sim_world does, each followed by a wait for the lidar's
    report of the step and the scan it names."""

    def __init__(self, executor, probe, reports, scans):
        self.executor, self.reports, self.scans = executor, reports, scans
        self.clock_pub = probe.create_publisher(Clock, "/clock", 10)
        self.truth_pub = probe.create_publisher(Odometry, "/sim/ground_truth", 10)

    def step(self, truth):
        t_ns = truth.header.stamp.sec * 1_000_000_000 + truth.header.stamp.nanosec
        deadline = time.monotonic() + 20.0
        while not (self.truth_pub.get_subscription_count() and self.reports.matched()):
            assert time.monotonic() < deadline, "the lidar did not subscribe"
            self.executor.spin_once(timeout_sec=0.01)
        self.truth_pub.publish(truth)
        self.reports.wait(t_ns, {"/scan": self.scans})
        self.clock_pub.publish(Clock(clock=truth.header.stamp))


def run_sim(sim, until_s, pose, start_s=1.0, step_s=0.05, min_scans=3):
    t_s = start_s
    while t_s <= until_s and len(sim.scans) < min_scans:
        sim.step(ground_truth(t_s, *pose))
        t_s = round(t_s + step_s, 9)


def test_scan_sees_the_wall_with_sim_stamps_and_metadata(ros_context, executor, scenario_file, sensor_reports):
    lidar = make_lidar(ros_context, scenario=scenario_file, range_noise_fraction=0.01, seed=3)
    probe = Node("lidar_probe", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    run_sim(Sim(executor, probe, sensor_reports, scans), until_s=20.0, pose=(3.0, 12.0, 0.0))
    assert len(scans) >= 3
    scan = scans[-1]
    assert scan.header.frame_id == "laser"
    assert len(scan.ranges) == 360
    assert scan.angle_min == pytest.approx(-math.pi)
    assert scan.angle_increment == pytest.approx(math.radians(1.0))
    assert scan.angle_max == pytest.approx(scan.angle_min + 359 * scan.angle_increment)
    assert scan.scan_time == pytest.approx(1.0 / 6.0)
    assert (scan.range_min, scan.range_max) == (pytest.approx(0.15), pytest.approx(5.0))
    ranges = np.array(scan.ranges)
    forward = int(round((0.0 - scan.angle_min) / scan.angle_increment))
    assert ranges[forward] == pytest.approx(2.0, abs=0.08)
    at_40_deg = forward + 40
    assert ranges[at_40_deg] == pytest.approx(2.0 / math.cos(math.radians(40.0)), abs=0.1)
    assert ranges[forward + 180 - 360] == math.inf  # backwards: nothing within 5 m
    stamps_s = np.array([s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in scans])
    # Stamps are the sim steps (0.05 s grid) at or after each instant k / 6 s.
    np.testing.assert_allclose(stamps_s / 0.05, np.round(stamps_s / 0.05), atol=1e-6)
    assert np.all(np.abs(np.diff(stamps_s) - 1.0 / 6.0) <= 0.05 + 1e-9)
    assert np.all(stamps_s >= 1.0) and np.all(stamps_s <= 20.0)


def test_moving_obstacle_and_moving_robot_are_scanned_at_the_stamp_time(ros_context, executor, scenario_file,
                                                                        sensor_reports):
    """The cart's near side is at y = 16.5 - t; the robot, at x = 3 m with ground truth stamped on the 0.05 s
    grid, drives +y at 0.4 m/s, so the range at +90 degrees is 16.5 - t - (12 + 0.4 (t - 1)): each scan is
    taken at its step's true pose and world."""
    lidar = make_lidar(ros_context, scenario=scenario_file, range_noise_fraction=0.0)
    probe = Node("lidar_probe_moving", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    sim = Sim(executor, probe, sensor_reports, scans)
    for step in range(40):
        t_s = round(1.0 + 0.05 * step, 9)
        truth = ground_truth(t_s, 3.0, 12.0 + 0.4 * (t_s - 1.0), math.pi / 2)
        truth.twist.twist.linear.x = 0.4  # body frame: forward = +y here
        sim.step(truth)
    assert len(scans) >= 5
    for scan in scans:
        t_s = scan.header.stamp.sec + 1e-9 * scan.header.stamp.nanosec
        beam = int(round((0.0 - scan.angle_min) / scan.angle_increment))  # robot faces +y: laser 0 deg is +y
        assert scan.ranges[beam] == pytest.approx(16.5 - t_s - (12.0 + 0.4 * (t_s - 1.0)), abs=1e-3)


def test_no_scan_and_no_report_without_ground_truth(ros_context, executor, scenario_file, sensor_reports):
    """The clock alone does not make the lidar sample: it samples on sim_world's ground truth."""
    lidar = make_lidar(ros_context, scenario=scenario_file)
    probe = Node("lidar_probe_quiet", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    sim = Sim(executor, probe, sensor_reports, scans)
    for step in range(30):
        sim.clock_pub.publish(Clock(clock=ground_truth(1.0 + 0.1 * step, 0.0, 0.0, 0.0).header.stamp))
    sim.step(ground_truth(5.0, 3.0, 12.0, 0.0))  # a ground truth after the clock ticks: one scan, reported
    assert [s.header.stamp.sec for s in scans] == [5] and sorted(sensor_reports.published) == [5_000_000_000]


def test_bad_parameters_refuse_construction(ros_context, scenario_file):
    with pytest.raises(ParameterError, match="range_min_m .* must be smaller than range_max_m"):
        make_lidar(ros_context, scenario=scenario_file, range_min_m=6.0, range_max_m=5.0)
    with pytest.raises(ParameterError, match="scenario: .*no_such_world"):
        make_lidar(ros_context, scenario="no_such_world")


def test_parameters_are_fixed_after_start(ros_context, scenario_file):
    lidar = make_lidar(ros_context, scenario=scenario_file)
    result = lidar.set_parameters([Parameter("rate_hz", value=1.0)])[0]
    assert not result.successful
    assert lidar.get_parameter("rate_hz").value == 6.0
    assert "REP-117" in lidar.describe_parameter("range_max_m").description
    lidar.destroy_node()


@pytest.mark.parametrize("bad_field", ["pose", "twist"])
def test_a_non_finite_ground_truth_gives_no_scan_then_scanning_resumes_on_a_valid_one(ros_context, executor,
                                                                                      scenario_file, bad_field,
                                                                                      sensor_reports):
    """Ground truth with NaN in its pose (or its twist): no scan but the step is reported, no crash; the first
    valid ground truth brings the scans back, with the wall 2 m ahead."""
    lidar = make_lidar(ros_context, scenario=scenario_file, range_noise_fraction=0.0)
    probe = Node("lidar_probe_nan", context=ros_context)
    scans = []
    probe.create_subscription(LaserScan, "/scan", scans.append, 10)
    executor.add_node(lidar)
    executor.add_node(probe)
    sim = Sim(executor, probe, sensor_reports, scans)
    valid_from_s = 2.0
    for step in range(40):  # 1 s .. 2.95 s of sim time: 1 s of bad ground truth (6 lidar ticks), then 1 s valid
        t_s = round(1.0 + 0.05 * step, 9)
        truth = ground_truth(t_s, 3.0, 12.0, 0.0)
        if t_s < valid_from_s:
            if bad_field == "pose":
                truth.pose.pose.position.x = math.nan
            else:
                truth.twist.twist.linear.x = math.nan
        sim.step(truth)
    stamps_s = [s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in scans]
    assert len(sensor_reports.published) == 40
    assert len(scans) >= 5, stamps_s  # 6 due instants in the valid second
    assert min(stamps_s) >= valid_from_s - 1e-9, stamps_s
    forward = int(round((0.0 - scans[-1].angle_min) / scans[-1].angle_increment))
    assert all(s.ranges[forward] == pytest.approx(2.0, abs=1e-3) for s in scans)
