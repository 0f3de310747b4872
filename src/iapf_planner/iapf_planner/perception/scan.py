"""Planar laser scan -> obstacle points in the map frame (the paper's Delta-1A lidar input, Section 6.4).

The selection of the valid returns is a loop compiled with numba (``@numba.njit(cache=True)``): at 200x real
time (500 us per closed-loop step) the per-call overhead of the half dozen numpy mask operations it takes as
array expressions on a 360-beam scan counted. The trigonometry stays in numpy (its vectorised sin/cos).
"""
from __future__ import annotations

import math
from typing import Sequence

import numba
import numpy as np


def scan_to_points(ranges: Sequence[float], angle_min_rad: float, angle_increment_rad: float, range_min_m: float,
                   range_max_m: float, laser_pose_xyyaw: Sequence[float]) -> np.ndarray:
    """Map-frame points (N, 2) of the valid returns of a scan taken from ``laser_pose_xyyaw`` (x_m, y_m, yaw_rad).

    Returns outside ``[range_min_m, range_max_m]`` and NaN/inf returns (no echo) are dropped. Raises
    ValueError for a malformed scan description (non-finite angles or pose, ranges not 1-D, bad limits).
    """
    ranges = np.asarray(ranges, dtype=float)
    if ranges.ndim != 1:
        raise ValueError(f"scan_to_points: ranges must be 1-D, got shape {ranges.shape}")
    pose = np.asarray(laser_pose_xyyaw, dtype=float)
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ValueError(f"scan_to_points: laser pose must be 3 finite numbers (x, y, yaw), got {laser_pose_xyyaw!r}")
    scalars = (angle_min_rad, angle_increment_rad, range_min_m, range_max_m)
    if not all(math.isfinite(value) for value in scalars):
        raise ValueError(f"scan_to_points: scan angles and limits must be finite, got {scalars!r}")
    if not 0.0 <= range_min_m <= range_max_m:
        raise ValueError(f"scan_to_points: need 0 <= range_min ({range_min_m}) <= range_max ({range_max_m})")
    index, distance, _ = scan_returns(np.ascontiguousarray(ranges), float(range_min_m), float(range_max_m), False)
    bearing = pose[2] + angle_min_rad + angle_increment_rad * index
    return np.column_stack([pose[0] + distance * np.cos(bearing), pose[1] + distance * np.sin(bearing)])


@numba.njit(cache=True)
def scan_returns(ranges, range_min_m, range_max_m, too_close_at_min, beyond_at_max=False):
    """Beam indices, distances (m) and whether each is a return within ``[range_min_m, range_max_m]``, in beam
    order, of those returns; with ``too_close_at_min`` also the REP-117 ``-inf`` readings (closer than
    range_min), at ``range_min_m``; with ``beyond_at_max`` also the readings beyond range_max (``+inf``: free
    space, REP-117), at ``range_max_m``. NaN is no return."""
    index, distance = np.empty(len(ranges), dtype=np.int64), np.empty(len(ranges))
    returned = np.empty(len(ranges), dtype=np.bool_)
    count = 0
    for beam in range(len(ranges)):
        reading = ranges[beam]
        if math.isfinite(reading) and range_min_m <= reading <= range_max_m:
            index[count], distance[count], returned[count] = beam, reading, True
            count += 1
        elif too_close_at_min and reading == -math.inf:
            index[count], distance[count], returned[count] = beam, range_min_m, False
            count += 1
        elif beyond_at_max and reading > range_max_m:
            index[count], distance[count], returned[count] = beam, range_max_m, False
            count += 1
    return index[:count], distance[:count], returned[:count]
