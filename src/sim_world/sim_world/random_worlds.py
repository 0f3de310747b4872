"""Seeded random worlds for robustness runs beyond the paper's ten arena variants (Section 6.4, Figure 27).

A world is an empty rectangle with the start in a band near x = 0 and the goal in a band near x = width,
then (in this order, all from one ``numpy.random.default_rng(seed)``):

* ``trap_count`` traps across the start-goal line, open toward the start (the local-minimum case of
  Section 5.3): U-shaped (three plates) or C-shaped (an arc of columns too tight for the robot), each
  with ``trap_nesting - 1`` larger traps around it (traps inside traps);
* static clutter, discs and boxes, ``clutter_per_100m2`` items per 100 m^2;
* pedestrians walking back and forth across the start-goal line (Section 6.3).

More generators feed the benchmark suite: :func:`corridor_scenario` (a closed corridor with bends and
boxes jutting out of its walls), :func:`crowd_scenario` (an open area crossed by pedestrians walking back
and forth on random straight paths at random speeds), and two cell-grid worlds for the global guidance
(Section 7's intricate scenes): :func:`maze_scenario` (a depth-first maze) and :func:`dead_end_scenario`
(a long corridor with side dead ends, the goal behind its end wall). Two families for a small fast robot and
for crossing traffic: :func:`dense_clutter_world` (a BARN-like field of thin cylinders from a cellular
automaton, with a solvability check, difficulty figures and seed splits), :func:`crossing_scenario`
(pedestrians walking lanes across the route over a whole open field) and :func:`dense_moving_scenario` (the
dense field with moving cylinders on such lanes); ``src/sim_world/README.md`` documents their choices.

Every item keeps a body clearance of at least ``start_goal_clearance_m`` from the start and the goal (a
pedestrian over its whole path); an item that violates it is redrawn up to ``max_attempts`` times and then
dropped, so the start and the goal are always free. Solvability is not guaranteed (see
:func:`sim_world.world.free_space_connected` to filter).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Optional

import numpy as np
from scipy import ndimage
from scipy.spatial import Delaunay, cKDTree

from iapf_common.parameters import validate
from iapf_common.robot import load_robot_values
from sim_world.geometry import Circle, Geometry, Shape, Wall, box
from sim_world.metrics import shortest_grid_path
from sim_world.motion import BackAndForthMotion, StaticMotion
from sim_world.params import (CORRIDOR_WORLD_PARAMETERS, CORRIDOR_WORLD_RULES, CROSSING_WORLD_PARAMETERS,
                              CROSSING_WORLD_RULES, CROWD_WORLD_PARAMETERS, CROWD_WORLD_RULES,
                              DEAD_END_WORLD_PARAMETERS, DEAD_END_WORLD_RULES, DENSE_CLUTTER_PARAMETERS,
                              DENSE_CLUTTER_RULES, DENSE_MOVING_PARAMETERS, DENSE_MOVING_RULES,
                              MAZE_WORLD_PARAMETERS, MAZE_WORLD_RULES, RANDOM_WORLD_PARAMETERS,
                              RANDOM_WORLD_RULES)
from sim_world.robot import RobotLimits
from sim_world.scenario import RobotConfig, Scenario
from sim_world.world import Bounds, MovingObstacle, World

_TRAP_COLUMN_RADIUS_M = 0.2
_TRAP_COLUMN_GAP_M = 0.3


def _keeps_clear(shapes: list[Shape], points: np.ndarray, min_distance_m: float) -> bool:
    return bool(np.all(Geometry.from_shapes(shapes).distance(points) >= min_distance_m))


def _draw(rng: np.random.Generator, make: Callable[[np.random.Generator], Any], accept: Callable[[Any], bool],
          attempts: int) -> Optional[Any]:
    for _ in range(attempts):
        candidate = make(rng)
        if accept(candidate):
            return candidate
    return None


def _u_trap(center: np.ndarray, axis: np.ndarray, width_m: float, depth_m: float) -> list[Shape]:
    across = np.array([-axis[1], axis[0]]) * 0.5 * width_m
    mouth, back = center - 0.5 * depth_m * axis, center + 0.5 * depth_m * axis
    return [Wall([mouth + across, back + across, back - across, mouth - across])]


def _c_trap(center: np.ndarray, axis: np.ndarray, width_m: float) -> list[Shape]:
    radius = 0.5 * width_m + _TRAP_COLUMN_RADIUS_M
    spacing = 2.0 * _TRAP_COLUMN_RADIUS_M + _TRAP_COLUMN_GAP_M
    span = math.radians(110.0)
    count = max(3, int(math.ceil(2.0 * span * radius / spacing)) + 1)
    heading = math.atan2(axis[1], axis[0])
    angles = heading + np.linspace(-span, span, count)
    return [Circle(center + radius * np.array([math.cos(a), math.sin(a)]), _TRAP_COLUMN_RADIUS_M) for a in angles]


def _nested_traps(center: np.ndarray, axis: np.ndarray, p: Mapping[str, Any]) -> list[Shape]:
    """``trap_nesting`` traps around one centre, each ``2 trap_nest_gap_m`` wider and deeper than the one inside."""
    shapes: list[Shape] = []
    for level in range(p["trap_nesting"]):
        grow = 2.0 * level * p["trap_nest_gap_m"]
        if p["trap_curved"]:
            shapes += _c_trap(center, axis, p["trap_width_m"] + grow)
        else:
            shapes += _u_trap(center, axis, p["trap_width_m"] + grow, p["trap_depth_m"] + grow)
    return shapes


def _clutter_item(rng: np.random.Generator, p: Mapping[str, Any]) -> Shape:
    size = rng.uniform(p["obstacle_size_min_m"], p["obstacle_size_max_m"])
    center = rng.uniform([0.0, 0.0], [p["width_m"], p["height_m"]])
    if rng.uniform() < p["box_fraction"]:
        aspect = rng.uniform(0.5, 1.0)
        return box(center, (2.0 * size, 2.0 * size * aspect), rng.uniform(-math.pi, math.pi))
    return Circle(center, size)


def random_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """A random :class:`~sim_world.scenario.Scenario` from :data:`RANDOM_WORLD_PARAMETERS` values.

    Raises :class:`~iapf_common.parameters.ParameterError` for bad values.
    """
    p = validate(RANDOM_WORLD_PARAMETERS, dict(values or {}), RANDOM_WORLD_RULES)
    rng = np.random.default_rng(p["seed"])
    width, height, radius = p["width_m"], p["height_m"], p["robot_radius_m"]
    margin, band = radius + 0.5, 0.2 * width
    start = np.array([rng.uniform(margin, band), rng.uniform(margin, height - margin)])
    goal = np.array([rng.uniform(width - band, width - margin), rng.uniform(margin, height - margin)])
    ends = np.array([start, goal])
    min_distance = p["start_goal_clearance_m"] + radius
    line = goal - start
    axis = line / np.linalg.norm(line)
    attempts = p["max_attempts"]

    def accept(shapes: list[Shape]) -> bool:
        return _keeps_clear(shapes, ends, min_distance)

    shapes: list[Shape] = []
    for index in range(p["trap_count"]):
        def make_trap(generator, index=index):
            fraction = (index + 1) / (p["trap_count"] + 1) + generator.uniform(-0.1, 0.1)
            return _nested_traps(start + fraction * line, axis, p)
        shapes += _draw(rng, make_trap, accept, attempts) or []
    clutter_count = int(round(p["clutter_per_100m2"] * width * height / 100.0))
    for _ in range(clutter_count):
        shapes += _draw(rng, lambda generator: [_clutter_item(generator, p)], accept, attempts) or []

    pedestrians = []
    bounds = Bounds(0.0, width, 0.0, height, walls=p["arena_walls"])
    for index in range(p["pedestrian_count"]):
        def make_path(generator):
            crossing = start + generator.uniform(0.25, 0.75) * line
            angle = math.atan2(axis[1], axis[0]) + math.pi / 2.0 + generator.uniform(-0.5, 0.5)
            half = generator.uniform(2.0, 5.0) * np.array([math.cos(angle), math.sin(angle)])
            return (crossing - half, crossing + half) if generator.uniform() < 0.5 else (crossing + half,
                                                                                          crossing - half)

        def accept_path(path):
            return (bool(np.all(bounds.contains(np.array(path))))
                    and _keeps_clear([Wall(np.array(path))], ends, min_distance + p["pedestrian_radius_m"]))
        path = _draw(rng, make_path, accept_path, attempts)
        if path is not None:
            pedestrians.append(MovingObstacle(f"pedestrian_{index}", p["pedestrian_radius_m"],
                                              BackAndForthMotion(path[0], path[1], p["pedestrian_speed_mps"])))

    world = World(shapes, pedestrians, StaticMotion(goal), bounds)
    yaw = math.atan2(line[1], line[0])
    return Scenario(
        name=f"random_{p['seed']}",
        description=(f"random world seed {p['seed']}: {len(shapes)} static shapes, "
                     f"{len(pedestrians)} pedestrians"),
        world=world,
        robot=RobotConfig((float(start[0]), float(start[1]), yaw), radius, RobotLimits()),
        dt_s=p["dt_s"],
        timeout_s=p["timeout_s"],
        goal_tolerance_m=0.3,
        planner_overrides={},
    )


def random_scenarios(count: int, values: Optional[Mapping[str, Any]] = None) -> list[Scenario]:
    """``count`` random scenarios with seeds ``seed, seed + 1, ...`` (``seed`` from ``values``, default 0)."""
    base = dict(values or {})
    first = int(base.get("seed", 0))
    return [random_scenario({**base, "seed": first + i}) for i in range(count)]


def _offset_polyline(points: np.ndarray, offset_m: float) -> np.ndarray:
    """The polyline shifted sideways by ``offset_m`` (left positive), mitred at the vertices."""
    directions = np.diff(points, axis=0)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    normals = np.column_stack([-directions[:, 1], directions[:, 0]])
    vertex_normals = np.vstack([normals[:1], normals[:-1] + normals[1:], normals[-1:]])
    vertex_normals /= np.linalg.norm(vertex_normals, axis=1, keepdims=True)
    cosines = np.einsum("ij,ij->i", vertex_normals, np.vstack([normals[:1], normals]))
    return points + offset_m * vertex_normals / cosines[:, None]


def _wall_box(rng: np.random.Generator, centre_line: np.ndarray, p: Mapping[str, Any]) -> Shape:
    """A box jutting ``depth`` into the corridor from one wall at a random place along the centre line."""
    segment = int(rng.integers(len(centre_line) - 1))
    a, b = centre_line[segment], centre_line[segment + 1]
    along = (b - a) / np.linalg.norm(b - a)
    side = rng.choice([-1.0, 1.0])
    normal = side * np.array([-along[1], along[0]])
    depth = rng.uniform(0.2, p["clutter_depth_max_m"])
    wall_point = a + rng.uniform(0.0, 1.0) * (b - a) + 0.5 * p["corridor_width_m"] * normal
    centre = wall_point - 0.5 * depth * normal
    return box(centre, (rng.uniform(0.5, 1.5), depth), math.atan2(along[1], along[0]))


def corridor_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """A corridor from :data:`~sim_world.params.CORRIDOR_WORLD_PARAMETERS` values: a centre line from x = 0
    to ``length_m`` through ``bend_count`` waypoints at random lateral offsets, two walls at half the width
    either side joined by end caps, boxes jutting out of the walls; start 1 m inside the first cap facing
    along the corridor, goal 1 m inside the last. Raises ParameterError for bad values."""
    p = validate(CORRIDOR_WORLD_PARAMETERS, dict(values or {}), CORRIDOR_WORLD_RULES)
    rng = np.random.default_rng(p["seed"])
    xs = np.linspace(0.0, p["length_m"], p["bend_count"] + 2)
    offsets = np.concatenate([[0.0], rng.uniform(-p["bend_offset_max_m"], p["bend_offset_max_m"],
                                                 p["bend_count"]), [0.0]])
    centre_line = np.column_stack([xs, offsets])
    half = 0.5 * p["corridor_width_m"]
    left, right = _offset_polyline(centre_line, half), _offset_polyline(centre_line, -half)
    shapes: list[Shape] = [Wall(np.vstack([left, right[::-1], left[:1]]))]
    first_dir = (centre_line[1] - centre_line[0]) / np.linalg.norm(centre_line[1] - centre_line[0])
    last_dir = (centre_line[-1] - centre_line[-2]) / np.linalg.norm(centre_line[-1] - centre_line[-2])
    start, goal = centre_line[0] + first_dir, centre_line[-1] - last_dir
    ends = np.array([start, goal])
    min_distance = p["start_goal_clearance_m"] + p["robot_radius_m"]
    for _ in range(p["clutter_count"]):
        shapes += _draw(rng, lambda generator: [_wall_box(generator, centre_line, p)],
                        lambda candidate: _keeps_clear(candidate, ends, min_distance), p["max_attempts"]) or []
    corners = np.vstack([left, right])
    bounds = Bounds(float(corners[:, 0].min() - 1.0), float(corners[:, 0].max() + 1.0),
                    float(corners[:, 1].min() - 1.0), float(corners[:, 1].max() + 1.0))
    return Scenario(
        name=f"corridor_{p['seed']}",
        description=(f"corridor seed {p['seed']}: {p['corridor_width_m']:.1f} m wide, {p['bend_count']} bends, "
                     f"{len(shapes) - 1} wall boxes"),
        world=World(shapes, [], StaticMotion(goal), bounds),
        robot=RobotConfig((float(start[0]), float(start[1]), math.atan2(first_dir[1], first_dir[0])),
                          p["robot_radius_m"], RobotLimits()),
        dt_s=p["dt_s"], timeout_s=p["timeout_s"], goal_tolerance_m=0.3, planner_overrides={},
    )


def crowd_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """An open area from :data:`~sim_world.params.CROWD_WORLD_PARAMETERS` values crossed by a crowd: each
    pedestrian walks back and forth on a straight path of random length and direction centred in the middle
    60 % of the area, at a random speed, keeping the start/goal clearance over its whole path (redrawn up to
    ``max_attempts`` times, then dropped). Start near x = 0 and goal near x = width at mid height. Raises
    ParameterError for bad values."""
    p = validate(CROWD_WORLD_PARAMETERS, dict(values or {}), CROWD_WORLD_RULES)
    rng = np.random.default_rng(p["seed"])
    width, height, radius = p["width_m"], p["height_m"], p["robot_radius_m"]
    start, goal = np.array([radius + 1.0, 0.5 * height]), np.array([width - radius - 1.0, 0.5 * height])
    ends = np.array([start, goal])
    bounds = Bounds(0.0, width, 0.0, height)
    min_distance = p["start_goal_clearance_m"] + radius + p["pedestrian_radius_m"]

    def make_path(generator):
        centre = generator.uniform([0.2 * width, 0.2 * height], [0.8 * width, 0.8 * height])
        angle = generator.uniform(-math.pi, math.pi)
        half = 0.5 * generator.uniform(p["path_length_min_m"], p["path_length_max_m"])
        offset = half * np.array([math.cos(angle), math.sin(angle)])
        return centre - offset, centre + offset, generator.uniform(p["pedestrian_speed_min_mps"],
                                                                   p["pedestrian_speed_max_mps"])

    def accept(path):
        points = np.array(path[:2])
        return bool(np.all(bounds.contains(points))) and _keeps_clear([Wall(points)], ends, min_distance)

    pedestrians = []
    for index in range(p["pedestrian_count"]):
        path = _draw(rng, make_path, accept, p["max_attempts"])
        if path is not None:
            pedestrians.append(MovingObstacle(f"pedestrian_{index}", p["pedestrian_radius_m"],
                                              BackAndForthMotion(path[0], path[1], path[2])))
    return Scenario(
        name=f"crowd_{p['seed']}",
        description=f"crowd seed {p['seed']}: {len(pedestrians)} pedestrians",
        world=World([], pedestrians, StaticMotion(goal), bounds),
        robot=RobotConfig((float(start[0]), float(start[1]), 0.0), radius, RobotLimits()),
        dt_s=p["dt_s"], timeout_s=p["timeout_s"], goal_tolerance_m=0.3, planner_overrides={},
    )


Cell = tuple[int, int]


def cell_walls(cells: set[Cell], links: set[frozenset], cell_size_m: float) -> list[Shape]:
    """Walls of a cell-grid world: a plate on every side of an open cell (in ``cells``) that is not a link
    (``frozenset({a, b})`` of two neighbouring open cells); collinear plates merged into one wall."""
    vertical: dict[int, set[int]] = {}
    horizontal: dict[int, set[int]] = {}
    for cx, cy in cells:
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            if frozenset({(cx, cy), (cx + dx, cy + dy)}) in links:
                continue
            if dx:
                vertical.setdefault(cx + max(dx, 0), set()).add(cy)
            else:
                horizontal.setdefault(cy + max(dy, 0), set()).add(cx)
    walls: list[Shape] = []
    for line, is_vertical in ((vertical, True), (horizontal, False)):
        for fixed, units in sorted(line.items()):
            for first, last in _runs(sorted(units)):
                ends = [[fixed, first], [fixed, last + 1]] if is_vertical else [[first, fixed], [last + 1, fixed]]
                walls.append(Wall(cell_size_m * np.array(ends, dtype=float)))
    return walls


def _runs(values: list[int]) -> list[tuple[int, int]]:
    """Consecutive runs ``(first, last)`` of sorted integers."""
    runs, first = [], values[0]
    for previous, value in zip(values, values[1:]):
        if value != previous + 1:
            runs.append((first, previous))
            first = value
    runs.append((first, values[-1]))
    return runs


def _cell_centre(cell: Cell, cell_size_m: float) -> np.ndarray:
    return (np.asarray(cell, dtype=float) + 0.5) * cell_size_m


def _cell_world_scenario(name: str, description: str, cells: set[Cell], links: set[frozenset], start: Cell,
                         goal: Cell, p: Mapping[str, Any]) -> Scenario:
    size = p["cell_size_m"]
    corners = np.array(sorted(cells))
    bounds = Bounds(-1.0, float((corners[:, 0].max() + 1) * size + 1.0), -1.0,
                    float((corners[:, 1].max() + 1) * size + 1.0))
    first_step = next((b for link in links if start in link for b in link if b != start), goal)
    heading = np.subtract(first_step, start)
    start_xy, goal_xy = _cell_centre(start, size), _cell_centre(goal, size)
    return Scenario(
        name=name, description=description,
        world=World(cell_walls(cells, links, size), [], StaticMotion(goal_xy), bounds),
        robot=RobotConfig((float(start_xy[0]), float(start_xy[1]), math.atan2(heading[1], heading[0])),
                          p["robot_radius_m"], RobotLimits()),
        dt_s=p["dt_s"], timeout_s=p["timeout_s"], goal_tolerance_m=0.3, planner_overrides={},
    )


def maze_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """A maze from :data:`~sim_world.params.MAZE_WORLD_PARAMETERS` values: a depth-first (recursive
    backtracker) spanning tree over ``cells_x`` x ``cells_y`` cells of ``cell_size_m``, then a share
    ``extra_openings`` of the remaining interior walls removed; walls are plates on the cell sides. Start at
    the centre of cell (0, 0) facing its first passage, goal at the centre of the opposite corner cell. Every
    cell is reachable, so the maze is solvable for a robot narrower than a cell. ParameterError for bad values."""
    p = validate(MAZE_WORLD_PARAMETERS, dict(values or {}), MAZE_WORLD_RULES)
    rng = np.random.default_rng(p["seed"])
    nx, ny = p["cells_x"], p["cells_y"]
    cells = {(x, y) for x in range(nx) for y in range(ny)}
    links: set[frozenset] = set()
    visited, stack = {(0, 0)}, [(0, 0)]
    while stack:
        x, y = stack[-1]
        unvisited = [(x + dx, y + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                     if (x + dx, y + dy) in cells and (x + dx, y + dy) not in visited]
        if not unvisited:
            stack.pop()
            continue
        chosen = unvisited[int(rng.integers(len(unvisited)))]
        links.add(frozenset({(x, y), chosen}))
        visited.add(chosen)
        stack.append(chosen)
    closed = sorted((a, b) for a in sorted(cells) for b in ((a[0] + 1, a[1]), (a[0], a[1] + 1))
                    if b in cells and frozenset({a, b}) not in links)
    opened = rng.uniform(size=len(closed)) < p["extra_openings"]
    links |= {frozenset(pair) for pair, chosen in zip(closed, opened) if chosen}
    return _cell_world_scenario(f"maze_{p['seed']}", f"maze seed {p['seed']}: {nx} x {ny} cells of "
                                f"{p['cell_size_m']:.1f} m, {int(opened.sum())} extra openings", cells, links,
                                (0, 0), (nx - 1, ny - 1), p)


def dead_end_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """Dead-end corridors from :data:`~sim_world.params.DEAD_END_WORLD_PARAMETERS` values, on a grid of
    ``cell_size_m`` cells: a straight main corridor of ``length_cells`` cells from the start toward the goal,
    closed at its end; the goal in the cell just behind that end wall. The way there branches off the main
    corridor at a random cell, runs parallel to it 1..``detour_offset_max_cells`` cells to one side and comes
    back to the goal cell. ``stub_count`` side dead ends of 1..``stub_length_max_cells`` cells branch off the
    main corridor where they do not meet the detour. The straight line start -> goal runs into the dead end,
    the local-minimum case a local planner cannot resolve. ParameterError for bad values."""
    p = validate(DEAD_END_WORLD_PARAMETERS, dict(values or {}), DEAD_END_WORLD_RULES)
    rng = np.random.default_rng(p["seed"])
    length, reach = p["length_cells"], max(p["detour_offset_max_cells"], p["stub_length_max_cells"])
    row = reach
    side = int(rng.choice([-1, 1]))
    offset = int(rng.integers(1, p["detour_offset_max_cells"] + 1))
    branch = int(rng.integers(1, length - 1))
    main = [(x, row) for x in range(length)]
    detour = ([(branch, row + side * k) for k in range(1, offset + 1)]
              + [(x, row + side * offset) for x in range(branch + 1, length + 1)]
              + [(length, row + side * k) for k in range(offset - 1, -1, -1)])
    route = main[: branch + 1] + detour
    links = {frozenset(pair) for pair in zip(main, main[1:])}
    links |= {frozenset(pair) for pair in zip(route[branch:], route[branch + 1:])}
    cells = set(main) | set(detour)
    for _ in range(p["stub_count"]):
        x = int(rng.integers(1, length))
        stub_side = int(rng.choice([-1, 1]))
        stub_length = int(rng.integers(1, p["stub_length_max_cells"] + 1))
        stub = [(x, row + stub_side * k) for k in range(1, stub_length + 1)]
        if any(cell in cells for cell in stub):
            continue
        cells |= set(stub)
        links |= {frozenset(pair) for pair in zip([(x, row)] + stub, stub)}
    return _cell_world_scenario(f"dead_end_{p['seed']}", f"dead-end corridors seed {p['seed']}: "
                                f"{length} cells of {p['cell_size_m']:.1f} m, detour {offset} cells "
                                f"{'left' if side > 0 else 'right'} from cell {branch}", cells, links,
                                (0, row), (length, row), p)


# -------------------------------------------------------------------- dense clutter (issue 11, BARN-like)
_NEIGHBOURS_KERNEL = np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]])


def occupied_neighbours(occupied: np.ndarray) -> np.ndarray:
    """Per cell of a dense-clutter grid (index ``[along, across]``) its occupied 8-neighbours; beyond the side
    edges (across) the side walls count as occupied, beyond the entry and exit edges the open floor as free."""
    padded = np.pad(np.pad(occupied, ((1, 1), (0, 0)), constant_values=False), ((0, 0), (1, 1)),
                    constant_values=True)
    return ndimage.convolve(padded.astype(int), _NEIGHBOURS_KERNEL, mode="constant")[1:-1, 1:-1]


def smooth_cells(occupied: np.ndarray, birth_neighbours: int, survival_neighbours: int) -> np.ndarray:
    """One pass of the cellular automaton: occupied with at least ``birth_neighbours`` occupied neighbours, free
    with fewer than ``survival_neighbours``, unchanged in between (all cells at once)."""
    count = occupied_neighbours(occupied)
    return np.where(count >= birth_neighbours, True, np.where(count < survival_neighbours, False, occupied))


def cylinder_cells(occupied: np.ndarray) -> np.ndarray:
    """The occupied cells with a free 8-neighbour (the others are hidden behind them and get no cylinder)."""
    return occupied & (occupied_neighbours(occupied) < 8)


@dataclass(frozen=True)
class DenseClutterWorld:
    """A dense-clutter scenario with what made it: the smoothed cell grid ``occupied`` (``[along, across]``),
    the cylinder cells ``(K, 2)``, the drawn initial fill share and pass count, the validated parameters."""

    scenario: Scenario
    occupied: np.ndarray
    cylinder_cells: np.ndarray
    initial_fill: float
    smoothing_passes: int
    params: Mapping[str, Any]


def dense_clutter_world(values: Optional[Mapping[str, Any]] = None,
                        occupied: Optional[np.ndarray] = None) -> DenseClutterWorld:
    """A dense-clutter world from :data:`~sim_world.params.DENSE_CLUTTER_PARAMETERS` values (BARN, Perille et
    al., SSRR 2020): a field of ``cells_along`` x ``cells_across`` cells of ``cell_size_m`` from x = 0 along
    +x, filled at random with a share drawn in [fill_min, fill_max], smoothed by a drawn number of
    :func:`smooth_cells` passes; a cylinder in every :func:`cylinder_cells` cell. The hall is closed: its side
    walls run along the field's sides (y = 0 and y = field width) from behind the start to beyond the goal.
    Start 2-3 m before the field facing +x, goal 3-4 m beyond it (defaults), each offset sideways.
    ``occupied`` replaces the automaton's cells (a hand-made field, same shape). ParameterError for bad
    values; solvability is :func:`dense_clutter_path`'s."""
    p = validate(DENSE_CLUTTER_PARAMETERS, dict(values or {}), DENSE_CLUTTER_RULES)
    rng = np.random.default_rng(p["seed"])
    shape = (p["cells_along"], p["cells_across"])
    initial_fill = float(rng.uniform(p["fill_min"], p["fill_max"]))
    passes = int(rng.integers(p["smoothing_passes_min"], p["smoothing_passes_max"] + 1))
    if occupied is None:
        occupied = rng.uniform(size=shape) < initial_fill
        for _ in range(passes):
            occupied = smooth_cells(occupied, p["birth_neighbours"], p["survival_neighbours"])
    elif np.shape(occupied) != shape:
        raise ValueError(f"occupied must have shape {shape} (cells_along, cells_across), got {np.shape(occupied)}")
    occupied = np.asarray(occupied, dtype=bool)
    cells = np.argwhere(cylinder_cells(occupied))
    size = p["cell_size_m"]
    length_m, width_m = shape[0] * size, shape[1] * size
    offset = p["lateral_offset_max_m"]
    start = np.array([-rng.uniform(p["start_distance_min_m"], p["start_distance_max_m"]),
                      0.5 * width_m + rng.uniform(-offset, offset)])
    goal = np.array([length_m + rng.uniform(p["goal_distance_min_m"], p["goal_distance_max_m"]),
                     0.5 * width_m + rng.uniform(-offset, offset)])
    margin = p["end_wall_margin_m"]
    bounds = Bounds(float(start[0] - margin), float(goal[0] + margin), 0.0, width_m, walls=True)
    scenario = Scenario(
        name=f"dense_{p['seed']}",
        description=(f"dense clutter seed {p['seed']}: {shape[0]} x {shape[1]} cells of {size:.2f} m, initial fill "
                     f"{initial_fill:.2f}, {passes} passes, {len(cells)} cylinders"),
        world=World([Circle((cell + 0.5) * size, p["cylinder_radius_m"]) for cell in cells], [],
                    StaticMotion(goal), bounds),
        robot=RobotConfig.from_description((float(start[0]), float(start[1]), 0.0),
                                           load_robot_values(p["robot_description"])),
        dt_s=p["dt_s"], timeout_s=p["timeout_s"], goal_tolerance_m=p["goal_tolerance_m"], planner_overrides={},
        robot_description=p["robot_description"],
    )
    return DenseClutterWorld(scenario, occupied, cells, initial_fill, passes, p)


