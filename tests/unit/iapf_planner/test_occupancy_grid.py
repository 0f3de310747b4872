"""Occupancy grid: log-odds scan updates, clamping, inflation layers, nav_msgs/OccupancyGrid convention; the
compiled kernels against the array code they replaced (grid_reference.py), bit for bit."""
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from iapf_planner.guidance.occupancy_grid import (GridGeometry, OccupancyGrid, beam_endpoints, distance_to_occupied_m,
                                         edge_distance_m, segment_cell, segment_steps)

_spec = importlib.util.spec_from_file_location("grid_reference", Path(__file__).with_name("grid_reference.py"))
reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(reference)

HIT, MISS, L_MIN, L_MAX, OCCUPIED = 0.85, -0.4, -2.0, 3.5, 0.6
RADIUS_M, SAFETY_M, PENALTY = 0.5, 1.0, 3.0


def make_grid(origin=(-5.0, -5.0), size_m=(20.0, 10.0), resolution_m=0.1):
    geometry = GridGeometry.from_extent(origin[0], origin[1], size_m[0], size_m[1], resolution_m)
    return OccupancyGrid(geometry, HIT, MISS, L_MIN, L_MAX, OCCUPIED, RADIUS_M, SAFETY_M, PENALTY)


def wall_scan(x_wall_m, beams=181, half_fov_rad=math.radians(60.0)):
    """Ends of beams from the origin hitting the vertical wall x = x_wall_m within +-half_fov."""
    angles = np.linspace(-half_fov_rad, half_fov_rad, beams)
    ranges = x_wall_m / np.cos(angles)
    return np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)]), np.ones(beams, bool)


def cell_value(grid, xy):
    (ix, iy), = grid.geometry.cells_of(np.array([xy]))[0]
    return grid.log_odds[iy, ix]


def test_wall_cells_occupied_ray_cells_free_rest_unknown():
    grid = make_grid()
    ends, hit = wall_scan(4.0)
    grid.update((0.0, 0.0), ends, hit)
    assert cell_value(grid, (4.05, 0.05)) == pytest.approx(HIT)
    assert cell_value(grid, (4.05, 1.55)) == pytest.approx(HIT)
    assert cell_value(grid, (2.05, 0.05)) == pytest.approx(MISS)
    assert cell_value(grid, (3.85, 0.05)) == pytest.approx(MISS)
    assert cell_value(grid, (6.0, 0.0)) == 0.0   # behind the wall
    assert cell_value(grid, (-2.0, 0.0)) == 0.0  # outside the field of view
    occupied = grid.occupied()
    occupied_x = grid.geometry.cell_centers_xy(np.argwhere(occupied)[:, ::-1])[:, 0]
    assert np.all(np.abs(occupied_x - 4.0) <= 0.1)
    assert 100 <= occupied.sum() <= 110  # the wall across the whole 10 m high grid, one cell thick


def test_a_cell_both_crossed_and_hit_in_one_scan_counts_as_hit_once():
    grid = make_grid()
    ends = np.array([[3.05, 0.05], [3.05, 0.05], [5.0, 0.05]])
    grid.update((0.05, 0.05), ends, np.array([True, True, False]))
    assert cell_value(grid, (3.05, 0.05)) == pytest.approx(HIT)
    assert cell_value(grid, (4.95, 0.05)) == pytest.approx(MISS)  # a no-return beam clears to its end


def test_log_odds_are_clamped():
    grid = make_grid()
    ends, hit = wall_scan(4.0, beams=31)
    for _ in range(20):
        grid.update((0.0, 0.0), ends, hit)
    assert cell_value(grid, (4.05, 0.05)) == pytest.approx(L_MAX)
    assert cell_value(grid, (2.05, 0.05)) == pytest.approx(L_MIN)
    assert grid.log_odds.max() == pytest.approx(L_MAX) and grid.log_odds.min() == pytest.approx(L_MIN)


