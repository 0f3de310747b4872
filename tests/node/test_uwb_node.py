"""uwb_sim in-process: Tag0 from /sim/ground_truth, Tag1 on the scenario's pedestrian; ranges and poses out."""
import math
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Range

from iapf_common.lifecycle import start
from iapf_common.parameters import ParameterError
from uwb_lidar_sim.uwb_node import UwbSimNode

pytestmark = pytest.mark.ros

ROBOT_XY = (10.0, 5.0)
SCENARIO = """
name: uwb_open
timeout_s: 10.0
robot: {start: [10.0, 5.0, 0.0]}
world:
  bounds: {x_m: [0.0, 15.5], y_m: [0.0, 25.0], walls: true}
  moving_obstacles:
    - {name: cart, radius_m: 0.4, position: [12.0, 20.0]}
    - name: pedestrian
      radius_m: 0.3
      position: [1.5, 12.0]
      motion: {type: back_and_forth, to: [11.0, 12.0], speed_mps: 0.3}
  goal: {position: [5.0, 21.0]}
"""


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "uwb_open.yaml"
    path.write_text(SCENARIO)
    return str(path)


def stamp_s(header):
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def set_time(stamp, t_s):
    stamp.sec = int(math.floor(t_s))
    stamp.nanosec = int(round((t_s - stamp.sec) * 1e9))


def make_uwb(ros_context, **overrides):
    parameters = [Parameter("use_sim_time", value=True)] + [Parameter(k, value=v) for k, v in overrides.items()]
    return start(UwbSimNode(context=ros_context, parameter_overrides=parameters))


def standing_truth(t_s, bad_field=None):
    """Ground truth of the robot standing at ROBOT_XY at ``t_s``, NaN in its pose or twist with ``bad_field``."""
    truth = Odometry()
    set_time(truth.header.stamp, t_s)
    truth.header.frame_id = "map"
    truth.pose.pose.position.x, truth.pose.pose.position.y = ROBOT_XY
    truth.pose.pose.orientation.w = 1.0
    if bad_field == "pose":
        truth.pose.pose.position.y = math.nan
    elif bad_field == "twist":
        truth.twist.twist.angular.z = math.nan
    return truth


def run_uwb(ros_context, executor, uwb, sensor_reports, duration_s=3.0, bad_until_s=0.0, bad_field=None):
    """Drive sim time from 1 s in 0.05 s steps with the robot standing at ROBOT_XY (the ground truth not finite
    before ``bad_until_s``), each step followed by a wait for the node's report and the samples it names;
    every output."""
    probe = Node("uwb_probe", context=ros_context)
    received = {topic: [] for topic in ("/uwb/tag0/ranges", "/uwb/tag1/ranges")}
    received.update({topic: [] for topic in ("/uwb/tag0/pose", "/uwb/tag1/pose")})
    for topic in ("/uwb/tag0/ranges", "/uwb/tag1/ranges"):
        probe.create_subscription(Range, topic, received[topic].append, 100)
    for topic in ("/uwb/tag0/pose", "/uwb/tag1/pose"):
        probe.create_subscription(PoseWithCovarianceStamped, topic, received[topic].append, 100)
    truth_pub = probe.create_publisher(Odometry, "/sim/ground_truth", 10)
    executor.add_node(uwb)
    executor.add_node(probe)
    deadline = time.monotonic() + 20.0
    while not (truth_pub.get_subscription_count() and sensor_reports.matched()):
        assert time.monotonic() < deadline, "the UWB node did not subscribe"
        executor.spin_once(timeout_sec=0.01)
    for step in range(int(round(duration_s / 0.05))):
        t_s = round(1.0 + 0.05 * step, 9)
        truth = standing_truth(t_s, bad_field if t_s < bad_until_s else None)
        truth_pub.publish(truth)
        sensor_reports.wait(truth.header.stamp.sec * 1_000_000_000 + truth.header.stamp.nanosec, received)
    return received


def pedestrian_xy(t_s):
    """The scenario pedestrian: from (1.5, 12) toward (11, 12) at 0.3 m/s (still on its first leg here)."""
    return np.array([1.5 + 0.3 * t_s, 12.0])


def test_poses_of_both_tags_are_within_0_3_m_of_the_truth(ros_context, executor, scenario_file, sensor_reports):
    uwb = make_uwb(ros_context, scenario=scenario_file, dropout_probability=0.0, seed=1)
    received = run_uwb(ros_context, executor, uwb, sensor_reports)
    tag0, tag1 = received["/uwb/tag0/pose"], received["/uwb/tag1/pose"]
    assert len(tag0) >= 20 and len(tag1) >= 20  # 10 Hz over 3 s of sim time
    for pose in tag0:
        assert pose.header.frame_id == "map"
        position = np.array([pose.pose.pose.position.x, pose.pose.pose.position.y])
        assert np.linalg.norm(position - ROBOT_XY) < 0.3
        covariance = np.array(pose.pose.covariance).reshape(6, 6)
        assert np.all(np.linalg.eigvalsh(covariance[:2, :2]) > 0) and covariance[0, 0] < 0.1
    for pose in tag1:
        position = np.array([pose.pose.pose.position.x, pose.pose.pose.position.y])
        assert np.linalg.norm(position - pedestrian_xy(stamp_s(pose.header))) < 0.3
    stamps = np.array([stamp_s(p.header) for p in tag0])
    assert np.all(np.abs(np.diff(stamps) - 0.1) <= 0.05 + 1e-9)


