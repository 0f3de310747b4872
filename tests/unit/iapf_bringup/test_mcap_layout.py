"""rosbag2 MCAP layout: definition text, QoS YAML, metadata documents (no rclpy)."""
import yaml
import pytest
from mcap_ros2._dynamic import generate_dynamic

from iapf_bringup.bags import mcap_layout as layout


def test_laserscan_definition_has_nested_blocks_in_rosbag2_order():
    text = layout.full_message_definition("sensor_msgs/msg/LaserScan")
    blocks = text.split("\n" + "=" * 80 + "\n")
    headers = [block.splitlines()[0] for block in blocks[1:]]
    assert headers == ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    assert "float32[] ranges" in blocks[0]


def test_definition_lists_each_nested_type_once_depth_first():
    text = layout.full_message_definition("visualization_msgs/msg/MarkerArray")
    headers = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert len(headers) == len(set(headers))
    assert headers[0] == "MSG: visualization_msgs/Marker"
    for nested in ("geometry_msgs/Pose", "geometry_msgs/Point", "std_msgs/ColorRGBA", "builtin_interfaces/Duration",
                   "sensor_msgs/CompressedImage", "visualization_msgs/UVCoordinate", "visualization_msgs/MeshFile"):
        assert f"MSG: {nested}" in headers


@pytest.mark.parametrize("type_name", ["sensor_msgs/msg/LaserScan", "nav_msgs/msg/Odometry",
                                       "visualization_msgs/msg/MarkerArray", "diagnostic_msgs/msg/DiagnosticArray",
                                       "sensor_msgs/msg/JointState", "rosgraph_msgs/msg/Clock"])
def test_independent_parser_builds_a_decoder_from_the_text(type_name):
    decoders = generate_dynamic(type_name, layout.full_message_definition(type_name))
    assert type_name in decoders


def test_dependencies_skip_primitives_constants_and_comments():
    text = "uint8 KIND=1\nHeader header  # stamp\nfloat64[36] covariance\ngeometry_msgs/Point[] points\n# Foo bar\n"
    assert layout.field_type_dependencies(text, "nav_msgs") == ["geometry_msgs/Point", "nav_msgs/Header"]


def test_unknown_or_malformed_type_names_are_clear_errors():
    with pytest.raises(layout.MessageDefinitionError, match="no definition of nope_msgs/msg/Thing"):
        layout.full_message_definition("nope_msgs/msg/Thing")
    with pytest.raises(layout.MessageDefinitionError, match="not a ROS message type name"):
        layout.split_type_name("LaserScan")


def test_qos_yaml_has_rosbag2_keys_and_infinite_durations_round_trip():
    profile = layout.QosProfile(depth=5, reliability="best_effort", durability="transient_local",
                                deadline_ns=layout.INFINITE_DURATION_NS, lifespan_ns=1_500_000_000)
    text = layout.qos_profiles_yaml([profile])
    entry = yaml.safe_load(text)[0]
    assert list(entry) == ["history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
                           "liveliness_lease_duration", "avoid_ros_namespace_conventions"]
    assert entry["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    assert entry["lifespan"] == {"sec": 1, "nsec": 500000000}
    assert layout.parse_qos_profiles(text) == [profile]


def test_legacy_integer_qos_policies_are_read():
    text = "- history: 1\n  depth: 3\n  reliability: 2\n  durability: 1\n  liveliness: 1\n"
    (profile,) = layout.parse_qos_profiles(text)
    assert (profile.reliability, profile.durability, profile.depth) == ("best_effort", "transient_local", 3)


def test_metadata_documents_count_and_time_range():
    bag = layout.BagRecord(
        topics=[layout.TopicRecord("/scan", "sensor_msgs/msg/LaserScan", "", 3)],
        files=[layout.FileRecord("b_0.mcap", 1_000, 500, 2), layout.FileRecord("b_1.mcap", 2_000, 0, 1)])
    info = yaml.safe_load(layout.metadata_yaml_text(bag))["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 3
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_000
    assert info["duration"]["nanoseconds"] == 1_000
    assert info["relative_file_paths"] == ["b_0.mcap", "b_1.mcap"]
    assert yaml.safe_load(layout.metadata_record(bag)["serialized_metadata"]) == info
