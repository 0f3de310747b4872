"""``bag_play``: replay a rosbag2-layout MCAP bag, with the options of ``ros2 bag play``.

``bag_play BAG [--rate R] [--loop] [--topics T ...] [--start-offset S] [--clock [HZ]] [--remap FROM:=TO ...]
[--order-gap S] [--lockstep TOPIC [--lockstep-timeout S]] [--no-progress]``

Messages are published still serialized (no decoding), paced by their log times divided by the rate,
with the recorded QoS (reliability and durability of the recorded offers). ``--clock`` publishes
``/clock`` from the bag's log times at HZ (default 40, as ros2 bag play), so ``use_sim_time`` nodes run on
the recorded time.

Log times are sim time, so many messages share one log time (all that the recorder received within one sim
step). Published in one burst, they would reach a subscribing node in its executor's order (its subscriptions'
creation order), not in the recorded order. Consecutive publications are therefore at least ``--order-gap``
(default 1 ms) of wall time apart, which makes a live consumer receive them in the bag's file order: the
order the recorder received them in. Replaying the recorded ``/clock`` topic (in ``--topics``, without
``--clock``) puts the clock ticks exactly where they were among the messages; ``--clock`` can only put its
ticks before the first message of a later log time.

``--lockstep TOPIC`` replays a run into a live node in the run's own lockstep (as sim_world paced it), at
whatever speed the node keeps up with and independent of the machine's load: for each recorded message on
TOPIC (e.g. ``/iapf/status``: the recorded planner's steps), the played messages stamped at or before its
stamp (header stamp; log time for a type without a header) are published, then ``/clock`` at that stamp, and
the player waits until the live node publishes on TOPIC with that stamp (or ``--lockstep-timeout``). A
deterministic node then repeats the recorded run exactly (``tests/integration/test_record_replay.py``).

A missing, unreadable or foreign bag ends with one ``bag_play: error:`` line and exit status 1; a bad option
(``--rate 0``, a ``--start-offset`` past the bag's end) with exit status 2; Ctrl-C with 130. A truncated bag
is played as far as it is readable, with a warning naming the file. A progress bar shows the messages played
(stderr, not on a non-tty or with ``--no-progress``).
"""
from __future__ import annotations

import argparse
import sys
import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Optional, Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from iapf_bringup.bags import mcap_layout as layout
from iapf_bringup.bags.bag_reader import BagInfo, BagMessage, BagReadError, inspect_bag, iter_bag
from iapf_common.cli import EXIT_DATA, UsageError, run_command
from iapf_common.messages import header_stamp_ns, message_class

DEFAULT_CLOCK_HZ = 40.0
DEFAULT_ORDER_GAP_S = 0.001
DEFAULT_LOCKSTEP_TIMEOUT_S = 5.0
EXIT_BAG_ERROR = EXIT_DATA


@dataclass
class PlaybackOptions:
    """``ros2 bag play`` options: --rate, --loop, --topics, --start-offset, --clock, --remap; and the wall-time
    gap kept between consecutive publications so subscribers receive them in the recorded order."""

    rate: float = 1.0
    loop: bool = False
    topics: Optional[Sequence[str]] = None
    start_offset_s: float = 0.0
    clock_hz: Optional[float] = None
    remaps: Optional[dict[str, str]] = None
    order_gap_s: float = DEFAULT_ORDER_GAP_S
    lockstep_topic: Optional[str] = None
    lockstep_timeout_s: float = DEFAULT_LOCKSTEP_TIMEOUT_S

    def __post_init__(self) -> None:
        if not self.rate > 0 or self.rate != self.rate or self.rate == float("inf"):
            raise ValueError(f"--rate must be a positive finite number, got {self.rate}")
        if not self.start_offset_s >= 0:
            raise ValueError(f"--start-offset must be >= 0 s, got {self.start_offset_s}")
        if self.clock_hz is not None and not 0 < self.clock_hz <= 10000:
            raise ValueError(f"--clock rate must be in (0, 10000] Hz, got {self.clock_hz}")
        if not 0 <= self.order_gap_s <= 1.0:
            raise ValueError(f"--order-gap must be in [0, 1] s, got {self.order_gap_s}")
        if not 0 < self.lockstep_timeout_s <= 600:
            raise ValueError(f"--lockstep-timeout must be in (0, 600] s, got {self.lockstep_timeout_s}")
        if self.lockstep_topic is not None and (self.loop or self.clock_hz is not None):
            raise ValueError("--lockstep publishes /clock itself, once through the bag: not with --loop or --clock")


