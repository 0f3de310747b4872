"""Episode metrics for the APF vs IAPF comparison (paper Table 2 and Figure 27: time and path length;
Sections 5.1-5.3: collisions, safety distance, oscillation in traps), plus the benchmark suite's jerk and
BARN score.

BARN score (Perille, Truong, Xiao, Stone, "Benchmarking Metric Ground Navigation", IEEE SSRR 2020, and the
BARN Challenge at ICRA 2022, Xiao et al., arXiv:2208.10473): ``score = success * OT / clip(AT, 2 OT, 8 OT)``
with AT the actual traversal time and OT the optimal time, the length of the shortest collision-free path
divided by the robot's maximum speed. A successful run scores between 1/8 (8 OT or slower) and 1/2 (2 OT or
faster); a failure scores 0. The shortest path is a grid Dijkstra (:func:`shortest_path_length_m`) on the
static map inflated by the robot radius, as BARN computes it on its occupancy grids.

That shortest path knows the whole map. A robot that sees only what its lidar has shown it cannot, in general,
match it (it walks into a dead end before it can see the end). :func:`optimistic_exploration_length_m` is the
reference for such a robot: the same grid search under the freespace assumption (unknown space is free,
replanned as the map is revealed; Koenig and Likhachev, "D* Lite", AAAI 2002; the guidance's optimistic
unknown cells), driven ideally with a perfect sensor.

Functions take plain arrays so they apply to synthetic trajectories as well as to
:class:`~sim_world.runner.EpisodeResult` (:func:`episode_metrics`).
"""
from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from sim_world.geometry import as_point
from sim_world.runner import EpisodeResult
from sim_world.world import World, free_space_grid, grid_cell

DEFAULT_OSCILLATION_THRESHOLD_RADPS = 0.1


