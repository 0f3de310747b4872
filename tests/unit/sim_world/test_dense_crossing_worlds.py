"""The dense-clutter family (issue 11), the crossing-traffic family and the dense field with moving cylinders
(issue 12): seeding, the cellular automaton and cylinder rules, the solvability check, placement, lanes."""
import math

import numpy as np
import pytest

from iapf_common.parameters import ParameterError
from sim_world.random_worlds import (CROSSING_BANDS, DENSE_CLUTTER_SPLITS, DENSE_MOVING_BANDS, crossing_scenario,
                                     crossing_split, dense_clutter_difficulty, dense_clutter_family,
                                     dense_clutter_path, dense_clutter_scenario, dense_clutter_world,
                                     dense_moving_scenario, smooth_cells)

FIELD_M = 30 * 0.15
ROBOT_RADIUS_M = 0.3


def _reference_neighbours(occupied: np.ndarray, i: int, j: int) -> int:
    """Occupied 8-neighbours counted one by one: across the side edges a wall (occupied), beyond the entry and
    exit edges open floor (free)."""
    count = 0
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if (di, dj) == (0, 0):
                continue
            a, b = i + di, j + dj
            if not 0 <= b < occupied.shape[1]:
                count += 1
            elif 0 <= a < occupied.shape[0]:
                count += int(occupied[a, b])
    return count


def _reference_pass(occupied: np.ndarray) -> np.ndarray:
    result = occupied.copy()
    for i in range(occupied.shape[0]):
        for j in range(occupied.shape[1]):
            count = _reference_neighbours(occupied, i, j)
            result[i, j] = True if count >= 5 else False if count < 2 else occupied[i, j]
    return result


def test_dense_clutter_is_the_seeded_automaton_and_its_cylinders_stand_on_occupied_cells_with_a_free_neighbour():
    world = dense_clutter_world({"seed": 7})
    rng = np.random.default_rng(7)
    fill, passes = rng.uniform(0.10, 0.30), int(rng.integers(2, 5))
    cells = rng.uniform(size=(30, 30)) < fill
    for _ in range(passes):
        cells = _reference_pass(cells)
    assert (world.initial_fill, world.smoothing_passes) == (fill, passes)
    assert np.array_equal(world.occupied, cells)
    expected = {(i, j) for i, j in zip(*np.nonzero(cells)) if _reference_neighbours(cells, i, j) < 8}
    circles = world.scenario.world.static_geometry.circles
    assert {tuple(cell) for cell in np.round(circles[:, :2] / 0.15 - 0.5).astype(int)} == expected
    assert len(circles) == len(expected) > 20 and np.all(circles[:, 2] == 0.075)
    assert np.allclose(circles[:, :2], (np.array(sorted(expected)) + 0.5) * 0.15)
    assert len(expected) < int(cells.sum())  # some occupied cells are hidden inside clusters


def test_same_seed_same_dense_world_and_fill_and_passes_come_from_the_seed():
    a, b, c = (dense_clutter_scenario({"seed": seed}) for seed in (3, 3, 4))
    assert np.array_equal(a.world.static_geometry.circles, b.world.static_geometry.circles)
    assert a.robot == b.robot and np.array_equal(a.world.goal_position(0.0), b.world.goal_position(0.0))
    assert not np.array_equal(a.world.static_geometry.circles, c.world.static_geometry.circles)
    worlds = [dense_clutter_world({"seed": seed}) for seed in range(40)]
    fills = [world.initial_fill for world in worlds]
    assert 0.10 <= min(fills) < 0.13 and 0.27 < max(fills) <= 0.30
    assert {world.smoothing_passes for world in worlds} == {2, 3, 4}


