"""Global path search on hand-built grid layers, line-of-sight shortcuts, replanning triggers; the compiled
search and sight tests against the array code and scipy search they replaced (grid_reference.py)."""
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from iapf_planner.guidance.global_path import (FOUND, OUTSIDE_GRID, UNSOLVABLE, GlobalPath, GridGraph, ReplanPolicy,
                                      _cheapest_path, path_blocked, plan_path, replan_reason, segments_clear)
from iapf_planner.guidance.occupancy_grid import GridGeometry, GridLayers

_spec = importlib.util.spec_from_file_location("grid_reference", Path(__file__).with_name("grid_reference.py"))
reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(reference)

RES_M = 0.1
OCTILE_OVER_EUCLID = math.sqrt(4.0 - 2.0 * math.sqrt(2.0))
"""Worst ratio of the 8-connected (octile) distance to the Euclidean one (1.0824, at 22.5 degrees)."""


def layers(lethal, cost=None, unknown=None):
    lethal = np.asarray(lethal, bool)
    geometry = GridGeometry(np.zeros(2), RES_M, lethal.shape[1], lethal.shape[0])
    cost = np.ones(lethal.shape) if cost is None else cost
    unknown = np.zeros(lethal.shape, bool) if unknown is None else unknown
    return GridLayers(geometry, lethal, cost, unknown, lethal.copy(), 0.0)


def block(lethal, x0, x1, y0, y1):
    """Mark the cells whose centres lie in [x0, x1] x [y0, y1] (m) lethal."""
    centers = (np.arange(lethal.shape[1]) + 0.5) * RES_M, (np.arange(lethal.shape[0]) + 0.5) * RES_M
    cols = (centers[0] >= x0) & (centers[0] <= x1)
    rows = (centers[1] >= y0) & (centers[1] <= y1)
    lethal[np.ix_(rows, cols)] = True
    return lethal


def plan(grid_layers, start, goal, penalty=0.0, snap_m=0.3):
    return plan_path(grid_layers, start, goal, penalty, snap_m)


def test_free_space_path_is_the_straight_segment():
    result = plan(layers(np.zeros((100, 150))), (1.0, 1.0), (13.0, 8.0))
    assert result.status == FOUND
    np.testing.assert_allclose(result.points_xy, [[1.0, 1.0], [13.0, 8.0]])
    assert result.length_m == pytest.approx(math.hypot(12.0, 7.0))


