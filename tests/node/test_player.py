"""bag_play in-process: order, rate, /clock, topic filter, replay into a live consumer, clear errors."""
import threading
import time

import pytest
from geometry_msgs.msg import Twist
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from iapf_bringup.bags.bag_reader import iter_bag
from iapf_bringup.bags.player import BagPlayer, PlaybackOptions, run
from iapf_bringup.bags.recorder import BagWriter

pytestmark = pytest.mark.ros
STEPS = 10
PERIOD_NS = 100_000_000


def stand_in_planner(scan):
    """A deterministic stand-in for the planner: command from the scan (v from the nearest range, omega from
    the side it is on)."""
    ranges = list(scan.ranges)
    nearest = min(range(len(ranges)), key=ranges.__getitem__)
    command = Twist()
    command.linear.x = 0.1 * ranges[nearest]
    command.angular.z = 0.5 if nearest < len(ranges) / 2 else -0.5
    return command


def recorded_scans():
    return [LaserScan(ranges=[3.0 - 0.1 * i, 1.0 + 0.2 * i, 2.0, 0.5 + 0.3 * i], range_max=10.0) for i in range(STEPS)]


def write_bag(path):
    writer = BagWriter(path)
    for i, scan in enumerate(recorded_scans()):
        t = 1_000_000_000 + i * PERIOD_NS
        writer.write("/scan", "sensor_msgs/msg/LaserScan", serialize_message(scan), t)
        writer.write("/cmd_vel", "geometry_msgs/msg/Twist", serialize_message(stand_in_planner(scan)), t + 1)
    writer.close()


@pytest.fixture
def spinning(ros_context, executor):
    """A subscriber node spun in a background thread; yields (node, received list of (topic, msg, wall_s))."""
    node = Node("listener", context=ros_context)
    received = []
    executor.add_node(node)
    stop = threading.Event()
    thread = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.01) for _ in iter(stop.is_set, True)])
    thread.start()
    yield node, received
    stop.set()
    thread.join()
    node.destroy_node()


