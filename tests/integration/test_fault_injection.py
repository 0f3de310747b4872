"""Fault injection through the full in-process graph: the safety layer of iapf_planner on real node traffic.

A short scenario written by the test (one column beside the line from start to goal), V_rob = 0.5 m/s.
Faults are injected between nodes with ``run_in_process(tamper=...)`` (drop or edit the messages the
planner receives) or by node parameters (``node_overrides``). Outcomes asserted: goal reached or failed as
expected, no collision, and the stop timing against the watchdog timeout.
"""
import math

import numpy as np
import pytest
import yaml

from iapf_bringup.launch.inprocess import run_in_process
from iapf_common.planner_status import FaultCode, GoalFailure

pytestmark = [pytest.mark.ros, pytest.mark.integration]

SPEED = {"robot_speed_mps": 0.5}
PERIOD_S = 0.1
SCAN_TIMEOUT_S = 0.5


def write_scenario(tmp_path, goal_xy=(9.0, 2.0), obstacles=({"type": "circle", "center": [5.0, 2.8], "radius_m": 0.4},),
                   timeout_s=60.0):
    scenario = {
        "name": "fault_run", "description": "short run past one column (fault injection)", "dt_s": PERIOD_S,
        "timeout_s": timeout_s, "robot": {"start": [1.0, 2.0, 0.0]},
        "world": {"bounds": {"x_m": [-1.0, 12.0], "y_m": [-2.0, 8.0]}, "static_obstacles": list(obstacles),
                  "goal": {"position": list(goal_xy)}}}
    path = tmp_path / "fault_run.yaml"
    path.write_text(yaml.safe_dump(scenario))
    return str(path)


def stamp_s(message):
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


class Recorder:
    """``observe`` callback: per planner step (sim time) its speed command, status, fault codes, the true robot
    speed, the recoveries spent and the goal failure (None: not failed)."""

    def __init__(self):
        self.steps = []

    def __call__(self, nodes):
        planner, sim = nodes["iapf_planner"], nodes["sim_world"]
        result = planner.last_result
        if result is None:
            return
        t_s = planner.last_step_t_s
        entry = (t_s, result.cmd_v_mps, result.status, tuple(fault.code for fault in result.faults),
                 sim.robot.state.v_mps, result.recoveries, result.failure)
        if self.steps and t_s == self.steps[-1][0]:
            self.steps[-1] = entry  # a later step at the same sim time (a scan arrived): keep the newest
        elif not self.steps or t_s > self.steps[-1][0]:
            self.steps.append(entry)


def assert_reached_without_collision(run):
    summary = run.summary
    assert summary is not None, "no episode end within the wall timeout"
    assert summary["outcome"] == "goal_reached", summary
    assert summary["collision_steps"] == 0 and summary["min_clearance_m"] > 0.0, summary


def test_scan_dropout_stops_within_one_period_after_the_timeout_then_resumes_and_reaches(tmp_path):
    gap_s = (5.0, 8.0)
    delivered = []

    def drop_scans_in_gap(message):
        if gap_s[0] <= stamp_s(message) < gap_s[1]:
            return None
        delivered.append(stamp_s(message))
        return message

    recorder = Recorder()
    run = run_in_process(write_scenario(tmp_path), drive="joint_commands", planner_overrides=SPEED,
                         observe=recorder, tamper={"iapf_planner": {"/scan": drop_scans_in_gap}}, wall_timeout_s=300)
    assert_reached_without_collision(run)
    last_before_s = max(t for t in delivered if t < gap_s[0])
    first_after_s = min(t for t in delivered if t >= gap_s[1])
    in_gap = [s for s in recorder.steps if last_before_s < s[0] < first_after_s]
    moving = [s for s in in_gap if s[1] != 0.0]
    assert moving and max(s[0] for s in moving) - last_before_s <= SCAN_TIMEOUT_S + 1e-6
    # the first step that reports the stale scan (the robot may have slowed to 0 for a turn before it)
    first_zero_s = min(s[0] for s in in_gap if FaultCode.SCAN_STALE in s[3])
    delay_s = first_zero_s - last_before_s
    assert SCAN_TIMEOUT_S < delay_s <= SCAN_TIMEOUT_S + PERIOD_S + 1e-6, (delay_s, in_gap[:8])
    assert all(s[1] == 0.0 and FaultCode.SCAN_STALE in s[3] for s in in_gap if s[0] >= first_zero_s)
    stopped = [s for s in in_gap if abs(s[4]) < 1e-3]
    assert stopped, "the robot never came to rest during the dropout"
    print(f"scan dropout: last scan {last_before_s:.2f} s, zero twist after {delay_s:.2f} s, robot at rest "
          f"{stopped[0][0] - last_before_s:.2f} s after the last scan; reached at {run.summary['sim_time_s']} s")


