"""Occupancy grid built online from laser scans, with its inflated cost layers (the map of the global guidance).

Section 7 of Tang et al. (Sensors 2024) names the IAPF's weakness, being local, in intricate environments and
proposes a hybrid with a global algorithm such as A* on a map built online ("SLAM-based terrain
construction"). This module is that map: a fixed map-frame grid of log-odds (0 = unknown, Thrun et al.,
Probabilistic Robotics Ch. 9), updated per scan with a hit at each return and a miss at every cell a beam
crosses before it (a DDA walk along each beam), clamped to ``[log_odds_min, log_odds_max]``.

Layers for planning (:class:`GridLayers`), from the Euclidean distance of each cell to the nearest occupied
cell or to the grid's edge (the map ends there: a path must not lead the robot off it, so the edge counts
as a wall): ``lethal`` within the robot radius (the centre cannot be there), a ``clearance_cost`` that falls
from ``1 + clearance_penalty`` at the lethal border to 1 at robot radius + S (the paper's safe distance),
and the ``unknown`` mask. Cells are indexed ``[iy, ix]``; cell ``(ix, iy)`` spans
``origin + resolution * [ix, ix + 1) x [iy, iy + 1)``, the ``nav_msgs/OccupancyGrid`` convention (REP-103).

A site map (``nav_msgs/OccupancyGrid`` on ``/map``, what Nav2's static layer reads) can seed the grid
(:meth:`OccupancyGrid.seed`): its occupied cells start at ``log_odds_max``, its free cells at ``log_odds_min``,
its unknown cells unknown; the scans keep updating on top, so an obstacle that is new or gone since the map
was made is learnt in a few scans (3 hits, 8 misses with the default log-odds).

The scan update, the distance transform and the inflation are loops compiled with numba
(``@numba.njit(cache=True)``, the same IEEE operations as the array code they replaced): as dozens of numpy
operations per scan they took several milliseconds, most of the closed loop's budget. The cell walk
(:func:`segment_steps`, :func:`segment_cell`) is shared with the line-of-sight tests of
:mod:`iapf_planner.guidance.global_path`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from iapf_planner.perception.scan import scan_returns


@dataclass(frozen=True)
class GridGeometry:
    """Where the grid lies in the map frame: lower-left corner (m), cell size (m), size in cells."""

    origin_xy: np.ndarray
    resolution_m: float
    width_cells: int
    height_cells: int

    def __post_init__(self):
        origin = np.asarray(self.origin_xy, dtype=float).reshape(-1)
        if origin.shape != (2,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"GridGeometry: origin_xy must be 2 finite numbers, got {self.origin_xy!r}")
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0.0):
            raise ValueError(f"GridGeometry: resolution_m must be positive, got {self.resolution_m!r}")
        if self.width_cells < 1 or self.height_cells < 1:
            raise ValueError(f"GridGeometry: need at least 1x1 cells, got {self.width_cells}x{self.height_cells}")
        object.__setattr__(self, "origin_xy", origin)

    @classmethod
    def from_extent(cls, origin_x_m: float, origin_y_m: float, width_m: float, height_m: float,
                    resolution_m: float) -> "GridGeometry":
        """The grid covering ``[origin, origin + (width, height)]``, rounded up to whole cells."""
        return cls(np.array([origin_x_m, origin_y_m]), resolution_m, int(math.ceil(width_m / resolution_m - 1e-9)),
                   int(math.ceil(height_m / resolution_m - 1e-9)))

    @property
    def shape(self) -> tuple[int, int]:
        """Array shape ``(height, width)``: row = y index, column = x index."""
        return self.height_cells, self.width_cells

    def to_cell_coordinates(self, points_xy: np.ndarray) -> np.ndarray:
        """Continuous cell coordinates (N, 2) = (x, y) in cells from the origin; cell (ix, iy) is [ix, ix + 1)."""
        return (np.asarray(points_xy, dtype=float) - self.origin_xy) / self.resolution_m

    def cells_of(self, points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integer cells (N, 2) = (ix, iy) of the points and whether each lies inside the grid."""
        cells = np.floor(self.to_cell_coordinates(points_xy)).astype(np.int64)
        return cells, self.contains(cells)

    def contains(self, cells: np.ndarray) -> np.ndarray:
        """Whether integer cells (..., 2) = (ix, iy) lie inside the grid."""
        return ((cells[..., 0] >= 0) & (cells[..., 0] < self.width_cells)
                & (cells[..., 1] >= 0) & (cells[..., 1] < self.height_cells))

    def cell_centers_xy(self, cells: np.ndarray) -> np.ndarray:
        """Map points (N, 2) at the centres of integer cells (N, 2) = (ix, iy)."""
        return self.origin_xy + (np.asarray(cells, dtype=float) + 0.5) * self.resolution_m