def path_length_m(xy: np.ndarray) -> float:
    """Length of the polyline through the ``(T, 2)`` positions (m); 0 for fewer than two points."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0


def oscillation_count(omega_radps: np.ndarray, threshold_radps: float = DEFAULT_OSCILLATION_THRESHOLD_RADPS) -> int:
    """Number of turn-direction reversals: sign changes between successive turn-rate samples whose
    magnitude exceeds ``threshold_radps`` (samples below it are ignored, so small jitter does not count)."""
    if not threshold_radps >= 0.0:
        raise ValueError(f"threshold_radps must be >= 0, got {threshold_radps!r}")
    omega = np.asarray(omega_radps, dtype=float).reshape(-1)
    signs = np.sign(omega[np.abs(omega) > threshold_radps])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def jerk_rms_mps3(v_mps: np.ndarray, dt_s: float) -> float:
    """RMS jerk (m/s^3) of a linear-velocity series sampled every ``dt_s``: second differences over dt^2;
    0 for fewer than three samples."""
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
    v = np.asarray(v_mps, dtype=float).reshape(-1)
    if len(v) < 3:
        return 0.0
    return float(np.sqrt(np.mean((np.diff(v, n=2) / dt_s**2) ** 2)))


def barn_score(success: bool, optimal_time_s: float, actual_time_s: float) -> float:
    """``success * OT / clip(AT, 2 OT, 8 OT)`` (BARN, see the module docstring); 0 for a failure."""
    if not (math.isfinite(optimal_time_s) and optimal_time_s > 0.0):
        raise ValueError(f"optimal_time_s must be finite and > 0, got {optimal_time_s!r}")
    if not success:
        return 0.0
    if not (math.isfinite(actual_time_s) and actual_time_s >= 0.0):
        raise ValueError(f"actual_time_s of a success must be finite and >= 0, got {actual_time_s!r}")
    return optimal_time_s / float(np.clip(actual_time_s, 2.0 * optimal_time_s, 8.0 * optimal_time_s))


def _grid_edges(free: np.ndarray, resolution_m: float) -> coo_matrix:
    """8-connected graph of the free cells of a ``(nx, ny)`` grid, edge weights in m."""
    index = np.arange(free.size).reshape(free.shape)
    rows, cols, weights = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        a = (slice(0, free.shape[0] - dx), slice(max(0, -dy), free.shape[1] - max(0, dy)))
        b = (slice(dx, free.shape[0]), slice(max(0, dy), free.shape[1] - max(0, -dy)))
        both = free[a] & free[b]
        rows.append(index[a][both])
        cols.append(index[b][both])
        weights.append(np.full(int(both.sum()), resolution_m * math.hypot(dx, dy)))
    rows, cols, weights = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    return coo_matrix((weights, (rows, cols)), shape=(free.size, free.size))


def shortest_grid_path(world: World, start_xy, goal_xy, inflation_m: float,
                       resolution_m: float = 0.1) -> tuple[float, np.ndarray]:
    """``(length m, cell centres (K, 2))`` of the shortest 8-connected grid path from start to goal through the
    static free space inflated by ``inflation_m`` (cells of ``resolution_m`` inside the bounds; moving
    obstacles ignored); ``(inf, (0, 2))`` when none exists or an end point lies in inflated space. Start and
    goal snap to their cells."""
    if not (math.isfinite(inflation_m) and inflation_m >= 0.0 and math.isfinite(resolution_m)
            and resolution_m > 0.0):
        raise ValueError(f"inflation_m must be >= 0 and resolution_m > 0, got {inflation_m!r}, {resolution_m!r}")
    free = free_space_grid(world, inflation_m, resolution_m)
    cells = []
    for point in (as_point(start_xy, "start_xy"), as_point(goal_xy, "goal_xy")):
        i, j = grid_cell(world, point, resolution_m)
        if not (0 <= i < free.shape[0] and 0 <= j < free.shape[1] and free[i, j]):
            return math.inf, np.zeros((0, 2))
        cells.append(i * free.shape[1] + j)
    lengths, predecessors = dijkstra(_grid_edges(free, resolution_m), directed=False, indices=cells[0],
                                     return_predecessors=True)
    if not math.isfinite(lengths[cells[1]]):
        return math.inf, np.zeros((0, 2))
    chain = [cells[1]]
    while chain[-1] != cells[0]:
        chain.append(int(predecessors[chain[-1]]))
    ij = np.array(np.unravel_index(chain[::-1], free.shape), dtype=float).T
    origin_xy = np.array([world.bounds.x_min_m, world.bounds.y_min_m])
    return float(lengths[cells[1]]), origin_xy + resolution_m * ij


def shortest_path_length_m(world: World, start_xy, goal_xy, inflation_m: float,
                           resolution_m: float = 0.1) -> float:
    """The length (m) of :func:`shortest_grid_path`: ``inf`` when there is no path."""
    return shortest_grid_path(world, start_xy, goal_xy, inflation_m, resolution_m)[0]


_NEIGHBOURS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


def optimistic_exploration_length_m(world: World, start_xy, goal_xy, inflation_m: float, sensor_range_m: float,
                                    resolution_m: float = 0.1, replan_distance_m: float = 0.3,
                                    beam_count: int = 360) -> float:
    """Length (m) driven by an ideal robot that navigates the static world knowing only what it has seen: at
    every stop a noise-free ``beam_count``-beam 360 degree range sensor of ``sensor_range_m`` reveals the
    surfaces in sight; cells within ``inflation_m`` of a seen surface are blocked, every other cell is free
    (the freespace assumption); it drives the shortest 8-connected path on that map (the grid of
    :func:`shortest_path_length_m`) for ``replan_distance_m``, then stops, senses and replans, until it is in
    the goal's cell. ``inf`` when its map shows no way. Equal to :func:`shortest_path_length_m` when nothing
    hides the way (the comparison point of a planner that explores with its lidar, as the guidance does)."""
    for name, value in (("inflation_m", inflation_m), ("sensor_range_m", sensor_range_m),
                        ("resolution_m", resolution_m), ("replan_distance_m", replan_distance_m)):
        if not (math.isfinite(value) and value >= 0.0 and (value > 0.0 or name == "inflation_m")):
            raise ValueError(f"{name} must be finite and > 0 (inflation_m >= 0), got {value!r}")
    shape = free_space_grid(world, 0.0, resolution_m).shape
    origin_xy = np.array([world.bounds.x_min_m, world.bounds.y_min_m])
    angles = np.linspace(-math.pi, math.pi, beam_count, endpoint=False)
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    seen_surface = np.zeros(shape, dtype=bool)
    cell, goal = grid_cell(world, start_xy, resolution_m), grid_cell(world, goal_xy, resolution_m)
    driven_m = 0.0
    while cell != goal:
        robot_xy = origin_xy + resolution_m * np.array(cell, dtype=float)
        ranges = world.static_geometry.raycast(robot_xy, angles, sensor_range_m)
        hit = np.isfinite(ranges)
        i, j = np.round((robot_xy + ranges[hit, None] * directions[hit] - origin_xy) / resolution_m).astype(int).T
        on_grid = (i >= 0) & (i < shape[0]) & (j >= 0) & (j < shape[1])
        seen_surface[i[on_grid], j[on_grid]] = True
        free = ndimage.distance_transform_edt(~seen_surface) * resolution_m > inflation_m
        free[cell] = True  # a cell seen too close only now can still be left
        if not (0 <= goal[0] < shape[0] and 0 <= goal[1] < shape[1] and free[goal]):
            return math.inf
        to_goal_m = dijkstra(_grid_edges(free, resolution_m), directed=False,
                             indices=goal[0] * shape[1] + goal[1]).reshape(shape)
        if not math.isfinite(to_goal_m[cell]):
            return math.inf
        leg_m = 0.0
        while cell != goal and leg_m < replan_distance_m:
            step_m, cell = _downhill_step(to_goal_m, cell, resolution_m)
            leg_m += step_m
        driven_m += leg_m
    return driven_m


def _downhill_step(to_goal_m: np.ndarray, cell: tuple[int, int], resolution_m: float) -> tuple[float, tuple[int, int]]:
    """The step (length m, next cell) along the shortest path of the distance-to-goal field ``to_goal_m``."""
    candidates = []
    for di, dj in _NEIGHBOURS:
        i, j = cell[0] + di, cell[1] + dj
        if 0 <= i < to_goal_m.shape[0] and 0 <= j < to_goal_m.shape[1]:
            step_m = resolution_m * math.hypot(di, dj)
            candidates.append((step_m + to_goal_m[i, j], step_m, (i, j)))
    _, step_m, next_cell = min(candidates)
    return step_m, next_cell


@dataclass(frozen=True)
class EpisodeMetrics:
    """Summary of one episode; ``time_to_goal_s`` is NaN when the goal was not reached."""

    success: bool
    collision: bool
    outcome: str
    min_clearance_m: float
    path_length_m: float
    time_to_goal_s: float
    duration_s: float
    oscillation_count: int
    mean_compute_time_s: float
    max_compute_time_s: float
    steps: int
    jerk_rms_mps3: float
    command_jerk_rms_mps3: float


CONTACT_STOPPED_MPS = 0.05
"""Below this speed (m/s) the robot counts as stopped at a contact."""


def contact_kind(result: EpisodeResult, world: World) -> str:
    """How the robot met the obstacle of its first collision (issue 12's split): ``""`` without a collision,
    ``"static"`` when the nearest obstacle at the contact is static, else ``"stopped"`` (speed below
    :data:`CONTACT_STOPPED_MPS`), ``"toward"`` (its velocity has a positive component toward the moving
    obstacle's centre) or ``"away"``."""
    if not result.collided:
        return ""
    index = int(np.argmax(result.clearances_m < 0.0))
    t_s, pose, v_mps = float(result.times_s[index]), result.poses[index], float(result.body_velocities[index, 0])
    static_m = float(world.static_geometry.distance(pose[None, :2])[0])
    moving = [(np.hypot(*(obstacle.motion.position(t_s) - pose[:2])) - obstacle.radius_m, obstacle)
              for obstacle in world.moving_obstacles]
    if not moving or static_m <= min(distance for distance, _ in moving):
        return "static"
    if abs(v_mps) < CONTACT_STOPPED_MPS:
        return "stopped"
    nearest = min(moving, key=lambda item: item[0])[1]
    offset = nearest.motion.position(t_s) - pose[:2]
    heading = np.array([math.cos(pose[2]), math.sin(pose[2])])
    return "toward" if v_mps * float(heading @ offset) > 0.0 else "away"


def episode_metrics(result: EpisodeResult,
                    oscillation_threshold_radps: float = DEFAULT_OSCILLATION_THRESHOLD_RADPS) -> EpisodeMetrics:
    """Metrics of a recorded episode (compute time is the controller's time per step; jerk of the actual
    and of the commanded linear velocity, at the episode's step)."""
    compute = result.controller_times_s
    dt_s = float(result.times_s[1] - result.times_s[0]) if len(result.times_s) > 1 else 1.0
    return EpisodeMetrics(
        success=result.success,
        collision=result.collided,
        outcome=result.outcome,
        min_clearance_m=float(np.min(result.clearances_m)),
        path_length_m=path_length_m(result.poses[:, :2]),
        time_to_goal_s=float(result.times_s[-1]) if result.success else float("nan"),
        duration_s=float(result.times_s[-1]),
        oscillation_count=oscillation_count(result.body_velocities[:, 1], oscillation_threshold_radps),
        mean_compute_time_s=float(np.mean(compute)) if len(compute) else 0.0,
        max_compute_time_s=float(np.max(compute)) if len(compute) else 0.0,
        steps=len(compute),
        jerk_rms_mps3=jerk_rms_mps3(result.body_velocities[:, 0], dt_s),
        command_jerk_rms_mps3=jerk_rms_mps3(result.commands[:, 0], dt_s),
    )
