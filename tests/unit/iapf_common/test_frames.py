"""SE(2) maths of iapf_common.frames: poses, points between frames, twist exponential and logarithm."""
import math

import numpy as np
import pytest

from iapf_common.frames import (compose, constant_twist_pose, inverse, points_in_frame, relative_pose, se2_exp,
                                se2_log_twist, transform_points)


def test_frames_round_trip():
    pose = (1.0, -2.0, 0.7)
    points = np.array([[0.3, 0.4], [-1.0, 2.0]])
    np.testing.assert_allclose(points_in_frame(pose, transform_points(pose, points)), points, atol=1e-12)
    np.testing.assert_allclose(relative_pose((1.0, 1.0, math.pi / 2), (1.0, 2.0, math.pi)), [1.0, 0.0, math.pi / 2],
                               atol=1e-12)


def test_compose_inverse_and_twist_exponential():
    a = np.array([0.3, -0.2, 0.7])
    assert compose(a, inverse(a)) == pytest.approx(np.zeros(3), abs=1e-15)
    assert se2_exp(0.2, 0.0, 2.0) == pytest.approx([0.4, 0.0, 0.0])


def test_twist_logarithm_inverts_the_exponential_and_interpolates_it():
    end = se2_exp(0.3, 0.4, 2.0)
    assert se2_log_twist(end, 2.0) == pytest.approx((0.3, 0.0, 0.4), abs=1e-12)
    assert constant_twist_pose(end, 0.5) == pytest.approx(se2_exp(0.3, 0.4, 1.0), abs=1e-12)
    assert constant_twist_pose(end, 1.0) == pytest.approx(end, abs=1e-12)
