"""Raw obstacle points -> the planner's obstacles (Step 1 of Section 4.3: detection range R0).

The paper sums one repulsion per obstacle (Eq 8) over discrete obstacle points. A lidar returns 360-1440
points, and summing over raw points would make the repulsion grow with scan density (and with the angular
resolution's dependence on distance). The points within R0 are therefore reduced on a fixed map-aligned voxel
grid of ``resolution_m``: each occupied voxel becomes one obstacle at the mean position, velocity and
acceleration of its points. A wall thus contributes one obstacle per ``resolution_m`` of its length, whatever
the scan density.

The grouping is one loop compiled with numba (``@numba.njit(cache=True)``): at 200x real time (500 us per
closed-loop step) the per-call overhead of the dozen numpy operations it takes as array expressions (a sort,
weighted bincounts) outweighed the arithmetic on a few hundred points. Each mean is summed in point order, as
numpy's bincount did, so the obstacles are the same floats.
"""
from __future__ import annotations

from dataclasses import dataclass

import math

import numba
import numpy as np


@dataclass(frozen=True)
class Obstacles:
    """Grouped obstacles: positions, velocities and accelerations, all (M, 2) in the map frame."""

    xy: np.ndarray
    velocity_xy: np.ndarray
    accel_xy: np.ndarray

    @classmethod
    def empty(cls) -> "Obstacles":
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)))

    def __len__(self) -> int:
        return self.xy.shape[0]


def group_obstacles(robot_xy: np.ndarray, points_xy: np.ndarray, velocity_xy: np.ndarray, accel_xy: np.ndarray,
                    detection_range_m: float, resolution_m: float) -> Obstacles:
    """Voxel-grid means of the finite points within ``detection_range_m`` of the robot (a non-finite point
    fails the range test). Obstacles come in increasing voxel key order, each mean summed in point order."""
    robot_x, robot_y = (float(value) for value in robot_xy)
    means = _voxel_means(robot_x, robot_y, *(np.ascontiguousarray(array, dtype=float).reshape(-1, 2)
                                             for array in (points_xy, velocity_xy, accel_xy)),
                         float(detection_range_m) ** 2, float(resolution_m))
    if len(means) == 0:
        return Obstacles.empty()
    return Obstacles(means[:, 0:2], means[:, 2:4], means[:, 4:6])


@numba.njit(cache=True)
def _voxel_means(robot_x, robot_y, points, velocity, accel, range_sq, resolution_m):
    """``(M, 6)`` rows ``x, y, vx, vy, ax, ay`` (means per voxel, voxels in increasing key order: the x cell
    index, then the y cell index) of the points with squared distance ``<= range_sq`` from the robot."""
    near = np.empty(len(points), dtype=np.int64)
    keys = np.empty(len(points), dtype=np.int64)
    count = 0
    for i in range(len(points)):
        offset_x, offset_y = points[i, 0] - robot_x, points[i, 1] - robot_y
        if offset_x * offset_x + offset_y * offset_y <= range_sq:
            cell_x = np.int64(math.floor(points[i, 0] / resolution_m))
            cell_y = np.int64(math.floor(points[i, 1] / resolution_m))
            near[count] = i
            keys[count] = (cell_x << 32) + (cell_y & 0xFFFFFFFF)
            count += 1
    keys = keys[:count]
    order = np.argsort(keys, kind="mergesort")
    group = np.empty(count, dtype=np.int64)
    groups = 0
    for rank in range(count):
        if rank > 0 and keys[order[rank]] != keys[order[rank - 1]]:
            groups += 1
        group[order[rank]] = groups
    groups = groups + 1 if count else 0
    sums = np.zeros((groups, 6))
    sizes = np.zeros(groups)
    for k in range(count):
        i, row = near[k], group[k]
        sums[row, 0] += points[i, 0]
        sums[row, 1] += points[i, 1]
        sums[row, 2] += velocity[i, 0]
        sums[row, 3] += velocity[i, 1]
        sums[row, 4] += accel[i, 0]
        sums[row, 5] += accel[i, 1]
        sizes[row] += 1.0
    for row in range(groups):
        for column in range(6):
            sums[row, column] /= sizes[row]
    return sums