def test_uwb_dropouts_and_nlos_bias_still_reach_without_collision(tmp_path):
    fixes = []
    uwb = {"dropout_probability": 0.15, "nlos_bias_min_m": 0.3, "nlos_bias_max_m": 0.8, "seed": 3}

    def count(message):
        fixes.append(stamp_s(message))
        return message

    run = run_in_process(write_scenario(tmp_path), drive="cmd_vel", planner_overrides=SPEED,
                         node_overrides={"uwb_sim": uwb}, tamper={"iapf_planner": {"/uwb/tag0/pose": count}},
                         wall_timeout_s=300)
    assert_reached_without_collision(run)
    rate_hz = len(fixes) / run.summary["sim_time_s"]
    assert rate_hz < 0.8 * 10.0, rate_hz  # the dropouts did cost fixes (10 Hz without them)
    print(f"uwb dropouts: {rate_hz:.1f} fixes/s, min clearance {run.summary['min_clearance_m']} m, "
          f"{run.summary['sim_time_s']} s")


def test_injected_uwb_outliers_still_reach_without_collision(tmp_path):
    rng = np.random.default_rng(7)
    outliers = []

    def corrupt(message):
        if rng.random() < 0.2:
            bearing = rng.uniform(-math.pi, math.pi)
            message.pose.pose.position.x += 1.0 * math.cos(bearing)
            message.pose.pose.position.y += 1.0 * math.sin(bearing)
            outliers.append(stamp_s(message))
        return message

    run = run_in_process(write_scenario(tmp_path), drive="cmd_vel", planner_overrides=SPEED,
                         tamper={"iapf_planner": {"/uwb/tag0/pose": corrupt}}, wall_timeout_s=300)
    assert_reached_without_collision(run)
    assert len(outliers) >= 10
    print(f"uwb outliers: {len(outliers)} fixes moved by 1 m, min clearance {run.summary['min_clearance_m']} m")


SCAN_FAULTS = {
    # kind: (edit of the ranges, why the planner rejects the scan; None: a valid scan)
    "nan": (lambda ranges: [math.nan] * len(ranges), "360 of 360 beams are NaN"),
    "empty": (lambda ranges: [], "ranges must be a non-empty 1-D array"),
    "wrong_size": (lambda ranges: list(ranges[:100]), "angle fields disagree with 100 ranges"),
    "inf": (lambda ranges: [math.inf] * len(ranges), None),
}


@pytest.mark.parametrize("kind", list(SCAN_FAULTS))
def test_bad_scans_stop_the_robot_at_once_or_read_as_open_space_without_a_crash_then_it_reaches(tmp_path, kind):
    """Every scan stamped in [5 s, 7 s) edited. NaN-filled, empty and wrong-size (100 ranges under the angle
    fields of 360) scans are rejected: zero twist from the first one, the reason in the faults, each counted.
    An all +inf scan is valid (REP-117: no return within range_max): the planner drives on it as open space,
    blind for those 2 s; here that stays clear of the column, which the next real scan shows again."""
    window_s = (5.0, 7.0)
    edit_ranges, reason = SCAN_FAULTS[kind]
    edited = []

    def edit(message):
        if window_s[0] <= stamp_s(message) < window_s[1]:
            message.ranges = edit_ranges(message.ranges)
            edited.append(stamp_s(message))
        return message

    recorder = Recorder()
    run = run_in_process(write_scenario(tmp_path), drive="joint_commands", planner_overrides=SPEED,
                         observe=recorder, tamper={"iapf_planner": {"/scan": edit}}, wall_timeout_s=300)
    assert_reached_without_collision(run)
    assert len(edited) >= 10  # about 6 Hz over 2 s
    during = [s for s in recorder.steps if min(edited) <= s[0] <= max(edited)]
    rejections = run.nodes["iapf_planner"].pipeline.rejections.get("scan", 0)
    if reason is None:
        assert rejections == 0 and all(not s[3] for s in during)
        assert any(s[1] > 0.0 for s in during), "the all +inf (no return) scans did not let the planner drive"
    else:
        assert during and all(s[1] == 0.0 for s in during), "moved while the latest scan was bad"
        assert any(FaultCode.SCAN_REJECTED in s[3] for s in during), during[0][3]
        assert rejections == len(edited)
    print(f"{kind} scans: {len(edited)} edited, {rejections} rejected, min clearance "
          f"{run.summary['min_clearance_m']} m, reached at {run.summary['sim_time_s']} s")


