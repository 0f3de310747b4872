"""Threat weighting: the repulsion must not close a passage the robot's path needs (narrow passages).

Not in Tang et al. (Sensors 2024). Summing Eq 12 over every obstacle within rho0 pushes the robot back from
any gap narrower than about 2 rho0: the obstacles on both sides of the gap ahead have repulsions whose lateral
parts cancel and whose backward parts add up, against an attraction bounded by ``k_ax d0`` (Eq 10). The robot
then hovers in front of a gap it fits through (measured: a 0.3 m robot in 0.75 m gaps between thin cylinders).

The remedy weights each obstacle by how it threatens the path the robot is about to take, the segment from the
robot to its attraction target (the goal, the virtual target, or the guidance carrot):

* the passage half-width ``h``: along the segment, half the sum of the nearest lateral offsets of the
  obstacles on the left and on the right of it (``inf`` when one side is empty);
* the threat corridor half-width ``c = min(S, h)``: an obstacle within S of the path threatens (the paper's
  safety distance, kept in open space), but never one farther out than the passage allows;
* an obstacle's weight ``w`` falls linearly from 1 at distance ``r`` (robot radius: the body would touch it)
  from the segment to 0 at ``c``;
* its influence range is the passage's, ``rho0_i = min(rho0, h)``, unless it lies on the path (within ``r``
  of the segment: the robot would hit it), so that in a passage the robot on its centre line feels no push from
  its sides and one off the centre line a push back toward it that grows from zero with the offset (a unicycle
  can then hold its heading along the gap: with the full rho0 the sideways push near the sides is many times
  the attraction ``k_ax d0`` and turns the robot across the gap);
* its repulsion (Eq 12 with ``rho0_i``) keeps its lateral part in full and ``w`` of its part along the path:
  ``F' = F - (1 - w) (F . u) u`` with ``u`` the unit path direction.

So an obstacle beside the path only pushes sideways (keeping the robot centred in a gap, where the lateral
pushes of both sides balance), and an obstacle on the path repels in full. The field is no longer the exact
gradient of a potential off the path; the paper's reading applies again when every obstacle is within
``r`` of the path or farther than rho0. Evidence and the alternatives tried: README.md, "Narrow passages".

The weights are one loop compiled with numba (``@numba.njit(cache=True)``, the same IEEE operations as the
array code it replaced): the per-call overhead of the dozen numpy operations on a few dozen obstacles counted in
the closed loop's step. The offsets along and across the path stay numpy matrix products (BLAS rounds them).
"""
from __future__ import annotations

import math

import numba
import numpy as np


def threat_weights(robot_xy: np.ndarray, target_xy: np.ndarray, obstacles_xy: np.ndarray, radius_m: float,
                   safety_m: float) -> tuple[np.ndarray, float]:
    """Weights in [0, 1] (M,) of the obstacles (M, 2) for the path robot -> target, and the passage half-width
    ``h`` (m, ``inf`` outside a passage); see the module docstring."""
    obstacles = np.asarray(obstacles_xy, dtype=float).reshape(-1, 2)
    offset = np.asarray(target_xy, dtype=float) - np.asarray(robot_xy, dtype=float)
    length_m = float(np.hypot(*offset))
    if len(obstacles) == 0 or length_m == 0.0:
        return np.ones(len(obstacles)), math.inf
    along_unit = offset / length_m
    relative = obstacles - np.asarray(robot_xy, dtype=float)
    return _weights(relative @ along_unit, relative @ np.array([-along_unit[1], along_unit[0]]), length_m,
                    float(radius_m), float(safety_m))


@numba.njit(cache=True)
def _weights(along, lateral, length_m, radius_m, safety_m):
    """:func:`threat_weights` from the obstacles' offsets along and left of the path (M,) (m)."""
    count = len(along)
    distance = np.empty(count)
    left = right = math.inf
    for i in range(count):
        if 0.0 <= along[i] <= length_m:
            distance[i] = abs(lateral[i])
            if lateral[i] > 0.0:
                left = min(left, lateral[i])
            elif lateral[i] < 0.0:
                right = min(right, -lateral[i])
        else:
            distance[i] = math.hypot(max(0.0, max(-along[i], along[i] - length_m)), lateral[i])
    half_width = 0.5 * (left + right) if left < math.inf and right < math.inf else math.inf
    corridor = min(safety_m, half_width)
    weights = np.empty(count)
    for i in range(count):
        if corridor <= radius_m:
            weights[i] = 1.0 if distance[i] <= radius_m else 0.0
        else:
            weights[i] = min(max((corridor - distance[i]) / (corridor - radius_m), 0.0), 1.0)
    return weights, half_width


def influence_ranges(weights: np.ndarray, half_width_m: float, rho0_m: float) -> np.ndarray:
    """Per-obstacle influence range (M,): rho0 for the obstacles on the path (weight 1), ``min(rho0, h)`` for
    the others."""
    return np.where(weights >= 1.0, rho0_m, min(rho0_m, half_width_m))


def weighted_repulsion(forces_xy: np.ndarray, weights: np.ndarray, robot_xy: np.ndarray,
                       target_xy: np.ndarray) -> np.ndarray:
    """``F - (1 - w) (F . u) u`` per obstacle (M, 2), ``u`` the unit direction robot -> target."""
    offset = np.asarray(target_xy, dtype=float) - np.asarray(robot_xy, dtype=float)
    length_m = float(np.hypot(*offset))
    if length_m == 0.0 or len(forces_xy) == 0:
        return forces_xy
    along_unit = offset / length_m
    along = forces_xy @ along_unit
    return forces_xy - ((1.0 - weights) * along)[:, None] * along_unit[None, :]
