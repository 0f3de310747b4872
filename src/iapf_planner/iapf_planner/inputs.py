"""The planner's inputs between two steps: readings from sensor messages, applied in one fixed order.

Messages arrive in whatever order the processes and the executor deliver them, and the pipeline's state (pose
fusion, obstacle tracking) depends on the order it is fed in. So the node does not feed a message when it
arrives: it converts it to a :class:`Reading` and queues it, and before each step :meth:`InputQueue.apply`
feeds everything queued sorted by stamp and, within one stamp, in :data:`KINDS` order (the headless loop's:
odometry, UWB Tag0, goal, UWB Tag1, scan), arrival order last. A step then depends only on which readings
came before it, not on how they interleaved, and a recorded run can be re-run exactly from its bag
(:mod:`iapf_bringup.bags.bag_replan` feeds the same queue).

The converters read message fields by name only (duck typing), so they take rclpy messages and the ones
``mcap_ros2`` decodes from a bag alike; no message types are imported here.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from iapf_common.frames import yaw_from_quaternion
from iapf_planner.guidance.occupancy_grid import GridGeometry, SiteMap
from iapf_planner.pipeline import NavigationPipeline, ScanReading

KINDS = ("odom", "tag0", "goal", "tag1", "scan")
"""Application order of readings with the same stamp."""


@dataclass(frozen=True)
class Reading:
    """One input of the pipeline: its kind, stamp (integer ns) and the arguments of ``NavigationPipeline.on_*``."""

    kind: str
    t_ns: int
    arguments: tuple

    @property
    def t_s(self) -> float:
        return self.t_ns * 1e-9


def stamp_ns(stamp: Any) -> int:
    """A ``builtin_interfaces/Time`` in integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def odometry_reading(message: Any) -> Reading:
    """nav_msgs/Odometry: odom-frame position, heading and forward speed."""
    pose, q = message.pose.pose, message.pose.pose.orientation
    t_ns = stamp_ns(message.header.stamp)
    return Reading("odom", t_ns, (t_ns * 1e-9, (pose.position.x, pose.position.y),
                                  yaw_from_quaternion(q.x, q.y, q.z, q.w), message.twist.twist.linear.x))


def tag0_reading(message: Any) -> Reading:
    """geometry_msgs/PoseWithCovarianceStamped of UWB Tag0: position and its 2x2 covariance."""
    position = message.pose.pose.position
    covariance = np.asarray(message.pose.covariance, dtype=float).reshape(6, 6)[:2, :2]
    t_ns = stamp_ns(message.header.stamp)
    return Reading("tag0", t_ns, (t_ns * 1e-9, (position.x, position.y), covariance))


def tag1_reading(message: Any) -> Reading:
    """geometry_msgs/PoseWithCovarianceStamped of UWB Tag1 (the pedestrian): position."""
    position = message.pose.pose.position
    t_ns = stamp_ns(message.header.stamp)
    return Reading("tag1", t_ns, (t_ns * 1e-9, (position.x, position.y)))


def goal_reading(message: Any) -> Reading:
    """geometry_msgs/PoseStamped goal: position."""
    t_ns = stamp_ns(message.header.stamp)
    return Reading("goal", t_ns, (t_ns * 1e-9, (message.pose.position.x, message.pose.position.y)))


def scan_reading(message: Any) -> Reading:
    """sensor_msgs/LaserScan as a :class:`~iapf_planner.pipeline.ScanReading`."""
    t_ns = stamp_ns(message.header.stamp)
    return Reading("scan", t_ns, (ScanReading(t_ns * 1e-9, np.asarray(message.ranges, dtype=float),
                                              message.angle_min, message.angle_increment, message.range_min,
                                              message.range_max, message.angle_max),))


def site_map_from_message(message: Any) -> SiteMap:
    """A ``/map`` message as a :class:`SiteMap`; ValueError when it is not an axis-aligned grid in ``map``."""
    info, origin = message.info, message.info.origin
    if message.header.frame_id != "map":
        raise ValueError(f"frame_id {message.header.frame_id!r}, expected 'map'")
    if abs(origin.orientation.z) > 1e-6 or abs(origin.orientation.x) > 1e-6 or abs(origin.orientation.y) > 1e-6:
        raise ValueError("a rotated map origin is not supported")
    if len(message.data) != info.width * info.height:
        raise ValueError(f"{len(message.data)} cells for {info.width} x {info.height}")
    geometry = GridGeometry(np.array([origin.position.x, origin.position.y]), float(info.resolution), info.width,
                            info.height)
    return SiteMap(geometry, np.asarray(message.data, dtype=np.int16).reshape(info.height, info.width))


CONVERTERS: dict[str, Callable[[Any], Reading]] = {
    "odom": odometry_reading, "tag0": tag0_reading, "goal": goal_reading, "tag1": tag1_reading,
    "scan": scan_reading}


class InputQueue:
    """Readings waiting for the next step; ``stamps_ns[kind]``: the stamp of the latest one applied (None: none
    yet), what the planner reports it stepped on."""

    def __init__(self) -> None:
        self._pending: list[tuple[int, int, int, Reading]] = []
        self._arrivals = itertools.count()
        self.stamps_ns: dict[str, Optional[int]] = {kind: None for kind in KINDS}

    def add(self, reading: Reading) -> None:
        self._pending.append((reading.t_ns, KINDS.index(reading.kind), next(self._arrivals), reading))

    def pending_ns(self, kind: str) -> list[int]:
        """The stamps of the queued readings of ``kind``."""
        return [item[0] for item in self._pending if item[3].kind == kind]

    def apply(self, pipeline: NavigationPipeline) -> list[tuple[Reading, Optional[str]]]:
        """Feed every queued reading to ``pipeline`` in the fixed order; each scan with why it was rejected
        (None: used)."""
        pending, self._pending = sorted(self._pending, key=lambda item: item[:3]), []
        scans = []
        for _, _, _, reading in pending:
            problem = getattr(pipeline, f"on_{_METHODS[reading.kind]}")(*reading.arguments)
            if reading.kind == "scan":
                scans.append((reading, problem))
            self.stamps_ns[reading.kind] = reading.t_ns
        return scans


_METHODS = {"odom": "odometry", "tag0": "tag0_fix", "goal": "goal", "tag1": "tag1_fix", "scan": "scan"}


def stamps_s(stamps_ns: dict[str, Optional[int]], topics: dict[str, str]) -> dict[str, Optional[float]]:
    """``{topic: stamp in s or None}`` of the latest applied reading of each kind (``topics``: kind -> topic)."""
    return {topics[kind]: None if t_ns is None else t_ns * 1e-9 for kind, t_ns in stamps_ns.items() if kind in topics}
