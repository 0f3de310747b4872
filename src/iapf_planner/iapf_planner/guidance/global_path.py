"""Global path on the occupancy grid: the A*-class search the paper's Section 7 proposes to pair with IAPF.

Dijkstra's algorithm (``scipy.sparse.csgraph.dijkstra``, the exact single-source search A* accelerates) on the
8-connected cell graph: a move costs its length (resolution, or sqrt(2) resolution diagonally) times the cost
of the cell it enters, the cell cost being the clearance cost of :mod:`iapf_planner.guidance.occupancy_grid` times
``1 + unknown_penalty`` for unknown cells (unknown space is optimistically traversable). Lethal cells have no
moves, nor has a diagonal that cuts a lethal corner. The cell path is shortened by greedy line-of-sight
shortcuts: a shortcut is kept when it crosses no lethal cell and gets no closer to obstacles than its ends
(:func:`segments_clear`). :func:`replan_reason` is the replanning policy: on a low period, and at most every
``min_interval_s`` when the path became blocked, the goal moved or the robot left the path.

The search, the sight tests and the blocked-path test are loops compiled with numba (``@numba.njit(cache=True)``,
the same IEEE operations as the array code and scipy search they replaced, which took most of a replan's 10 ms
on a 200 x 75 grid in building the CSR graph and searching all of it): the search stops once the goal is
settled and gives scipy's path (see :meth:`GridGraph.shortest`).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Optional

import numba
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iapf_planner.guidance.occupancy_grid import GridGeometry, GridLayers, segment_cell, segment_steps

FOUND = "found"
UNSOLVABLE = "unsolvable"
OUTSIDE_GRID = "outside_grid"

_NEIGHBOURS = ((-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1))
"""(dx, dy) of the 8 moves."""


@dataclass(frozen=True)
class GlobalPath:
    """A search result: ``status`` FOUND (``points_xy`` (N, 2) from start to goal, ``length_m``), UNSOLVABLE (no
    path through known free and unknown cells) or OUTSIDE_GRID (start or goal off the map); ``reason`` says why."""

    status: str
    points_xy: np.ndarray
    length_m: float
    start_xy: np.ndarray
    goal_xy: np.ndarray
    reason: str = ""

    @property
    def found(self) -> bool:
        return self.status == FOUND


class GridGraph:
    """The moves of one grid shape, reused by every search on that grid: searched by a compiled Dijkstra, and in
    scipy's CSR form for the rare exact ties its predecessors cannot settle (see :meth:`shortest`)."""

    def __init__(self, geometry: GridGeometry):
        self.geometry = geometry
        self._orthogonal_m = math.hypot(1, 0) * geometry.resolution_m
        self._diagonal_m = math.hypot(1, 1) * geometry.resolution_m

    @functools.cached_property
    def _csr(self) -> tuple[np.ndarray, ...]:
        """Targets, lengths, diagonal moves, their corner cells and the row pointers of the CSR move graph."""
        height, width = self.geometry.shape
        index = np.arange(height * width).reshape(height, width)
        sources, targets, corners_a, corners_b, lengths = [], [], [], [], []
        for dx, dy in _NEIGHBOURS:
            rows = slice(max(0, -dy), height - max(0, dy))
            cols = slice(max(0, -dx), width - max(0, dx))
            source = index[rows, cols].ravel()
            sources.append(source)
            targets.append(source + dy * width + dx)
            corners_a.append(source + dx)
            corners_b.append(source + dy * width)
            lengths.append(np.full(source.size, math.hypot(dx, dy) * self.geometry.resolution_m))
        order = np.argsort(np.concatenate(sources), kind="stable")
        sources = np.concatenate(sources)[order]
        lengths_m = np.concatenate(lengths)[order]
        diagonal = np.flatnonzero(lengths_m > 1.2 * self.geometry.resolution_m)
        return (np.concatenate(targets)[order], lengths_m, diagonal, np.concatenate(corners_a)[order][diagonal],
                np.concatenate(corners_b)[order][diagonal], np.searchsorted(sources, np.arange(height * width + 1)))

    def shortest(self, cell_cost: np.ndarray, lethal: np.ndarray, start: int, goal: int) -> Optional[np.ndarray]:
        """Flat cell indices of the cheapest path start -> goal, or None when the goal cannot be reached.

        A move costs its length times the cost of the cell it enters (infinite into a lethal cell, so no
        path passes one; the start must not be lethal), diagonals also infinite past a lethal corner.
        The path is the one of ``scipy.sparse.csgraph.dijkstra``'s predecessors: a cell's predecessor is the
        neighbour first settled among those reaching it at its cost, i.e. the one of least cost; when two of
        them tie exactly, the order scipy's heap settled them in decides, so scipy's search is run.
        """
        blocked = lethal.reshape(-1)
        entry_cost = np.where(blocked, np.inf, cell_cost.reshape(-1))
        path, tied = _cheapest_path(entry_cost, blocked, self.geometry.width_cells, self._orthogonal_m,
                                    self._diagonal_m, start, goal)
        if tied:
            return self._scipy_shortest(entry_cost, blocked, start, goal)
        return path if len(path) else None

    def _scipy_shortest(self, entry_cost: np.ndarray, blocked: np.ndarray, start: int,
                        goal: int) -> Optional[np.ndarray]:
        targets, lengths_m, diagonal, corner_a, corner_b, indptr = self._csr
        weights = lengths_m * entry_cost[targets]
        corner_block = np.where(blocked, np.inf, 0.0)
        weights[diagonal] += corner_block[corner_a] + corner_block[corner_b]
        size = entry_cost.size
        graph = csr_matrix((weights, targets, indptr), shape=(size, size))
        distance, predecessors = dijkstra(graph, directed=True, indices=start, return_predecessors=True)
        if not np.isfinite(distance[goal]):
            return None
        path = [goal]
        while path[-1] != start:
            path.append(int(predecessors[path[-1]]))
        return np.array(path[::-1])


