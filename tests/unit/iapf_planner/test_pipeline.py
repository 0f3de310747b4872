"""NavigationPipeline: watchdogs hold the robot, fresh data drives it, scans become map-frame obstacles."""
import numpy as np
import pytest

from iapf_common.planner_status import FaultCode, GoalFailure, PlannerMode
from iapf_planner.params import default_params
from iapf_planner.pipeline import NavigationPipeline, PointMotion, ScanReading, covariance_problem

ANGLES = np.deg2rad(np.arange(360.0))


def wall_scan(t_s, robot_xy, wall_x_m):
    """Ranges from ``robot_xy`` (yaw 0) to the vertical wall x = wall_x_m (inf where the beam misses it)."""
    with np.errstate(divide="ignore"):
        ranges = (wall_x_m - robot_xy[0]) / np.cos(ANGLES)
    ranges[(ranges <= 0) | (ranges > 5.0)] = np.inf
    return ScanReading(t_s, ranges, 0.0, np.deg2rad(1.0), 0.15, 5.0)


def feed(pipeline, t_s, robot_xy=(0.0, 0.0), goal_xy=(5.0, 0.0), scan=True, wall_x_m=20.0):
    pipeline.on_odometry(t_s, robot_xy, 0.0, 0.0)
    pipeline.on_tag0_fix(t_s, robot_xy, np.eye(2) * 1e-4)
    pipeline.on_goal(t_s, goal_xy)
    if scan:
        pipeline.on_scan(wall_scan(t_s, np.asarray(robot_xy), wall_x_m))


def codes(faults) -> set:
    return {fault.code for fault in faults}


def test_nothing_moves_before_every_sensor_has_reported():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    result = pipeline.step(0.0)
    assert result.output is None and (result.cmd_v_mps, result.cmd_omega_radps) == (0.0, 0.0)
    assert codes(result.faults) == {FaultCode.NO_SCAN, FaultCode.NO_POSE, FaultCode.NO_ODOM}
    assert result.mode == PlannerMode.HOLD


def test_fresh_data_drives_toward_the_goal_and_a_stale_scan_stops_the_robot():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    for k in range(5):
        feed(pipeline, 0.1 * k)
        result = pipeline.step(0.1 * k)
    assert result.faults == () and result.cmd_v_mps > 0.1 and result.output.mode == "goal"
    for k in range(5, 12):
        feed(pipeline, 0.1 * k, scan=False)
        result = pipeline.step(0.1 * k)
    assert result.cmd_v_mps == 0.0 and codes(result.faults) == {FaultCode.SCAN_STALE}


def test_scan_points_are_placed_in_the_map_frame():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    feed(pipeline, 0.0, robot_xy=(10.0, 3.0), wall_x_m=12.0)
    result = pipeline.step(0.0)
    assert result.output is not None
    obstacles = result.output.obstacles_xy
    assert len(obstacles) > 0
    np.testing.assert_allclose(obstacles[:, 0], 12.0, atol=1e-6)
    assert np.all(np.hypot(obstacles[:, 0] - 10.0, obstacles[:, 1] - 3.0) <= 2.5 + 1e-9)


def test_a_scan_between_odometry_samples_is_placed_at_its_own_stamp_while_turning():
    """Odometry every 0.1 s of a robot turning in place at 2 rad/s; a scan stamped between two samples sees the
    wall x = 1.5 m from the heading at its stamp (0.5 rad). Placed with the sample before it (0.4 rad) the wall's
    points would be turned by 0.1 rad, up to 0.2 m off the wall."""
    pipeline = NavigationPipeline(default_params(profile="paper"))
    for t_s in (0.0, 0.1, 0.2):
        pipeline.on_odometry(t_s, (0.0, 0.0), 2.0 * t_s, 0.0)
        pipeline.on_tag0_fix(t_s, (0.0, 0.0), np.eye(2) * 1e-4)
    pipeline.on_goal(0.2, (5.0, 0.0))
    with np.errstate(divide="ignore"):
        ranges = 1.5 / np.cos(0.5 + ANGLES)
    ranges[(ranges <= 0) | (ranges > 5.0)] = np.inf
    pipeline.on_scan(ScanReading(0.25, ranges, 0.0, np.deg2rad(1.0), 0.15, 5.0))
    result = pipeline.step(0.25)
    assert result.output is not None and len(result.output.obstacles_xy) > 0
    np.testing.assert_allclose(result.output.obstacles_xy[:, 0], 1.5, atol=1e-6)