@numba.njit(cache=True)
def segment_steps(delta_x: float, delta_y: float) -> int:
    """Samples of the DDA walk along a segment of ``(delta_x, delta_y)`` cells, minus one: the larger axis extent
    rounded up. Sample 0 is the start cell, the last one the end cell; consecutive samples differ by at most one
    cell per axis (an 8-connected line like Bresenham's)."""
    return np.int64(math.ceil(max(abs(delta_x), abs(delta_y))))


@numba.njit(cache=True)
def segment_cell(start_x: float, start_y: float, delta_x: float, delta_y: float, steps: int,
                 k: int) -> tuple[int, int]:
    """Cell ``(ix, iy)`` of sample ``k`` (0..steps) of the DDA walk from continuous cell coordinates ``start``
    along ``delta`` (see :func:`segment_steps`). The cell may lie outside the grid."""
    fraction = min(k / max(steps, 1), 1.0)
    return np.int64(math.floor(start_x + fraction * delta_x)), np.int64(math.floor(start_y + fraction * delta_y))


_MISSED, _HIT = 1, 2
"""Marks of the cells a scan touches (a hit wins over a miss)."""


@numba.njit(cache=True)
def _integrate_scan(log_odds, start_x, start_y, end_cells, hit, log_odds_hit, log_odds_miss, log_odds_min,
                    log_odds_max, occupied_log_odds):
    """Add one scan to the log-odds in place: a miss at every grid cell a beam's walk crosses, a hit at the end
    cell of each return, at most one per cell. Returns the box ``[[ix_min, iy_min], [ix_max, iy_max]]`` of the
    cells that crossed the occupied threshold (``ix_max`` -1 when none did)."""
    height, width = log_odds.shape
    mark = np.zeros((height, width), dtype=np.int8)
    touched = np.empty((width * height, 2), dtype=np.int64)
    count = 0
    for beam in range(len(end_cells)):
        delta_x, delta_y = end_cells[beam, 0] - start_x, end_cells[beam, 1] - start_y
        steps = segment_steps(delta_x, delta_y)
        for k in range(steps + 1):
            ix, iy = segment_cell(start_x, start_y, delta_x, delta_y, steps, k)
            if not (0 <= ix < width and 0 <= iy < height):
                continue
            if mark[iy, ix] == 0:
                touched[count, 0], touched[count, 1] = ix, iy
                count += 1
                mark[iy, ix] = _MISSED
            if k == steps and hit[beam]:
                mark[iy, ix] = _HIT
    box = np.array([[width, height], [-1, -1]])
    for n in range(count):
        ix, iy = touched[n, 0], touched[n, 1]
        before = log_odds[iy, ix] > occupied_log_odds
        if mark[iy, ix] == _HIT:
            log_odds[iy, ix] = min(log_odds[iy, ix] + log_odds_hit, log_odds_max)
        else:
            log_odds[iy, ix] = max(log_odds[iy, ix] + log_odds_miss, log_odds_min)
        if before != (log_odds[iy, ix] > occupied_log_odds):
            box[0, 0], box[0, 1] = min(box[0, 0], ix), min(box[0, 1], iy)
            box[1, 0], box[1, 1] = max(box[1, 0], ix), max(box[1, 1], iy)
    return box