@numba.njit(cache=True)
def _settle(entry_cost, blocked, width, orthogonal_m, diagonal_m, start, goal):
    """Dijkstra from ``start`` until ``goal`` is settled, on an indexed binary heap written out in the loop (helper
    calls with array arguments cost reference counting per move): the path cost of every settled cell (the
    floats of any exact Dijkstra: each is its least ``neighbour cost + move cost``) and which cells are settled.
    A move costs its length times the entry cost of the cell it enters; a diagonal past a blocked corner is
    no move."""
    size_cells = len(entry_cost)
    height = size_cells // width
    cost = np.full(size_cells, np.inf)
    settled = np.zeros(size_cells, dtype=np.bool_)
    heap = np.empty(size_cells, dtype=np.int64)
    slot_of = np.full(size_cells, -1, dtype=np.int64)
    cost[start], heap[0], slot_of[start], size = 0.0, start, 0, 1
    while size > 0:
        cell = heap[0]
        settled[cell] = True
        if cell == goal:
            break
        size -= 1
        last, slot = heap[size], 0
        while 2 * slot + 1 < size:
            child = 2 * slot + 1
            if child + 1 < size and cost[heap[child + 1]] < cost[heap[child]]:
                child += 1
            if not cost[heap[child]] < cost[last]:
                break
            heap[slot] = heap[child]
            slot_of[heap[slot]] = slot
            slot = child
        heap[slot], slot_of[last] = last, slot
        x, y = cell % width, cell // width
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                if (dx == 0 and dy == 0) or not (0 <= x + dx < width and 0 <= y + dy < height):
                    continue
                target = cell + dy * width + dx
                if settled[target]:
                    continue
                if dx == 0 or dy == 0:
                    reached = cost[cell] + orthogonal_m * entry_cost[target]
                elif blocked[cell + dx] or blocked[cell + dy * width]:
                    continue
                else:
                    reached = cost[cell] + diagonal_m * entry_cost[target]
                if not reached < cost[target]:
                    continue
                cost[target] = reached
                slot = slot_of[target]
                if slot < 0:
                    slot, size = size, size + 1
                while slot > 0 and reached < cost[heap[(slot - 1) // 2]]:
                    heap[slot] = heap[(slot - 1) // 2]
                    slot_of[heap[slot]] = slot
                    slot = (slot - 1) // 2
                heap[slot], slot_of[target] = target, slot
    return cost, settled


@numba.njit(cache=True)
def _cheapest_path(entry_cost, blocked, width, orthogonal_m, diagonal_m, start, goal):
    """Flat cells of the cheapest path start -> goal (empty when the goal cannot be reached) with scipy's
    predecessors (see :meth:`GridGraph.shortest`), and whether an exact tie left a predecessor open."""
    cost, settled = _settle(entry_cost, blocked, width, orthogonal_m, diagonal_m, start, goal)
    if not settled[goal]:
        return np.zeros(0, dtype=np.int64), False
    height = len(entry_cost) // width
    reverse = [goal]
    cell = goal
    while cell != start:
        best, tied = -1, False
        x, y = cell % width, cell // width
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                if (dx == 0 and dy == 0) or not (0 <= x - dx < width and 0 <= y - dy < height):
                    continue
                source = cell - dy * width - dx
                if not settled[source]:
                    continue
                if dx == 0 or dy == 0:
                    reached = cost[source] + orthogonal_m * entry_cost[cell]
                elif blocked[source + dx] or blocked[source + dy * width]:
                    continue
                else:
                    reached = cost[source] + diagonal_m * entry_cost[cell]
                if reached != cost[cell]:
                    continue
                if best < 0 or cost[source] < cost[best]:
                    best, tied = source, False
                elif cost[source] == cost[best]:
                    tied = True
        if tied:
            return np.zeros(0, dtype=np.int64), True
        reverse.append(best)
        cell = best
    return np.array(reverse[::-1], dtype=np.int64), False


def segments_clear(layers: GridLayers, start_xy: np.ndarray, ends_xy: np.ndarray) -> np.ndarray:
    """For each segment start -> end (ends (N, 2)): no lethal cell on it, all its cells inside the grid, and
    no cell costlier (closer to obstacles) than the costlier of its two end cells plus one cell's worth."""
    ends = np.asarray(ends_xy, dtype=float).reshape(-1, 2)
    geometry = layers.geometry
    return _segments_clear(layers.lethal, layers.clearance_cost, layers.cost_per_cell,
                           *geometry.to_cell_coordinates(start_xy), geometry.to_cell_coordinates(ends))


@numba.njit(cache=True)
def _clipped_cost(clearance_cost, ix, iy):
    height, width = clearance_cost.shape
    return clearance_cost[min(max(iy, 0), height - 1), min(max(ix, 0), width - 1)]


@numba.njit(cache=True)
def _segments_clear(lethal, clearance_cost, cost_per_cell, start_x, start_y, end_cells):
    """:func:`segments_clear` on the cell walks (:func:`~iapf_planner.guidance.occupancy_grid.segment_cell`) from the
    continuous cell coordinates ``start`` to each of ``end_cells``."""
    height, width = lethal.shape
    clear = np.ones(len(end_cells), dtype=np.bool_)
    for segment in range(len(end_cells)):
        delta_x, delta_y = end_cells[segment, 0] - start_x, end_cells[segment, 1] - start_y
        steps = segment_steps(delta_x, delta_y)
        first_x, first_y = segment_cell(start_x, start_y, delta_x, delta_y, steps, 0)
        last_x, last_y = segment_cell(start_x, start_y, delta_x, delta_y, steps, steps)
        allowed = (max(_clipped_cost(clearance_cost, first_x, first_y), _clipped_cost(clearance_cost, last_x, last_y))
                   + cost_per_cell)
        for k in range(steps + 1):
            ix, iy = segment_cell(start_x, start_y, delta_x, delta_y, steps, k)
            if not (0 <= ix < width and 0 <= iy < height) or lethal[iy, ix] or clearance_cost[iy, ix] > allowed:
                clear[segment] = False
                break
    return clear


def shortcut(layers: GridLayers, points_xy: np.ndarray) -> np.ndarray:
    """Greedy line-of-sight shortening: from each kept point jump to the farthest later point in clear sight."""
    points = np.asarray(points_xy, dtype=float)
    kept, anchor = [0], 0
    while anchor < len(points) - 1:
        candidates = np.arange(anchor + 1, len(points))
        clear = segments_clear(layers, points[anchor], points[candidates])
        visible = candidates[clear]
        anchor = int(visible.max()) if visible.size else anchor + 1
        kept.append(anchor)
    return points[kept]


def nearest_free_cell(layers: GridLayers, cell: np.ndarray, max_distance_cells: int) -> Optional[np.ndarray]:
    """The non-lethal cell (ix, iy) nearest to ``cell`` within ``max_distance_cells``, None if there is none."""
    ix, iy = int(cell[0]), int(cell[1])
    if not layers.lethal[iy, ix]:
        return np.array([ix, iy])
    height, width = layers.geometry.shape
    x0, x1 = max(ix - max_distance_cells, 0), min(ix + max_distance_cells + 1, width)
    y0, y1 = max(iy - max_distance_cells, 0), min(iy + max_distance_cells + 1, height)
    gy, gx = np.mgrid[y0:y1, x0:x1]
    distance_sq = np.where(layers.lethal[y0:y1, x0:x1], np.inf, (gx - ix) ** 2 + (gy - iy) ** 2)
    best = np.unravel_index(np.argmin(distance_sq), distance_sq.shape)
    if not distance_sq[best] <= max_distance_cells**2:
        return None
    return np.array([gx[best], gy[best]])


def _polyline_length_m(points_xy: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(points_xy, axis=0).T)))


def plan_path(layers: GridLayers, start_xy, goal_xy, unknown_penalty: float, snap_distance_m: float,
              graph: Optional[GridGraph] = None) -> GlobalPath:
    """Cheapest 8-connected path start -> goal on ``layers``, shortened by line-of-sight shortcuts.

    A start or goal in a lethal cell (the robot brushing a wall, a goal beside one) is moved to the nearest
    non-lethal cell within ``snap_distance_m``. Pass ``graph`` (built once for the grid) to save its set-up.
    Raises ValueError for non-finite start/goal or a negative penalty.
    """
    start = np.asarray(start_xy, dtype=float).reshape(-1)
    goal = np.asarray(goal_xy, dtype=float).reshape(-1)
    if start.shape != (2,) or goal.shape != (2,) or not (np.all(np.isfinite(start)) and np.all(np.isfinite(goal))):
        raise ValueError(f"plan_path: start and goal must be 2 finite numbers, got {start_xy!r}, {goal_xy!r}")
    if not unknown_penalty >= 0.0:
        raise ValueError(f"plan_path: unknown_penalty must be >= 0, got {unknown_penalty!r}")
    geometry = layers.geometry
    cells, inside = geometry.cells_of(np.vstack([start, goal]))
    if not np.all(inside):
        return GlobalPath(OUTSIDE_GRID, np.zeros((0, 2)), math.inf, start, goal, "start or goal outside the grid")
    snap_cells = int(math.ceil(snap_distance_m / geometry.resolution_m))
    ends = [nearest_free_cell(layers, cell, snap_cells) for cell in cells]
    if ends[0] is None or ends[1] is None:
        where = "start" if ends[0] is None else "goal"
        return GlobalPath(UNSOLVABLE, np.zeros((0, 2)), math.inf, start, goal, f"{where} enclosed by obstacles")
    graph = graph if graph is not None and graph.geometry is geometry else GridGraph(geometry)
    cell_cost = layers.clearance_cost * np.where(layers.unknown, 1.0 + unknown_penalty, 1.0)
    width = geometry.width_cells
    flat = graph.shortest(cell_cost, layers.lethal, int(ends[0][1] * width + ends[0][0]),
                          int(ends[1][1] * width + ends[1][0]))
    if flat is None:
        return GlobalPath(UNSOLVABLE, np.zeros((0, 2)), math.inf, start, goal,
                          "no path through known free and unknown cells")
    centers = geometry.cell_centers_xy(np.column_stack([flat % width, flat // width]))
    first = start if np.array_equal(ends[0], cells[0]) else centers[0]
    last = goal if np.array_equal(ends[1], cells[1]) else centers[-1]
    points = shortcut(layers, np.vstack([first, centers[1:-1], last]))
    return GlobalPath(FOUND, points, _polyline_length_m(points), start, goal)


def path_blocked(layers: GridLayers, path: GlobalPath) -> bool:
    """Whether a lethal cell (or the grid's edge) now lies on the path's polyline."""
    if not path.found or len(path.points_xy) < 2:
        return False
    return _polyline_blocked(layers.lethal, layers.geometry.to_cell_coordinates(path.points_xy))


@numba.njit(cache=True)
def _polyline_blocked(lethal, vertex_cells):
    """Whether a cell walk along the polyline through ``vertex_cells`` (continuous cell coordinates) leaves the
    grid or enters a lethal cell."""
    height, width = lethal.shape
    for segment in range(len(vertex_cells) - 1):
        start_x, start_y = vertex_cells[segment]
        delta_x, delta_y = vertex_cells[segment + 1, 0] - start_x, vertex_cells[segment + 1, 1] - start_y
        steps = segment_steps(delta_x, delta_y)
        for k in range(steps + 1):
            ix, iy = segment_cell(start_x, start_y, delta_x, delta_y, steps, k)
            if not (0 <= ix < width and 0 <= iy < height) or lethal[iy, ix]:
                return True
    return False


def distance_to_polyline_m(points_xy: np.ndarray, xy: np.ndarray) -> tuple[float, float]:
    """Distance from ``xy`` to the polyline and the arc length (m) of the nearest point on it."""
    starts, ends = points_xy[:-1], points_xy[1:]
    segment = ends - starts
    length_sq = np.maximum(np.sum(segment**2, axis=1), 1e-18)
    along = np.clip(np.sum((xy - starts) * segment, axis=1) / length_sq, 0.0, 1.0)
    nearest = starts + along[:, None] * segment
    distance = np.hypot(*(nearest - xy).T)
    best = int(np.argmin(distance))
    lengths = np.sqrt(length_sq)
    arc = float(np.sum(lengths[:best]) + along[best] * lengths[best])
    return float(distance[best]), arc


@dataclass(frozen=True)
class ReplanPolicy:
    """When to search again: every ``period_s``; after ``min_interval_s`` when the path is blocked, the goal
    moved more than ``goal_shift_m`` from the planned one or the robot is farther than ``deviation_m`` from it."""

    period_s: float
    min_interval_s: float
    goal_shift_m: float
    deviation_m: float


def replan_reason(policy: ReplanPolicy, t_s: float, planned_t_s: Optional[float], path: Optional[GlobalPath],
                  layers: GridLayers, robot_xy: np.ndarray, goal_xy: np.ndarray) -> Optional[str]:
    """Why to replan now ("first plan", "periodic", "path blocked", "goal moved", "off path"), or None.

    An UNSOLVABLE or OUTSIDE_GRID result is retried on the period only (or at once when the goal moved).
    """
    if path is None or planned_t_s is None:
        return "first plan"
    elapsed_s = t_s - planned_t_s
    if elapsed_s >= policy.period_s or elapsed_s < 0.0:
        return "periodic"
    if elapsed_s < policy.min_interval_s:
        return None
    if float(np.hypot(*(np.asarray(goal_xy, float) - path.goal_xy))) > policy.goal_shift_m:
        return "goal moved"
    if not path.found:
        return None
    if path_blocked(layers, path):
        return "path blocked"
    if len(path.points_xy) >= 2 and distance_to_polyline_m(path.points_xy, robot_xy)[0] > policy.deviation_m:
        return "off path"
    return None