@dataclass
class PlaybackReport:
    """What a playback did."""

    published: int
    clock_ticks: int
    loops: int
    truncated: list[str]


def publisher_qos(offered_qos_profiles: str) -> QoSProfile:
    """rosbag2's ``adapt_offer_to_recorded_offers``: offer what the recorded publishers offered."""
    offers = layout.parse_qos_profiles(offered_qos_profiles)
    reliable = all(p.reliability != "best_effort" for p in offers)
    latched = bool(offers) and all(p.durability == "transient_local" for p in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=max([10] + [p.depth for p in offers]),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def parse_remaps(pairs: Iterable[str]) -> dict[str, str]:
    """``from:=to`` pairs as a mapping; ValueError naming a malformed pair."""
    remaps = {}
    for pair in pairs:
        source, sep, target = pair.partition(":=")
        if not sep or not source or not target:
            raise ValueError(f"--remap expects FROM:=TO, got {pair!r}")
        remaps[source] = target
    return remaps


def stamp_of(message: BagMessage, has_header: bool) -> int:
    """The header stamp of a message whose type starts with a std_msgs/Header, else its log time (ns)."""
    return header_stamp_ns(message.data) if has_header else message.log_time_ns


class BagPlayer:
    """Publishes a bag's messages on ``node`` in real time scaled by ``options.rate`` (or in the run's lockstep,
    ``options.lockstep_topic``; ``node`` must then be spun by the caller, for the live answers)."""

    def __init__(self, node: Node, bag_path: str, options: PlaybackOptions,
                 sleep: Callable[[float], None] = time.sleep, now: Callable[[], float] = time.monotonic) -> None:
        """``sleep`` and ``now`` (wall seconds) pace the playback; tests give it a clock of their own."""
        self.node = node
        self.bag_path = bag_path
        self.options = options
        self._sleep = sleep
        self._now = now
        self.info: BagInfo = inspect_bag(bag_path)
        selected = set(self.info.topic_types) if options.topics is None else set(options.topics)
        unknown = sorted(selected - set(self.info.topic_types))
        if unknown:
            raise BagReadError(f"bag {bag_path} has no topic {', '.join(unknown)}; it has "
                               f"{', '.join(sorted(self.info.topic_types))}")
        self.topics = sorted(selected)
        remaps = options.remaps or {}
        self._publishers = {
            topic: node.create_publisher(self._message_class(topic), remaps.get(topic, topic),
                                         publisher_qos(self.info.offered_qos_profiles[topic]))
            for topic in self.topics}
        if options.start_offset_s > self.info.duration_s:
            raise UsageError(f"--start-offset {options.start_offset_s:g} s is past the end of bag {bag_path} "
                             f"({self.info.duration_s:.2f} s long)")
        lockstep = options.lockstep_topic
        if lockstep is not None and lockstep not in self.info.topic_types:
            raise BagReadError(f"--lockstep {lockstep}: bag {bag_path} has no such topic")
        self._clock_publisher = (node.create_publisher(Clock, "/clock", 10)
                                 if options.clock_hz is not None or lockstep is not None else None)
        self._answered_ns = -1
        self._answer = threading.Condition()
        if lockstep is not None:
            node.create_subscription(self._message_class(lockstep), lockstep, self._on_answer, 100, raw=True)

    def selected_count(self) -> int:
        """How many messages one pass publishes (before --start-offset)."""
        return sum(self.info.message_counts[topic] for topic in self.topics)

    def _on_answer(self, data: bytes) -> None:
        with self._answer:
            self._answered_ns = max(self._answered_ns, header_stamp_ns(data))
            self._answer.notify_all()

    def _message_class(self, topic: str):
        type_name = self.info.topic_types[topic]
        try:
            return message_class(type_name)
        except (ImportError, AttributeError, layout.MessageDefinitionError) as error:
            raise BagReadError(f"bag {self.bag_path}: topic {topic} has type {type_name}, "
                               f"which is not installed here ({error})") from error

    def play(self, should_stop: Callable[[], bool] = lambda: False,
             on_published: Callable[[], None] = lambda: None) -> PlaybackReport:
        """Play once (or until ``should_stop`` with --loop); returns counts and truncation notes.
        ``on_published`` is called after each message (a progress bar)."""
        report = PlaybackReport(0, 0, 0, [])
        self._on_published = on_published
        while True:
            truncated: list[str] = []
            play_once = self._play_once if self.options.lockstep_topic is None else self._play_lockstep
            finished = play_once(report, truncated, should_stop)
            report.truncated = truncated
            report.loops += 1
            if not finished or not self.options.loop or should_stop():
                return report

    def _play_once(self, report: PlaybackReport, truncated: list[str], should_stop: Callable[[], bool]) -> bool:
        start_ns = self.info.start_ns + int(self.options.start_offset_s * 1e9)
        rate = self.options.rate
        wall_start = self._now()
        clock_period_ns = int(1e9 / self.options.clock_hz) if self._clock_publisher else None
        next_clock_ns = start_ns
        last_publish_s = -float("inf")

        def wait_for_turn(bag_ns: int) -> bool:
            """Until the message's scaled log time and at least order_gap_s after the previous publication."""
            due_s = wall_start + (bag_ns - start_ns) * 1e-9 / rate
            return self._wait_until(max(due_s, last_publish_s + self.options.order_gap_s), should_stop)

        for message in iter_bag(self.bag_path, self.topics, truncated):
            if message.log_time_ns < start_ns:
                continue
            while clock_period_ns is not None and next_clock_ns <= message.log_time_ns:
                if not wait_for_turn(next_clock_ns):
                    return False
                self._publish_clock(next_clock_ns)
                last_publish_s = self._now()
                report.clock_ticks += 1
                next_clock_ns += clock_period_ns
            if not wait_for_turn(message.log_time_ns):
                return False
            self._publish(message, report)
            last_publish_s = self._now()
        return True

    def _publish(self, message: BagMessage, report: PlaybackReport) -> None:
        self._publishers[message.topic].publish(message.data)
        report.published += 1
        self._on_published()

    def _play_lockstep(self, report: PlaybackReport, truncated: list[str], should_stop: Callable[[], bool]) -> bool:
        """The recorded steps of the lockstep topic in order: the messages stamped up to a step, its clock, the
        live answer (module docstring)."""
        start_ns = self.info.start_ns + int(self.options.start_offset_s * 1e9)
        lockstep = self.options.lockstep_topic
        steps = sorted({header_stamp_ns(message.data) for message in iter_bag(self.bag_path, [lockstep])
                        if message.log_time_ns >= start_ns})
        headers = {topic: "header" in self._publishers[topic].msg_type.get_fields_and_field_types()
                   for topic in self.topics}
        messages = sorted((m for m in iter_bag(self.bag_path, [t for t in self.topics if t != "/clock"], truncated)
                           if m.log_time_ns >= start_ns), key=lambda m: stamp_of(m, headers[m.topic]))
        played = 0
        for step_ns in steps:
            while played < len(messages) and stamp_of(messages[played], headers[messages[played].topic]) <= step_ns:
                self._publish(messages[played], report)
                played += 1
            self._publish_clock(step_ns)
            report.clock_ticks += 1
            if not self._wait_for_answer(step_ns, should_stop):
                return False
        for message in messages[played:]:
            self._publish(message, report)
        return True

    def _wait_for_answer(self, step_ns: int, should_stop: Callable[[], bool]) -> bool:
        deadline = time.monotonic() + self.options.lockstep_timeout_s
        with self._answer:
            while self._answered_ns < step_ns:
                if should_stop():
                    return False
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    self.node.get_logger().warn(f"no {self.options.lockstep_topic} stamped {step_ns * 1e-9:.3f} s "
                                                f"within {self.options.lockstep_timeout_s} s: going on")
                    return True
                self._answer.wait(min(remaining, 0.1))
        return True

    def _wait_until(self, wall_s: float, should_stop: Callable[[], bool]) -> bool:
        while True:
            if should_stop():
                return False
            remaining = wall_s - self._now()
            if remaining <= 0:
                return True
            self._sleep(min(remaining, 0.05))

    def _publish_clock(self, bag_ns: int) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self._clock_publisher.publish(msg)


def argument_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bag_play", description="Replay a rosbag2-layout MCAP bag "
                                     "(options as ros2 bag play).")
    parser.add_argument("bag", help="bag directory or .mcap file")
    parser.add_argument("-r", "--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    parser.add_argument("-l", "--loop", action="store_true", help="play the bag again and again")
    parser.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="play only these topics")
    parser.add_argument("--start-offset", type=float, default=0.0, metavar="S",
                        help="skip the first S seconds of the bag")
    parser.add_argument("--clock", type=float, nargs="?", const=DEFAULT_CLOCK_HZ, default=None, metavar="HZ",
                        help=f"publish /clock from the bag's time at HZ (default {DEFAULT_CLOCK_HZ:g})")
    parser.add_argument("-m", "--remap", nargs="+", default=[], metavar="FROM:=TO", help="rename topics")
    parser.add_argument("--order-gap", type=float, default=DEFAULT_ORDER_GAP_S, metavar="S",
                        help="wall time kept between consecutive publications so subscribers receive them in "
                             f"the recorded order (default {DEFAULT_ORDER_GAP_S:g} s; 0: bursts)")
    parser.add_argument("--lockstep", default=None, metavar="TOPIC",
                        help="replay in the run's lockstep: before each recorded message on TOPIC, the messages "
                             "stamped up to it and /clock at it, then wait for the live node's TOPIC at that stamp")
    parser.add_argument("--lockstep-timeout", type=float, default=DEFAULT_LOCKSTEP_TIMEOUT_S, metavar="S",
                        help=f"wall s to wait for the live answer (default {DEFAULT_LOCKSTEP_TIMEOUT_S:g})")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (none on a non-tty either)")
    return parser


