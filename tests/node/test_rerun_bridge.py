"""rerun_bridge in-process: live topics at sim time are saved to an .rrd, loaded back and checked."""
import math
import time

import numpy as np
import pytest
from geometry_msgs.msg import Point, Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rerun.chunk import RrdReader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker, MarkerArray

from iapf_bringup.bags.rerun_bridge import RerunBridgeNode
from iapf_bringup.bags.rerun_mapping import TIMELINE

pytestmark = pytest.mark.ros
START_NS = 7_000_000_000
PERIOD_NS = 250_000_000
STEPS = 4


def spin_until(executor, condition, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "condition not met in time"
        executor.spin_once(timeout_sec=0.02)


def stamped(message, t_ns):
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    message.header.frame_id = "map"
    return message


def ground_truth(i, t_ns):
    odometry = stamped(Odometry(), t_ns)
    odometry.pose.pose.position.x, odometry.pose.pose.position.y = 1.0 + 0.2 * i, -0.5
    odometry.pose.pose.orientation.z, odometry.pose.pose.orientation.w = math.sin(0.25), math.cos(0.25)  # yaw 0.5
    return odometry


def scan(t_ns):
    return stamped(LaserScan(angle_min=0.0, angle_increment=0.5, range_min=0.1, range_max=8.0,
                             ranges=[2.0, 3.0, 4.0]), t_ns)


def forces(i, t_ns):
    markers = MarkerArray()
    for marker_id, dx in ((0, 1.0), (1, -0.5), (2, 0.5 + 0.1 * i)):
        marker = stamped(Marker(ns="forces", id=marker_id, type=Marker.ARROW, action=Marker.ADD), t_ns)
        marker.points = [Point(x=1.0, y=0.0), Point(x=1.0 + dx, y=0.5)]
        markers.markers.append(marker)
    return markers


def command(i):
    twist = Twist()
    twist.linear.x, twist.angular.z = 0.1 * i, -0.2
    return twist


def columns(rrd_path, entity, name):
    """(sim_time values in ns, component values) of ``entity`` in the .rrd."""
    times, values = [], []
    for chunk in RrdReader(rrd_path).stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if name in batch.schema.names:
            times += batch.column(batch.schema.get_field_index(TIMELINE)).cast("int64").to_pylist()
            values += batch.column(batch.schema.get_field_index(name)).to_pylist()
    return times, values


def test_live_topics_are_saved_on_the_sim_time_timeline(ros_context, executor, tmp_path):
    rrd_path = tmp_path / "live.rrd"
    bridge = RerunBridgeNode(context=ros_context, parameter_overrides=[
        Parameter("use_sim_time", value=True), Parameter("rrd_path", value=str(rrd_path)),
        Parameter("heatmap_period_s", value=0.0)])
    source = Node("source", context=ros_context)
    publishers = {topic: source.create_publisher(kind, topic, 10) for topic, kind in (
        ("/clock", Clock), ("/sim/ground_truth", Odometry), ("/scan", LaserScan), ("/cmd_vel", Twist),
        ("/iapf/markers", MarkerArray))}
    executor.add_node(bridge)
    executor.add_node(source)
    spin_until(executor, lambda: all(p.get_subscription_count() > 0 for p in publishers.values()))
    sim_times_ns = [START_NS + i * PERIOD_NS for i in range(STEPS)]
    for i, t_ns in enumerate(sim_times_ns):
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = divmod(t_ns, 1_000_000_000)
        publishers["/clock"].publish(clock)
        spin_until(executor, lambda: bridge.get_clock().now().nanoseconds == t_ns)
        before = bridge.logged_messages
        publishers["/sim/ground_truth"].publish(ground_truth(i, t_ns))
        spin_until(executor, lambda: bridge.logged_messages == before + 1)  # the pose first: the scan needs it
        for topic, message in (("/scan", scan(t_ns)), ("/cmd_vel", command(i)), ("/iapf/markers", forces(i, t_ns))):
            publishers[topic].publish(message)
        spin_until(executor, lambda: bridge.logged_messages == before + 4)
    executor.remove_node(bridge)
    bridge.destroy_node()  # flushes and closes the .rrd

    times, robots = columns(rrd_path, "/world/robot", "Points2D:positions")
    assert times == sim_times_ns
    np.testing.assert_allclose([r[0] for r in robots], [[1.0 + 0.2 * i, -0.5] for i in range(STEPS)], atol=1e-6)
    times, scans = columns(rrd_path, "/world/scan", "Points2D:positions")
    assert times == sim_times_ns
    for i, points in enumerate(scans):
        expected = [[1.0 + 0.2 * i + r * math.cos(0.5 + 0.5 * k), -0.5 + r * math.sin(0.5 + 0.5 * k)]
                    for k, r in enumerate([2.0, 3.0, 4.0])]
        np.testing.assert_allclose(points, expected, atol=1e-5)
    times, v = columns(rrd_path, "/plots/v", "Scalars:scalars")
    assert times == sim_times_ns and [x[0] for x in v] == pytest.approx([0.1 * i for i in range(STEPS)])
    times, omega = columns(rrd_path, "/plots/omega", "Scalars:scalars")
    assert times == sim_times_ns and [x[0] for x in omega] == pytest.approx([-0.2] * STEPS)
    times, totals = columns(rrd_path, "/world/forces/total", "Arrows2D:vectors")
    assert times == sim_times_ns
    np.testing.assert_allclose([t[0] for t in totals], [[0.5 + 0.1 * i, 0.5] for i in range(STEPS)], atol=1e-6)
    for entity in ("/world/forces/attractive", "/world/forces/repulsive", "/world/robot/heading"):
        assert columns(rrd_path, entity, "Arrows2D:vectors")[0] == sim_times_ns, entity
    assert len(RrdReader(rrd_path).blueprints()) == 1
    source.destroy_node()