def dense_clutter_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """The scenario of :func:`dense_clutter_world` (not filtered for solvability: see
    :func:`dense_clutter_family`)."""
    return dense_clutter_world(values).scenario


def dense_clutter_path(world: DenseClutterWorld) -> tuple[float, np.ndarray]:
    """The solvability check: ``(length m, (K, 2) points)`` of the shortest grid path
    (:func:`~sim_world.metrics.shortest_grid_path`, cells of ``solvability_resolution_m``) of the robot disc
    grown by ``clearance_margin_m``, less half a cell (the grid's tolerance: a passage of 2 (r + margin)
    between surfaces always has free cells, one narrower than 2 (r + margin) - resolution never);
    ``inf`` when the world has no such path."""
    p, scenario = world.params, world.scenario
    resolution_m = p["solvability_resolution_m"]
    inflation_m = p["robot_radius_m"] + p["clearance_margin_m"] - 0.5 * resolution_m
    return shortest_grid_path(scenario.world, scenario.robot.start_pose[:2], scenario.world.goal_position(0.0),
                              inflation_m, resolution_m)


def _gates(world: World) -> tuple[np.ndarray, np.ndarray]:
    """The passages between the static circles and the two side walls: the edges ``(G, 2, 2)`` of the Delaunay
    triangulation of the circle centres and their feet on the walls (and the hall's corners), and the surface
    gap (m) across each (centre distance less the radii; a foot has none). For circles of one radius the
    Delaunay edges are the narrowest passages between them."""
    circles, bounds = world.static_geometry.circles, world.bounds
    xs = np.unique(np.concatenate([circles[:, 0], [bounds.x_min_m, bounds.x_max_m]]))
    feet = np.vstack([np.column_stack([xs, np.full(len(xs), y)]) for y in (bounds.y_min_m, bounds.y_max_m)])
    points = np.vstack([circles[:, :2], feet])
    radii = np.concatenate([circles[:, 2], np.zeros(len(feet))])
    triangles = Delaunay(points).simplices
    edges = np.unique(np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [0, 2]]]), axis=1),
                      axis=0)
    a, b = edges.T
    return np.stack([points[a], points[b]], axis=1), np.hypot(*(points[a] - points[b]).T) - radii[a] - radii[b]