def test_freed_wall_stops_being_occupied_and_bumps_revision():
    grid = make_grid()
    ends, hit = wall_scan(4.0, beams=31)
    grid.update((0.0, 0.0), ends, hit)
    revision = grid.revision
    assert grid.layers().occupied.any()
    far_ends, _ = wall_scan(6.0, beams=31)
    for _ in range(3):
        grid.update((0.0, 0.0), far_ends, np.zeros(31, bool))
    assert not grid.occupied()[:, :92].any()  # x < 4.2 m: the old wall is free now
    assert grid.revision > revision and not grid.layers().occupied.any()


def test_inflation_lethal_within_radius_cost_falls_to_one_at_radius_plus_safety():
    grid = make_grid()
    grid.update((0.05, 0.05), np.array([[3.05, 0.05]]), np.array([True]))
    layers = grid.layers()
    centers = grid.geometry.cell_centers_xy(np.argwhere(np.ones(grid.geometry.shape, bool))[:, ::-1])
    to_hit = np.hypot(*(centers - [3.05, 0.05]).T).reshape(grid.geometry.shape)
    distance = np.minimum(to_hit, edge_distance_m(grid.geometry))  # the grid's edge counts as a wall
    assert np.array_equal(layers.lethal, distance <= RADIUS_M + 1e-9)
    expected = 1.0 + PENALTY * np.clip((RADIUS_M + SAFETY_M - distance) / SAFETY_M, 0.0, 1.0)
    np.testing.assert_allclose(layers.clearance_cost, expected, atol=1e-9)
    assert layers.clearance_cost[distance >= RADIUS_M + SAFETY_M].max() == 1.0


def test_the_grid_edge_is_a_wall_for_the_layers():
    grid = make_grid()  # x in [-5, 15], y in [-5, 5]
    layers = grid.layers()
    assert not layers.occupied.any()
    centers_x = grid.geometry.cell_centers_xy(np.column_stack([np.arange(200), np.full(200, 50)]))[:, 0]
    row = layers.lethal[50]
    # a cell is lethal when the centre of the cell just outside lies within the robot radius (0.5 m = 5 cells)
    np.testing.assert_array_equal(row, (centers_x - (-5.0 - 0.05) <= RADIUS_M + 1e-9)
                                  | ((15.0 + 0.05) - centers_x <= RADIUS_M + 1e-9))
    assert row[:4].all() and not row[5:195].any() and row[-4:].all()
    middle = layers.clearance_cost[50, 100]
    assert middle == 1.0 and layers.clearance_cost[50, 6] > 1.0