def test_raw_8_connected_search_is_within_octile_bounds():
    grid_layers = layers(np.zeros((100, 150)))
    graph = GridGraph(grid_layers.geometry)
    cells = graph.shortest(np.ones((100, 150)), grid_layers.lethal, 10 * 150 + 10, 80 * 150 + 130)
    xy = np.column_stack([cells % 150, cells // 150]) * RES_M
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert np.all((np.isclose(steps, RES_M)) | np.isclose(steps, RES_M * math.sqrt(2.0)))
    euclid = math.hypot(12.0, 7.0)
    octile = (12.0 - 7.0) + 7.0 * math.sqrt(2.0)
    assert steps.sum() == pytest.approx(octile, abs=1e-9)
    assert euclid <= steps.sum() <= OCTILE_OVER_EUCLID * euclid


def test_path_goes_around_a_wall_near_the_euclidean_lower_bound():
    lethal = block(np.zeros((120, 160), bool), 7.5, 8.5, 3.0, 12.0)  # wall from y = 3 to the top
    result = plan(layers(lethal), (2.0, 6.0), (14.0, 6.0))
    assert result.status == FOUND
    corner = np.array([[7.45, 2.95], [8.55, 2.95]])  # the lethal block's lower corners
    bound = math.hypot(*(corner[0] - [2.0, 6.0])) + 1.1 + math.hypot(*([14.0, 6.0] - corner[1]))
    assert bound - 0.05 <= result.length_m <= bound * OCTILE_OVER_EUCLID
    assert result.length_m <= bound * 1.035  # greedy shortcuts on the 8-connected cells: 3 % over the taut string
    assert np.min(result.points_xy[:, 1]) < 3.0
    assert not path_blocked(layers(lethal), result)


def test_path_leaves_a_u_trap_through_its_opening():
    lethal = np.zeros((140, 200), bool)
    block(lethal, 4.0, 12.0, 10.5, 11.0)   # upper arm
    block(lethal, 4.0, 12.0, 3.0, 3.5)     # lower arm
    block(lethal, 11.5, 12.0, 3.0, 11.0)   # bottom, facing +x; opening at x = 4
    result = plan(layers(lethal), (10.0, 7.0), (16.0, 7.0))
    assert result.status == FOUND
    assert np.min(result.points_xy[:, 0]) < 4.0  # it leaves through the opening
    assert result.length_m > 2.0 * (10.0 - 4.0)
    assert not path_blocked(layers(lethal), result)


def test_enclosed_goal_or_start_is_unsolvable_not_an_error():
    lethal = np.zeros((100, 100), bool)
    block(lethal, 6.0, 9.0, 6.0, 6.3)
    block(lethal, 6.0, 9.0, 8.7, 9.0)
    block(lethal, 6.0, 6.3, 6.0, 9.0)
    block(lethal, 8.7, 9.0, 6.0, 9.0)
    grid_layers = layers(lethal)
    into = plan(grid_layers, (1.0, 1.0), (7.5, 7.5))
    out_of = plan(grid_layers, (7.5, 7.5), (1.0, 1.0))
    assert into.status == UNSOLVABLE and out_of.status == UNSOLVABLE
    assert into.points_xy.shape == (0, 2) and math.isinf(into.length_m) and "no path" in into.reason


def test_unknown_space_is_traversable_at_an_extra_cost():
    unknown = np.ones((100, 150), bool)
    grid_layers = layers(np.zeros((100, 150)), unknown=unknown)
    assert plan(grid_layers, (1.0, 5.0), (14.0, 5.0), penalty=0.2).status == FOUND
    unknown[45:55, :] = False  # a known free corridor along y = 5 (rows 45..54)
    bent = layers(np.zeros((100, 150)), unknown=unknown)
    graph = GridGraph(bent.geometry)
    cost = np.where(bent.unknown, 1.5, 1.0)
    cells = graph.shortest(cost, bent.lethal, 20 * 150 + 10, 20 * 150 + 140)
    rows = cells // 150
    assert np.mean((rows >= 45) & (rows < 55)) > 0.5  # detours through the cheaper known corridor


def test_diagonal_moves_do_not_cut_lethal_corners():
    lethal = np.zeros((3, 3), bool)
    lethal[0, 1] = lethal[1, 0] = True
    grid_layers = layers(lethal)
    assert GridGraph(grid_layers.geometry).shortest(np.ones((3, 3)), lethal, 0, 4) is None


def test_start_in_a_lethal_cell_is_snapped_to_the_nearest_free_cell():
    lethal = block(np.zeros((100, 100), bool), 0.0, 10.0, 0.0, 2.0)
    result = plan(layers(lethal), (5.0, 1.95), (5.0, 8.0), snap_m=0.3)
    assert result.status == FOUND
    np.testing.assert_allclose(result.points_xy[0], [5.05, 2.05])
    assert plan(layers(lethal), (5.0, 1.0), (5.0, 8.0), snap_m=0.3).status == UNSOLVABLE


def test_outside_grid_and_bad_inputs():
    grid_layers = layers(np.zeros((50, 50)))
    assert plan(grid_layers, (1.0, 1.0), (20.0, 1.0)).status == OUTSIDE_GRID
    with pytest.raises(ValueError, match="finite"):
        plan(grid_layers, (math.nan, 1.0), (2.0, 1.0))
    with pytest.raises(ValueError, match="unknown_penalty"):
        plan(grid_layers, (1.0, 1.0), (2.0, 1.0), penalty=-1.0)


def test_line_of_sight_may_not_get_closer_to_obstacles_than_its_ends():
    cost = np.ones((100, 100))
    cost[:, 48:52] = 3.0  # a high-cost band (close to an obstacle) across x = 4.8..5.2
    grid_layers = layers(np.zeros((100, 100)), cost=cost)
    clear = segments_clear(grid_layers, np.array([1.0, 5.0]), np.array([[9.0, 5.0], [4.0, 5.0], [5.0, 8.0]]))
    assert clear.tolist() == [False, True, True]  # the last one ends inside the band


def test_path_blocked_when_a_path_cell_becomes_lethal():
    lethal = np.zeros((60, 120), bool)
    result = plan(layers(lethal), (1.0, 3.0), (11.0, 3.0))
    assert not path_blocked(layers(lethal), result)
    block(lethal, 6.0, 6.2, 2.8, 3.2)
    assert path_blocked(layers(lethal), result)


def test_replan_triggers():
    policy = ReplanPolicy(period_s=2.0, min_interval_s=0.5, goal_shift_m=0.5, deviation_m=1.0)
    lethal = np.zeros((60, 120), bool)
    goal = np.array([11.0, 3.0])
    path = plan(layers(lethal), (1.0, 3.0), goal)
    free = layers(lethal)
    robot = np.array([2.0, 3.1])
    assert replan_reason(policy, 0.0, None, None, free, robot, goal) == "first plan"
    assert all(replan_reason(policy, t, 0.0, path, free, robot, goal) is None for t in np.arange(0.1, 1.95, 0.1))
    assert replan_reason(policy, 2.0, 0.0, path, free, robot, goal) == "periodic"
    blocked = layers(block(lethal.copy(), 6.0, 6.2, 2.8, 3.2))
    assert replan_reason(policy, 0.3, 0.0, path, blocked, robot, goal) is None  # within the minimum interval
    assert replan_reason(policy, 0.6, 0.0, path, blocked, robot, goal) == "path blocked"
    assert replan_reason(policy, 0.6, 0.0, path, free, robot, goal + [0.0, 0.6]) == "goal moved"
    assert replan_reason(policy, 0.6, 0.0, path, free, np.array([5.0, 4.5]), goal) == "off path"
    unsolvable = plan(layers(np.ones((60, 120), bool)), (1.0, 3.0), goal)
    assert unsolvable.status == UNSOLVABLE
    assert replan_reason(policy, 1.5, 0.0, unsolvable, free, robot, goal) is None
    assert replan_reason(policy, 2.0, 0.0, unsolvable, free, robot, goal) == "periodic"


def random_layers(rng, shape, resolution_m=RES_M):
    """Layers with random lethal cells and a cost field of a few levels (many exact ties) or continuous."""
    lethal = rng.random(shape) < rng.choice([0.0, 0.05, 0.2])
    cost = (1.0 + 0.5 * rng.integers(0, 3, shape) if rng.random() < 0.5 else 1.0 + 10.0 * rng.random(shape))
    geometry = GridGeometry(rng.uniform(-2.0, 2.0, 2), resolution_m, shape[1], shape[0])
    return GridLayers(geometry, lethal, cost, rng.random(shape) < 0.3, lethal.copy(), rng.uniform(0.0, 2.0))


def test_shortest_path_is_scipys_dijkstra_path():
    rng = np.random.default_rng(2)
    for trial in range(150):
        shape = tuple(int(n) for n in rng.integers(2, 50, 2))
        grid_layers = random_layers(rng, shape, rng.choice([0.05, 0.1]))
        free = np.flatnonzero(~grid_layers.lethal.reshape(-1))
        if len(free) == 0:
            continue
        start, goal = (int(cell) for cell in rng.choice(free, 2))
        cost = grid_layers.clearance_cost * np.where(grid_layers.unknown, 1.2, 1.0)
        got = GridGraph(grid_layers.geometry).shortest(cost, grid_layers.lethal, start, goal)
        expected = reference.shortest(grid_layers.geometry, cost, grid_layers.lethal, start, goal)
        assert (got is None) == (expected is None), trial
        if expected is not None:
            np.testing.assert_array_equal(got, expected, err_msg=str(trial))


def test_an_exact_tie_between_predecessors_takes_scipys_choice():
    # around a lethal centre cell the two ways between opposite cells cost exactly the same
    lethal = np.zeros((3, 3), bool)
    lethal[1, 1] = True
    graph = GridGraph(GridGeometry(np.zeros(2), RES_M, 3, 3))
    blocked = lethal.reshape(-1)
    for start, goal in ((0, 8), (1, 7), (5, 3)):
        _, tied = _cheapest_path(np.where(blocked, np.inf, 1.0), blocked, 3, RES_M, math.sqrt(2.0) * RES_M, start,
                                 goal)
        assert tied
        np.testing.assert_array_equal(graph.shortest(np.ones((3, 3)), lethal, start, goal),
                                      reference.shortest(graph.geometry, np.ones((3, 3)), lethal, start, goal))


def test_sight_and_blocked_path_tests_equal_the_array_code():
    rng = np.random.default_rng(4)
    clear_seen, blocked_seen = set(), set()
    for trial in range(40):
        grid_layers = random_layers(rng, tuple(int(n) for n in rng.integers(5, 80, 2)))
        height, width = grid_layers.geometry.shape
        low = grid_layers.geometry.origin_xy - 0.3
        high = grid_layers.geometry.origin_xy + RES_M * np.array([width, height]) + 0.3
        start, ends = rng.uniform(low, high), rng.uniform(low, high, (int(rng.integers(0, 60)), 2))
        clear = segments_clear(grid_layers, start, ends)
        np.testing.assert_array_equal(clear, reference.segments_clear(grid_layers, start, ends))
        clear_seen.update(clear.tolist())
        for count in (2, 3, 8):
            points = rng.uniform(low + 0.3, high - 0.3, (count, 2)) if trial % 2 else rng.uniform(low, high, (count, 2))
            path = GlobalPath(FOUND, points, 1.0, points[0], points[-1])
            blocked = path_blocked(grid_layers, path)
            assert blocked == reference.polyline_blocked(grid_layers, points)
            blocked_seen.add(blocked)
    assert clear_seen == blocked_seen == {False, True}