# One explicit signature (any-layout arrays): the mask is a window of the grid, C-contiguous only when it spans
# the grid's width, and a lazily compiled second layout cost a 0.7 s stall in the first guided run after set-up.
@numba.njit("void(b1[:, :], i8, i8, i8, i8, f8, f8[:, :])", cache=True)
def distance_to_occupied_m(occupied, inner_lo_x, inner_lo_y, inner_hi_x, inner_hi_y, resolution_m, distance_m):
    """Euclidean distance (m) from the cells ``[inner_lo, inner_hi)`` (x, y; exclusive upper corner) of the 2-D
    mask to its nearest occupied cell, into ``distance_m`` (the inner box's shape); inf where no cell is occupied.
    Exact squared distances in cells by Meijster et al.'s two passes (2000; the row pass only on the inner rows),
    then ``sqrt * resolution``: the values of ``scipy.ndimage.distance_transform_edt(~occupied) * resolution``."""
    height, width = occupied.shape
    if not occupied.any():
        distance_m[:] = np.inf
        return
    far = height + width
    column = np.empty((height, width), dtype=np.int64)
    for ix in range(width):
        column[0, ix] = 0 if occupied[0, ix] else far
    for iy in range(1, height):
        for ix in range(width):
            column[iy, ix] = 0 if occupied[iy, ix] else column[iy - 1, ix] + 1
    for iy in range(height - 2, -1, -1):
        for ix in range(width):
            if column[iy + 1, ix] < column[iy, ix]:
                column[iy, ix] = column[iy + 1, ix] + 1
    sites, starts = np.empty(width, dtype=np.int64), np.empty(width, dtype=np.int64)
    column_sq = np.empty(width, dtype=np.int64)
    for iy in range(inner_lo_y, inner_hi_y):
        for ix in range(width):
            column_sq[ix] = column[iy, ix] * column[iy, ix]
        top = 0
        sites[0], starts[0] = 0, 0
        for u in range(1, width):
            while top >= 0:
                before, after = starts[top] - sites[top], starts[top] - u
                if before * before + column_sq[sites[top]] <= after * after + column_sq[u]:
                    break
                top -= 1
            if top < 0:
                top = 0
                sites[0] = u
            else:
                i = sites[top]
                start = 1 + (u * u - i * i + column_sq[u] - column_sq[i]) // (2 * (u - i))
                if start < width:
                    top += 1
                    sites[top], starts[top] = u, start
        for u in range(width - 1, inner_lo_x - 1, -1):
            i = sites[top]
            if u < inner_hi_x:
                distance_m[iy - inner_lo_y, u - inner_lo_x] = math.sqrt((u - i) * (u - i) + column_sq[i]) * resolution_m
            if u == starts[top]:
                top -= 1


@numba.njit(cache=True)
def _inflate(distance_m, edge_distance_m, box, radius_m, safety_m, penalty, lethal, clearance_cost):
    """Lethal and clearance-cost layers (see the module docstring) on the cells of ``box`` ``[[ix_lo, iy_lo],
    [ix_hi, iy_hi]]`` (exclusive upper corner), in place."""
    reach_m = radius_m + safety_m
    for iy in range(box[0, 1], box[1, 1]):
        for ix in range(box[0, 0], box[1, 0]):
            distance = min(distance_m[iy, ix], edge_distance_m[iy, ix])
            lethal[iy, ix] = distance <= radius_m
            clearance_cost[iy, ix] = 1.0 + penalty * min(max((reach_m - distance) / safety_m, 0.0), 1.0)


