"""rosbag2's MCAP layout, written without rosbag2: schema text, channel metadata, the ``rosbag2`` record.

What ``ros2 bag record -s mcap`` (rosbag2_storage_mcap, Jazzy) puts in a file, so that bags written here open
in ``ros2 bag info/play``, Foxglove, Rerun and ``mcap_ros2``:

- header profile ``ros2``; one schema per type, named ``pkg/msg/Type``, encoding ``ros2msg``, holding the
  full ``.msg`` text with every nested definition appended after a line of 80 ``=`` and ``MSG: pkg/Type``
  (rosbag2 ``LocalMessageDefinitionSource``: dependencies depth-first, sorted, each type once);
- channels with message encoding ``cdr`` and metadata ``offered_qos_profiles`` (YAML list of QoS profiles,
  metadata version 9: policy names as strings);
- a metadata record ``rosbag2`` with key ``serialized_metadata``: the bag's ``BagMetadata`` YAML, the same
  document as ``metadata.yaml`` without its ``rosbag2_bagfile_information`` top key.

Pure module: no rclpy, no message packages (the ``.msg`` files are read from ``$AMENT_PREFIX_PATH``).
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import yaml

from iapf_common.messages import MessageDefinitionError, split_type_name  # noqa: F401 (re-exported)

PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
STORAGE_IDENTIFIER = "mcap"
METADATA_RECORD_NAME = "rosbag2"
METADATA_RECORD_KEY = "serialized_metadata"
METADATA_FILE_NAME = "metadata.yaml"
METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
DEFINITION_DELIMITER = "=" * 80

INFINITE_DURATION_NS = 9223372036854775807
"""RMW_DURATION_INFINITE in nanoseconds (what rosbag2 writes as sec 9223372036, nsec 854775807)."""

PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"})

_MAX_NESTING_DEPTH = 50


def ament_prefixes() -> list[Path]:
    """The install prefixes listed in ``$AMENT_PREFIX_PATH``, in search order."""
    return [Path(entry) for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if entry]


def definition_file(type_name: str, prefixes: Optional[Sequence[Path]] = None) -> Path:
    """Path of ``share/<pkg>/<ns>/<Type>.msg`` in the first prefix that has it."""
    package, namespace, name = split_type_name(type_name)
    searched = list(ament_prefixes() if prefixes is None else prefixes)
    for prefix in searched:
        candidate = Path(prefix) / "share" / package / namespace / f"{name}.msg"
        if candidate.is_file():
            return candidate
    raise MessageDefinitionError(
        f"no definition of {type_name}: {package}/{namespace}/{name}.msg is in none of "
        f"{[str(p) for p in searched] or 'the (empty) AMENT_PREFIX_PATH'}")


def field_type_dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a ``.msg`` text as sorted ``pkg/Type`` names (constants skipped)."""
    found = set()
    for line in text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) < 2 or "=" in tokens[1]:
            continue
        base = re.split(r"[\[<]", tokens[0], maxsplit=1)[0]
        if not base or base in PRIMITIVE_TYPES:
            continue
        found.add(base if "/" in base else f"{package}/{base}")
    return sorted(found)


def full_message_definition(type_name: str, prefixes: Optional[Sequence[Path]] = None) -> str:
    """The ``ros2msg`` schema text of ``type_name`` with every nested definition, as rosbag2 writes it."""
    seen: set[str] = set()

    def append_recursive(name: str, depth: int) -> str:
        if depth > _MAX_NESTING_DEPTH:
            raise MessageDefinitionError(f"nesting deeper than {_MAX_NESTING_DEPTH} resolving {type_name}")
        text = definition_file(name, prefixes).read_text()
        result = text
        for dependency in field_type_dependencies(text, split_type_name(name)[0]):
            if dependency in seen:
                continue
            seen.add(dependency)
            result += f"\n{DEFINITION_DELIMITER}\nMSG: {dependency}\n" + append_recursive(dependency, depth + 1)
        return result

    return append_recursive(type_name, 0)


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile, policy names as in rmw's ``*_policy_to_str`` (what rosbag2 writes)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False


def _rmw_time(nanoseconds: int) -> dict[str, int]:
    if nanoseconds >= INFINITE_DURATION_NS:
        nanoseconds = INFINITE_DURATION_NS
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def qos_profiles_yaml(profiles: Sequence[QosProfile]) -> str:
    """The ``offered_qos_profiles`` text: a YAML list with rosbag2's keys, in rosbag2's order."""
    documents = [{
        "history": p.history,
        "depth": int(p.depth),
        "reliability": p.reliability,
        "durability": p.durability,
        "deadline": _rmw_time(p.deadline_ns),
        "lifespan": _rmw_time(p.lifespan_ns),
        "liveliness": p.liveliness,
        "liveliness_lease_duration": _rmw_time(p.liveliness_lease_duration_ns),
        "avoid_ros_namespace_conventions": bool(p.avoid_ros_namespace_conventions),
    } for p in profiles]
    return yaml.safe_dump(documents, sort_keys=False, default_flow_style=False) if documents else ""