def test_smoothing_rule_births_at_five_frees_below_two_and_counts_the_side_walls():
    cells = np.zeros((8, 8), dtype=bool)
    cells[1, 1] = True                                    # alone: freed
    cells[[3, 3, 3, 4], [3, 4, 5, 3]] = True              # (4, 4) sees 4 of them: stays free
    cells[[6, 6, 6, 7, 7], [2, 3, 4, 2, 4]] = True        # (7, 3) sees 5 of them: born
    cells[[0, 2], [6, 6]] = True                          # (1, 7) sees 2 of them and 3 wall cells: born
    smoothed = smooth_cells(cells, 5, 2)
    assert not smoothed[1, 1] and not smoothed[4, 4] and smoothed[7, 3] and smoothed[1, 7]
    assert smoothed[3, 4] and smoothed[4, 3]              # 2-4 neighbours: kept
    assert np.array_equal(smoothed, _reference_pass(cells))
    lone = np.zeros((6, 6), dtype=bool)
    lone[3, 0] = True            # at the side wall: its 3 wall neighbours keep it
    assert smooth_cells(lone, 5, 2)[3, 0] and not smooth_cells(lone, 5, 4)[3, 0]
    entry = np.zeros((6, 6), dtype=bool)
    entry[0, 3] = True           # at the entry edge: the open floor does not count
    assert not smooth_cells(entry, 5, 2)[0, 3]


def test_start_goal_and_robot_of_the_dense_family():
    for seed in range(12):
        scenario = dense_clutter_scenario({"seed": seed})
        x, y, yaw = scenario.robot.start_pose
        goal = scenario.world.goal_position(0.0)
        assert -3.0 <= x <= -2.0 and FIELD_M + 3.0 <= goal[0] <= FIELD_M + 4.0 and yaw == 0.0
        assert abs(y - FIELD_M / 2) <= 1.0 and abs(goal[1] - FIELD_M / 2) <= 1.0
        bounds = scenario.world.bounds
        assert bounds.walls and (bounds.y_min_m, bounds.y_max_m) == (0.0, FIELD_M)
        assert bounds.x_min_m == pytest.approx(x - 1.0) and bounds.x_max_m == pytest.approx(goal[0] + 1.0)
        assert scenario.world.clearance(np.array([x, y]), 0.0, ROBOT_RADIUS_M) == pytest.approx(1.0 - ROBOT_RADIUS_M)
        # the side walls are solid from behind the start to beyond the goal: no way round the field
        sides = scenario.world.static_geometry.distance(np.array([[x, 0.0], [goal[0], FIELD_M]]))
        assert sides == pytest.approx([0.0, 0.0], abs=1e-12)
    robot = scenario.robot
    assert robot.radius_m == ROBOT_RADIUS_M and robot.limits.max_speed_mps == 2.0
    assert (robot.limits.max_accel_mps2, robot.limits.max_turn_rate_radps) == (2.0, 3.0)
    assert scenario.robot_description == "compact" and robot.limits.max_decel_mps2 == 3.0
    assert (scenario.goal_tolerance_m, scenario.timeout_s, scenario.dt_s) == (1.0, 100.0, 0.1)


def _column_world(free_rows: slice, cell_size_m: float = 0.15, seed: int = 0):
    """A field whose only occupied cells form the column 15 (two cells thick), rows ``free_rows`` left free."""
    cells = np.zeros((30, 30), dtype=bool)
    cells[15:17, :] = True
    cells[15:17, free_rows] = False
    return dense_clutter_world({"seed": seed, "cell_size_m": cell_size_m, "cylinder_radius_m": cell_size_m / 2},
                               occupied=cells)


def test_solvability_rejects_a_blocked_field_and_a_2r_plus_10cm_gap_and_keeps_a_2r_plus_15cm_gap():
    assert math.isinf(dense_clutter_path(_column_world(slice(0, 0)))[0])
    for seed, first_row in ((0, 3), (1, 12), (2, 20), (3, 0)):  # seeds shift the grid against the field
        # 5 free cells of 0.15 m between cylinders touching their neighbours: a 0.75 m = 2 r + 0.15 m gap
        wide = _column_world(slice(first_row, first_row + 5), seed=seed)
        length_m, path = dense_clutter_path(wide)
        assert math.isfinite(length_m)
        at_column = path[np.argmin(np.abs(path[:, 0] - 15.5 * 0.15))]
        assert first_row * 0.15 < at_column[1] < (first_row + 5) * 0.15
        # 5 free cells of 0.14 m: 0.70 m = 2 r + 0.10 m
        assert math.isinf(dense_clutter_path(_column_world(slice(first_row, first_row + 5), 0.14, seed))[0])
    # a gap at the side wall: 5 free cells from the wall, 0.75 m between the wall and the nearest cylinder
    assert math.isfinite(dense_clutter_path(_column_world(slice(25, 30)))[0])


