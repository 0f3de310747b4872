"""Message classes by type name and the header stamp of a serialized message, for generic subscribers.

No rclpy: the recorder, the player, the Rerun bridge and sim_world's sensor lockstep resolve ``pkg/msg/Type``
names with :func:`message_class`; :func:`header_stamp_ns` reads ``header.stamp`` from CDR bytes without
deserializing the rest (a LaserScan's 360 ranges are not needed to know when it was taken).
"""
from __future__ import annotations

import importlib
import re
import struct

_ROS_NAME = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$")
_ENCAPSULATION_BYTES = 4
_LITTLE_ENDIAN_KINDS = (1, 3)  # CDR_LE, PL_CDR_LE (the second byte of the encapsulation header)


class MessageDefinitionError(LookupError):
    """A type name is malformed or its ``.msg`` file (or a nested one) cannot be found."""


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (package, interface namespace, type)."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise MessageDefinitionError(f"not a ROS message type name: {type_name!r} (expected pkg/msg/Type)")
    package, namespace, name = match.groups()
    return package, namespace or "msg", name


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` (ImportError/AttributeError if the package is not installed)."""
    package, namespace, name = split_type_name(type_name)
    return getattr(importlib.import_module(f"{package}.{namespace}"), name)


def header_stamp_ns(serialized: bytes) -> int:
    """``header.stamp`` in nanoseconds of a CDR-serialized message whose first field is a std_msgs/Header
    (LaserScan, Range, Odometry, PoseWithCovarianceStamped, ...): int32 sec then uint32 nanosec right after the
    4-byte encapsulation header."""
    if len(serialized) < _ENCAPSULATION_BYTES + 8:
        raise ValueError(f"{len(serialized)} bytes cannot hold a CDR header stamp")
    order = "<" if serialized[1] in _LITTLE_ENDIAN_KINDS else ">"
    sec, nanosec = struct.unpack_from(f"{order}iI", serialized, _ENCAPSULATION_BYTES)
    return sec * 1_000_000_000 + nanosec
