"""UWB multilateration (paper Sections 6.1-6.2: anchors A, B, C; Tag0 robot, Tag1 pedestrian): a 2D position
and its covariance from ranges to the anchors, with outlier rejection.

Anchor A is the origin, AB the x axis, AC the y axis (arena 15.5 m x 25 m: B (15.5, 0), C (0, 25)); an
optional fourth anchor D adds the redundancy needed to reject one bad range (a non-line-of-sight range of
:mod:`uwb_lidar_sim.uwb_ranging`).

Position solver: the range equations linearised by subtracting the first one give a least-squares start,
Gauss-Newton on the range residuals refines it, a leave-one-out residual test rejects one range at a time
while at least four remain, and the covariance is ``sigma^2 (J^T J)^-1`` at the solution. The unknown is 2D,
so every normal matrix is 2x2, accumulated and solved in closed form. The solver is scalar loops compiled
with numba (``@numba.njit(cache=True)``): with 3-8 anchors numpy's per-call overhead (about 1 us per operation)
outweighs the arithmetic, and at 200x real time (500 us per closed-loop step, two fixes in it) even the same
loops on Python floats cost too much. The kernels do the float operations of those loops in the same order.

Pure core: numpy and numba only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numba
import numpy as np

MIN_ANCHORS = 3
FIX_OK = "ok"
FIX_TOO_FEW_RANGES = "too_few_ranges"
FIX_DEGENERATE = "degenerate_geometry"
_MIN_TRIANGLE_AREA_M2 = 1e-3
_STEP_TOLERANCE_M = 1e-6
"""Gauss-Newton convergence (m per step, 3-5 steps from the linear start): the fix is then within ~1e-7 m of
the converged one. Coarser tolerances are barely cheaper but let closed-loop runs drift apart sooner."""
_MAX_CONDITION = 1e12
MIN_RANGE_STD_M = 1e-3
"""Floor of the range stddev in the outlier test, so noise-free ranges are not rejected for rounding errors."""


@dataclass(frozen=True)
class PositionFix:
    """A multilateration result. ``status`` is ``ok``, ``too_few_ranges`` or ``degenerate_geometry``.

    Without a fix, ``position_xy`` and ``covariance_xy`` are NaN. ``used`` marks the ranges in the solution,
    ``rejected`` the ones discarded as outliers.
    """

    status: str
    position_xy: np.ndarray
    covariance_xy: np.ndarray
    used: np.ndarray
    rejected: np.ndarray
    residual_rms_m: float

    @property
    def ok(self) -> bool:
        return self.status == FIX_OK


def anchor_layout_problem(anchors_xy: np.ndarray) -> Optional[str]:
    """A message when the anchors cannot fix a 2D position (fewer than 3, non-finite, or all collinear)."""
    anchors = np.asarray(anchors_xy, dtype=float)
    if anchors.ndim != 2 or anchors.shape[1] != 2 or len(anchors) < MIN_ANCHORS:
        return f"need at least {MIN_ANCHORS} anchors as (x, y) rows, got shape {anchors.shape}"
    if not np.isfinite(anchors).all():
        return "anchor coordinates must be finite"
    if _max_triangle_area_m2(np.ascontiguousarray(anchors), np.arange(len(anchors))) < _MIN_TRIANGLE_AREA_M2:
        return "anchors are collinear: a 2D position is ambiguous"
    return None


@numba.njit(cache=True)
def _max_triangle_area_m2(anchors, indices):
    """Largest area of a triangle of the ``anchors`` rows ``indices`` with the first of them as a corner (0 for
    fewer than 3)."""
    x0, y0 = anchors[indices[0], 0], anchors[indices[0], 1]
    largest = 0.0
    for i in range(1, len(indices)):
        ux, uy = anchors[indices[i], 0] - x0, anchors[indices[i], 1] - y0
        for j in range(i + 1, len(indices)):
            vx, vy = anchors[indices[j], 0] - x0, anchors[indices[j], 1] - y0
            largest = max(largest, abs(ux * vy - uy * vx))
    return 0.5 * largest


def solve_position(anchors_xy: np.ndarray, ranges_m: np.ndarray, range_std_m: float,
                   outlier_threshold_sigma: float = 3.0, iterations: int = 10) -> PositionFix:
    """Multilaterate a 2D position from ranges to anchors; non-finite ranges are ignored.

    While at least four valid ranges remain, the range whose removal leaves the most self-consistent fit is
    rejected if its own (positive) residual against that fit exceeds ``outlier_threshold_sigma`` times
    ``range_std_m`` (at least :data:`MIN_RANGE_STD_M`).
    """
    anchors = np.ascontiguousarray(anchors_xy, dtype=float)
    ranges = np.ascontiguousarray(ranges_m, dtype=float)
    if anchors.ndim != 2 or anchors.shape[1] != 2 or ranges.shape != (len(anchors),):
        raise ValueError(f"need anchors (M, 2) and ranges (M,), got {anchors.shape} and {ranges.shape}")
    status, position, covariance, used, rejected, residual_rms_m = _solve(
        anchors, ranges, float(range_std_m) ** 2, outlier_threshold_sigma * max(range_std_m, MIN_RANGE_STD_M),
        int(iterations))
    return PositionFix(status=_STATUSES[status], position_xy=position, covariance_xy=covariance, used=used,
                       rejected=rejected, residual_rms_m=residual_rms_m)


_STATUSES = (FIX_OK, FIX_TOO_FEW_RANGES, FIX_DEGENERATE)
"""Status names by the status codes of :func:`_solve`."""


@numba.njit(cache=True)
def _solve(anchors, ranges, variance_m2, outlier_m, iterations):
    """:func:`solve_position` on checked arrays: ``(status, position (2,), covariance (2, 2), used, rejected,
    residual rms)``, status an index into :data:`_STATUSES` (0 ok, 1 too few ranges, 2 degenerate geometry),
    NaN position, covariance and rms without a fix; ``variance_m2`` is the range variance and ``outlier_m``
    the residual above which the most suspect range is rejected."""
    count = len(ranges)
    used, rejected = np.zeros(count, dtype=np.bool_), np.zeros(count, dtype=np.bool_)
    for k in range(count):
        used[k] = (math.isfinite(ranges[k]) and ranges[k] >= 0.0 and math.isfinite(anchors[k, 0])
                   and math.isfinite(anchors[k, 1]))
    position, covariance = np.full(2, np.nan), np.full((2, 2), np.nan)
    while np.count_nonzero(used) >= MIN_ANCHORS + 1:
        index, residual = _most_consistent_leave_one_out(anchors, ranges, np.flatnonzero(used), iterations)
        if index < 0 or residual <= outlier_m:
            break
        used[index] = False
        rejected[index] = True
    indices = np.flatnonzero(used)
    if len(indices) < MIN_ANCHORS:
        return 1, position, covariance, used, rejected, math.nan
    ok, x, y = _fit(anchors, ranges, indices, iterations)
    if not ok:
        return 2, position, covariance, used, rejected, math.nan
    a, b, d, _, _, sse = _normal_equations(anchors, ranges, indices, x, y)
    if not _condition_number(a, b, d) <= _MAX_CONDITION:
        return 2, position, covariance, used, rejected, math.nan
    scale = variance_m2 / (a * d - b * b)
    position[0], position[1] = x, y
    covariance[0, 0], covariance[0, 1], covariance[1, 0], covariance[1, 1] = scale * d, scale * -b, scale * -b, scale * a
    return 0, position, covariance, used, rejected, math.sqrt(sse / len(indices))


@numba.njit(cache=True)
def _fit(anchors, ranges, indices, iterations):
    """Least-squares position ``(ok, x_m, y_m)`` from the ranges ``indices`` by the linear start and
    Gauss-Newton; not ok when those anchors are collinear or a normal matrix is singular."""
    if _max_triangle_area_m2(anchors, indices) < _MIN_TRIANGLE_AREA_M2:
        return False, math.nan, math.nan
    ok, x, y = _linear_start(anchors, ranges, indices)
    for _ in range(iterations if ok else 0):
        a, b, d, g0, g1, _ = _normal_equations(anchors, ranges, indices, x, y)
        ok, step_x, step_y = _solve_2x2(a, b, d, g0, g1)
        if not ok:
            return False, math.nan, math.nan
        x, y = x + step_x, y + step_y
        if max(abs(step_x), abs(step_y)) < _STEP_TOLERANCE_M:
            break
    return ok, x, y


@numba.njit(cache=True)
def _solve_2x2(a, b, d, g0, g1):
    """``(ok, [[a, b], [b, d]]^-1 (g0, g1))`` (Cramer's rule); not ok when the matrix is singular."""
    determinant = a * d - b * b
    if not determinant > 0.0:
        return False, math.nan, math.nan
    return True, (d * g0 - b * g1) / determinant, (a * g1 - b * g0) / determinant


@numba.njit(cache=True)
def _linear_start(anchors, ranges, indices):
    """|x - a_i|^2 = r_i^2 minus the first equation: 2 (a_i - a_0) . x = r_0^2 - r_i^2 + |a_i|^2 - |a_0|^2,
    solved by least squares (normal equations); as :func:`_solve_2x2`."""
    x0, y0, r0 = anchors[indices[0], 0], anchors[indices[0], 1], ranges[indices[0]]
    offset0 = r0 * r0 - x0 * x0 - y0 * y0
    a = b = d = g0 = g1 = 0.0
    for k in indices[1:]:
        x, y, r = anchors[k, 0], anchors[k, 1], ranges[k]
        mx, my, rhs = 2.0 * (x - x0), 2.0 * (y - y0), offset0 - r * r + x * x + y * y
        a, b, d, g0, g1 = a + mx * mx, b + mx * my, d + my * my, g0 + mx * rhs, g1 + my * rhs
    return _solve_2x2(a, b, d, g0, g1)


@numba.njit(cache=True)
def _normal_equations(anchors, ranges, indices, x, y):
    """At ``(x, y)``: ``J^T J = [[a, b], [b, d]]``, ``J^T (r - |x - a|) = (g0, g1)`` and the residual sum of
    squares over the ranges ``indices``, with J the unit vectors from the anchors (a distance floor of 1e-9 m
    at an anchor)."""
    a = b = d = g0 = g1 = sse = 0.0
    for k in indices:
        dx, dy = x - anchors[k, 0], y - anchors[k, 1]
        distance = math.sqrt(dx * dx + dy * dy)
        if distance < 1e-9:
            distance = 1e-9
        ux, uy, residual = dx / distance, dy / distance, ranges[k] - distance
        a, b, d = a + ux * ux, b + ux * uy, d + uy * uy
        g0, g1, sse = g0 + ux * residual, g1 + uy * residual, sse + residual * residual
    return a, b, d, g0, g1, sse


@numba.njit(cache=True)
def _condition_number(a, b, d):
    """2-norm condition number of the symmetric positive semi-definite ``[[a, b], [b, d]]`` (inf if singular)."""
    mean, radius = 0.5 * (a + d), math.hypot(0.5 * (a - d), b)
    smallest = mean - radius
    return (mean + radius) / smallest if smallest > 0.0 else math.inf


@numba.njit(cache=True)
def _most_consistent_leave_one_out(anchors, ranges, indices, iterations):
    """(index, residual in m) of the range ``indices`` whose removal leaves the most self-consistent fit
    (index -1: none).

    The residual (measured minus predicted) is that of the removed range against the fit on the others: an
    NLOS-biased range leaves a consistent remainder and a large positive residual of its own. Only removals
    with a positive residual are candidates, since NLOS only lengthens a range; removals leaving collinear
    anchors are skipped.
    """
    best_index, best_residual, best_sse = -1, math.nan, math.inf
    for index in indices:
        others = indices[indices != index]
        ok, x, y = _fit(anchors, ranges, others, iterations)
        if not ok:
            continue
        remainder_sse = _normal_equations(anchors, ranges, others, x, y)[5]
        residual = ranges[index] - math.hypot(x - anchors[index, 0], y - anchors[index, 1])
        if residual > 0.0 and (best_index < 0 or remainder_sse < best_sse):
            best_index, best_residual, best_sse = index, residual, remainder_sse
    return best_index, best_residual
