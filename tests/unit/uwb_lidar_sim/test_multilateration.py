"""UWB multilateration: exact fix, accuracy and covariance under the simulated range noise, NLOS outlier
rejection, no-fix cases."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from uwb_lidar_sim.multilateration import (FIX_DEGENERATE, FIX_OK, FIX_TOO_FEW_RANGES, anchor_layout_problem,
                                           solve_position)
from uwb_lidar_sim.uwb_ranging import UwbConfig, UwbRangingModel

_spec = importlib.util.spec_from_file_location("fake_geometry", Path(__file__).with_name("fake_geometry.py"))
fake_geometry = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fake_geometry)

ABC = np.array([[0.0, 0.0], [15.5, 0.0], [0.0, 25.0]])
ABCD = np.vstack([ABC, [15.5, 25.0]])


def exact_ranges(anchors, tag_xy):
    return np.linalg.norm(anchors - tag_xy, axis=1)


@pytest.mark.parametrize("tag_xy", [(10.0, 0.5), (5.0, 21.0), (7.75, 12.5), (1.0, 24.0), (20.0, 30.0)])
def test_noiseless_fix_is_exact(tag_xy):
    fix = solve_position(ABC, exact_ranges(ABC, np.array(tag_xy)), range_std_m=0.1)
    assert fix.status == FIX_OK and fix.ok
    assert np.linalg.norm(fix.position_xy - tag_xy) < 1e-6
    assert fix.residual_rms_m < 1e-6


def test_noisy_fix_error_is_about_the_range_noise():
    rng = np.random.default_rng(11)
    model = UwbRangingModel(ABC, UwbConfig(range_noise_std_m=0.1, dropout_probability=0.0), seed=5)
    tags = rng.uniform([1.0, 1.0], [14.5, 24.0], size=(400, 2))
    errors = []
    for tag in tags:
        fix = solve_position(ABC, model.measure(tag, fake_geometry.Empty()).ranges_m, range_std_m=0.1)
        assert fix.ok
        errors.append(np.linalg.norm(fix.position_xy - tag))
    rms_m = float(np.sqrt(np.mean(np.square(errors))))
    assert 0.05 < rms_m < 0.2


def test_covariance_is_2x2_symmetric_positive_definite_and_scales_with_variance():
    ranges = exact_ranges(ABC, np.array([5.0, 21.0]))
    fix = solve_position(ABC, ranges, range_std_m=0.1)
    assert fix.covariance_xy.shape == (2, 2)
    np.testing.assert_allclose(fix.covariance_xy, fix.covariance_xy.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(fix.covariance_xy) > 0)
    double = solve_position(ABC, ranges, range_std_m=0.2)
    np.testing.assert_allclose(double.covariance_xy, 4.0 * fix.covariance_xy, rtol=1e-9)


def test_covariance_matches_the_empirical_scatter():
    tag = np.array([5.0, 12.0])
    model = UwbRangingModel(ABCD, UwbConfig(range_noise_std_m=0.1, dropout_probability=0.0), seed=2)
    fixes = [solve_position(ABCD, model.measure(tag, fake_geometry.Empty()).ranges_m, 0.1,
                            outlier_threshold_sigma=100.0) for _ in range(3000)]
    empirical = np.cov(np.array([fix.position_xy for fix in fixes]).T)
    np.testing.assert_allclose(empirical, fixes[0].covariance_xy, rtol=0.15, atol=2e-4)


def test_nlos_outlier_is_rejected_with_four_anchors():
    tag = np.array([10.0, 3.0])
    ranges = exact_ranges(ABCD, tag) + np.array([0.0, 0.6, 0.0, 0.0])
    fix = solve_position(ABCD, ranges, range_std_m=0.1)
    assert fix.ok
    np.testing.assert_array_equal(fix.rejected, [False, True, False, False])
    assert np.linalg.norm(fix.position_xy - tag) < 1e-6
    unrejected = solve_position(ABCD, ranges, range_std_m=0.1, outlier_threshold_sigma=100.0)
    assert np.linalg.norm(unrejected.position_xy - tag) > 0.1


def test_nlos_rejection_over_random_noisy_trials():
    """One NLOS range among four: mostly identified (opposite corners are sometimes confused, as the geometry
    allows), and the fix is far better than the plain least-squares fit on all four."""
    rng = np.random.default_rng(4)
    rejected_right, errors, plain_errors = 0, [], []
    for _ in range(200):
        tag = rng.uniform([1.0, 1.0], [14.5, 24.0])
        bad = rng.integers(4)
        ranges = exact_ranges(ABCD, tag) + 0.05 * rng.standard_normal(4)
        ranges[bad] += rng.uniform(0.5, 0.8)
        fix = solve_position(ABCD, ranges, range_std_m=0.05)
        rejected_right += int(fix.rejected[bad] and fix.rejected.sum() == 1)
        errors.append(np.linalg.norm(fix.position_xy - tag))
        plain = solve_position(ABCD, ranges, range_std_m=0.05, outlier_threshold_sigma=100.0)
        plain_errors.append(np.linalg.norm(plain.position_xy - tag))
    assert rejected_right >= 175
    assert np.median(errors) < 0.07 < 0.25 < np.median(plain_errors)
    assert np.sqrt(np.mean(np.square(errors))) < 0.7 * np.sqrt(np.mean(np.square(plain_errors)))


def test_no_rejection_with_three_anchors_and_consistent_ranges_with_four():
    tag = np.array([6.0, 9.0])
    assert not solve_position(ABC, exact_ranges(ABC, tag) + [0.0, 0.6, 0.0], 0.1).rejected.any()
    assert not solve_position(ABCD, exact_ranges(ABCD, tag), 0.1).rejected.any()


def test_two_valid_ranges_give_no_fix_not_an_exception():
    ranges = exact_ranges(ABC, np.array([5.0, 5.0]))
    ranges[1] = np.nan
    fix = solve_position(ABC, ranges, 0.1)
    assert fix.status == FIX_TOO_FEW_RANGES and not fix.ok
    assert np.all(np.isnan(fix.position_xy)) and np.all(np.isnan(fix.covariance_xy))
    np.testing.assert_array_equal(fix.used, [True, False, True])
    infinite = exact_ranges(ABC, np.array([5.0, 5.0]))
    infinite[0] = np.inf
    assert solve_position(ABC, infinite, 0.1).status == FIX_TOO_FEW_RANGES


def test_dropout_to_three_of_four_still_fixes():
    tag = np.array([3.0, 20.0])
    ranges = exact_ranges(ABCD, tag)
    ranges[3] = np.nan
    fix = solve_position(ABCD, ranges, 0.1)
    assert fix.ok and np.linalg.norm(fix.position_xy - tag) < 1e-6


def test_collinear_remaining_anchors_are_degenerate():
    anchors = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    ranges = exact_ranges(anchors, np.array([3.0, 4.0]))
    ranges[3] = np.nan
    assert solve_position(anchors, ranges, 0.1).status == FIX_DEGENERATE


def test_bad_inputs_give_clear_errors():
    assert "collinear" in anchor_layout_problem(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]))
    assert "at least 3" in anchor_layout_problem(ABC[:2])
    with pytest.raises(ValueError, match="anchors"):
        solve_position(ABC, np.ones(2), 0.1)


def test_zero_noise_four_consistent_ranges_reject_nothing():
    tag = np.array([7.3, 11.1])
    fix = solve_position(ABCD, exact_ranges(ABCD, tag), range_std_m=0.0)
    assert fix.ok and not fix.rejected.any() and np.linalg.norm(fix.position_xy - tag) < 1e-9


def test_fix_is_the_least_squares_optimum_of_the_used_ranges():
    """Gauss-Newton stops within its tolerance of the true minimiser of the range residuals (scipy reference)."""
    from scipy.optimize import least_squares
    rng = np.random.default_rng(8)
    for anchors in (ABC, ABCD):
        for _ in range(100):
            tag = rng.uniform([1.0, 1.0], [14.5, 24.0])
            ranges = exact_ranges(anchors, tag) + rng.uniform(0.0, 0.3, len(anchors))
            fix = solve_position(anchors, ranges, 0.1, outlier_threshold_sigma=100.0)
            reference = least_squares(lambda xy: np.linalg.norm(anchors - xy, axis=1) - ranges, tag,
                                      xtol=1e-14, ftol=1e-14, gtol=1e-14).x
            assert np.abs(fix.position_xy - reference).max() < 1e-6
            residuals = np.linalg.norm(anchors - fix.position_xy, axis=1) - ranges
            assert fix.residual_rms_m == pytest.approx(np.sqrt(np.mean(residuals ** 2)), abs=1e-9)
