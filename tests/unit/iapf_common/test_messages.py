"""Type names and header stamps of serialized messages (no rclpy)."""
import struct

import pytest

from iapf_common.messages import MessageDefinitionError, header_stamp_ns, message_class, split_type_name


def test_type_names_in_both_forms_split_and_malformed_ones_are_clear_errors():
    assert split_type_name("sensor_msgs/msg/LaserScan") == ("sensor_msgs", "msg", "LaserScan")
    assert split_type_name("sensor_msgs/LaserScan") == ("sensor_msgs", "msg", "LaserScan")
    with pytest.raises(MessageDefinitionError, match="not a ROS message type name"):
        split_type_name("LaserScan")
    assert message_class("std_msgs/msg/Header").__name__ == "Header"


@pytest.mark.parametrize("encapsulation, order", [(b"\x00\x01\x00\x00", "<"), (b"\x00\x00\x00\x00", ">")])
def test_header_stamp_is_read_from_cdr_bytes_in_either_byte_order(encapsulation, order):
    serialized = encapsulation + struct.pack(f"{order}iI", 12, 345_000_000) + b"\x05\x00\x00\x00laser\x00"
    assert header_stamp_ns(serialized) == 12_345_000_000


def test_bytes_too_short_for_a_stamp_are_a_clear_error():
    with pytest.raises(ValueError, match="cannot hold a CDR header stamp"):
        header_stamp_ns(b"\x00\x01\x00\x00\x01\x00")
