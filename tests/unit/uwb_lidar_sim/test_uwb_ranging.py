"""UWB ranging simulation: NLOS bias where the sight is blocked, clearances at anchor and tag, dropouts, range
limit, seeding, one line-of-sight query per round."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from uwb_lidar_sim.uwb_ranging import UwbConfig, UwbRangingModel, measure_tags

_spec = importlib.util.spec_from_file_location("fake_geometry", Path(__file__).with_name("fake_geometry.py"))
fake_geometry = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fake_geometry)

ABC = np.array([[0.0, 0.0], [15.5, 0.0], [0.0, 25.0]])
ABCD = np.vstack([ABC, [15.5, 25.0]])
NOISELESS = UwbConfig(range_noise_std_m=0.0, dropout_probability=0.0)


def exact_ranges(anchors, tag_xy):
    return np.linalg.norm(anchors - tag_xy, axis=1)


def test_nlos_bias_applies_only_to_blocked_anchors():
    wall = fake_geometry.VerticalWall(12.0)  # between the tag at x=10 and anchor B (x=15.5)
    model = UwbRangingModel(ABC, UwbConfig(range_noise_std_m=0.0, nlos_bias_min_m=0.3, nlos_bias_max_m=0.8,
                                           dropout_probability=0.0), seed=0)
    tag = np.array([10.0, 3.0])
    measurement = model.measure(tag, wall)
    np.testing.assert_array_equal(measurement.line_of_sight, [True, False, True])
    excess = measurement.ranges_m - exact_ranges(ABC, tag)
    np.testing.assert_allclose(excess[[0, 2]], 0.0, atol=1e-12)
    assert 0.3 <= excess[1] <= 0.8


def test_los_clearance_ignores_the_carriers_own_body():
    body = fake_geometry.VerticalWall(10.1)  # a "body" 0.1 m in front of the tag towards anchor B
    model = UwbRangingModel(ABC, NOISELESS, seed=0)
    tag = np.array([10.0, 0.0])
    assert not model.measure(tag, body).line_of_sight[1]
    assert model.measure(tag, body, tag_clearance_m=0.2).line_of_sight[1]


def test_anchor_clearance_ignores_walls_through_the_anchor():
    wall_through_b = fake_geometry.VerticalWall(15.5)
    tag = np.array([10.0, 3.0])
    assert UwbRangingModel(ABC, UwbConfig(anchor_clearance_m=0.05), seed=0).measure(tag, wall_through_b
                                                                                    ).line_of_sight.all()
    assert not UwbRangingModel(ABC, UwbConfig(anchor_clearance_m=0.0), seed=0).measure(tag, wall_through_b
                                                                                       ).line_of_sight[1]


def test_dropouts_and_out_of_range_in_the_ranging_model():
    model = UwbRangingModel(ABC, UwbConfig(dropout_probability=0.25), seed=9)
    ranges = np.array([model.measure(np.array([5.0, 5.0]), fake_geometry.Empty()).ranges_m for _ in range(4000)])
    assert np.isnan(ranges).mean() == pytest.approx(0.25, abs=0.02)
    far = UwbRangingModel(ABC, UwbConfig(range_max_m=20.0, dropout_probability=0.0), seed=9)
    assert far.measure(np.array([14.0, 20.0]), fake_geometry.Empty()).ranges_m[0] == np.inf


def test_same_seed_same_ranges():
    tag = np.array([4.0, 4.0])
    first = UwbRangingModel(ABC, UwbConfig(), seed=[1, 0]).measure(tag, fake_geometry.Empty()).ranges_m
    again = UwbRangingModel(ABC, UwbConfig(), seed=[1, 0]).measure(tag, fake_geometry.Empty()).ranges_m
    other = UwbRangingModel(ABC, UwbConfig(), seed=[1, 1]).measure(tag, fake_geometry.Empty()).ranges_m
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)


def test_bad_inputs_give_clear_errors():
    with pytest.raises(ValueError, match="collinear"):
        UwbRangingModel(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), UwbConfig())
    with pytest.raises(ValueError, match="tag position"):
        UwbRangingModel(ABC, UwbConfig()).measure(np.array([np.inf, 0.0]), fake_geometry.Empty())


class _CountingGeometry:
    def __init__(self):
        self.calls = []

    def blocked_pairs(self, a, b):
        self.calls.append(len(a))
        return np.zeros(len(a), dtype=bool)


def test_one_line_of_sight_query_per_ranging_round():
    geometry = _CountingGeometry()
    UwbRangingModel(ABCD, UwbConfig(), seed=0).measure(np.array([3.0, 4.0]), geometry)
    assert geometry.calls == [4]


class _CountingWall(fake_geometry.VerticalWall):
    def __init__(self, wall_x_m):
        super().__init__(wall_x_m)
        self.calls = []

    def blocked_pairs(self, a, b):
        self.calls.append(len(a))
        return super().blocked_pairs(a, b)


def test_tags_ranged_together_read_as_when_ranged_alone():
    wall = fake_geometry.VerticalWall(9.0)
    tags, clearances = [np.array([12.0, 4.0]), np.array([3.0, 20.0])], [0.0, 0.4]
    alone = [UwbRangingModel(ABC, UwbConfig(dropout_probability=0.2), seed=[5, tag]).measure(xy, wall, clearance)
             for tag, xy, clearance in zip((0, 1), tags, clearances)]
    geometry = _CountingWall(9.0)
    together = measure_tags([UwbRangingModel(ABC, UwbConfig(dropout_probability=0.2), seed=[5, tag]) for tag in (0, 1)],
                            tags, geometry, clearances)
    assert geometry.calls == [6]
    for one, other in zip(alone, together):
        np.testing.assert_array_equal(one.ranges_m, other.ranges_m)
        np.testing.assert_array_equal(one.line_of_sight, other.line_of_sight)
    np.testing.assert_array_equal(together[0].line_of_sight, [False, True, False])
