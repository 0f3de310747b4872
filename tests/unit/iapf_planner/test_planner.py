"""Planner: input handling, algorithm wiring, and the paper's qualitative outcomes on a kinematic harness.

Harness: a holonomic point robot (the paper's MATLAB model) moving V_rob * dt along the planner's resultant
force every dt = 0.1 s among ideal point obstacles. Outcomes of Section 5: three-point collinear (Figs 13-14),
U-shaped trap (Figs 15-16), obstacles near the goal (Figs 11-12).
"""
import math

import numpy as np
import pytest

from iapf_planner.params import default_params
from iapf_planner.potential.planner import Planner, PlannerInput

DT_S = 0.1


def planner_input(robot_xy, goal_xy, points, yaw=0.0, robot_velocity=(0.0, 0.0), goal_velocity=(0.0, 0.0),
                  obstacle_velocity=None, t_s=0.0):
    return PlannerInput(t_s, np.asarray(robot_xy, float), yaw, np.asarray(robot_velocity, float), np.zeros(2),
                        np.asarray(goal_xy, float), np.asarray(goal_velocity, float), np.zeros(2),
                        np.asarray(points, float), obstacle_velocity, None)


def run_point_robot(algorithm, start, goal, obstacles, t_max_s=200.0):
    """Returns (reached, final position, smallest obstacle distance, modes seen)."""
    params = default_params(profile="paper", algorithm=algorithm)
    planner = Planner(params)
    x, goal, obstacles = np.array(start, float), np.array(goal, float), np.asarray(obstacles, float)
    yaw = math.atan2(goal[1] - x[1], goal[0] - x[0])
    clearance, modes = math.inf, set()
    for k in range(int(t_max_s / DT_S)):
        out = planner.step(planner_input(x, goal, obstacles, yaw=yaw, t_s=k * DT_S))
        modes.add(out.mode)
        if out.mode == "reached":
            return True, x, clearance, modes
        force = out.force_total_xy
        x = x + params.robot_speed_mps * DT_S * force / np.hypot(*force)
        yaw = math.atan2(force[1], force[0])
        clearance = min(clearance, float(np.min(np.hypot(*(obstacles - x).T))))
    return False, x, clearance, modes


def u_trap(spacing=0.5):
    """Opening toward the start at x = 4, bottom at x = 7, arms at y = +-2.5, point obstacles ~0.5 m apart."""
    arms = [(x, s * 2.5) for x in np.arange(4.0, 7.0 + 1e-9, spacing) for s in (1, -1)]
    bottom = [(7.0, y) for y in np.arange(-2.0, 2.0 + 1e-9, spacing)]
    return np.array(arms + bottom)


ROBOT_RADIUS_M = 0.5


def test_three_point_collinear_apf_stalls_iapf_reaches():
    start, obstacle, goal = (0.0, 0.0), [(5.0, 0.0)], (10.0, 0.0)
    reached, final, _, modes = run_point_robot("apf", start, goal, obstacle)
    assert not reached and final[0] < 5.0 and abs(final[1]) < 1e-9 and modes == {"goal"}
    reached, final, clearance, modes = run_point_robot("iapf", start, goal, obstacle)
    assert reached and "virtual_single" in modes and clearance > ROBOT_RADIUS_M


def test_u_trap_apf_trapped_iapf_escapes():
    reached, final, _, _ = run_point_robot("apf", (0.0, 0.0), (10.0, 0.0), u_trap())
    assert not reached and 4.0 < final[0] < 7.0 and abs(final[1]) < 2.5
    reached, _, clearance, modes = run_point_robot("iapf", (0.0, 0.0), (10.0, 0.0), u_trap())
    assert reached and "virtual_trap" in modes and clearance > ROBOT_RADIUS_M


