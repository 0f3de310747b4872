"""``bag_recorder`` node: records discovered topics, still serialized, into a rosbag2-layout MCAP bag.

The ``ros2 bag record -s mcap`` of this stack: periodic graph discovery, raw (serialized) subscriptions with a
QoS adapted to the offers (reliable / transient local only when every publisher offers it), log time = the
node clock (sim time with ``use_sim_time``). A bag that cannot be created (an existing bag of that name, an
unwritable directory) makes the node refuse to start (exit code 2), as ``ros2 bag record`` refuses an existing
output. Write failures later (a full disk) are logged and the data dropped; the node keeps running and exits
with code 1 when it stops, so the loss is not silent. The bag is closed (summary, ``metadata.yaml``) when the
node is destroyed; a recorder killed before that leaves files complete up to their last chunk (at most
``chunk_flush_period_s`` of data lost), without summary and ``metadata.yaml`` (see :mod:`iapf_bringup.bags.recorder`,
:func:`iapf_bringup.bags.bag_reader.recover_bag`).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from iapf_common.messages import message_class
from iapf_common.node_main import main_for
from iapf_common.node_parameters import declare_and_validate
from iapf_common.parameters import ParameterError
from iapf_bringup.bags import mcap_layout as layout
from iapf_bringup.bags.recorder import (RECORDER_PARAMETERS, RECORDER_RULES, BagWriteError, BagWriter,
                                   TopicSelection, default_bag_name)

EXIT_DATA_LOST = 1
_POLICY_NAMES = {"history": "keep_last", "reliability": "reliable", "durability": "volatile",
                 "liveliness": "automatic"}


def _policy_name(policy, default: str) -> str:
    name = getattr(policy, "name", "")
    return name.lower() if name else default


def offered_profile(qos: QoSProfile) -> layout.QosProfile:
    """An rclpy QoS profile (from ``get_publishers_info_by_topic``) as the layout's plain profile."""
    return layout.QosProfile(
        history=_policy_name(qos.history, "keep_last"), depth=int(qos.depth),
        reliability=_policy_name(qos.reliability, "reliable"), durability=_policy_name(qos.durability, "volatile"),
        deadline_ns=qos.deadline.nanoseconds, lifespan_ns=qos.lifespan.nanoseconds,
        liveliness=_policy_name(qos.liveliness, "automatic"),
        liveliness_lease_duration_ns=qos.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions))


def subscription_qos(offers: list[QoSProfile]) -> QoSProfile:
    """rosbag2's ``adapt_request_to_offers``: the strongest request every offer is compatible with."""
    reliable = bool(offers) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offers)
    latched = bool(offers) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=100,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class BagRecorderNode(Node):
    """Records every selected topic to ``<output_dir>/<bag_name>/`` until destroyed."""

    def __init__(self, **kwargs) -> None:
        super().__init__("bag_recorder", **kwargs)
        self.params = declare_and_validate(self, RECORDER_PARAMETERS, RECORDER_RULES)
        p = self.params
        self.selection = TopicSelection(p["topics"], p["topics_regex"], p["exclude_regex"])
        self.bag_dir = Path(p["output_dir"]) / (p["bag_name"] or default_bag_name())
        self.dropped_messages = 0
        self.recorded_messages = 0
        self._failed_topics: set[str] = set()
        self._raw_subscriptions: dict[str, object] = {}
        self.exit_status = 0
        try:
            self._writer = BagWriter(
                self.bag_dir, chunk_size_bytes=p["chunk_size_bytes"], compression=p["compression"],
                max_bag_size_bytes=p["max_bag_size_bytes"], max_bag_duration_s=p["max_bag_duration_s"])
        except BagWriteError as error:
            raise ParameterError(f"output_dir, bag_name: cannot record to {self.bag_dir}: {error}") from error
        self.get_logger().info(f"recording to {self.bag_dir}")
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["discovery_period_s"], self.discover, clock=wall)
        if p["chunk_flush_period_s"] > 0:
            self.create_timer(p["chunk_flush_period_s"], self._flush, clock=wall)
        self.discover()

    @property
    def recorded_topics(self) -> list[str]:
        return sorted(self._raw_subscriptions)

    @property
    def topic_message_counts(self) -> dict[str, int]:
        """Messages written so far per topic."""
        return {topic: record.message_count for topic, record in self._writer.topics.items()}

    def discover(self) -> None:
        """Subscribe to every newly seen selected topic."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self._raw_subscriptions or topic in self._failed_topics or not self.selection.selects(topic):
                continue
            self._subscribe(topic, types[0])

    def _subscribe(self, topic: str, type_name: str) -> None:
        offers = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
        try:
            msg_type = message_class(type_name)
            self._writer.add_topic(topic, type_name, layout.qos_profiles_yaml([offered_profile(q) for q in offers]))
        except (ImportError, AttributeError, layout.MessageDefinitionError, ValueError) as error:
            self._failed_topics.add(topic)
            self.get_logger().warning(f"not recording {topic} ({type_name}): {error}")
            return
        self._raw_subscriptions[topic] = self.create_subscription(
            msg_type, topic, lambda data, t=topic, n=type_name: self._on_message(t, n, data),
            subscription_qos(offers), raw=True)
        self.get_logger().info(f"subscribed to {topic} [{type_name}]")

    def _on_message(self, topic: str, type_name: str, data: bytes) -> None:
        if self._writer.closed:
            self.dropped_messages += 1
            return
        try:
            self._writer.write(topic, type_name, data, self.get_clock().now().nanoseconds)
            self.recorded_messages += 1
        except BagWriteError as error:
            self.dropped_messages += 1
            self.get_logger().error(f"{error}; dropping data", throttle_duration_sec=5.0)

    def _flush(self) -> None:
        if self._writer.closed:
            return
        try:
            self._writer.flush()
        except BagWriteError as error:
            self.get_logger().error(str(error), throttle_duration_sec=5.0)

    def close_bag(self) -> Optional[layout.BagRecord]:
        """Finish the bag (idempotent); returns its description, or None when it could not be closed."""
        try:
            bag = self._writer.close()
        except BagWriteError as error:
            self.exit_status = EXIT_DATA_LOST
            self.get_logger().error(f"{error}: the bag is not closed ({self.dropped_messages} messages LOST before "
                                    f"that); bag_recover {self.bag_dir} reads what was written")
            return None
        if self.dropped_messages:
            self.exit_status = EXIT_DATA_LOST
            self.get_logger().error(f"bag {self.bag_dir}: {bag.message_count} messages, {self.dropped_messages} "
                                    "LOST (not written)")
        else:
            self.get_logger().info(f"bag {self.bag_dir}: {bag.message_count} messages")
        return bag

    def destroy_node(self) -> None:
        self.close_bag()
        super().destroy_node()


main = main_for(BagRecorderNode, "bag_recorder", RECORDER_PARAMETERS)

if __name__ == "__main__":
    main()