def _orientation(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _crossed(path_xy: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """``(G,)`` True where the polyline ``path_xy`` crosses or touches the segment (not merely runs along it)."""
    turns = np.any(np.abs(np.diff(np.diff(path_xy, axis=0), axis=0)) > 1e-9, axis=1)
    corners = path_xy[np.concatenate([[0], np.flatnonzero(turns) + 1, [len(path_xy) - 1]])]
    p1, p2 = corners[:-1, None], corners[1:, None]
    q1, q2 = segments[None, :, 0], segments[None, :, 1]
    d1, d2 = _orientation(q1, q2, p1), _orientation(q1, q2, p2)
    d3, d4 = _orientation(p1, p2, q1), _orientation(p1, p2, q2)
    return np.any((d1 * d2 <= 0.0) & (d3 * d4 <= 0.0) & ~((d1 == 0.0) & (d2 == 0.0)), axis=0)


@dataclass(frozen=True)
class DenseClutterDifficulty:
    """Difficulty of one dense-clutter world. ``fill_pct``: occupied cells after smoothing; ``shortest_path_m``:
    :func:`dense_clutter_path` (inf: unsolvable, then the path figures are NaN); ``path_ratio``: over the
    shortest 8-connected grid path between its end cells in an empty hall (the octile distance; 1 = no
    detour); ``narrowest_gap_m``: the smallest surface-to-surface gap the path passes through
    (between two cylinders or a cylinder and a side wall; at most the hall width); ``mean_clearance_m``: mean
    distance from the path's points inside the field to the nearest cylinder surface."""

    seed: int
    initial_fill: float
    smoothing_passes: int
    fill_pct: float
    cylinder_count: int
    shortest_path_m: float
    path_ratio: float
    narrowest_gap_m: float
    mean_clearance_m: float

    @property
    def solvable(self) -> bool:
        return math.isfinite(self.shortest_path_m)


def dense_clutter_difficulty(world: DenseClutterWorld) -> DenseClutterDifficulty:
    """The :class:`DenseClutterDifficulty` figures of ``world``."""
    scenario, p = world.scenario, world.params
    length_m, path_xy = dense_clutter_path(world)
    figures = (math.nan, math.nan, math.nan)
    if math.isfinite(length_m):
        start, goal = path_xy[0], path_xy[-1]
        gates, gaps_m = _gates(scenario.world)
        width_m = scenario.world.bounds.y_max_m - scenario.world.bounds.y_min_m
        circles = scenario.world.static_geometry.circles
        inside = path_xy[(path_xy[:, 0] >= 0.0) & (path_xy[:, 0] <= p["cells_along"] * p["cell_size_m"])]
        clearance_m = (float(np.mean(cKDTree(circles[:, :2]).query(inside)[0] - p["cylinder_radius_m"]))
                       if len(circles) and len(inside) else math.inf)
        along, across = sorted(np.abs(goal - start), reverse=True)
        figures = (length_m / float(along + (math.sqrt(2.0) - 1.0) * across),
                   float(min(width_m, np.min(gaps_m[_crossed(path_xy, gates)], initial=math.inf))), clearance_m)
    return DenseClutterDifficulty(p["seed"], world.initial_fill, world.smoothing_passes,
                                  100.0 * float(np.mean(world.occupied)), len(world.cylinder_cells), length_m,
                                  *figures)


def dense_clutter_family(count: int, first_seed: int = 0, values: Optional[Mapping[str, Any]] = None) -> list[int]:
    """The first ``count`` seeds from ``first_seed`` on whose world (``values`` over the defaults) is solvable
    (:func:`dense_clutter_path`), in order; the unsolvable ones are skipped. ValueError when fewer than 1 in 20
    seeds is solvable (parameters that leave no room)."""
    seeds, seed, last = [], first_seed, first_seed + 20 * count
    while len(seeds) < count:
        if seed >= last:
            raise ValueError(f"only {len(seeds)} of {seed - first_seed} dense-clutter seeds from {first_seed} are "
                             f"solvable with {dict(values or {})}")
        if math.isfinite(dense_clutter_path(dense_clutter_world({**dict(values or {}), "seed": seed}))[0]):
            seeds.append(seed)
        seed += 1
    return seeds


DENSE_CLUTTER_SPLITS = {"training": (0, 100), "held_out": (100_000, 300)}
"""Seed splits of the dense-clutter family (defaults): ``(first seed, count)``, the first ``count`` solvable
seeds from ``first seed`` (:func:`dense_clutter_family`); disjoint, so defaults chosen on ``training`` are
reported on ``held_out``."""


@functools.lru_cache(maxsize=None)
def dense_clutter_split(name: str) -> tuple[int, ...]:
    """The seeds of the :data:`DENSE_CLUTTER_SPLITS` split ``name`` (computed once per process)."""
    first_seed, count = DENSE_CLUTTER_SPLITS[name]
    return tuple(dense_clutter_family(count, first_seed))


# ---------------------------------------------------------------- crossing traffic (issue 12)
def _lane(crossing_xy: np.ndarray, direction_xy: np.ndarray, box: tuple[float, float, float, float]) -> np.ndarray:
    """``(2, 2)`` ends of the straight lane through ``crossing_xy`` along ``direction_xy`` (unit) from side to side
    of the rectangle ``box`` = (x_min, x_max, y_min, y_max)."""
    low, high = -math.inf, math.inf
    for axis, edges in enumerate((box[:2], box[2:])):
        if abs(direction_xy[axis]) > 1e-12:
            near, far = sorted((edge - crossing_xy[axis]) / direction_xy[axis] for edge in edges)
            low, high = max(low, near), min(high, far)
    return crossing_xy + np.multiply.outer([low, high], direction_xy)


def _keeps_clear_until(motion: BackAndForthMotion, point: np.ndarray, min_distance_m: float, until_s: float) -> bool:
    """True when the walk's centre keeps ``min_distance_m`` from ``point`` over [0, ``until_s``] (exact: the track
    is straight between the turns)."""
    leg_s = motion.length_m / motion.speed_mps
    turns_s = leg_s - motion.phase_s % leg_s + leg_s * np.arange(int(until_s / leg_s) + 1)
    track = motion.position(np.concatenate([[0.0], turns_s[turns_s < until_s], [until_s]]))
    return _keeps_clear([Wall(track)], point[None], min_distance_m)


def crossing_walkers(rng: np.random.Generator, p: Mapping[str, Any], start: np.ndarray, goal: np.ndarray,
                     box: tuple[float, float, float, float], count: int, radius_m: float,
                     speeds_mps: tuple[float, float], name: str) -> list[MovingObstacle]:
    """``count`` discs walking back and forth on straight lanes across the start-goal route, each lane from side
    to side of ``box`` (centres; the whole field), crossing the route at a uniform point between start +
    ``lane_route_margin_m`` and goal - ``lane_route_margin_m`` at an angle to the route's normal drawn in
    +-``crossing_angle_max_rad``, from a random end, at a speed drawn in ``speeds_mps``, with a random phase
    (uniform over its period). A walker that comes closer than ``start_clearance_m`` to the robot's start disc
    (radius ``robot_radius_m``) during the first ``start_clear_time_s`` is redrawn, up to ``max_attempts``
    times, then dropped."""
    route = (goal - start) / np.linalg.norm(goal - start)
    normal = np.array([-route[1], route[0]])
    margin = p["lane_route_margin_m"] / np.linalg.norm(goal - start)

    def make(generator):
        crossing = start + generator.uniform(margin, 1.0 - margin) * (goal - start)
        angle = generator.uniform(-p["crossing_angle_max_rad"], p["crossing_angle_max_rad"])
        ends = _lane(crossing, math.cos(angle) * normal + math.sin(angle) * route, box)
        first, last = ends if generator.uniform() < 0.5 else ends[::-1]
        speed = generator.uniform(*speeds_mps)
        return BackAndForthMotion(first, last, speed,
                                  generator.uniform(0.0, 2.0 * np.linalg.norm(last - first) / speed))

    min_distance = p["start_clearance_m"] + p["robot_radius_m"] + radius_m
    walkers = []
    for index in range(count):
        motion = _draw(rng, make, lambda m: _keeps_clear_until(m, start, min_distance, p["start_clear_time_s"]),
                       p["max_attempts"])
        if motion is not None:
            walkers.append(MovingObstacle(f"{name}_{index}", radius_m, motion))
    return walkers


def crossing_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """Crossing traffic from :data:`~sim_world.params.CROSSING_WORLD_PARAMETERS` values (issue 12): an open
    field of ``width_m`` x ``height_m``, start at (route_margin_m, height / 2) facing +x, goal at (width -
    route_margin_m, height / 2), ``pedestrian_count`` non-reacting pedestrians on :func:`crossing_walkers`
    lanes over the whole field (their discs inside it). :data:`CROSSING_BANDS` holds the slow and fast speed
    bands. ParameterError for bad values."""
    p = validate(CROSSING_WORLD_PARAMETERS, dict(values or {}), CROSSING_WORLD_RULES)
    rng = np.random.default_rng(p["seed"])
    width, height, radius = p["width_m"], p["height_m"], p["pedestrian_radius_m"]
    start = np.array([p["route_margin_m"], 0.5 * height])
    goal = np.array([width - p["route_margin_m"], 0.5 * height])
    pedestrians = crossing_walkers(rng, p, start, goal, (radius, width - radius, radius, height - radius),
                                   p["pedestrian_count"], radius,
                                   (p["pedestrian_speed_min_mps"], p["pedestrian_speed_max_mps"]), "pedestrian")
    speeds = [walker.motion.speed_mps for walker in pedestrians]
    return Scenario(
        name=f"crossing_{p['seed']}",
        description=(f"crossing traffic seed {p['seed']}: {len(pedestrians)} pedestrians at "
                     f"{min(speeds, default=0.0):.2f}-{max(speeds, default=0.0):.2f} m/s"),
        world=World([], pedestrians, StaticMotion(goal), Bounds(0.0, width, 0.0, height)),
        robot=RobotConfig.from_description((float(start[0]), float(start[1]), 0.0),
                                           load_robot_values(p["robot_description"])),
        dt_s=p["dt_s"], timeout_s=p["timeout_s"], goal_tolerance_m=p["goal_tolerance_m"], planner_overrides={},
        robot_description=p["robot_description"],
    )


CROSSING_BANDS = {"slow": {"pedestrian_speed_min_mps": 0.2, "pedestrian_speed_max_mps": 0.5},
                  "fast": {"pedestrian_speed_min_mps": 0.3, "pedestrian_speed_max_mps": 0.9}}
"""Issue 12's speed bands for the 0.5 m/s robot: slow = up to its speed, fast = up to 1.8 times it. One seed
draws the same lanes and phase fractions in both bands (the speeds scale), so the bands compare like for like."""

CROSSING_SPLITS = {"training": (0, 100), "held_out": (100_000, 100)}
"""Seed splits of the crossing family, per band: ``(first seed, count)`` (every seed is a valid world)."""


def crossing_split(name: str) -> tuple[int, ...]:
    """The seeds of the :data:`CROSSING_SPLITS` split ``name``."""
    first_seed, count = CROSSING_SPLITS[name]
    return tuple(range(first_seed, first_seed + count))


def dense_moving_scenario(values: Optional[Mapping[str, Any]] = None) -> Scenario:
    """The dense-clutter world of the same seed (:func:`dense_clutter_world`, so the seed splits and the
    solvability carry over) with ``moving_count`` moving cylinders from
    :data:`~sim_world.params.DENSE_MOVING_PARAMETERS` values on :func:`crossing_walkers` lanes from side wall to
    side wall, before, in and beyond the field, at speeds of the ratio band times ``reference_speed_mps``
    (:data:`DENSE_MOVING_BANDS`); they pass through the static cylinders. The walkers draw from their own
    generator (seeded ``[seed, 1]``). ParameterError for bad values."""
    p = validate(DENSE_MOVING_PARAMETERS, dict(values or {}), DENSE_MOVING_RULES)
    static = dense_clutter_world({spec.name: p[spec.name] for spec in DENSE_CLUTTER_PARAMETERS}).scenario
    world, radius = static.world, p["moving_radius_m"]
    bounds = world.bounds
    start, goal = np.array(static.robot.start_pose[:2]), world.goal_position(0.0)
    speeds = (p["moving_speed_min_ratio"] * p["reference_speed_mps"],
              p["moving_speed_max_ratio"] * p["reference_speed_mps"])
    walkers = crossing_walkers(np.random.default_rng([p["seed"], 1]), p, start, goal,
                               (bounds.x_min_m + radius, bounds.x_max_m - radius, bounds.y_min_m + radius,
                                bounds.y_max_m - radius), p["moving_count"], radius, speeds, "moving")
    return replace(
        static, name=f"dense_moving_{p['seed']}",
        description=f"{static.description}, {len(walkers)} moving cylinders at {speeds[0]:.2f}-{speeds[1]:.2f} m/s",
        world=World(world.static_shapes, walkers, world.goal_motion, bounds))


DENSE_MOVING_BANDS = {"slow": {"moving_speed_min_ratio": 0.4, "moving_speed_max_ratio": 1.0},
                      "fast": {"moving_speed_min_ratio": 0.6, "moving_speed_max_ratio": 1.8}}
"""Speed bands of the moving cylinders relative to ``reference_speed_mps``: the crossing family's bands over
its robot's 0.5 m/s (slow 0.2-0.5 m/s, fast 0.3-0.9 m/s)."""
