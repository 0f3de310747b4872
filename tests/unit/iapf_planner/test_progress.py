"""Progress checker (Nav2 simple progress checker), back-off and bounded recoveries."""
import numpy as np

from iapf_planner.safety.progress import (PROGRESS, STUCK, WAITING, BackOff, GoalApproachChecker, ProgressChecker,
                                   RecoverySupervisor)

GOAL_XY = (10.0, 0.0)


def test_no_movement_beyond_the_radius_within_the_allowance_is_stuck():
    checker = ProgressChecker(required_movement_radius_m=0.5, movement_time_allowance_s=10.0)
    verdicts = [checker.update(0.1 * k, (0.004 * k, 0.0)) for k in range(102)]  # 0.4 m in 10.1 s
    assert verdicts[0] == WAITING and verdicts[100] == WAITING and verdicts[101] == STUCK


def test_movement_beyond_the_radius_moves_the_baseline():
    checker = ProgressChecker(0.5, 10.0)
    checker.update(0.0, (0.0, 0.0))
    assert checker.update(9.0, (0.5, 0.0)) == PROGRESS
    assert checker.update(18.9, (0.6, 0.0)) == WAITING  # 9.9 s since the new baseline
    assert checker.update(19.1, (0.6, 0.0)) == STUCK


def test_back_off_ends_at_its_distance_or_deadline():
    backoff = BackOff(np.zeros(2), distance_m=0.3, speed_mps=0.1, deadline_t_s=6.0)
    assert backoff.command_mps(1.0, (-0.1, 0.0)) == -0.1
    assert backoff.command_mps(2.0, (-0.3, 0.0)) is None
    assert backoff.command_mps(6.0, (0.0, 0.0)) is None


def supervisor(max_recoveries=2, backoff_distance_m=0.3, approach_time_allowance_s=1000.0):
    return RecoverySupervisor(ProgressChecker(0.5, 5.0), GoalApproachChecker(0.5, approach_time_allowance_s),
                              max_recoveries, backoff_distance_m, 0.1)


def stand_still(sup, t0_s, seconds_s, rear_clear=True):
    """Step a motionless robot every 0.1 s; the times a recovery started."""
    starts = []
    for k in range(int(round(seconds_s / 0.1))):
        t_s = t0_s + 0.1 * k
        if sup.backoff is None and sup.update(t_s, (0.0, 0.0), GOAL_XY, lambda: rear_clear):
            starts.append(round(t_s, 3))
        elif sup.backoff is not None:
            sup.backoff_command_mps(t_s, (0.0, 0.0))
    return starts


def test_recoveries_are_bounded_then_the_goal_fails():
    sup = supervisor(max_recoveries=2)
    starts = stand_still(sup, 0.0, 40.0)
    # stuck at 5.1 s; the back-off (not moving here) runs to its 6 s deadline; the allowance restarts after it
    assert starts == [5.1, 16.3]
    assert sup.recoveries == 2 and sup.failed and sup.stuck


def test_a_blocked_rear_skips_the_back_off_and_a_new_goal_clears_the_count():
    sup = supervisor(max_recoveries=1)
    assert stand_still(sup, 0.0, 5.2, rear_clear=False) == [5.1]
    assert sup.backoff is None and sup.recoveries == 1
    sup.new_goal()
    assert sup.recoveries == 0 and not sup.failed and not sup.stuck


def test_progress_after_a_recovery_clears_stuck():
    sup = supervisor(backoff_distance_m=0.0)
    stand_still(sup, 0.0, 5.2)
    assert sup.stuck and sup.backoff is None
    sup.update(5.3, (0.0, 0.0), GOAL_XY, lambda: True)
    sup.update(6.0, (0.6, 0.0), GOAL_XY, lambda: True)
    assert not sup.stuck and sup.recoveries == 1


def test_zero_recoveries_fails_at_the_first_stall():
    sup = supervisor(max_recoveries=0)
    assert stand_still(sup, 0.0, 5.2) == [] and sup.failed


def circle_around(center_xy, radius_m, t_s):
    """A robot circling ``center_xy`` at 0.3 m/s: always moving, never closer."""
    angle = 0.3 * t_s / radius_m
    return (center_xy[0] + radius_m * np.cos(angle), center_xy[1] + radius_m * np.sin(angle))


def test_circling_a_static_goal_fails_it_as_unreachable_though_the_robot_keeps_moving():
    sup = supervisor(approach_time_allowance_s=60.0)
    for k in range(700):
        t_s = 0.1 * k
        sup.update(t_s, circle_around(GOAL_XY, 2.0, t_s), GOAL_XY, lambda: True)
        if sup.failed:
            break
    assert sup.failed and sup.unreachable and sup.recoveries == 0  # the movement check never fired
    assert 60.0 < t_s <= 60.2


def test_approaching_or_chasing_a_moving_goal_is_never_unreachable():
    approaching, chasing = GoalApproachChecker(0.5, 10.0), GoalApproachChecker(0.5, 10.0)
    for k in range(3000):
        t_s = 0.1 * k
        assert not approaching.update(t_s, (0.01 * k, 0.0), (40.0, 0.0))  # 0.1 m/s toward a static goal
        goal_xy = circle_around((0.0, 0.0), 2.5, 5.0 / 3.0 * t_s)  # the goal circles at 0.5 m/s ...
        assert not chasing.update(t_s, circle_around((0.0, 0.0), 2.0, t_s), goal_xy)  # ... the robot lags


def test_the_approach_allowance_restarts_on_pause_and_new_goal():
    checker = GoalApproachChecker(0.5, 10.0)
    assert not checker.update(0.0, (0.0, 0.0), GOAL_XY)
    assert not checker.update(10.0, (0.2, 0.0), GOAL_XY)
    assert checker.update(10.2, (0.2, 0.0), GOAL_XY)  # only 0.2 m closer in 10.2 s
    checker.reset()
    assert not checker.update(10.3, (0.2, 0.0), GOAL_XY)
    sup = supervisor(approach_time_allowance_s=10.0)
    for k in range(105):
        sup.update(0.1 * k, circle_around(GOAL_XY, 2.0, 0.1 * k), GOAL_XY, lambda: True)
    assert sup.unreachable
    sup.new_goal()
    assert not sup.failed and not sup.unreachable