def test_obstacles_near_goal_apf_misses_iapf_reaches():
    obstacles, goal = [(8.8, 0.6), (8.6, -0.9)], (8.0, 0.0)
    reached, final, _, _ = run_point_robot("apf", (0.0, 0.0), goal, obstacles)
    assert not reached and np.hypot(*(final - goal)) > 0.4
    reached, _, clearance, _ = run_point_robot("iapf", (0.0, 0.0), goal, obstacles)
    assert reached and clearance > ROBOT_RADIUS_M


def test_dynamic_5_4_in_the_point_model_iapf_is_about_as_long_as_apf_not_31_percent_shorter():
    """Section 5.4 (config/scenarios/dynamic_5_4.yaml) in the paper's own point model, obstacle centres as
    points: both reach the moving goal with about the same path (measured 16.28 m APF, 16.02 m IAPF), not
    the paper's -31.25 %; the README states the deviation (the closed loop with sensors: +6 %)."""
    lengths = {}
    for algorithm in ("apf", "iapf"):
        params = default_params(profile="paper", algorithm=algorithm)
        planner, x, yaw, velocity, length_m = Planner(params), np.array([1.0, 1.0]), math.pi / 4, np.zeros(2), 0.0
        for k in range(4000):
            t_s = k * DT_S
            obstacles = np.array([[6.0, 5.0 - 0.1 * t_s], [11.0, -1.5 + 0.1 * t_s]])
            out = planner.step(planner_input(x, (15.0, 12.0 - 0.1 * t_s), obstacles, yaw, velocity, (0.0, -0.1),
                                             np.array([[0.0, -0.1], [0.0, 0.1]]), t_s))
            if out.mode == "reached":
                break
            step = params.robot_speed_mps * DT_S * out.force_total_xy / np.hypot(*out.force_total_xy)
            x, velocity, yaw = x + step, step / DT_S, math.atan2(step[1], step[0])
            length_m += float(np.hypot(*step))
        assert out.mode == "reached"
        lengths[algorithm] = length_m
    assert abs(lengths["iapf"] / lengths["apf"] - 1.0) < 0.05


def test_apf_never_uses_a_virtual_target_or_motion_terms():
    planner = Planner(default_params(profile="paper", algorithm="apf"))
    out = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), [(1.0, 0.5)], goal_velocity=(0.5, 0.0),
                                     obstacle_velocity=np.array([[-1.0, 0.0]])))
    np.testing.assert_allclose(out.force_att_xy, [200.0 * 5.0, 0.0])
    rho = math.hypot(1.0, 0.5)
    expected = 1000.0 * (1 / rho - 1 / 2.0) / rho**2 * np.array([-1.0, -0.5]) / rho
    np.testing.assert_allclose(out.force_rep_xy, expected)


def test_iapf_adds_goal_and_obstacle_motion_terms():
    planner = Planner(default_params(profile="paper"))
    still = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), [(1.0, 0.0)]))
    planner.reset()
    moving = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), [(1.0, 0.0)], goal_velocity=(0.0, 0.1),
                                        obstacle_velocity=np.array([[-0.3, 0.0]])))
    np.testing.assert_allclose(moving.force_att_xy - still.force_att_xy, [0.0, 200.0 * 0.1])
    np.testing.assert_allclose(moving.force_rep_xy - still.force_rep_xy, [-0.5 * 1000.0 * 0.3, 0.0])


def test_reaching_the_goal_stops_the_robot():
    planner = Planner(default_params(profile="paper"))
    out = planner.step(planner_input((4.95, 0.03), (5.0, 0.0), np.zeros((0, 2))))
    assert out.mode == "reached" and out.cmd_v_mps == 0.0 and out.cmd_omega_radps == 0.0


def test_free_space_drives_toward_the_goal():
    planner = Planner(default_params(profile="paper"))
    for k in range(5):
        out = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), np.zeros((0, 2)), t_s=0.1 * k))
    assert out.mode == "goal" and out.cmd_v_mps == pytest.approx(0.2) and out.cmd_omega_radps == 0.0
    assert not out.local_minimum


