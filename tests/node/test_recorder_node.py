"""bag_recorder in-process: discovers topics, records serialized messages at sim time, refuses a bag it cannot
create, reports lost messages."""
import time

import pytest
from geometry_msgs.msg import Twist
from mcap_ros2.reader import read_ros2_messages
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from iapf_bringup.bags.recorder import BagWriteError
from iapf_bringup.bags.recorder_node import BagRecorderNode
from iapf_common.parameters import ParameterError

pytestmark = pytest.mark.ros


def spin_until(executor, condition, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "condition not met in time"
        executor.spin_once(timeout_sec=0.02)


def make_recorder(ros_context, **overrides):
    values = dict(use_sim_time=True, discovery_period_s=0.1, chunk_size_bytes=4096)
    values.update(overrides)
    return BagRecorderNode(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])


def test_records_scan_and_twist_at_sim_time(ros_context, executor, tmp_path):
    source = Node("source", context=ros_context)
    clock_pub = source.create_publisher(Clock, "/clock", 10)
    scan_pub = source.create_publisher(LaserScan, "/scan", 10)
    twist_pub = source.create_publisher(Twist, "/cmd_vel", 10)
    recorder = make_recorder(ros_context, output_dir=str(tmp_path), bag_name="run", exclude_regex="/(rosout|parameter_events)")
    executor.add_node(source)
    executor.add_node(recorder)
    spin_until(executor, lambda: {"/scan", "/cmd_vel", "/clock"} <= set(recorder.recorded_topics)
               and scan_pub.get_subscription_count() and twist_pub.get_subscription_count())
    sim_times_ns = [5_000_000_000 + i * 200_000_000 for i in range(10)]
    for i, t_ns in enumerate(sim_times_ns):
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = divmod(t_ns, 1_000_000_000)
        clock_pub.publish(clock)
        spin_until(executor, lambda: recorder.get_clock().now().nanoseconds == t_ns)
        scan = LaserScan(ranges=[float(i)] * 4, range_max=10.0)
        scan.header.frame_id = "laser"
        scan_pub.publish(scan)
        twist_pub.publish(Twist())
        spin_until(executor, lambda: recorder.topic_message_counts.get("/scan") == i + 1
                   and recorder.topic_message_counts.get("/cmd_vel") == i + 1)
    executor.remove_node(recorder)
    recorder.destroy_node()
    messages = list(read_ros2_messages(str(tmp_path / "run" / "run_0.mcap")))
    scans = [m for m in messages if m.channel.topic == "/scan"]
    assert [m.log_time_ns for m in scans] == sim_times_ns
    assert [m.ros_msg.ranges[0] for m in scans] == [float(i) for i in range(10)]
    assert scans[0].schema.name == "sensor_msgs/msg/LaserScan"
    assert len([m for m in messages if m.channel.topic == "/cmd_vel"]) == 10
    assert {m.channel.topic for m in messages} <= {"/scan", "/cmd_vel", "/clock"}
    assert "reliability: reliable" in scans[0].channel.metadata["offered_qos_profiles"]
    assert (tmp_path / "run" / "metadata.yaml").is_file()
    source.destroy_node()


@pytest.mark.parametrize("bad", ["unwritable_dir", "existing_bag"])
def test_a_bag_that_cannot_be_created_refuses_to_start(ros_context, tmp_path, bad):
    """As ``ros2 bag record`` refuses an existing output: nothing is recorded silently into the void."""
    (tmp_path / "not_a_dir").write_text("x")
    (tmp_path / "bags" / "run").mkdir(parents=True)
    output_dir = tmp_path / ("not_a_dir" if bad == "unwritable_dir" else "bags")
    with pytest.raises(ParameterError, match="cannot record to"):
        make_recorder(ros_context, output_dir=str(output_dir), bag_name="run")
    assert list((tmp_path / "bags" / "run").iterdir()) == []


def test_a_write_failure_keeps_recording_going_and_ends_with_exit_status_1(ros_context, executor, tmp_path,
                                                                          monkeypatch):
    source = Node("source", context=ros_context)
    twist_pub = source.create_publisher(Twist, "/cmd_vel", 10)
    recorder = make_recorder(ros_context, use_sim_time=False, output_dir=str(tmp_path), bag_name="run",
                             topics="/cmd_vel")

    def full_disk(*_):
        raise BagWriteError("No space left on device")

    monkeypatch.setattr(recorder._writer, "write", full_disk)
    executor.add_node(source)
    executor.add_node(recorder)
    spin_until(executor, lambda: twist_pub.get_subscription_count() > 0)
    for _ in range(3):
        twist_pub.publish(Twist())
    spin_until(executor, lambda: recorder.dropped_messages == 3)
    assert recorder.recorded_topics == ["/cmd_vel"] and recorder.exit_status == 0
    assert recorder.close_bag() is not None
    assert recorder.exit_status == 1
    executor.remove_node(recorder)
    recorder.destroy_node()
    source.destroy_node()