def test_difficulty_figures_of_a_hand_made_gap_and_an_empty_field():
    world = _column_world(slice(12, 17))
    gap = dense_clutter_difficulty(world)
    assert gap.solvable and gap.narrowest_gap_m == pytest.approx(0.75)
    assert gap.cylinder_count == 2 * 25 and gap.fill_pct == pytest.approx(100.0 * 50 / 900)
    length_m, path = dense_clutter_path(world)
    assert gap.shortest_path_m == length_m
    along, across = sorted(np.abs(path[-1] - path[0]), reverse=True)
    assert gap.path_ratio == pytest.approx(length_m / (along + (math.sqrt(2.0) - 1.0) * across))
    assert 1.0 < gap.path_ratio < 1.1
    inside = path[(path[:, 0] >= 0.0) & (path[:, 0] <= FIELD_M)]
    centres = world.scenario.world.static_geometry.circles[:, :2]
    nearest = np.min(np.linalg.norm(inside[:, None] - centres[None], axis=2), axis=1) - 0.075
    assert gap.mean_clearance_m == pytest.approx(nearest.mean()) and nearest.min() >= 0.3 + 0.075 - 0.0125
    empty = dense_clutter_difficulty(dense_clutter_world({"seed": 1}, occupied=np.zeros((30, 30), dtype=bool)))
    assert empty.solvable and empty.narrowest_gap_m == FIELD_M and empty.cylinder_count == 0
    assert empty.path_ratio == pytest.approx(1.0)
    blocked = dense_clutter_difficulty(_column_world(slice(0, 0)))
    assert not blocked.solvable and math.isnan(blocked.narrowest_gap_m)


def test_family_keeps_the_first_solvable_seeds_in_order_and_the_splits_are_disjoint():
    seeds = dense_clutter_family(6, first_seed=20)
    assert seeds == dense_clutter_family(6, first_seed=20) and seeds == sorted(seeds) and seeds[0] >= 20
    for seed in range(20, seeds[-1] + 1):
        solvable = math.isfinite(dense_clutter_path(dense_clutter_world({"seed": seed}))[0])
        assert solvable == (seed in seeds)
    assert len(seeds) < seeds[-1] - 20 + 1  # some seeds were skipped
    (train_first, train_count), (held_first, held_count) = DENSE_CLUTTER_SPLITS["training"], \
        DENSE_CLUTTER_SPLITS["held_out"]
    assert train_first + 20 * train_count <= held_first and held_count >= 300 and train_count >= 100
    with pytest.raises(ValueError, match="solvable"):
        dense_clutter_family(1, values={"fill_min": 0.9, "fill_max": 1.0})


def test_dense_parameters_are_checked():
    with pytest.raises(ParameterError, match="fill_min .* must not exceed fill_max"):
        dense_clutter_world({"fill_min": 0.4, "fill_max": 0.2})
    with pytest.raises(ParameterError, match="half of cell_size_m"):
        dense_clutter_world({"cylinder_radius_m": 0.1})
    with pytest.raises(ParameterError, match="lateral_offset_max_m"):
        dense_clutter_world({"lateral_offset_max_m": 2.0})
    with pytest.raises(ValueError, match="shape"):
        dense_clutter_world(occupied=np.zeros((10, 10), dtype=bool))


def _lane_angle_rad(motion) -> float:
    """Angle of a lane to the route's normal (+y), positive toward +x."""
    direction = motion.end_xy - motion.start_xy
    direction = direction if direction[1] > 0 else -direction
    return math.atan2(direction[0], direction[1])


