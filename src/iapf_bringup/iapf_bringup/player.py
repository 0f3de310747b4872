"""``bag_play``: replay a rosbag2-layout MCAP bag, with the options of ``ros2 bag play``.

``bag_play BAG [--rate R] [--loop] [--topics T ...] [--start-offset S] [--clock [HZ]] [--remap FROM:=TO ...]
[--order-gap S]``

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

A missing, unreadable or foreign bag ends with one ``bag_play: error:`` line and exit status 1; a truncated bag is played as far as it is readable, with a warning naming the file.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Optional, Sequence

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from iapf_bringup import mcap_layout as layout
from iapf_bringup.bag_reader import BagInfo, BagReadError, inspect_bag, iter_bag
from iapf_common.messages import message_class

DEFAULT_CLOCK_HZ = 40.0
DEFAULT_ORDER_GAP_S = 0.001
EXIT_BAG_ERROR = 1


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

    def __post_init__(self) -> None:
        if not self.rate > 0 or self.rate != self.rate or self.rate == float("inf"):
            raise ValueError(f"--rate must be a positive finite number, got {self.rate}")
        if not self.start_offset_s >= 0:
            raise ValueError(f"--start-offset must be >= 0 s, got {self.start_offset_s}")
        if self.clock_hz is not None and not 0 < self.clock_hz <= 10000:
            raise ValueError(f"--clock rate must be in (0, 10000] Hz, got {self.clock_hz}")
        if not 0 <= self.order_gap_s <= 1.0:
            raise ValueError(f"--order-gap must be in [0, 1] s, got {self.order_gap_s}")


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


class BagPlayer:
    """Publishes a bag's messages on ``node`` in real time scaled by ``options.rate``."""

    def __init__(self, node: Node, bag_path: str, options: PlaybackOptions,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.node = node
        self.bag_path = bag_path
        self.options = options
        self._sleep = sleep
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
        self._clock_publisher = (node.create_publisher(Clock, "/clock", 10)
                                 if options.clock_hz is not None else None)

    def _message_class(self, topic: str):
        type_name = self.info.topic_types[topic]
        try:
            return message_class(type_name)
        except (ImportError, AttributeError, layout.MessageDefinitionError) as error:
            raise BagReadError(f"bag {self.bag_path}: topic {topic} has type {type_name}, "
                               f"which is not installed here ({error})") from error

    def play(self, should_stop: Callable[[], bool] = lambda: False) -> PlaybackReport:
        """Play once (or until ``should_stop`` with --loop); returns counts and truncation notes."""
        report = PlaybackReport(0, 0, 0, [])
        while True:
            truncated: list[str] = []
            finished = self._play_once(report, truncated, should_stop)
            report.truncated = truncated
            report.loops += 1
            if not finished or not self.options.loop or should_stop():
                return report

    def _play_once(self, report: PlaybackReport, truncated: list[str], should_stop: Callable[[], bool]) -> bool:
        start_ns = self.info.start_ns + int(self.options.start_offset_s * 1e9)
        rate = self.options.rate
        wall_start = time.monotonic()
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
                last_publish_s = time.monotonic()
                report.clock_ticks += 1
                next_clock_ns += clock_period_ns
            if not wait_for_turn(message.log_time_ns):
                return False
            self._publishers[message.topic].publish(message.data)
            last_publish_s = time.monotonic()
            report.published += 1
        return True

    def _wait_until(self, wall_s: float, should_stop: Callable[[], bool]) -> bool:
        while True:
            if should_stop():
                return False
            remaining = wall_s - time.monotonic()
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
    return parser


def _fail(message: str) -> int:
    print(f"bag_play: error: {message}", file=sys.stderr)
    return EXIT_BAG_ERROR


def run(argv: Optional[Sequence[str]] = None) -> int:
    """The ``bag_play`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    args = argument_parser().parse_args(argv[:len(argv) - len(ros_args)])
    try:
        options = PlaybackOptions(args.rate, args.loop, args.topics, args.start_offset, args.clock,
                                  parse_remaps(args.remap), args.order_gap)
    except ValueError as error:
        return _fail(str(error))
    rclpy.init(args=["bag_play"] + ros_args)
    node = Node("bag_player")
    try:
        player = BagPlayer(node, args.bag, options)
        print(f"bag_play: {args.bag}: {player.info.message_count} messages on {len(player.topics)} topics, "
              f"{player.info.duration_s:.2f} s", file=sys.stderr)
        for note in player.info.truncated:
            print(f"bag_play: warning: {note}; playing what is readable", file=sys.stderr)
        report = player.play()
        print(f"bag_play: published {report.published} messages", file=sys.stderr)
        return 0
    except BagReadError as error:
        return _fail(str(error))
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def main() -> None:
    sys.exit(run())

if __name__ == "__main__":
    main()