def beam_endpoints(ranges_m: np.ndarray, angle_min_rad: float, angle_increment_rad: float, range_min_m: float,
                   range_max_m: float, laser_pose_xyyaw) -> tuple[np.ndarray, np.ndarray]:
    """Map-frame beam ends (N, 2) and whether each is a return (hit) or free space up to range_max (REP-117).

    Finite ranges in ``[range_min, range_max]`` are hits; ``+inf`` and finite ranges beyond range_max are
    free space to range_max; NaN, ``-inf`` and ranges below range_min are dropped. Raises ValueError for a
    malformed scan (ranges not 1-D, non-finite angles, limits or pose, range_min > range_max).
    """
    ranges = np.asarray(ranges_m, dtype=float)
    pose = np.asarray(laser_pose_xyyaw, dtype=float)
    scalars = (angle_min_rad, angle_increment_rad, range_min_m, range_max_m)
    if ranges.ndim != 1:
        raise ValueError(f"beam_endpoints: ranges must be 1-D, got shape {ranges.shape}")
    if pose.shape != (3,) or not np.all(np.isfinite(pose)) or not all(math.isfinite(v) for v in scalars):
        raise ValueError(f"beam_endpoints: pose {laser_pose_xyyaw!r} and scan limits {scalars!r} must be finite")
    if not 0.0 <= range_min_m <= range_max_m:
        raise ValueError(f"beam_endpoints: need 0 <= range_min ({range_min_m}) <= range_max ({range_max_m})")
    index, distance, hit = scan_returns(np.ascontiguousarray(ranges), float(range_min_m), float(range_max_m), False,
                                        True)
    bearing = pose[2] + angle_min_rad + angle_increment_rad * index
    ends = np.column_stack([pose[0] + distance * np.cos(bearing), pose[1] + distance * np.sin(bearing)])
    return ends, hit



def edge_distance_m(geometry: GridGeometry) -> np.ndarray:
    """Distance (m) from each cell centre to the centre of the nearest cell just outside the grid (the metric
    of the distance transform, so the edge acts like a row of occupied cells around the grid)."""
    height, width = geometry.shape
    ix, iy = np.arange(width), np.arange(height)
    to_x = np.minimum(ix + 1, width - ix)
    to_y = np.minimum(iy + 1, height - iy)
    return geometry.resolution_m * np.minimum(to_x[None, :], to_y[:, None]).astype(float)


MAP_OCCUPIED_MIN = 65
"""A site-map cell at or above this occupancy (0..100) is occupied (map_server's occupied_thresh 0.65)."""
MAP_FREE_MAX = 25
"""A site-map cell from 0 to this occupancy is free (map_server's free_thresh 0.25); -1 is unknown."""


@dataclass(frozen=True)
class SiteMap:
    """A site map in the ``nav_msgs/OccupancyGrid`` layout: ``occupancy`` (height, width) int, 0..100 or -1,
    row = y index, over the cells of ``geometry``."""

    geometry: GridGeometry
    occupancy: np.ndarray

    def __post_init__(self):
        occupancy = np.asarray(self.occupancy)
        if occupancy.shape != self.geometry.shape:
            raise ValueError(f"SiteMap: occupancy shape {occupancy.shape} != grid shape {self.geometry.shape}")
        if occupancy.size and not np.all((occupancy == -1) | ((occupancy >= 0) & (occupancy <= 100))):
            raise ValueError("SiteMap: occupancy values must be -1 (unknown) or 0..100")
        object.__setattr__(self, "occupancy", occupancy.astype(np.int16))


@dataclass(frozen=True)
class GridLayers:
    """Planning layers of the grid, arrays of the grid shape ``(height, width)``."""

    geometry: GridGeometry
    lethal: np.ndarray
    clearance_cost: np.ndarray
    unknown: np.ndarray
    occupied: np.ndarray
    cost_per_cell: float
    """Largest clearance-cost change between neighbouring cells (tolerance of line-of-sight tests)."""


@dataclass(frozen=True)
class GridMessageData:
    """What ``nav_msgs/OccupancyGrid`` needs: ``data`` int8 row-major from the origin cell (index
    ``iy * width + ix``), 0..100 occupancy probability in percent, -1 unknown; ``info`` fields alongside."""

    data: np.ndarray
    origin_xy: np.ndarray
    resolution_m: float
    width: int
    height: int