def test_a_goal_inside_an_obstacle_fails_and_the_robot_stops_without_collision(tmp_path):
    block = {"type": "circle", "center": [7.0, 2.0], "radius_m": 0.4}
    recorder = Recorder()
    run = run_in_process(write_scenario(tmp_path, goal_xy=(7.0, 2.0), obstacles=(block,), timeout_s=25.0),
                         drive="cmd_vel", planner_overrides=SPEED, observe=recorder, wall_timeout_s=300)
    summary = run.summary  # the planner's failure ends the episode (planner_failure_end_s 1 s), not the timeout
    assert summary is not None and summary["outcome"] == "goal_failed", summary
    assert summary["planner_failure"] == GoalFailure.GOAL_BLOCKED, summary
    assert summary["collision_steps"] == 0 and summary["min_clearance_m"] > 0.0, summary
    failed = [s for s in recorder.steps if s[6] == GoalFailure.GOAL_BLOCKED]
    assert failed and recorder.steps[-1][6] == GoalFailure.GOAL_BLOCKED
    assert all(s[1] == 0.0 for s in failed)
    final_x = summary["final_pose"][0]
    assert final_x < 7.0 - 0.4 - 0.5, summary  # the body stayed outside the block
    print(f"goal in obstacle: failed at {failed[0][0]:.2f} s, stopped at x = {final_x} m, "
          f"min clearance {summary['min_clearance_m']} m")


