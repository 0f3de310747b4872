"""UWB + odometry fusion: converges to the truth, rejects NaN fixes, beats raw UWB noise, removes heading drift."""
import numpy as np

from iapf_planner.perception.pose_estimation import PoseEstimator


def drive(estimator, rng, steps=300, dt=0.1, odom_drift_xy=(0.01, -0.005), uwb_sigma_m=0.1):
    """Robot moving at 0.5 m/s along +x from (10, 0); odometry drifts, UWB is noisy. Returns errors."""
    truth = np.array([10.0, 0.0])
    odom = np.zeros(2)
    fused_errors, raw_errors = [], []
    for k in range(steps):
        t = k * dt
        truth = truth + np.array([0.5 * dt, 0.0])
        odom = odom + np.array([0.5 * dt, 0.0]) + np.asarray(odom_drift_xy) * dt
        estimator.add_odometry(t, odom, 0.0, 0.5)
        fix = truth + rng.normal(0.0, uwb_sigma_m, 2)
        estimator.add_uwb_fix(t, fix, np.eye(2) * uwb_sigma_m**2)
        fused_errors.append(np.linalg.norm(estimator.estimate().xy - truth))
        raw_errors.append(np.linalg.norm(fix - truth))
    return np.array(fused_errors), np.array(raw_errors)


def test_fusion_tracks_truth_and_is_smoother_than_raw_uwb():
    estimator = PoseEstimator()
    fused, raw = drive(estimator, np.random.default_rng(4))
    settled = slice(50, None)
    assert np.sqrt(np.mean(fused[settled] ** 2)) < 0.5 * np.sqrt(np.mean(raw[settled] ** 2))
    assert fused[settled].max() < 0.15
    estimate = estimator.estimate()
    np.testing.assert_allclose(estimate.velocity_xy, [0.5, 0.0], atol=0.01)
    np.testing.assert_allclose(estimate.accel_xy, [0.0, 0.0], atol=2e-3)


def test_not_ready_until_odometry_and_a_fix_and_nan_fixes_are_ignored():
    estimator = PoseEstimator()
    assert not estimator.ready
    estimator.add_uwb_fix(0.0, [1.0, 2.0], np.eye(2) * 0.01)
    assert not estimator.ready
    estimator.add_odometry(0.0, [0.0, 0.0], 0.0, 0.0)
    estimator.add_uwb_fix(0.1, [np.nan, 2.0], np.eye(2) * 0.01)
    assert not estimator.ready
    estimator.add_uwb_fix(0.2, [1.0, 2.0], np.eye(2) * 0.01)
    assert estimator.ready
    np.testing.assert_allclose(estimator.estimate().xy, [1.0, 2.0], atol=1e-3)


def test_acceleration_estimate_follows_a_speed_ramp():
    estimator = PoseEstimator(accel_time_s=0.2)
    for k in range(50):
        t = 0.1 * k
        estimator.add_odometry(t, [0.0, 0.0], np.pi / 2, 0.2 * t)
    np.testing.assert_allclose(estimator.estimate().accel_xy, [0.0, 0.2], atol=1e-3)


def wrap(angle_rad):
    return (angle_rad + np.pi) % (2.0 * np.pi) - np.pi


def test_heading_drift_of_odometry_is_estimated_from_the_uwb_track():
    """A robot circling for 5 min with a 0.002 rad/s yaw-rate bias: odometry alone ends 0.6 rad off; the
    filter's map heading stays within a few hundredths of a radian, and so does its position."""
    rng = np.random.default_rng(7)
    estimator = PoseEstimator(heading_drift_radps=0.005)
    dt, v_mps, omega_radps, bias_radps, sigma_m = 0.05, 0.5, 0.1, 0.002, 0.1
    truth = np.array([5.0, 3.0, 0.0])
    odom = truth.copy()
    heading_errors, position_errors = [], []
    for k in range(6000):
        t = k * dt
        for pose, turn in ((truth, omega_radps), (odom, omega_radps + bias_radps)):
            pose += (v_mps * np.cos(pose[2]) * dt, v_mps * np.sin(pose[2]) * dt, turn * dt)
        estimator.add_odometry(t, odom[:2], odom[2], v_mps)
        if k % 4 == 0:
            estimator.add_uwb_fix(t, truth[:2] + rng.normal(0.0, sigma_m, 2), np.eye(2) * sigma_m**2)
        estimate = estimator.estimate()
        heading_errors.append(abs(wrap(estimate.yaw_rad - truth[2])))
        position_errors.append(np.linalg.norm(estimate.xy - truth[:2]))
    settled = slice(1200, None)
    assert abs(wrap(odom[2] - truth[2])) > 0.55
    assert max(heading_errors[settled]) < 0.06
    assert max(position_errors[settled]) < 0.2
    np.testing.assert_allclose(estimator.heading_offset_rad, -bias_radps * 6000 * dt, atol=0.06)


def test_map_pose_composes_the_estimated_transform():
    estimator = PoseEstimator()
    estimator.offset = np.array([1.0, 2.0, np.pi / 2])
    np.testing.assert_allclose(estimator.map_pose((1.0, 0.0, 0.25)), (1.0, 3.0, np.pi / 2 + 0.25), atol=1e-12)


def test_one_prediction_and_one_fix_match_the_textbook_ekf_matrices():
    """One prediction and one fix, checked against the textbook matrices: P += L D L^T, K = P H^T S^-1."""
    estimator = PoseEstimator(offset_drift_mps=0.02, heading_drift_radps=0.005)
    estimator.offset = np.array([0.4, -0.3, 0.2])
    estimator.offset_cov = np.array([[0.04, 0.01, 0.002], [0.01, 0.05, -0.003], [0.002, -0.003, 0.01]])
    theta, cov = estimator.offset[2], estimator.offset_cov.copy()
    estimator.add_odometry(0.0, [3.0, 1.0], 0.1, 0.0)
    estimator.add_odometry(0.5, [3.0, 1.0], 0.1, 0.0)
    rotation = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    r_x, r_y = rotation @ [3.0, 1.0]
    lever = np.array([[1.0, 0.0, r_y], [0.0, 1.0, -r_x], [0.0, 0.0, 1.0]])
    cov = cov + lever @ np.diag([0.02**2, 0.02**2, 0.005**2]) @ lever.T * 0.5
    np.testing.assert_allclose(estimator.offset_cov, cov, rtol=1e-12, atol=1e-15)
    fix, fix_cov = np.array([3.2, 1.1]), np.array([[0.01, 0.001], [0.001, 0.02]])
    estimator.add_uwb_fix(0.5, fix, fix_cov)
    jacobian = np.array([[1.0, 0.0, -r_y], [0.0, 1.0, r_x]])
    gain = cov @ jacobian.T @ np.linalg.inv(jacobian @ cov @ jacobian.T + fix_cov)
    offset = np.array([0.4, -0.3, 0.2]) + gain @ (fix - ([0.4, -0.3] + np.array([r_x, r_y])))
    np.testing.assert_allclose(estimator.offset, offset, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(estimator.offset_cov, (np.eye(3) - gain @ jacobian) @ cov, rtol=1e-12, atol=1e-15)