def wait_for_subscribers(publisher_node, topics, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while any(publisher_node.count_subscribers(t) == 0 for t in topics):
        assert time.monotonic() < deadline
        time.sleep(0.02)


def wait_until(condition, timeout_s=20.0):
    """Until ``condition()`` holds (the listener spins on its own thread); a busy machine only takes longer."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "condition not met in time"
        time.sleep(0.01)


class VirtualClock:
    """The player's wall clock in a test: ``sleep`` advances it, so pacing is checked exactly, not by luck."""

    def __init__(self):
        self.now_s = 1000.0

    def now(self):
        return self.now_s

    def sleep(self, seconds):
        self.now_s += seconds


def test_plays_in_order_at_rate_with_clock(ros_context, spinning, tmp_path):
    write_bag(tmp_path / "bag")
    node, received = spinning
    for topic, kind in (("/scan", LaserScan), ("/cmd_vel", Twist), ("/clock", Clock)):
        node.create_subscription(kind, topic, lambda m, t=topic: received.append((t, m, time.monotonic())), 100)
    player_node = Node("bag_player", context=ros_context)
    clock = VirtualClock()
    player = BagPlayer(player_node, str(tmp_path / "bag"), PlaybackOptions(rate=2.0, clock_hz=20.0),
                       sleep=clock.sleep, now=clock.now)
    published_at = []
    wait_for_subscribers(player_node, ["/scan", "/cmd_vel", "/clock"])
    started_s = clock.now()
    report = player.play(on_published=lambda: published_at.append(clock.now() - started_s))
    assert report.published == 2 * STEPS and not report.truncated
    # 0.9 s of bag at rate 2: each scan at (log time - start) / 2, one order gap (1 ms) after the /clock tick of
    # the same bag time; its twist (1 ns later) one more order gap after it
    scan_times = published_at[0::2]
    assert scan_times == pytest.approx([i * 0.1 / 2.0 + 0.001 for i in range(STEPS)], abs=1e-6)
    assert all(twist - scan >= 0.001 - 1e-9 for scan, twist in zip(scan_times, published_at[1::2]))
    wait_until(lambda: sum(t == "/clock" for t, _, _ in received) == 19 and len(received) == 2 * STEPS + 19)
    scans = [m for t, m, _ in received if t == "/scan"]
    assert [s.ranges[0] for s in scans] == pytest.approx([3.0 - 0.1 * i for i in range(STEPS)])
    clocks = [m.clock.sec * 1e9 + m.clock.nanosec for t, m, _ in received if t == "/clock"]
    assert clocks == sorted(clocks) and clocks[0] == 1e9  # every 50 ms of bag time from 1.0 s to 1.9 s
    player_node.destroy_node()


def test_replayed_scans_drive_a_live_consumer_to_the_recorded_commands(ros_context, spinning, tmp_path):
    write_bag(tmp_path / "bag")
    node, received = spinning
    replayed_commands = []
    command_pub = node.create_publisher(Twist, "/replay/cmd_vel", 10)
    node.create_subscription(LaserScan, "/scan", lambda scan: command_pub.publish(stand_in_planner(scan)), 100)
    node.create_subscription(Twist, "/replay/cmd_vel", replayed_commands.append, 100)
    player_node = Node("bag_player", context=ros_context)
    player = BagPlayer(player_node, str(tmp_path / "bag"), PlaybackOptions(rate=5.0, topics=["/scan"]))
    wait_for_subscribers(player_node, ["/scan"])
    assert player.play().published == STEPS
    wait_until(lambda: len(replayed_commands) == STEPS)
    recorded = [deserialize_message(m.data, Twist) for m in iter_bag(tmp_path / "bag", ["/cmd_vel"])]
    assert len(recorded) == len(replayed_commands) == STEPS
    assert [c.linear.x for c in replayed_commands] == [c.linear.x for c in recorded]
    assert [c.angular.z for c in replayed_commands] == [c.angular.z for c in recorded]
    player_node.destroy_node()


def test_start_offset_skips_and_remap_renames(ros_context, spinning, tmp_path):
    write_bag(tmp_path / "bag")
    node, received = spinning
    node.create_subscription(LaserScan, "/old_scan", lambda m: received.append(m), 100)
    player_node = Node("bag_player", context=ros_context)
    player = BagPlayer(player_node, str(tmp_path / "bag"), PlaybackOptions(
        rate=10.0, topics=["/scan"], start_offset_s=0.5, remaps={"/scan": "/old_scan"}))
    wait_for_subscribers(player_node, ["/old_scan"])
    assert player.play().published == STEPS - 5
    wait_until(lambda: len(received) == STEPS - 5)
    assert [m.ranges[0] for m in received] == pytest.approx([3.0 - 0.1 * i for i in range(5, STEPS)])
    player_node.destroy_node()


def test_lockstep_waits_for_the_live_answer_to_each_recorded_step(ros_context, executor, spinning, tmp_path):
    """--lockstep /status: each recorded /status stamp is a step; the player publishes the scans stamped up to
    it, then /clock at it, and goes on only after the live node's /status at that stamp, so every tick comes
    after exactly its own scans however the machine schedules the processes."""
    from diagnostic_msgs.msg import DiagnosticArray

    writer = BagWriter(tmp_path / "bag")
    for i, scan in enumerate(recorded_scans()):
        t = 1_000_000_000 + i * PERIOD_NS
        scan.header.stamp.sec, scan.header.stamp.nanosec = divmod(t, 1_000_000_000)
        writer.write("/scan", "sensor_msgs/msg/LaserScan", serialize_message(scan), t - PERIOD_NS // 2)
        status = DiagnosticArray()
        status.header.stamp = scan.header.stamp
        writer.write("/status", "diagnostic_msgs/msg/DiagnosticArray", serialize_message(status), t)
    writer.close()
    node, received = spinning
    status_pub = node.create_publisher(DiagnosticArray, "/status", 10)
    seen_scans = []

    def answer(clock):  # a live node: one answer per tick, naming how many scans it had by then
        received.append((clock.clock.sec, clock.clock.nanosec, len(seen_scans)))
        status = DiagnosticArray()
        status.header.stamp = clock.clock
        status_pub.publish(status)

    node.create_subscription(LaserScan, "/scan", seen_scans.append, 100)
    node.create_subscription(Clock, "/clock", answer, 100)
    player_node = Node("bag_player", context=ros_context)
    player = BagPlayer(player_node, str(tmp_path / "bag"), PlaybackOptions(topics=["/scan"], lockstep_topic="/status"))
    executor.add_node(player_node)  # spun by the fixture's thread: the answers reach the player
    wait_for_subscribers(player_node, ["/scan", "/clock"])
    report = player.play()
    assert report.published == STEPS and report.clock_ticks == STEPS
    assert [scans for _, _, scans in received] == list(range(1, STEPS + 1))  # each tick after its own scan
    player_node.destroy_node()


def test_cli_errors_are_one_line_with_status_1_for_the_bag_and_2_for_an_option(tmp_path, capsys):
    assert run([str(tmp_path / "missing")]) == 1
    assert capsys.readouterr().err.strip() == f"bag_play: error: no such bag: {tmp_path / 'missing'}"
    (tmp_path / "x.mcap").write_bytes(b"garbage")
    assert run([str(tmp_path / "x.mcap")]) == 1
    assert "not an MCAP file" in capsys.readouterr().err
    assert run([str(tmp_path / "x.mcap"), "--rate", "0"]) == 2
    assert capsys.readouterr().err.strip() == "bag_play: error: --rate must be a positive finite number, got 0.0"
    write_bag(tmp_path / "bag")
    assert run([str(tmp_path / "bag"), "--start-offset", "5", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"bag_play: error: --start-offset 5 s is past the end of bag {tmp_path / 'bag'} (0.90 s long)"


def test_cli_plays_a_truncated_bag_and_warns(tmp_path, capsys):
    write_bag(tmp_path / "bag")
    path = tmp_path / "bag" / "bag_0.mcap"
    path.write_bytes(path.read_bytes()[:-200])
    assert run([str(tmp_path / "bag"), "--rate", "20"]) == 0
    err = capsys.readouterr().err
    assert "warning: bag_0.mcap: truncated or corrupt after 20 messages" in err
    assert "published 20 messages" in err