def test_a_clock_jumping_back_is_reported():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    feed(pipeline, 10.0)
    assert codes(pipeline.faults(5.0)) == {FaultCode.SCAN_FROM_FUTURE, FaultCode.POSE_FROM_FUTURE,
                                           FaultCode.ODOM_FROM_FUTURE}


def test_point_motion_estimates_constant_velocity():
    motion = PointMotion(smoothing_s=0.2)
    for k in range(100):
        motion.add(0.1 * k, (0.3 * 0.1 * k, 1.0))
    np.testing.assert_allclose(motion.velocity_xy, [0.3, 0.0], atol=1e-6)
    np.testing.assert_allclose(motion.accel_xy, [0.0, 0.0], atol=1e-6)


def post_scan(t_s, range_m, bearing_deg=0, beams=5, invalid=np.inf):
    ranges = np.full(360, invalid)
    ranges[(bearing_deg + np.arange(beams) - beams // 2) % 360] = range_m
    return ScanReading(t_s, ranges, 0.0, np.deg2rad(1.0), 0.15, 5.0, np.deg2rad(359.0))


def drive(pipeline, t0_s, steps, scan=None, **feed_kwargs):
    """Feed and step every 0.1 s from t0_s; the results."""
    results = []
    for k in range(steps):
        t_s = t0_s + 0.1 * k
        feed(pipeline, t_s, scan=scan is None, **feed_kwargs)
        if scan is not None:
            pipeline.on_scan(scan(t_s))
        results.append(pipeline.step(t_s))
    return results


@pytest.mark.parametrize("scan, reason", [
    (ScanReading(0.0, np.ones((2, 3)), 0.0, 0.01, 0.1, 5.0), "1-D"),
    (ScanReading(0.0, np.array([]), 0.0, 0.01, 0.1, 5.0), "non-empty"),
    (ScanReading(0.0, np.ones(7), 0.0, np.deg2rad(1.0), 0.15, 5.0, np.deg2rad(359.0)), "disagree"),
    (ScanReading(0.0, np.ones(360), np.nan, np.deg2rad(1.0), 0.15, 5.0), "finite"),
    (ScanReading(0.0, np.ones(360), 0.0, -np.deg2rad(1.0), 0.15, 5.0, np.deg2rad(359.0)), "disagree"),
    (ScanReading(0.0, np.ones(360), 0.0, 0.0, 0.15, 5.0), "increment is 0"),
    (ScanReading(0.0, np.ones(720), 0.0, np.deg2rad(1.0), 0.15, 5.0), "more than one turn"),
    (ScanReading(0.0, np.full(360, np.nan), 0.0, np.deg2rad(1.0), 0.15, 5.0), "NaN"),
    (ScanReading(0.0, np.ones(360), 0.0, np.deg2rad(1.0), 5.0, 0.15), "range_min"),
])
def test_malformed_scans_are_rejected_reported_and_hold_the_robot(scan, reason):
    pipeline = NavigationPipeline(default_params(profile="paper"))
    drive(pipeline, 0.0, 5)
    assert reason in pipeline.on_scan(scan)
    result = pipeline.step(0.4)
    assert (result.cmd_v_mps, result.cmd_omega_radps) == (0.0, 0.0) and result.status == "hold"
    assert codes(result.faults) == {FaultCode.SCAN_REJECTED} and pipeline.rejections == {"scan": 1}
    pipeline.on_scan(wall_scan(0.45, np.zeros(2), 20.0))
    assert pipeline.step(0.45).faults == ()


def test_a_consistent_negative_increment_is_an_upside_down_laser():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    feed(pipeline, 0.0, scan=False)
    ranges = np.full(360, np.inf)
    ranges[90] = 2.0  # beam 90 of a clockwise scan from 0: bearing -90 deg
    assert pipeline.on_scan(ScanReading(0.0, ranges, 0.0, -np.deg2rad(1.0), 0.15, 5.0, -np.deg2rad(359.0))) is None
    np.testing.assert_allclose(pipeline.monitor_points_base(), [[0.0, -2.0]], atol=1e-9)


def test_a_stale_scan_zeroes_the_twist_at_once_without_a_ramp():
    pipeline = NavigationPipeline(default_params(profile="paper", scan_timeout_s=0.5, max_linear_accel_mps2=0.1))
    moving = drive(pipeline, 0.0, 40)[-1]
    assert moving.cmd_v_mps == pytest.approx(0.2)
    last_scan_t_s = 3.9
    results = []
    for t_s in np.arange(4.0, 4.6, 0.05):
        feed(pipeline, t_s, scan=False)
        results.append((t_s, pipeline.step(t_s)))
    first_zero_t_s = next(t_s for t_s, result in results if result.cmd_v_mps == 0.0)
    assert 0.5 < first_zero_t_s - last_scan_t_s <= 0.5 + 0.1
    assert all(result.cmd_v_mps == pytest.approx(0.2) for t_s, result in results if t_s < first_zero_t_s)


def test_stop_zone_zeroes_v_but_keeps_the_turn_and_slowdown_scales_v():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    result = drive(pipeline, 0.0, 20, scan=lambda t_s: post_scan(t_s, 3.0))[-1]
    assert result.collision_monitor == "clear" and result.cmd_v_mps > 0.1
    stop = drive(pipeline, 2.0, 1, scan=lambda t_s: post_scan(t_s, 0.55, bearing_deg=30))[-1]
    assert stop.collision_monitor == "stop" and stop.cmd_v_mps == 0.0
    assert stop.cmd_omega_radps == stop.output.cmd_omega_radps
    slow = drive(pipeline, 2.1, 1, scan=lambda t_s: post_scan(t_s, 0.7, bearing_deg=60))[-1]
    assert slow.collision_monitor == "slowdown"
    assert slow.cmd_v_mps == pytest.approx(0.5 * slow.output.cmd_v_mps)


def test_monitor_points_follow_the_odometry_between_scans():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    feed(pipeline, 0.0, scan=False)
    pipeline.on_scan(post_scan(0.0, 1.0, beams=1))
    pipeline.on_odometry(0.1, (0.3, 0.0), 0.0, 0.2)
    np.testing.assert_allclose(pipeline.monitor_points_base(), [[0.7, 0.0]], atol=1e-9)


def test_a_goal_inside_an_obstacle_fails_and_holds_the_robot():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    result = drive(pipeline, 0.0, 5, goal_xy=(2.0, 0.0), wall_x_m=2.2)[-1]
    assert result.failure == GoalFailure.GOAL_BLOCKED and result.mode == PlannerMode.FAILED
    assert result.status.startswith("failed: ")  # and the words for people
    assert (result.cmd_v_mps, result.cmd_omega_radps) == (0.0, 0.0)
    assert drive(pipeline, 0.5, 3, goal_xy=(1.0, 0.0), wall_x_m=2.2)[-1].status == "ok"


def test_no_progress_runs_bounded_recoveries_then_fails():
    params = default_params(profile="paper", movement_time_allowance_s=3.0, max_recoveries=2, backoff_distance_m=0.2)
    pipeline = NavigationPipeline(params)
    results = drive(pipeline, 0.0, 200)  # the odometry never moves: every recovery is in vain
    statuses = [r.status for r in results]
    first_stuck = statuses.index("stuck")
    assert 3.0 < 0.1 * first_stuck <= 3.2
    backing = [r for r in results if r.mode == "recovery"]
    assert backing and all(r.cmd_v_mps == -0.1 and r.cmd_omega_radps == 0.0 for r in backing)
    final = results[-1]
    assert final.failure == GoalFailure.NO_PROGRESS and final.mode == PlannerMode.FAILED and final.recoveries == 2
    assert (final.cmd_v_mps, final.cmd_omega_radps) == (0.0, 0.0)
    assert drive(pipeline, 20.0, 1, goal_xy=(0.0, 5.0))[-1].recoveries == 0  # a new goal starts afresh


def test_a_clock_jumping_back_clears_the_history_and_holds_until_fresh_data():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    assert drive(pipeline, 0.0, 30)[-1].cmd_v_mps > 0.1
    jumped = pipeline.step(1.0)
    assert jumped.cmd_v_mps == 0.0 and pipeline.clock_jumps == 1
    assert codes(jumped.faults) == {FaultCode.CLOCK_JUMPED_BACK, FaultCode.NO_SCAN, FaultCode.NO_POSE,
                                    FaultCode.NO_ODOM}
    pipeline.on_odometry(4.0, (0.0, 0.0), 0.0, 0.0)  # a late message of the old timeline
    assert FaultCode.ODOM_FROM_FUTURE in codes(pipeline.step(1.05).faults)
    assert drive(pipeline, 1.1, 10)[-1].cmd_v_mps > 0.1


@pytest.mark.parametrize("call, source", [
    (lambda p: p.on_odometry(0.5, (np.nan, 0.0), 0.0, 0.0), "odom"),
    (lambda p: p.on_odometry(0.5, (0.0, 0.0), np.inf, 0.0), "odom"),
    (lambda p: p.on_tag0_fix(0.5, (np.nan, 0.0), np.eye(2) * 0.01), "tag0"),
    (lambda p: p.on_tag0_fix(0.5, (0.0, 0.0), np.full((2, 2), np.nan)), "tag0"),
    (lambda p: p.on_tag0_fix(0.5, (0.0, 0.0), np.zeros((2, 2))), "tag0"),
    (lambda p: p.on_tag0_fix(0.5, (0.0, 0.0), np.array([[0.01, 0.0], [0.5, 0.01]])), "tag0"),
    (lambda p: p.on_goal(0.5, (np.nan, 1.0)), "goal"),
    (lambda p: p.on_tag1_fix(0.5, (np.inf, 1.0)), "tag1"),
])
def test_non_finite_or_invalid_readings_are_dropped_and_counted(call, source):
    pipeline = NavigationPipeline(default_params(profile="paper"))
    drive(pipeline, 0.0, 5)
    call(pipeline)
    assert pipeline.rejections == {source: 1} and pipeline.last_rejection.startswith(source)
    result = pipeline.step(0.5)
    assert result.faults == () and np.all(np.isfinite(result.robot_xy)) and result.cmd_v_mps > 0.0


@pytest.mark.parametrize("covariance, usable", [
    ([[0.01, 0.002], [0.002, 0.02]], True),
    ([[0.01, 0.002], [0.002 * (1 + 1e-7), 0.02]], True),   # asymmetry within np.isclose's tolerance
    ([[0.01, 0.002], [0.003, 0.02]], False),               # asymmetric
    ([[0.01, 0.02], [0.02, 0.01]], False),                 # indefinite (eigenvalues 0.03, -0.01)
    ([[0.0, 0.0], [0.0, 0.01]], False),                    # singular
    ([[0.01, 0.0], [0.0, np.inf]], False),
])
def test_covariance_problem_accepts_only_finite_symmetric_positive_definite(covariance, usable):
    assert (covariance_problem(covariance) is None) == usable


def test_a_live_reconfigure_keeps_the_state_and_applies_the_new_values():
    pipeline = NavigationPipeline(default_params(profile="paper"))
    for k in range(5):
        feed(pipeline, 0.1 * k)
        before = pipeline.step(0.1 * k)
    pose, tracker, planner, recovery = pipeline.pose, pipeline.tracker, pipeline.planner, pipeline.recovery
    pipeline.reconfigure(default_params(profile="paper", robot_speed_mps=0.1, stop_zone_margin_m=0.2,
                                        required_movement_radius_m=0.4))
    assert (pipeline.pose, pipeline.tracker, pipeline.planner, pipeline.recovery) == (pose, tracker, planner,
                                                                                       recovery)
    assert pipeline.recovery.checker.required_movement_radius_m == 0.4
    assert pipeline._zones.stop_radius_m == pytest.approx(pipeline.params.robot_radius_m + 0.2)
    feed(pipeline, 0.5)
    result = pipeline.step(0.5)
    assert result.faults == () and result.output is not None
    assert 0.1 <= result.cmd_v_mps < before.cmd_v_mps  # braking toward the new speed from the kept command