def test_ranges_one_per_anchor_with_anchor_frames(ros_context, executor, scenario_file, sensor_reports):
    uwb = make_uwb(ros_context, scenario=scenario_file, dropout_probability=0.0, range_noise_std_m=0.05,
                   anchor_names=["A", "B", "C", "D"], anchor_x_m=[0.0, 15.5, 0.0, 15.5],
                   anchor_y_m=[0.0, 0.0, 25.0, 25.0])
    received = run_uwb(ros_context, executor, uwb, sensor_reports, duration_s=1.0)
    ranges = received["/uwb/tag0/ranges"]
    deadline = time.monotonic() + 20.0
    while len(ranges) < 4 * 10:  # a round every 0.1 s from t = 1.0 s to 1.9 s, four anchors each
        assert time.monotonic() < deadline, len(ranges)
        executor.spin_once(timeout_sec=0.01)
    assert len(ranges) == 4 * 10
    anchors = {"uwb_anchor_A": (0.0, 0.0), "uwb_anchor_B": (15.5, 0.0), "uwb_anchor_C": (0.0, 25.0),
               "uwb_anchor_D": (15.5, 25.0)}
    assert [r.header.frame_id for r in ranges[:4]] == list(anchors)
    for message in ranges:
        true_m = np.linalg.norm(np.subtract(ROBOT_XY, anchors[message.header.frame_id]))
        assert message.range == pytest.approx(true_m, abs=0.25)
        assert message.max_range == pytest.approx(60.0)
    assert len({stamp_s(r.header) for r in ranges[:4]}) == 1


def test_no_fix_without_enough_ranges(ros_context, executor, scenario_file, sensor_reports):
    uwb = make_uwb(ros_context, scenario=scenario_file, dropout_probability=1.0)
    received = run_uwb(ros_context, executor, uwb, sensor_reports, duration_s=1.0)
    assert len(received["/uwb/tag0/ranges"]) >= 15
    assert all(math.isnan(r.range) for r in received["/uwb/tag0/ranges"])
    assert received["/uwb/tag0/pose"] == [] and received["/uwb/tag1/pose"] == []


def test_bad_parameters_refuse_construction(ros_context, scenario_file):
    with pytest.raises(ParameterError, match="collinear"):
        make_uwb(ros_context, scenario=scenario_file, anchor_x_m=[0.0, 5.0, 10.0], anchor_y_m=[0.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="pedestrian_name: no moving obstacle named 'bob'"):
        make_uwb(ros_context, scenario=scenario_file, pedestrian_name="bob")


@pytest.mark.parametrize("bad_field", ["pose", "twist"])
def test_a_non_finite_ground_truth_gives_no_tag0_fix_then_fixes_resume_on_a_valid_one(ros_context, executor,
                                                                                      scenario_file, bad_field,
                                                                                      sensor_reports):
    """Ground truth with NaN in its pose (or twist): no Tag0 ranges or fix and no crash, while Tag1
    (the scripted pedestrian) keeps its fixes; the first valid ground truth brings Tag0's fixes back."""
    uwb = make_uwb(ros_context, scenario=scenario_file, dropout_probability=0.0, seed=2)
    valid_from_s = 2.0  # 1 s .. 2.95 s: 1 s of bad ground truth (10 UWB rounds), then 1 s valid
    received = run_uwb(ros_context, executor, uwb, sensor_reports, duration_s=2.0, bad_until_s=valid_from_s,
                       bad_field=bad_field)
    tag0, tag1 = received["/uwb/tag0/pose"], received["/uwb/tag1/pose"]
    tag1_during_bad = [p for p in tag1 if stamp_s(p.header) < valid_from_s - 1e-9]
    assert len(tag1_during_bad) >= 5  # the node kept ticking through the bad ground truth
    assert all(stamp_s(r.header) >= valid_from_s - 1e-9 for r in received["/uwb/tag0/ranges"])
    assert len(tag0) >= 5 and all(stamp_s(p.header) >= valid_from_s - 1e-9 for p in tag0)
    for pose in tag0:
        position = np.array([pose.pose.pose.position.x, pose.pose.pose.position.y])
        assert np.linalg.norm(position - ROBOT_XY) < 0.3