def test_incremental_inflation_equals_a_full_distance_transform():
    grid = make_grid()
    rng = np.random.default_rng(3)
    for origin in [(0.0, 0.0), (6.0, 2.0), (-3.0, -2.0), (10.0, -1.0)]:
        angles = rng.uniform(-math.pi, math.pi, 200)
        ranges = rng.uniform(0.5, 4.0, 200)
        ends = np.asarray(origin) + ranges[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
        grid.update(origin, ends, rng.random(200) < 0.7)
        layers = grid.layers()
    full = np.minimum(ndimage.distance_transform_edt(~grid.occupied()) * 0.1, edge_distance_m(grid.geometry))
    reach = RADIUS_M + SAFETY_M
    expected = 1.0 + PENALTY * np.clip((reach - full) / SAFETY_M, 0.0, 1.0)
    np.testing.assert_allclose(layers.clearance_cost, expected, atol=1e-9)
    assert np.array_equal(layers.lethal, full <= RADIUS_M)


def test_message_data_follows_nav_msgs_occupancy_grid_convention():
    grid = make_grid(origin=(-5.0, -5.0), size_m=(20.0, 10.0))
    grid.update((0.05, 0.05), np.array([[3.05, 1.05]]), np.array([True]))
    message = grid.message_data()
    assert (message.width, message.height, message.resolution_m) == (200, 100, 0.1)
    np.testing.assert_allclose(message.origin_xy, [-5.0, -5.0])
    assert message.data.dtype == np.int8 and message.data.shape == (200 * 100,)
    ix, iy = round((3.05 + 5.0) / 0.1 - 0.5), round((1.05 + 5.0) / 0.1 - 0.5)
    assert message.data[iy * message.width + ix] == round(100.0 / (1.0 + math.exp(-HIT)))
    assert message.data[55 * 200 + 55] < 50  # the free start cell (0.05, 0.05)
    assert message.data[0] == -1
    known = message.data != -1
    assert np.all((message.data[known] >= 0) & (message.data[known] <= 100))


def test_beam_endpoints_rep117():
    ranges = np.array([1.0, np.inf, np.nan, -np.inf, 0.05, 7.0])
    ends, hit = beam_endpoints(ranges, 0.0, math.pi / 2.0, 0.15, 5.0, (1.0, 2.0, 0.0))
    np.testing.assert_allclose(ends, [[2.0, 2.0], [1.0, 7.0], [1.0 + 5.0 * math.cos(2.5 * math.pi),
                                                                2.0 + 5.0 * math.sin(2.5 * math.pi)]], atol=1e-9)
    assert hit.tolist() == [True, False, False]
    with pytest.raises(ValueError, match="1-D"):
        beam_endpoints(np.zeros((2, 2)), 0.0, 0.1, 0.1, 5.0, (0, 0, 0))
    with pytest.raises(ValueError, match="finite"):
        beam_endpoints(np.zeros(3), math.nan, 0.1, 0.1, 5.0, (0, 0, 0))
    with pytest.raises(ValueError, match="range_min"):
        beam_endpoints(np.zeros(3), 0.0, 0.1, 6.0, 5.0, (0, 0, 0))


def walk(geometry, start_xy, end_xy):
    """The cells (K, 2) of the compiled DDA walk start -> end."""
    (start_x, start_y), (end_x, end_y) = geometry.to_cell_coordinates(np.array([start_xy, end_xy]))
    steps = segment_steps(end_x - start_x, end_y - start_y)
    return np.array([segment_cell(start_x, start_y, end_x - start_x, end_y - start_y, steps, k)
                     for k in range(steps + 1)])


def test_cell_walk_is_8_connected_from_start_to_end_cell():
    geometry = GridGeometry.from_extent(0.0, 0.0, 10.0, 10.0, 0.1)
    rng = np.random.default_rng(1)
    for end in rng.uniform(0.0, 10.0, (50, 2)):
        line = walk(geometry, np.array([5.02, 4.97]), end)
        assert np.all(np.abs(np.diff(line, axis=0)) <= 1)
        assert tuple(line[0]) == (50, 49) and tuple(line[-1]) == tuple(np.floor(end / 0.1).astype(int))


def test_cell_walk_equals_the_vectorised_dda():
    rng = np.random.default_rng(7)
    geometry = GridGeometry.from_extent(-3.3, 1.7, 9.0, 6.0, 0.07)
    start = rng.uniform(-5.0, 8.0, 2)
    ends = np.vstack([rng.uniform(-6.0, 9.0, (300, 2)), start + rng.normal(0.0, 0.05, (20, 2)), start[None]])
    cells, valid = reference.traverse(geometry, start, ends)
    for end, row, mask in zip(ends, cells, valid):
        np.testing.assert_array_equal(walk(geometry, start, end), row[mask])


def random_scan(rng, geometry, beams=360):
    """A scan from a random pose: ends of random ranges (some beyond the grid, a few NaN), random hit flags."""
    low, high = geometry.origin_xy, geometry.origin_xy + geometry.resolution_m * np.array(geometry.shape[::-1])
    origin = rng.uniform(low - 1.0, high + 1.0)
    angles = rng.uniform(-math.pi, math.pi, beams)
    ranges = rng.choice([rng.uniform(0.0, 0.3), rng.uniform(0.5, 6.0)], beams) * rng.uniform(0.2, 1.0, beams)
    ends = origin + ranges[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    ends[rng.random(beams) < 0.01] = np.nan
    return origin, ends, rng.random(beams) < 0.8


def test_scan_updates_and_layers_equal_the_array_code():
    rng = np.random.default_rng(11)
    for trial in range(12):
        resolution_m = rng.choice([0.05, 0.06, 0.1])
        geometry = GridGeometry.from_extent(*rng.uniform(-3.0, 3.0, 2), *rng.uniform(2.0, 9.0, 2), resolution_m)
        radius_m, safety_m = rng.uniform(0.1, 0.6), rng.uniform(0.1, 1.2)
        values = (HIT, MISS, L_MIN, L_MAX, OCCUPIED, radius_m, safety_m, rng.uniform(0.0, 10.0))
        grid, expected = OccupancyGrid(geometry, *values), reference.ReferenceGrid(geometry, *values)
        # three scans repeated (cells fill up and clamp) between fresh ones (cells are cleared again)
        repeated = [random_scan(rng, geometry) for _ in range(3)]
        for scan in range(25):
            fresh = random_scan(rng, geometry, beams=int(rng.integers(1, 400)))
            origin, ends, hit = repeated[scan % 3] if scan % 4 else fresh
            revision = grid.revision
            changed = expected.update(origin, ends, hit)
            grid.update(origin, ends, hit)
            np.testing.assert_array_equal(grid.log_odds, expected.log_odds)
            assert grid.revision == revision + changed
            if scan % 3 == 0 or scan == 24:
                got, want = grid.layers(), expected.layers()
                for name in ("lethal", "clearance_cost", "unknown", "occupied"):
                    np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=f"{trial} {name}")
                assert got.cost_per_cell == want.cost_per_cell
        assert np.any(grid.log_odds == L_MAX) and np.any(grid.log_odds == L_MIN) and grid.occupied().any()


def test_distance_to_occupied_equals_scipy_distance_transform():
    rng = np.random.default_rng(5)
    for trial in range(300):
        height, width = (int(n) for n in rng.integers(1, 70, 2))
        occupied = rng.random((height, width)) < rng.choice([0.0, 0.002, 0.03, 0.3, 0.95, 1.0])
        expected = (ndimage.distance_transform_edt(~occupied) * 0.06 if occupied.any()
                    else np.full((height, width), np.inf))
        low_x, high_x = np.sort(rng.integers(0, width + 1, 2)) if trial % 3 else (0, width)
        low_y, high_y = np.sort(rng.integers(0, height + 1, 2)) if trial % 3 else (0, height)
        distance_m = np.full((high_y - low_y, high_x - low_x), np.nan)
        distance_to_occupied_m(occupied, low_x, low_y, high_x, high_y, 0.06, distance_m)
        np.testing.assert_array_equal(distance_m, expected[low_y:high_y, low_x:high_x], err_msg=str(trial))


def test_bad_inputs_are_rejected_or_ignored():
    grid = make_grid()
    with pytest.raises(ValueError, match="origin"):
        grid.update((math.nan, 0.0), np.zeros((1, 2)), [True])
    with pytest.raises(ValueError, match="one flag per end"):
        grid.update((0.0, 0.0), np.zeros((2, 2)), [True])
    grid.update((0.0, 0.0), np.array([[np.nan, 1.0], [50.0, 0.05]]), [True, True])
    assert not grid.occupied().any()  # NaN end dropped, the end outside the grid only clears inside
    assert cell_value(grid, (14.95, 0.05)) == pytest.approx(MISS)
    grid.update((0.0, 0.0), np.zeros((0, 2)), np.zeros(0, bool))
    with pytest.raises(ValueError, match="resolution"):
        GridGeometry(np.zeros(2), 0.0, 10, 10)
    with pytest.raises(ValueError, match="log_odds"):
        OccupancyGrid(grid.geometry, HIT, MISS, L_MIN, L_MAX, L_MAX, RADIUS_M, SAFETY_M, PENALTY)
    assert GridGeometry.from_extent(0.0, 0.0, 25.0, 25.0, 0.1).shape == (250, 250)
