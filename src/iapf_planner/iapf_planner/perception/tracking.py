"""Velocity and acceleration of moving obstacles from successive scans (inputs V_obs, a_obs of Eqs 23-26).

Each scan's points are clustered (single linkage within ``cluster_distance_m``); cluster centroids are
associated greedily, nearest first, with the previous scan's tracks within ``gate_m``. A matched track's
velocity and acceleration are exponentially smoothed finite differences of its centroid. Clusters wider than
``max_extent_m`` are walls or large static structures: their visible part, hence their centroid, shifts as
the robot moves, so they are kept static. New and wide clusters have zero velocity and acceleration.

With confirmation on (:class:`Confirmation`), a cluster moves only once its centroid went one way over the window
(:func:`_confirmed`) and the scans leave evidence of motion (:func:`_free_space_fractions`): some of its points
stand where the scan at the window's start saw free space, or some old points around it stand where the newest
scan sees free space. The second test is what tells a walker from static clutter. Behind thin obstacles,
occlusion changes which part of a static cluster is visible, so its centroid can travel one way for a whole
window; but what comes into view was hidden before, and what goes out of view is hidden now, never seen free.
The test needs each scan placed where it was taken (the pipeline extrapolates the odometry to the scan's stamp):
a scan turned by a few degrees puts every object's edge into free space.
:func:`assign_tag_motion` overrides the estimate (velocity and acceleration) near a UWB tag carried by a
pedestrian (Tag1, Section 6.3).

The clustering, the per-cluster centroids and extents and the association with its smoothing are loops
compiled with numba (``@numba.njit(cache=True)``): a scan has one to a few hundred points, and at 200x real
time (500 us per closed-loop step) the per-call overhead of the dozens of numpy operations the same work takes
as array expressions (a k-d tree query, union-find rounds, weighted bincounts, a sorted pair list) dominated
the step. Sums run in point order, as numpy's bincount did, so the centroids are the same floats.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import math

import numba
import numpy as np


@dataclass(frozen=True)
class TrackedPoints:
    """Per-point velocity and acceleration (N, 2) of one scan's points and each point's cluster (-1: non-finite)."""

    velocity_xy: np.ndarray
    accel_xy: np.ndarray
    cluster: np.ndarray


def cluster_points(points_xy: np.ndarray, cluster_distance_m: float) -> np.ndarray:
    """Cluster label per point: single linkage with links no longer than ``cluster_distance_m``.

    Labels count from 0 in the order of each cluster's first point. Candidate links come from a grid of cells
    a little wider than ``cluster_distance_m`` (any point order), joined by union-find with each cluster rooted
    at its smallest index. Raises ValueError for non-finite points or a distance that is not > 0.
    """
    points = np.ascontiguousarray(points_xy, dtype=float).reshape(-1, 2)
    if not np.isfinite(points).all():
        raise ValueError("cluster_points: points must be finite")
    if not cluster_distance_m > 0.0:
        raise ValueError(f"cluster_points: cluster_distance_m must be > 0, got {cluster_distance_m!r}")
    return _cluster_labels(points, float(cluster_distance_m))


_CELL_WIDENING = 1.0 + 1e-9
"""Grid cells are ``cluster_distance_m`` times this wide, so the rounding of ``x / cell`` can never put two
linked points two cells apart."""


@numba.njit(cache=True)
def _cluster_labels(points, cluster_distance_m):
    """:func:`cluster_points` of a contiguous ``(N, 2)`` array: a link is a pair with squared distance
    ``<= cluster_distance_m**2``. Points sorted by grid cell (x cell, then y cell) are compared with the
    later points of their own cell and cell ``(x, y + 1)`` (one run of the order) and with the cells
    ``(x + 1, y - 1 .. y + 1)`` (a second run, whose start only moves forward with the rank), which covers every
    pair in neighbouring cells once."""
    count = len(points)
    cell = cluster_distance_m * _CELL_WIDENING
    keys = np.empty(count, dtype=np.int64)
    for i in range(count):
        keys[i] = (np.int64(math.floor(points[i, 0] / cell)) << 32) + np.int64(math.floor(points[i, 1] / cell))
    order = np.argsort(keys)
    sorted_keys = keys[order]
    roots = np.arange(count)
    limit_sq = cluster_distance_m * cluster_distance_m
    next_column = 0
    for rank in range(count):
        i = order[rank]
        root_i = _root(roots, i)
        key = sorted_keys[rank]
        while next_column < count and sorted_keys[next_column] < key + (1 << 32) - 1:
            next_column += 1
        for first, last in ((rank + 1, key + 1), (next_column, key + (1 << 32) + 1)):
            for other in range(first, count):
                if sorted_keys[other] > last:
                    break
                j = order[other]
                dx, dy = points[j, 0] - points[i, 0], points[j, 1] - points[i, 1]
                if dx * dx + dy * dy <= limit_sq:
                    root_j = _root(roots, j)
                    if root_j != root_i:
                        roots[max(root_i, root_j)] = min(root_i, root_j)
                        root_i = min(root_i, root_j)
    labels = np.empty(count, dtype=np.int64)
    clusters = 0
    for i in range(count):
        root = _root(roots, i)
        if root == i:
            labels[i] = clusters
            clusters += 1
        else:
            labels[i] = labels[root]
    return labels


@numba.njit(cache=True)
def _root(roots, index):
    """Root of ``index`` in the union-find forest ``roots`` (every root is its tree's smallest index), halving
    the path on the way."""
    while roots[index] != index:
        roots[index] = roots[roots[index]]
        index = roots[index]
    return index


@numba.njit(cache=True)
def _cluster_shapes(points, labels, count):
    """Centroid ``(count, 2)`` (coordinates summed in point order) and extent ``(count,)`` (largest distance of
    a point from its centroid) of each of the ``count`` clusters."""
    sums = np.zeros((count, 2))
    sizes = np.zeros(count)
    for i in range(len(points)):
        sums[labels[i], 0] += points[i, 0]
        sums[labels[i], 1] += points[i, 1]
        sizes[labels[i]] += 1.0
    centroids = np.empty((count, 2))
    for k in range(count):
        centroids[k, 0] = sums[k, 0] / max(sizes[k], 1.0)
        centroids[k, 1] = sums[k, 1] / max(sizes[k], 1.0)
    extent = np.zeros(count)
    for i in range(len(points)):
        k = labels[i]
        extent[k] = max(extent[k], math.hypot(points[i, 0] - centroids[k, 0], points[i, 1] - centroids[k, 1]))
    return centroids, extent


@numba.njit(cache=True)
def _smoothed_motion(centroids, extent, old_centroids, old_velocity, old_accel, dt, gate_m, smoothing, max_extent_m):
    """Velocity and acceleration ``(count, 2)`` of the clusters ``centroids`` after ``dt`` s (zeros unless
    ``dt > 0``) and each cluster's previous track (-1: none). Clusters are matched greedily to the previous
    tracks, nearest centroid pair first (ties in row-major pair order), within ``gate_m``; a matched cluster no
    wider than ``max_extent_m`` gets the exponentially smoothed finite differences of its track."""
    count, tracks = len(centroids), len(old_centroids)
    velocity, accel = np.zeros((count, 2)), np.zeros((count, 2))
    track = np.full(count, -1, dtype=np.int64)
    if not dt > 0.0:
        return velocity, accel, track
    pair_distance = np.empty(count * tracks)
    pair_index = np.empty(count * tracks, dtype=np.int64)
    pairs = 0
    for new in range(count):
        for old in range(tracks):
            distance = math.hypot(centroids[new, 0] - old_centroids[old, 0], centroids[new, 1] - old_centroids[old, 1])
            if distance <= gate_m:
                pair_distance[pairs], pair_index[pairs] = distance, new * tracks + old
                pairs += 1
    matched, taken = np.zeros(count, dtype=np.bool_), np.zeros(tracks, dtype=np.bool_)
    for rank in np.argsort(pair_distance[:pairs], kind="mergesort"):
        new, old = divmod(pair_index[rank], tracks)
        if matched[new] or taken[old]:
            continue
        matched[new], taken[old] = True, True
        track[new] = old
        if not 2.0 * extent[new] <= max_extent_m:
            continue
        for axis in range(2):
            raw_velocity = (centroids[new, axis] - old_centroids[old, axis]) / dt
            velocity[new, axis] = old_velocity[old, axis] + smoothing * (raw_velocity - old_velocity[old, axis])
            raw_accel = (velocity[new, axis] - old_velocity[old, axis]) / dt
            accel[new, axis] = old_accel[old, axis] + smoothing * (raw_accel - old_accel[old, axis])
    return velocity, accel, track


@numba.njit(cache=True)
def _confirmed(centroids, track, old_history, old_count, min_speed_mps, min_straightness, history_t, t_s):
    """Each cluster's centroid history ``(count, K, 2)`` (newest last) and count, carried along its track, and
    whether it is confirmed moving: a full history whose net displacement is at least ``min_speed_mps`` times
    its time span and ``min_straightness`` of the path along it (a static cluster's centroid jitters as its
    visible part changes; a walker's goes one way). ``history_t`` (K,) holds the times of the newest ``K`` scans,
    newest last."""
    count, size = len(centroids), old_history.shape[1]
    history = np.zeros((count, size, 2))
    filled = np.zeros(count, dtype=np.int64)
    moving = np.zeros(count, dtype=np.bool_)
    for k in range(count):
        if track[k] >= 0:
            history[k, :size - 1] = old_history[track[k], 1:]
            filled[k] = min(old_count[track[k]] + 1, size)
        else:
            filled[k] = 1
        history[k, size - 1] = centroids[k]
        if filled[k] < size:
            continue
        path = 0.0
        for i in range(size - 1):
            path += math.hypot(history[k, i + 1, 0] - history[k, i, 0], history[k, i + 1, 1] - history[k, i, 1])
        net = math.hypot(history[k, size - 1, 0] - history[k, 0, 0], history[k, size - 1, 1] - history[k, 0, 1])
        span = t_s - history_t[0]
        moving[k] = span > 0.0 and net >= min_speed_mps * span and net >= min_straightness * path
    return history, filled, moving


@dataclass(frozen=True)
class Viewpoint:
    """Where a scan was taken from (``sensor_xy``, in the tracker's frame), its beam spacing and its range limit:
    what the free-space test needs to know which space the scan saw empty."""

    sensor_xy: tuple[float, float]
    angle_increment_rad: float
    range_max_m: float


@numba.njit(cache=True)
def _bearing_bin(dx, dy, angle_increment_rad, bins):
    """The bin of ``angle_increment_rad`` (counted from -pi) of the bearing of the offset ``(dx, dy)``."""
    return min(int((math.atan2(dy, dx) + math.pi) / angle_increment_rad), bins - 1)


@numba.njit(cache=True)
def _free_ranges(points, sensor_xy, angle_increment_rad, range_max_m):
    """Per bearing bin (:func:`_bearing_bin`), the range up to which the scan of ``points`` taken from
    ``sensor_xy`` saw free space: its nearest return in the bin, ``range_max_m`` where it had none."""
    bins = int(math.ceil(2.0 * math.pi / angle_increment_rad))
    free = np.full(bins, range_max_m)
    for i in range(len(points)):
        dx, dy = points[i, 0] - sensor_xy[0], points[i, 1] - sensor_xy[1]
        b = _bearing_bin(dx, dy, angle_increment_rad, bins)
        free[b] = min(free[b], math.hypot(dx, dy))
    return free


@numba.njit(cache=True)
def _in_free_space(x, y, sensor_xy, free, angle_increment_rad, tolerance_m, tolerance_per_m):
    """Whether ``(x, y)`` lies short of what the scan of ``free`` (:func:`_free_ranges`) saw by more than
    ``tolerance_m + tolerance_per_m * range`` in its bearing bin and both neighbours (a beam grazing an edge
    must not count)."""
    dx, dy = x - sensor_xy[0], y - sensor_xy[1]
    distance = math.hypot(dx, dy)
    bins = len(free)
    b = _bearing_bin(dx, dy, angle_increment_rad, bins)
    seen_free = min(free[(b - 1) % bins], free[b], free[(b + 1) % bins])
    return distance < seen_free - tolerance_m - tolerance_per_m * distance


@numba.njit(cache=True)
def _free_space_fractions(points, labels, candidate, centroids, sensor_xy, old_points, old_sensor_xy,
                          angle_increment_rad, range_max_m, reach_m, tolerance_m, tolerance_per_m):
    """Per candidate cluster (0 elsewhere): the fraction of its points in space the old scan saw free, and of
    the old points within ``reach_m[k]`` of its centroid (``centroids``, :func:`_cluster_shapes`) in space the new
    scan sees free. A moving body leaves
    such evidence in front of or behind it; a static cluster whose visible part changes with occlusion does
    not (what appears was hidden before, what disappears is hidden now)."""
    count = len(candidate)
    old_free = _free_ranges(old_points, old_sensor_xy, angle_increment_rad, range_max_m)
    new_free = _free_ranges(points, sensor_xy, angle_increment_rad, range_max_m)
    entered, total = np.zeros(count), np.zeros(count)
    for i in range(len(points)):
        k = labels[i]
        if candidate[k]:
            total[k] += 1.0
            entered[k] += _in_free_space(points[i, 0], points[i, 1], old_sensor_xy, old_free, angle_increment_rad,
                                         tolerance_m, tolerance_per_m)
    left, near = np.zeros(count), np.zeros(count)
    for k in range(count):
        if not candidate[k]:
            continue
        for j in range(len(old_points)):
            if math.hypot(old_points[j, 0] - centroids[k, 0], old_points[j, 1] - centroids[k, 1]) <= reach_m[k]:
                near[k] += 1.0
                left[k] += _in_free_space(old_points[j, 0], old_points[j, 1], sensor_xy, new_free,
                                          angle_increment_rad, tolerance_m, tolerance_per_m)
    for k in range(count):
        entered[k] /= max(total[k], 1.0)
        left[k] /= max(near[k], 1.0)
    return entered, left


@dataclass(frozen=True)
class Confirmation:
    """When a tracked cluster counts as moving (``scans`` >= 2; fewer: every matched cluster does).

    Over the newest ``scans`` scans its centroid must have gone at least ``speed_mps`` times the time span, and
    at least ``straightness`` of the path along the centroids; and at least ``free_fraction`` of its points must
    lie in space the oldest of those scans saw free, or of the old points around it in space the newest sees
    free (:func:`_free_space_fractions`, by more than ``free_tolerance_m + free_tolerance_per_m * range``).
    """

    scans: int = 0
    speed_mps: float = 0.1
    straightness: float = 0.6
    free_tolerance_m: float = 0.05
    free_tolerance_per_m: float = 0.02
    free_fraction: float = 0.2


class ObstacleTracker:
    """Nearest-neighbour tracker of point clusters over successive scans; the velocity and acceleration of a
    cluster not confirmed moving (:class:`Confirmation`) are zero."""

    def __init__(self, cluster_distance_m: float, gate_m: float, smoothing: float, max_extent_m: float,
                 confirmation: Confirmation = Confirmation()):
        self._cluster_distance_m = cluster_distance_m
        self._gate_m = gate_m
        self._smoothing = smoothing
        self._max_extent_m = max_extent_m
        self._confirmation = confirmation
        self.reset()

    def reset(self) -> None:
        self._t_s = None
        self._centroids = np.zeros((0, 2))
        self._velocity = np.zeros((0, 2))
        self._accel = np.zeros((0, 2))
        size = max(self._confirmation.scans, 1)
        self._history = np.zeros((0, size, 2))
        self._history_count = np.zeros(0, dtype=np.int64)
        self._history_t = np.full(size, -np.inf)
        self._scans = deque(maxlen=size)

    def _confirm(self, t_s: float, points_xy: np.ndarray, labels: np.ndarray, extent: np.ndarray,
                 viewpoint: Viewpoint, centroids: np.ndarray, track: np.ndarray, velocity: np.ndarray,
                 accel: np.ndarray) -> None:
        """Zero the velocity and acceleration of the clusters not confirmed moving (in place)."""
        c = self._confirmation
        self._history_t = np.append(self._history_t[1:], t_s)
        self._history, self._history_count, moving = _confirmed(
            centroids, track, self._history, self._history_count, float(c.speed_mps), float(c.straightness),
            self._history_t, float(t_s))
        sensor_xy = np.asarray(viewpoint.sensor_xy, dtype=float)
        self._scans.append((points_xy, sensor_xy))
        if moving.any():
            old_points, old_sensor_xy = self._scans[0]
            entered, left = _free_space_fractions(
                points_xy, labels, moving, centroids, sensor_xy, old_points, old_sensor_xy,
                float(viewpoint.angle_increment_rad), float(viewpoint.range_max_m), extent + self._gate_m,
                float(c.free_tolerance_m), float(c.free_tolerance_per_m))
            moving &= np.maximum(entered, left) >= c.free_fraction
        velocity[~moving] = 0.0
        accel[~moving] = 0.0

    def update(self, t_s: float, points_xy: np.ndarray, viewpoint: Viewpoint | None = None) -> TrackedPoints:
        """Per-point velocity/acceleration for the scan at ``t_s`` taken from ``viewpoint`` (in the points' frame;
        needed with confirmation on) (non-finite rows get zeros); first scan: zeros."""
        if viewpoint is None and self._confirmation.scans >= 2:
            raise ValueError("ObstacleTracker.update: the free-space confirmation needs the scan's viewpoint")
        all_points = np.ascontiguousarray(points_xy, dtype=float).reshape(-1, 2)
        all_finite = bool(np.isfinite(all_points).all())
        finite = None if all_finite else np.isfinite(all_points).all(axis=1)
        points_xy = all_points if all_finite else all_points[finite]
        labels = _cluster_labels(points_xy, float(self._cluster_distance_m))
        count = int(labels.max()) + 1 if labels.size else 0
        centroids, extent = _cluster_shapes(points_xy, labels, count)
        dt = 0.0 if self._t_s is None else t_s - self._t_s
        velocity, accel, track = _smoothed_motion(centroids, extent, self._centroids, self._velocity, self._accel,
                                                  float(dt), float(self._gate_m), float(self._smoothing),
                                                  float(self._max_extent_m))
        self._t_s, self._centroids, self._velocity, self._accel = t_s, centroids, velocity, accel
        if self._confirmation.scans >= 2:
            velocity, accel = velocity.copy(), accel.copy()
            self._confirm(t_s, points_xy, labels, extent, viewpoint, centroids, track, velocity, accel)
        if all_finite:
            return TrackedPoints(velocity[labels], accel[labels], labels)
        point_velocity, point_accel = np.zeros_like(all_points), np.zeros_like(all_points)
        point_cluster = np.full(len(all_points), -1)
        point_velocity[finite], point_accel[finite], point_cluster[finite] = velocity[labels], accel[labels], labels
        return TrackedPoints(point_velocity, point_accel, point_cluster)


def assign_tag_motion(points_xy: np.ndarray, tracked: TrackedPoints, tag_xy: np.ndarray, tag_velocity_xy: np.ndarray,
                      tag_accel_xy: np.ndarray, radius_m: float) -> TrackedPoints:
    """``tracked`` with the points within ``radius_m`` of the tag given the tag's velocity and acceleration
    (the obstacle's ``V_obs`` and ``a_obs`` of Eqs 23-26); the other points and the clusters are unchanged."""
    velocity = np.array(tracked.velocity_xy, dtype=float, copy=True)
    accel = np.array(tracked.accel_xy, dtype=float, copy=True)
    near = np.hypot(*(np.asarray(points_xy, float) - np.asarray(tag_xy, float)[None, :]).T) <= radius_m
    velocity[near] = np.asarray(tag_velocity_xy, float)
    accel[near] = np.asarray(tag_accel_xy, float)
    return TrackedPoints(velocity, accel, tracked.cluster)
