"""The array (numpy/scipy) versions of the compiled grid kernels, as they were before them: the reference the
equivalence tests compare the kernels with, bit for bit."""
import math

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from iapf_planner.guidance.occupancy_grid import GridGeometry, GridLayers, edge_distance_m

NEIGHBOURS = ((-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1))


def traverse(geometry: GridGeometry, start_xy, end_xy):
    """Cells (N, K, 2) crossed by each segment start -> end and their validity (N, K): a vectorised DDA."""
    start = np.broadcast_to(geometry.to_cell_coordinates(start_xy), np.shape(end_xy))
    delta = geometry.to_cell_coordinates(end_xy) - start
    steps = np.ceil(np.max(np.abs(delta), axis=1)).astype(np.int64)
    k = np.arange(int(steps.max(initial=0)) + 1)
    fraction = k[None, :] / np.maximum(steps, 1)[:, None]
    valid = k[None, :] <= steps[:, None]
    points = start[:, None, :] + np.minimum(fraction, 1.0)[:, :, None] * delta[:, None, :]
    return np.floor(points).astype(np.int64), valid


class ReferenceGrid:
    """Log-odds updates and layers of ``OccupancyGrid`` as array code (full layer recomputation)."""

    def __init__(self, geometry, log_odds_hit, log_odds_miss, log_odds_min, log_odds_max, occupied_log_odds,
                 robot_radius_m, safety_m, clearance_penalty):
        self.geometry = geometry
        self._hit, self._miss, self._min, self._max = log_odds_hit, log_odds_miss, log_odds_min, log_odds_max
        self._occupied = occupied_log_odds
        self._radius_m, self._safety_m, self._penalty = robot_radius_m, safety_m, clearance_penalty
        self.log_odds = np.zeros(geometry.shape)
        self._unknown = None

    def update(self, origin_xy, ends_xy, hit) -> bool:
        """One scan; whether a cell crossed the occupied threshold."""
        origin = np.asarray(origin_xy, dtype=float)
        ends = np.asarray(ends_xy, dtype=float).reshape(-1, 2)
        hit = np.asarray(hit, dtype=bool)
        finite = np.all(np.isfinite(ends), axis=1)
        ends, hit = ends[finite], hit[finite]
        if len(ends) == 0:
            return False
        geometry = self.geometry
        cells, valid = traverse(geometry, origin, ends)
        steps = valid.sum(axis=1) - 1
        is_end = np.arange(valid.shape[1])[None, :] == steps[:, None]
        inside = geometry.contains(cells)
        flat = cells[..., 1] * geometry.width_cells + cells[..., 0]
        hit_mask = np.zeros(self.log_odds.size, dtype=bool)
        hit_mask[flat[is_end & hit[:, None] & inside]] = True
        miss_mask = np.zeros(self.log_odds.size, dtype=bool)
        miss_mask[flat[valid & inside]] = True
        miss_mask &= ~hit_mask
        hit_cells, miss_cells = np.flatnonzero(hit_mask), np.flatnonzero(miss_mask)
        values = self.log_odds.reshape(-1)
        touched = np.concatenate([hit_cells, miss_cells])
        before = values[touched] > self._occupied
        values[hit_cells] = np.minimum(values[hit_cells] + self._hit, self._max)
        values[miss_cells] = np.maximum(values[miss_cells] + self._miss, self._min)
        changed = bool(np.any(before != (values[touched] > self._occupied)))
        if changed:
            self._unknown = None
        return changed

    def occupied(self):
        return self.log_odds > self._occupied

    def layers(self) -> GridLayers:
        """The layers from a full distance transform; the unknown mask is the one of the first call after an
        occupancy change (``OccupancyGrid`` caches its layers until the next change)."""
        if self._unknown is None:
            self._unknown = self.log_odds == 0.0
        occupied = self.occupied()
        distance = (ndimage.distance_transform_edt(~occupied) * self.geometry.resolution_m if occupied.any()
                    else np.full(occupied.shape, np.inf))
        distance = np.minimum(distance, edge_distance_m(self.geometry))
        depth = np.clip((self._radius_m + self._safety_m - distance) / self._safety_m, 0.0, 1.0)
        return GridLayers(self.geometry, distance <= self._radius_m, 1.0 + self._penalty * depth, self._unknown,
                          occupied, self._penalty * self.geometry.resolution_m * math.sqrt(2.0) / self._safety_m)


def segments_clear(layers: GridLayers, start_xy, ends_xy):
    ends = np.asarray(ends_xy, dtype=float).reshape(-1, 2)
    if len(ends) == 0:
        return np.zeros(0, dtype=bool)
    cells, valid = traverse(layers.geometry, start_xy, ends)
    inside = layers.geometry.contains(cells)
    ix = np.clip(cells[..., 0], 0, layers.geometry.width_cells - 1)
    iy = np.clip(cells[..., 1], 0, layers.geometry.height_cells - 1)
    lethal = layers.lethal[iy, ix]
    cost = layers.clearance_cost[iy, ix]
    last = valid.sum(axis=1) - 1
    rows = np.arange(len(ends))
    allowed = np.maximum(cost[:, 0], cost[rows, last]) + layers.cost_per_cell
    bad = valid & (~inside | lethal | (cost > allowed[:, None]))
    return ~np.any(bad, axis=1)


def polyline_blocked(layers: GridLayers, points_xy) -> bool:
    cells, valid = traverse(layers.geometry, points_xy[:-1], points_xy[1:])
    cells = cells[valid]
    inside = layers.geometry.contains(cells)
    return bool(not np.all(inside) or np.any(layers.lethal[cells[:, 1], cells[:, 0]]))


def shortest(geometry: GridGeometry, cell_cost, lethal, start: int, goal: int):
    """Cell path of scipy's Dijkstra predecessors on the CSR move graph (None when unreachable)."""
    height, width = geometry.shape
    index = np.arange(height * width).reshape(height, width)
    sources, targets, corners_a, corners_b, lengths = [], [], [], [], []
    for dx, dy in NEIGHBOURS:
        rows = slice(max(0, -dy), height - max(0, dy))
        cols = slice(max(0, -dx), width - max(0, dx))
        source = index[rows, cols].ravel()
        sources.append(source)
        targets.append(source + dy * width + dx)
        corners_a.append(source + dx)
        corners_b.append(source + dy * width)
        lengths.append(np.full(source.size, math.hypot(dx, dy) * geometry.resolution_m))
    order = np.argsort(np.concatenate(sources), kind="stable")
    sources = np.concatenate(sources)[order]
    targets = np.concatenate(targets)[order]
    lengths_m = np.concatenate(lengths)[order]
    diagonal = np.flatnonzero(lengths_m > 1.2 * geometry.resolution_m)
    corner_a, corner_b = np.concatenate(corners_a)[order][diagonal], np.concatenate(corners_b)[order][diagonal]
    indptr = np.searchsorted(sources, np.arange(height * width + 1))
    blocked = lethal.reshape(-1)
    entry_cost = np.where(blocked, np.inf, cell_cost.reshape(-1))
    weights = lengths_m * entry_cost[targets]
    corner_block = np.where(blocked, np.inf, 0.0)
    weights[diagonal] += corner_block[corner_a] + corner_block[corner_b]
    graph = csr_matrix((weights, targets, indptr), shape=(blocked.size, blocked.size))
    distance, predecessors = dijkstra(graph, directed=True, indices=start, return_predecessors=True)
    if not np.isfinite(distance[goal]):
        return None
    path = [goal]
    while path[-1] != start:
        path.append(int(predecessors[path[-1]]))
    return np.array(path[::-1])