def test_a_walled_off_goal_goes_stuck_then_bounded_recoveries_then_fails_with_zero_twist(tmp_path):
    """A dead-end corridor 2.4 m wide, closed behind the start, whose end wall at x = 8 walls off the goal
    (9, 2) in a box of its own: unreachable, yet 1 m from any surface (not inside an obstacle). With a 4 s
    movement allowance and 2 recoveries: "stuck" once the robot has not moved 0.5 m for 4 s, a back-off
    (-backoff_speed_mps) per recovery, the count never above 2, then "failed: no progress" and a zero twist
    on /cmd_vel until sim_world ends the episode as goal_failed (planner_failure_end_s, 12 s here), at rest,
    without a collision."""
    corridor = {"type": "wall", "points": [[0.0, 0.8], [8.0, 0.8], [8.0, 3.2], [0.0, 3.2], [0.0, 0.8]]}
    goal_box = {"type": "wall", "points": [[8.0, 0.8], [10.0, 0.8], [10.0, 3.2], [8.0, 3.2]]}
    progress = {"movement_time_allowance_s": 4.0, "max_recoveries": 2}
    recorder = Recorder()
    commands = []  # every twist sim_world received on /cmd_vel, in order

    def record_command(message):
        commands.append((message.linear.x, message.angular.z))
        return message

    run = run_in_process(write_scenario(tmp_path, obstacles=(corridor, goal_box), timeout_s=60.0), drive="cmd_vel",
                         planner_overrides={**SPEED, **progress}, observe=recorder,
                         sim_overrides={"planner_failure_end_s": 12.0},
                         tamper={"sim_world": {"/cmd_vel": record_command}}, wall_timeout_s=300)
    summary = run.summary
    assert summary is not None and summary["outcome"] == "goal_failed", summary
    assert summary["planner_failure"] == GoalFailure.NO_PROGRESS, summary
    assert summary["collision_steps"] == 0 and summary["min_clearance_m"] > 0.0, summary
    assert summary["final_pose"][0] < 8.0 - 0.5, summary
    assert {s[6] for s in recorder.steps} == {None, GoalFailure.NO_PROGRESS}
    failed = [s for s in recorder.steps if s[6] == GoalFailure.NO_PROGRESS]
    assert failed and recorder.steps[-1] == failed[-1] and recorder.steps.index(failed[0]) + len(failed) == len(
        recorder.steps), "the failure did not hold to the end"
    assert failed[0][5] == 2  # after the 2 recoveries
    before = recorder.steps[:recorder.steps.index(failed[0])]
    first_stuck_s = min(s[0] for s in before if s[2] == "stuck")
    assert first_stuck_s > 4.0
    assert [s[5] for s in before] == sorted(s[5] for s in before) and max(s[5] for s in recorder.steps) == 2
    # each recovery starts at a stuck step and the ones with a clear rear back off at backoff_speed_mps
    assert all(s[2] == "stuck" for previous, s in zip(before, before[1:]) if s[5] > previous[5])
    assert any(s[2] == "stuck" and s[1] == pytest.approx(-0.1) for s in before)
    # every planner step publishes its twist: the last ones sim_world received (all but the failure's first
    # second, a margin for twists still in flight at the end) are the failed steps' zero twists
    after = commands[-(len(failed) - 10):]
    assert len(failed) > 100 and all(c == (0.0, 0.0) for c in after)
    assert all(abs(s[4]) < 1e-3 for s in failed if s[0] > failed[0][0] + 1.0)
    print(f"walled-off goal: first stuck at {first_stuck_s:.1f} s, failed at {failed[0][0]:.1f} s, "
          f"{len(after)} zero twists after, final pose {summary['final_pose']}, "
          f"min clearance {summary['min_clearance_m']} m")


def test_a_goal_walled_in_in_open_space_fails_as_unreachable_though_the_robot_keeps_moving(tmp_path):
    """A closed box around the goal (9, 2), 1 m from it, with open space all round: the potential field drives
    the robot around the box, so it keeps moving and the movement check never fires; the approach check fails
    the goal as unreachable once the robot has come no closer for approach_time_allowance_s (20 s here), and
    the robot then stands, without a collision, until the failure ends the episode (goal_failed)."""
    box = {"type": "wall", "points": [[8.0, 1.0], [10.0, 1.0], [10.0, 3.0], [8.0, 3.0], [8.0, 1.0]]}
    approach = {"approach_time_allowance_s": 20.0}
    recorder = Recorder()
    run = run_in_process(write_scenario(tmp_path, obstacles=(box,), timeout_s=90.0), drive="cmd_vel",
                         planner_overrides={**SPEED, **approach}, sim_overrides={"planner_failure_end_s": 3.0},
                         observe=recorder, wall_timeout_s=300)
    summary = run.summary
    assert summary is not None and summary["outcome"] == "goal_failed", summary
    assert summary["collision_steps"] == 0 and summary["min_clearance_m"] > 0.0, summary
    assert summary["planner_failure"] == GoalFailure.GOAL_UNREACHABLE, summary
    failed = [s for s in recorder.steps if s[6] == GoalFailure.GOAL_UNREACHABLE]
    assert failed and recorder.steps[-1] == failed[-1], [s[2] for s in recorder.steps[-3:]]
    assert all(s[1] == 0.0 for s in failed)
    assert all(abs(s[4]) < 1e-3 for s in failed if s[0] > failed[0][0] + 1.0)  # at rest after the failure
    before = recorder.steps[:recorder.steps.index(failed[0])]
    assert not any(s[6] for s in before)
    window = [abs(s[4]) for s in before if s[0] > failed[0][0] - 20.0]  # true speeds over the allowance
    assert np.mean(window) > 0.1, np.mean(window)  # > 2 m driven in it: moving, so only the approach check fails
    print(f"walled-in goal: failed at {failed[0][0]:.1f} s after {summary['path_length_m']} m, "
          f"recoveries {failed[0][5]}, min clearance {summary['min_clearance_m']} m")