def test_crossing_lanes_run_edge_to_edge_across_the_route_at_the_given_angles():
    angles = []
    for seed in range(10):
        scenario = crossing_scenario({"seed": seed})
        assert scenario.robot.start_pose == (2.0, 12.0, 0.0) and np.allclose(scenario.world.goal_position(0.0),
                                                                               [22.0, 12.0])
        assert len(scenario.world.moving_obstacles) == 8
        for pedestrian in scenario.world.moving_obstacles:
            motion = pedestrian.motion
            for end in (motion.start_xy, motion.end_xy):  # each end on an edge of the field, the disc inside
                assert np.all((end >= 0.3 - 1e-9) & (end <= 23.7 + 1e-9))
                assert np.min(np.abs(np.concatenate([end - 0.3, end - 23.7]))) < 1e-9
            lower, upper = sorted((motion.start_xy, motion.end_xy), key=lambda end: end[1])
            crossing_x = lower[0] + (12.0 - lower[1]) * (upper[0] - lower[0]) / (upper[1] - lower[1])
            assert 3.0 <= crossing_x <= 21.0
            angles.append(_lane_angle_rad(motion))
    angles = np.degrees(angles)
    assert np.all(np.abs(angles) <= 45.0 + 1e-9) and angles.min() < -30.0 and angles.max() > 30.0
    square = crossing_scenario({"seed": 4, "crossing_angle_max_rad": 0.0})
    assert all(abs(_lane_angle_rad(p.motion)) < 1e-12 for p in square.world.moving_obstacles)


def test_crossing_bands_share_lanes_and_keep_the_start_clear_at_first():
    slow = crossing_scenario({"seed": 5, **CROSSING_BANDS["slow"]}).world.moving_obstacles
    fast = crossing_scenario({"seed": 5, **CROSSING_BANDS["fast"]}).world.moving_obstacles
    assert 0.2 <= min(p.motion.speed_mps for p in slow) and max(p.motion.speed_mps for p in slow) <= 0.5
    assert 0.3 <= min(p.motion.speed_mps for p in fast) and max(p.motion.speed_mps for p in fast) <= 0.9
    assert max(p.motion.speed_mps for p in fast) > 0.5
    shared = [np.allclose(a.motion.start_xy, b.motion.start_xy) for a, b in zip(slow, fast)]
    assert sum(shared) >= 6
    times = np.arange(0.0, 10.0, 0.01)
    for seed in range(20):
        scenario = crossing_scenario({"seed": seed, "lane_route_margin_m": 0.0, **CROSSING_BANDS["fast"]})
        start = np.array(scenario.robot.start_pose[:2])
        for pedestrian in scenario.world.moving_obstacles:
            gaps = np.linalg.norm(pedestrian.motion.position(times) - start, axis=1) - 0.3 - 0.5
            assert gaps.min() >= 0.5 - 1e-9
    assert crossing_split("training") == tuple(range(100))
    assert set(crossing_split("held_out")).isdisjoint(crossing_split("training"))
    assert len(crossing_split("held_out")) >= 100


def test_dense_moving_adds_crossing_cylinders_to_the_same_field():
    static = dense_clutter_scenario({"seed": 9})
    moving = dense_moving_scenario({"seed": 9, **DENSE_MOVING_BANDS["fast"]})
    assert np.array_equal(moving.world.static_geometry.circles, static.world.static_geometry.circles)
    assert moving.robot == static.robot and moving.name == "dense_moving_9"
    walkers = moving.world.moving_obstacles
    assert len(walkers) == 6 and all(w.radius_m == 0.15 for w in walkers)
    assert all(0.6 <= w.motion.speed_mps <= 1.8 for w in walkers)
    bounds = moving.world.bounds
    for walker in walkers:
        track = walker.motion.position(np.linspace(0.0, 100.0, 2001))
        assert np.all(track[:, 1] >= 0.15 - 1e-9) and np.all(track[:, 1] <= FIELD_M - 0.15 + 1e-9)
        assert np.all(track[:, 0] >= bounds.x_min_m) and np.all(track[:, 0] <= bounds.x_max_m)
    again = dense_moving_scenario({"seed": 9, **DENSE_MOVING_BANDS["fast"]})
    assert np.array_equal(again.world.moving_positions(3.7), moving.world.moving_positions(3.7))