class OccupancyGrid:
    """Log-odds grid with hit/miss scan updates and lazily recomputed inflated layers."""

    def __init__(self, geometry: GridGeometry, log_odds_hit: float, log_odds_miss: float, log_odds_min: float,
                 log_odds_max: float, occupied_log_odds: float, robot_radius_m: float, safety_m: float,
                 clearance_penalty: float):
        if not (log_odds_min < 0.0 < log_odds_max and log_odds_miss < 0.0 < log_odds_hit
                and 0.0 < occupied_log_odds < log_odds_max):
            raise ValueError("OccupancyGrid: need log_odds_min < 0 < occupied_log_odds < log_odds_max and "
                             f"log_odds_miss < 0 < log_odds_hit, got min {log_odds_min}, max {log_odds_max}, "
                             f"occupied {occupied_log_odds}, miss {log_odds_miss}, hit {log_odds_hit}")
        if not (robot_radius_m > 0.0 and safety_m > 0.0 and clearance_penalty >= 0.0):
            raise ValueError(f"OccupancyGrid: robot_radius_m ({robot_radius_m}) and safety_m ({safety_m}) must be "
                             f"positive, clearance_penalty ({clearance_penalty}) non-negative")
        self.geometry = geometry
        self._hit, self._miss = float(log_odds_hit), float(log_odds_miss)
        self._min, self._max, self._occupied = float(log_odds_min), float(log_odds_max), float(occupied_log_odds)
        self._radius_m, self._safety_m, self._penalty = float(robot_radius_m), float(safety_m), float(clearance_penalty)
        self.log_odds = np.zeros(geometry.shape)
        self._distance_m = np.full(geometry.shape, np.inf)
        self._edge_distance_m = edge_distance_m(geometry)
        self._lethal = np.zeros(geometry.shape, dtype=bool)
        self._clearance_cost = np.zeros(geometry.shape)
        self._inflate(np.array([[0, 0], [geometry.width_cells, geometry.height_cells]]))
        self._dirty: list[np.ndarray] = []
        self._layers: GridLayers | None = None
        self.revision = 0
        """Incremented by every update that changes the occupied set (planners compare it)."""

    def update(self, origin_xy, ends_xy: np.ndarray, hit: np.ndarray) -> None:
        """Integrate one scan: a miss at every cell a beam crosses, a hit at the end cell of each return.

        A cell gets at most one hit or one miss per scan, the hit winning. Beams and cells outside the grid
        are ignored. ``origin_xy`` (2,) is the laser position, ``ends_xy`` (N, 2), ``hit`` (N,) bool.
        """
        origin = np.asarray(origin_xy, dtype=float).reshape(-1)
        ends = np.asarray(ends_xy, dtype=float).reshape(-1, 2)
        hit = np.asarray(hit, dtype=bool).reshape(-1)
        if origin.shape != (2,) or not np.all(np.isfinite(origin)) or len(hit) != len(ends):
            raise ValueError(f"OccupancyGrid.update: origin must be 2 finite numbers and hit one flag per end, got "
                             f"origin {origin_xy!r}, {len(ends)} ends, {len(hit)} flags")
        finite = np.all(np.isfinite(ends), axis=1)
        ends, hit = ends[finite], hit[finite]
        if len(ends) == 0:
            return
        flipped = _integrate_scan(self.log_odds, *self.geometry.to_cell_coordinates(origin),
                                  self.geometry.to_cell_coordinates(ends), hit, self._hit, self._miss, self._min,
                                  self._max, self._occupied)
        if flipped[1, 0] >= 0:
            self._dirty.append(flipped)
            self._layers = None
            self.revision += 1

    def seed(self, site_map: SiteMap) -> None:
        """Replace the log-odds with a site map's (see the module docstring), sampled at this grid's cell
        centres; cells the map does not cover become unknown."""
        cells, inside = site_map.geometry.cells_of(self._cell_centers_xy())
        occupancy = np.full(len(cells), -1, dtype=np.int16)
        occupancy[inside] = site_map.occupancy[cells[inside, 1], cells[inside, 0]]
        values = np.where(occupancy >= MAP_OCCUPIED_MIN, self._max,
                          np.where((occupancy >= 0) & (occupancy <= MAP_FREE_MAX), self._min, 0.0))
        self.log_odds = values.reshape(self.geometry.shape)
        height, width = self.geometry.shape
        self._dirty = [np.array([[0, 0], [width - 1, height - 1]])]
        self._layers = None
        self.revision += 1

    def _cell_centers_xy(self) -> np.ndarray:
        height, width = self.geometry.shape
        iy, ix = np.mgrid[0:height, 0:width]
        return self.geometry.cell_centers_xy(np.column_stack([ix.ravel(), iy.ravel()]))

    def occupied(self) -> np.ndarray:
        return self.log_odds > self._occupied

    def _refresh_layers(self, occupied: np.ndarray) -> None:
        """Distance to the nearest occupied cell and the lethal and clearance-cost layers, recomputed only around
        the cells whose occupancy changed since the last call (into copies: layers handed out earlier stay), from
        the current ``occupied`` mask.

        The layers need distances up to ``reach`` = radius + S (one cell more here) and only whether a distance
        exceeds it: the distances kept are exact up to ``reach`` and beyond it stay beyond it. A change can only
        alter the distances within ``reach`` of it, and a cell there has its nearest occupied cells within
        ``reach``, if any, within ``2 reach`` of the change, so the transform runs on the changed box grown by
        ``2 reach`` (exact up to ``reach`` on the box grown by ``reach``, beyond it elsewhere) and is written
        back on the box grown by ``reach``.
        """
        reach_cells = int(math.ceil((self._radius_m + self._safety_m) / self.geometry.resolution_m)) + 1
        height, width = self.geometry.shape
        self._lethal, self._clearance_cost = self._lethal.copy(), self._clearance_cost.copy()
        for low, high in self._dirty:
            outer_lo = np.maximum(low - 2 * reach_cells, 0)
            outer_hi = np.minimum(high + 2 * reach_cells + 1, (width, height))
            inner_lo = np.maximum(low - reach_cells, 0)
            inner_hi = np.minimum(high + reach_cells + 1, (width, height))
            distance_to_occupied_m(occupied[outer_lo[1]:outer_hi[1], outer_lo[0]:outer_hi[0]],
                                   *(inner_lo - outer_lo), *(inner_hi - outer_lo), self.geometry.resolution_m,
                                   self._distance_m[inner_lo[1]:inner_hi[1], inner_lo[0]:inner_hi[0]])
            self._inflate(np.array([inner_lo, inner_hi]))
        self._dirty.clear()

    def _inflate(self, box: np.ndarray) -> None:
        _inflate(self._distance_m, self._edge_distance_m, box, self._radius_m, self._safety_m, self._penalty,
                 self._lethal, self._clearance_cost)

    def layers(self) -> GridLayers:
        """Lethal cells (distance to an occupied cell or the edge <= robot radius), the clearance cost and the
        unknown mask, cached."""
        if self._layers is None:
            occupied = self.occupied()
            self._refresh_layers(occupied)
            self._layers = GridLayers(self.geometry, self._lethal, self._clearance_cost, self.log_odds == 0.0,
                                      occupied,
                                      self._penalty * self.geometry.resolution_m * math.sqrt(2.0) / self._safety_m)
        return self._layers

    def message_data(self) -> GridMessageData:
        """The grid in the ``nav_msgs/OccupancyGrid`` convention (see :class:`GridMessageData`)."""
        probability = 1.0 - 1.0 / (1.0 + np.exp(self.log_odds))
        data = np.where(self.log_odds == 0.0, -1, np.rint(100.0 * probability)).astype(np.int8)
        g = self.geometry
        return GridMessageData(data.reshape(-1), g.origin_xy.copy(), g.resolution_m, g.width_cells, g.height_cells)
