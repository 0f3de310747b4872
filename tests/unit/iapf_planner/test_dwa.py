"""DWA core: dynamic window bounds, admissibility (stop before collision), goal heading, parameters."""
import math

import numpy as np
import pytest

from iapf_common.parameters import ParameterError
from iapf_planner.baselines.dwa import (DwaLimits, DwaParams, DwaPlanner, admissible, braking_pose, dynamic_window,
                              free_arc_m, heading_term, rollout)
from iapf_planner.params import default_params
from iapf_planner.potential.planner import PlannerInput

LIMITS = DwaLimits(max_speed_mps=0.5, max_turn_rate_radps=1.5, max_accel_mps2=1.0, max_angular_accel_radps2=6.0,
                   control_period_s=0.1, robot_radius_m=0.5, goal_tolerance_m=0.2)


def planner(**values):
    return DwaPlanner(DwaParams.from_values(values), LIMITS)


def test_dynamic_window_is_reachable_set_within_speed_limits():
    assert dynamic_window(0.0, 0.0, LIMITS) == pytest.approx((0.0, 0.1, -0.6, 0.6))
    assert dynamic_window(0.45, 1.2, LIMITS) == pytest.approx((0.35, 0.5, 0.6, 1.5))
    v_low, v_high, w_low, w_high = dynamic_window(0.3, -1.5, LIMITS)
    assert (v_low, v_high) == pytest.approx((0.2, 0.4))
    assert (w_low, w_high) == pytest.approx((-1.5, -0.9))


def test_commands_stay_inside_the_window_step_after_step():
    dwa = planner()
    previous = (0.0, 0.0)
    for k in range(30):
        out = dwa.plan([0.0, 0.0], 0.0, [10.0, 5.0], np.zeros((0, 2)))
        assert abs(out.cmd_v_mps - previous[0]) <= 0.1 + 1e-9
        assert abs(out.cmd_omega_radps - previous[1]) <= 0.6 + 1e-9
        assert 0.0 <= out.cmd_v_mps <= 0.5 and abs(out.cmd_omega_radps) <= 1.5
        previous = (out.cmd_v_mps, out.cmd_omega_radps)
    assert previous[0] == pytest.approx(0.5)


def test_rollout_follows_the_circular_arc():
    poses = rollout(np.array([0.0, 0.0, 0.0]), np.array([0.5]), np.array([0.5]), 0.01, 100)
    # exact arc after 1 s: radius 1 m, turned 0.5 rad
    assert poses[0, -1] == pytest.approx([math.sin(0.5), 1.0 - math.cos(0.5), 0.5], abs=1e-4)


def test_admissible_only_when_robot_can_stop_within_free_arc():
    v = np.array([0.5, 0.5, 0.2, 0.0])
    hit = np.zeros((4, 30), dtype=bool)
    hit[0, 1] = True   # collision after 0.1 s at 0.5 m/s: free arc 0.05 m, needs 0.125 m to stop
    hit[1, 3] = True   # free arc 0.15 m >= 0.125 m
    hit[2, 0] = True   # first point already in collision: free arc 0
    free = free_arc_m(v, hit, 0.1)
    assert free[:3] == pytest.approx([0.05, 0.15, 0.0])
    assert np.isinf(free[3])
    assert admissible(v, free, 1.0).tolist() == [False, True, False, True]


def test_heading_term_is_one_facing_the_goal_and_zero_facing_away():
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi], [0.0, 0.0, math.pi / 2]])
    assert heading_term(poses, np.array([5.0, 0.0])) == pytest.approx([1.0, 0.0, 0.5])


def test_braking_pose_adds_stopping_distance_and_turn():
    pose = braking_pose(np.zeros(3), np.array([0.4]), np.array([0.0]), LIMITS)[0]
    assert pose == pytest.approx([0.04 + 0.08, 0.0, 0.0])


def test_turns_toward_a_goal_on_the_left():
    dwa = planner()
    out = dwa.plan([0.0, 0.0], 0.0, [0.0, 5.0], np.zeros((0, 2)))
    assert out.cmd_omega_radps == pytest.approx(0.6)
    assert planner().plan([0.0, 0.0], 0.0, [0.0, -5.0], np.zeros((0, 2))).cmd_omega_radps == pytest.approx(-0.6)
    # from a left turn, the window only reaches down to 0: turning right toward the goal starts by straightening
    assert dwa.plan([0.0, 0.0], 0.0, [0.0, -5.0], np.zeros((0, 2))).cmd_omega_radps == pytest.approx(0.0)


def test_stops_before_a_wall_across_the_way():
    wall = np.column_stack([np.full(81, 1.0), np.linspace(-4.0, 4.0, 81)])
    dwa = planner()
    x, yaw, v = 0.0, 0.0, 0.0
    for _ in range(100):
        out = dwa.plan([x, 0.0], yaw, [5.0, 0.0], wall)
        v, omega = out.cmd_v_mps, out.cmd_omega_radps
        yaw += omega * 0.1
        x += v * math.cos(yaw) * 0.1
        assert 1.0 - x - 0.5 >= 0.0, "body touched the wall"
    assert out.mode in ("goal", "braking")


def test_reached_goal_brakes_to_zero():
    dwa = planner()
    dwa.v_mps, dwa.omega_radps = 0.3, 0.0
    out = dwa.plan([1.0, 1.0], 0.0, [1.1, 1.0], np.zeros((0, 2)))
    assert out.mode == "reached" and out.cmd_v_mps == pytest.approx(0.2) and out.cmd_omega_radps == 0.0


def test_step_takes_planner_input_and_drops_non_finite_points():
    dwa = DwaPlanner(DwaParams.from_values({}), DwaLimits.from_planner_params(default_params(profile="paper")))
    points = np.array([[np.nan, 0.0], [3.0, 3.0]])
    out = dwa.step(PlannerInput(0.0, np.zeros(2), 0.0, np.zeros(2), np.zeros(2), np.array([5.0, 0.0]),
                                np.zeros(2), np.zeros(2), points))
    assert out.mode == "goal" and out.cmd_v_mps == pytest.approx(0.1) and out.admissible_count == 7 * 21


@pytest.mark.parametrize("bad", [dict(robot_xy=[np.nan, 0.0]), dict(goal_xy=[1.0]), dict(yaw=np.inf),
                                 dict(points=np.zeros((3, 3)))])
def test_bad_input_raises_clear_errors(bad):
    args = {"robot_xy": [0.0, 0.0], "yaw": 0.0, "goal_xy": [1.0, 1.0], "points": np.zeros((0, 2)), **bad}
    with pytest.raises(ValueError):
        planner().plan(args["robot_xy"], args["yaw"], args["goal_xy"], args["points"])


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="horizon_s"):
        DwaParams.from_values({"horizon_s": -1.0})
    with pytest.raises(ParameterError, match="must not all be 0"):
        DwaParams.from_values({"heading_weight": 0.0, "clearance_weight": 0.0, "velocity_weight": 0.0})
    with pytest.raises(ParameterError, match="rollout_step_s"):
        DwaParams.from_values({"horizon_s": 0.2, "rollout_step_s": 0.5})
