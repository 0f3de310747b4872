"""``rerun_bridge`` node: the live Rerun view of the running graph, with the mapping ``bag_to_rrd`` uses.

Subscribes to every topic of :data:`iapf_bringup.bags.rerun_mapping.TOPIC_TYPES`, logs each message at the node's
clock (sim time with ``use_sim_time``) and sends it to the configured sinks: an ``.rrd`` file (headless, the
default), a running viewer (``viewer_url``) and/or a spawned viewer.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Optional

import rerun as rr
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from iapf_common.node_main import main_for
from iapf_common.node_parameters import declare_and_validate
from iapf_common.parameters import ParameterSpec
from iapf_bringup.bags.recorder import default_bag_name
from iapf_common.messages import message_class
from iapf_bringup.bags.rerun_mapping import MAPPING_PARAMETERS, TOPIC_TYPES, RerunMapper, blueprint, planner_parameters

APPLICATION_ID = "iapf_navigation"
LATCHED_TOPICS = ("/sim/world_markers", "/iapf/grid", "/iapf/global_path")

BRIDGE_PARAMETERS = MAPPING_PARAMETERS + [
    ParameterSpec("rrd_path", "bags/", "Save the live recording to this .rrd file; a name "
                  "ending in '/' gets <dir>/rerun_<date>.rrd; empty: no file.", live=False),
    ParameterSpec("viewer_url", "", "Stream to a running viewer at this gRPC URL, e.g. "
                  "rerun+http://127.0.0.1:9876/proxy; empty: none.", live=False),
    ParameterSpec("spawn_viewer", False, "Start a Rerun viewer process and stream to it.", live=False),
]


def _has_a_sink(values: Mapping) -> Optional[str]:
    if not (values["rrd_path"] or values["viewer_url"] or values["spawn_viewer"]):
        return "rrd_path, viewer_url and spawn_viewer: set at least one sink (all are empty/false)"
    return None


BRIDGE_RULES = [_has_a_sink]


def resolved_rrd_path(setting: str) -> Optional[Path]:
    if not setting:
        return None
    return Path(setting) / f"rerun_{default_bag_name()[len('rosbag2_'):]}.rrd" if setting.endswith("/") \
        else Path(setting)


class RerunBridgeNode(Node):
    """Maps the graph's topics to a Rerun recording while it runs."""

    def __init__(self, **kwargs) -> None:
        super().__init__("rerun_bridge", **kwargs)
        self.params = declare_and_validate(self, BRIDGE_PARAMETERS, BRIDGE_RULES)
        self.recording = rr.RecordingStream(APPLICATION_ID)
        self.rrd_path = resolved_rrd_path(self.params["rrd_path"])
        self._open_sinks()
        self.mapper = RerunMapper(self.recording, self.params, planner_parameters())
        self.logged_messages = 0
        for topic, type_name in TOPIC_TYPES.items():
            self.create_subscription(message_class(type_name), topic,
                                     lambda msg, t=topic: self._on_message(t, msg), self._qos_for(topic))

    def _open_sinks(self) -> None:
        sinks = []
        if self.rrd_path is not None:
            self.rrd_path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.rrd_path)))
        if self.params["viewer_url"]:
            sinks.append(rr.GrpcSink(self.params["viewer_url"]))
        if self.params["spawn_viewer"]:
            rr.spawn(connect=False)
            sinks.append(rr.GrpcSink())
        self.recording.set_sinks(*sinks, default_blueprint=blueprint())
        self.get_logger().info(f"Rerun sinks: {', '.join(type(s).__name__ for s in sinks)}"
                               + (f" ({self.rrd_path})" if self.rrd_path else ""))

    @staticmethod
    def _qos_for(topic: str) -> QoSProfile:
        if topic in LATCHED_TOPICS:
            return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
        return qos_profile_sensor_data

    def _on_message(self, topic: str, msg) -> None:
        self.mapper.handle(topic, msg, self.get_clock().now().nanoseconds)
        self.logged_messages += 1

    def destroy_node(self) -> None:
        self.recording.flush()
        self.recording.disconnect()
        super().destroy_node()


main = main_for(RerunBridgeNode, "rerun_bridge", BRIDGE_PARAMETERS)

if __name__ == "__main__":
    main()