def _fail(message: str) -> int:
    print(f"bag_play: error: {message}", file=sys.stderr)
    return EXIT_BAG_ERROR


def _spun(node: Node) -> Callable[[], None]:
    """Spin ``node`` on a thread of its own (the lockstep's answers); returns the function that stops it."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    running = threading.Event()
    running.set()

    def spin() -> None:
        while running.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()

    def stop() -> None:
        running.clear()
        thread.join()
        executor.shutdown()
    return stop


def _play(args) -> int:
    from tqdm import tqdm

    try:
        options = PlaybackOptions(args.rate, args.loop, args.topics, args.start_offset, args.clock,
                                  parse_remaps(args.remap), args.order_gap, args.lockstep, args.lockstep_timeout)
    except ValueError as error:
        raise UsageError(str(error)) from error
    node = Node("bag_player")
    stop_spinning = None
    try:
        player = BagPlayer(node, args.bag, options)
        print(f"bag_play: {args.bag}: {player.info.message_count} messages on {len(player.topics)} topics, "
              f"{player.info.duration_s:.2f} s", file=sys.stderr)
        for note in player.info.truncated:
            print(f"bag_play: warning: {note}; playing what is readable", file=sys.stderr)
        if options.lockstep_topic is not None:
            stop_spinning = _spun(node)
        with tqdm(total=None if options.loop else player.selected_count(), unit="msg", desc="bag_play",
                  file=sys.stderr, disable=True if args.no_progress else None) as bar:
            report = player.play(on_published=bar.update)
        print(f"bag_play: published {report.published} messages", file=sys.stderr)
        return 0
    finally:
        if stop_spinning is not None:
            stop_spinning()
        node.destroy_node()


def run(argv: Optional[Sequence[str]] = None) -> int:
    """The ``bag_play`` command; returns the exit status (1 unusable bag, 2 bad option, 130 Ctrl-C)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    args = argument_parser().parse_args(argv[:len(argv) - len(ros_args)])

    def play(_) -> int:
        rclpy.init(args=["bag_play"] + ros_args)
        try:
            return _play(args)
        except BagReadError as error:
            return _fail(str(error))
        finally:
            rclpy.try_shutdown()
    return run_command("bag_play", play)


def main() -> None:
    sys.exit(run())

if __name__ == "__main__":
    main()