def parse_qos_profiles(text: str) -> list[QosProfile]:
    """Inverse of :func:`qos_profiles_yaml` (also accepts the integer policies of metadata version <= 8)."""
    if not text or not text.strip():
        return []
    legacy = {
        "history": {1: "keep_last", 2: "keep_all"},
        "reliability": {1: "reliable", 2: "best_effort"},
        "durability": {1: "transient_local", 2: "volatile"},
        "liveliness": {1: "automatic", 3: "manual_by_topic"},
    }
    profiles = []
    for entry in yaml.safe_load(text) or []:
        policies = {key: (table.get(entry.get(key), "system_default") if isinstance(entry.get(key), int)
                          else str(entry.get(key, "system_default"))) for key, table in legacy.items()}

        def nanoseconds(key: str) -> int:
            value = entry.get(key) or {}
            return int(value.get("sec", 0)) * 1_000_000_000 + int(value.get("nsec", 0))

        profiles.append(QosProfile(
            depth=int(entry.get("depth", 0)), deadline_ns=nanoseconds("deadline"),
            lifespan_ns=nanoseconds("lifespan"), liveliness_lease_duration_ns=nanoseconds("liveliness_lease_duration"),
            avoid_ros_namespace_conventions=bool(entry.get("avoid_ros_namespace_conventions", False)), **policies))
    return profiles


@dataclass
class TopicRecord:
    """A recorded topic as ``topics_with_message_count`` lists it."""

    name: str
    type_name: str
    offered_qos_profiles: str = ""
    message_count: int = 0
    serialization_format: str = MESSAGE_ENCODING
    type_description_hash: str = ""


@dataclass
class FileRecord:
    """One ``.mcap`` file of a bag as ``files`` lists it (path relative to the bag directory)."""

    path: str
    starting_time_ns: int = 0
    duration_ns: int = 0
    message_count: int = 0


@dataclass
class BagRecord:
    """The whole bag: what ``metadata.yaml`` and the ``rosbag2`` record describe."""

    topics: list[TopicRecord] = field(default_factory=list)
    files: list[FileRecord] = field(default_factory=list)

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    @property
    def starting_time_ns(self) -> int:
        counted = [f for f in self.files if f.message_count]
        return min((f.starting_time_ns for f in counted), default=0)

    @property
    def duration_ns(self) -> int:
        counted = [f for f in self.files if f.message_count]
        end = max((f.starting_time_ns + f.duration_ns for f in counted), default=0)
        return end - self.starting_time_ns if counted else 0


def bag_metadata(bag: BagRecord) -> dict:
    """rosbag2 ``BagMetadata`` (version 9) as a plain mapping, keys in rosbag2's order."""
    return {
        "version": METADATA_VERSION,
        "storage_identifier": STORAGE_IDENTIFIER,
        "duration": {"nanoseconds": int(bag.duration_ns)},
        "starting_time": {"nanoseconds_since_epoch": int(bag.starting_time_ns)},
        "message_count": int(bag.message_count),
        "topics_with_message_count": [{
            "topic_metadata": {
                "name": t.name,
                "type": t.type_name,
                "serialization_format": t.serialization_format,
                "offered_qos_profiles": t.offered_qos_profiles,
                "type_description_hash": t.type_description_hash,
            },
            "message_count": int(t.message_count),
        } for t in bag.topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in bag.files],
        "files": [{
            "path": f.path,
            "starting_time": {"nanoseconds_since_epoch": int(f.starting_time_ns)},
            "duration": {"nanoseconds": int(f.duration_ns)},
            "message_count": int(f.message_count),
        } for f in bag.files],
        "custom_data": None,
        "ros_distro": ROS_DISTRO,
    }


def metadata_record(bag: BagRecord) -> dict[str, str]:
    """Contents of the MCAP metadata record named ``rosbag2``."""
    return {METADATA_RECORD_KEY: yaml.safe_dump(bag_metadata(bag), sort_keys=False)}


def metadata_yaml_text(bag: BagRecord) -> str:
    """The ``metadata.yaml`` file of a bag directory."""
    return yaml.safe_dump({"rosbag2_bagfile_information": bag_metadata(bag)}, sort_keys=False)