def test_steps_between_control_periods_limit_acceleration_by_elapsed_time():
    planner = Planner(default_params(profile="paper", max_linear_accel_mps2=1.0))
    planner.step(planner_input((0.0, 0.0), (5.0, 0.0), np.zeros((0, 2)), t_s=0.0))
    out = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), np.zeros((0, 2)), t_s=0.05))
    assert out.cmd_v_mps == pytest.approx(0.1 + 0.05)
    same_instant = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), np.zeros((0, 2)), t_s=0.05))
    assert same_instant.cmd_v_mps == pytest.approx(0.15)


def test_non_finite_points_are_ignored():
    planner = Planner(default_params(profile="paper"))
    clean = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), [(1.0, 0.5)]))
    planner.reset()
    dirty = planner.step(planner_input((0.0, 0.0), (5.0, 0.0), [(1.0, 0.5), (np.nan, 1.0), (np.inf, 0.0)]))
    np.testing.assert_allclose(dirty.force_total_xy, clean.force_total_xy)


@pytest.mark.parametrize("change, message", [
    (dict(robot_xy=(np.nan, 0.0)), "robot_xy"),
    (dict(goal_xy=(1.0, 2.0, 3.0)), "goal_xy"),
    (dict(robot_yaw_rad=math.inf), "robot_yaw_rad"),
    (dict(obstacle_points_xy=np.zeros((3, 3))), r"shape \(N, 2\)"),
    (dict(obstacle_velocity_xy=np.zeros((2, 2))), "obstacle_velocity_xy"),
    (dict(goal_velocity_xy=(np.nan, 0.0)), "goal_velocity_xy"),
])
def test_bad_inputs_raise_clear_errors(change, message):
    values = dict(t_s=0.0, robot_xy=np.zeros(2), robot_yaw_rad=0.0, robot_velocity_xy=np.zeros(2),
                  robot_accel_xy=np.zeros(2), goal_xy=np.array([5.0, 0.0]), goal_velocity_xy=np.zeros(2),
                  goal_accel_xy=np.zeros(2), obstacle_points_xy=np.array([[1.0, 0.0]]))
    values.update(change)
    with pytest.raises(ValueError, match=message):
        Planner(default_params(profile="paper")).step(PlannerInput(**values))


def dense_u_trap(count=1440):
    """The U trap's walls as ``count`` lidar-like points."""
    t = np.linspace(0.0, 1.0, count)
    length = np.array([3.0, 5.0, 3.0])
    edges = np.cumsum(np.r_[0.0, length]) / length.sum()
    corners = np.array([[4.0, 2.5], [7.0, 2.5], [7.0, -2.5], [4.0, -2.5]])
    side = np.minimum(np.searchsorted(edges, t, side="right") - 1, 2)
    fraction = ((t - edges[side]) / (edges[side + 1] - edges[side]))[:, None]
    return corners[side] + fraction * (corners[side + 1] - corners[side])


def test_walking_into_a_dense_1440_point_u_trap_ends_in_the_virtual_target_mode_for_iapf_only():
    """A lidar-dense U (1440 points, a moving part): IAPF switches to its virtual target (Step 3) with the
    trap's grouped obstacles, APF keeps pulling at the goal. (Step cost: benchmarks/bench_planner.py.)"""
    points = dense_u_trap()
    velocity = np.zeros_like(points)
    velocity[:60] = (0.3, 0.0)
    for algorithm in ("apf", "iapf"):
        planner, x = Planner(default_params(profile="paper", algorithm=algorithm)), np.zeros(2)
        for k in range(3000):
            out = planner.step(planner_input(x, (10.0, 0.0), points, obstacle_velocity=velocity, t_s=k * DT_S))
            if out.mode == "virtual_trap" or (algorithm == "apf" and k == 1500):
                break
            x = x + 0.02 * out.force_total_xy / np.hypot(*out.force_total_xy)
        assert out.mode == ("virtual_trap" if algorithm == "iapf" else "goal") and len(out.obstacles_xy) >= 8
