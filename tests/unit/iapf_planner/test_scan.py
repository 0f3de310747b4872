"""scan_to_points: geometry, NaN/inf/out-of-range returns dropped, malformed scans rejected."""
import math

import numpy as np
import pytest

from iapf_planner.perception.scan import scan_to_points


def test_points_in_the_map_frame():
    points = scan_to_points([1.0, 2.0, 3.0], -math.pi / 2, math.pi / 2, 0.1, 10.0, (1.0, 2.0, math.pi / 2))
    # laser at (1, 2) facing +y: beams at yaw 0, pi/2, pi in the map
    np.testing.assert_allclose(points, [[2.0, 2.0], [1.0, 4.0], [-2.0, 2.0]], atol=1e-12)


def test_invalid_returns_are_dropped_and_indices_kept():
    ranges = [1.0, float("nan"), float("inf"), 0.05, 12.0, -1.0, 2.0]
    points = scan_to_points(ranges, 0.0, 0.1, 0.1, 10.0, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(points, [[1.0, 0.0], [2.0 * math.cos(0.6), 2.0 * math.sin(0.6)]])


@pytest.mark.parametrize("ranges", [[], [float("nan")] * 5])
def test_empty_or_all_invalid_scan_gives_no_points(ranges):
    assert scan_to_points(ranges, 0.0, 0.01, 0.1, 10.0, (0.0, 0.0, 0.0)).shape == (0, 2)


@pytest.mark.parametrize("kwargs, message", [
    (dict(ranges=[[1.0, 2.0]]), "1-D"),
    (dict(pose=(0.0, 0.0)), "laser pose"),
    (dict(pose=(0.0, float("nan"), 0.0)), "laser pose"),
    (dict(angle_increment=float("inf")), "finite"),
    (dict(range_min=5.0, range_max=1.0), "range_min"),
])
def test_malformed_scans_are_rejected(kwargs, message):
    args = dict(ranges=[1.0], angle_min=0.0, angle_increment=0.1, range_min=0.1, range_max=10.0,
                pose=(0.0, 0.0, 0.0))
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        scan_to_points(args["ranges"], args["angle_min"], args["angle_increment"], args["range_min"],
                       args["range_max"], args["pose"])
