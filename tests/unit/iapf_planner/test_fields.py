"""APF (Eqs 1-8) and IAPF (Eqs 9-12, 19-26) fields: F = -grad U, continuity at d0 and rho0, directions."""
import numpy as np
import pytest

from iapf_planner.potential import fields

K_AX, K_RX, RHO0, D0, N = 200.0, 1000.0, 2.0, 2.0, 2.0
GOAL = np.array([3.0, -1.0])
OBSTACLES = np.array([[0.5, 0.4], [-0.6, 0.9], [1.2, -0.8]])


def numeric_force(potential, x, step=1e-6):
    """-grad U by central differences."""
    grad = np.zeros(2)
    for axis in range(2):
        offset = np.zeros(2)
        offset[axis] = step
        grad[axis] = (potential(x + offset) - potential(x - offset)) / (2 * step)
    return -grad


def random_points(count, seed):
    """Points away from the kinks (rho = rho0, rho_g = d0) and singularities, where the gradient exists."""
    rng = np.random.default_rng(seed)
    points = []
    while len(points) < count:
        x = rng.uniform(-2.5, 4.5, size=2)
        rho = np.hypot(*(OBSTACLES - x).T)
        rho_g = np.hypot(*(x - GOAL))
        if np.all(np.abs(rho - RHO0) > 1e-3) and rho.min() > 0.3 and abs(rho_g - D0) > 1e-3 and rho_g > 0.1:
            points.append(x)
    return points


@pytest.mark.parametrize("x", random_points(25, seed=1))
def test_apf_forces_are_negative_gradients(x):
    att = fields.apf_attractive_force(x, GOAL, K_AX)
    np.testing.assert_allclose(att, numeric_force(lambda p: fields.apf_attractive_potential(p, GOAL, K_AX), x),
                               rtol=1e-6, atol=1e-5)
    rep = fields.apf_repulsive_forces(x, OBSTACLES, K_RX, RHO0).sum(axis=0)
    numeric = numeric_force(lambda p: fields.apf_repulsive_potential(p, OBSTACLES, K_RX, RHO0), x)
    np.testing.assert_allclose(rep, numeric, rtol=1e-5, atol=1e-4)


@pytest.mark.parametrize("x", random_points(25, seed=2))
def test_iapf_forces_are_negative_gradients(x):
    att = fields.iapf_attractive_force(x, GOAL, K_AX, D0)
    numeric = numeric_force(lambda p: fields.iapf_attractive_potential(p, GOAL, K_AX, D0), x)
    np.testing.assert_allclose(att, numeric, rtol=1e-6, atol=1e-5)
    f3, f4 = fields.iapf_repulsive_forces(x, OBSTACLES, GOAL, K_RX, RHO0, N)
    numeric = numeric_force(lambda p: fields.iapf_repulsive_potential(p, OBSTACLES, GOAL, K_RX, RHO0, N), x)
    np.testing.assert_allclose((f3 + f4).sum(axis=0), numeric, rtol=1e-5, atol=1e-4)


@pytest.mark.parametrize("n", [0.5, 1.0, 3.0])
def test_iapf_repulsion_gradient_for_other_exponents(n):
    x = np.array([0.1, -0.2])
    f3, f4 = fields.iapf_repulsive_forces(x, OBSTACLES, GOAL, K_RX, RHO0, n)
    numeric = numeric_force(lambda p: fields.iapf_repulsive_potential(p, OBSTACLES, GOAL, K_RX, RHO0, n), x)
    np.testing.assert_allclose((f3 + f4).sum(axis=0), numeric, rtol=1e-5)


def test_apf_attraction_is_the_direction_restored_eq_2():
    np.testing.assert_allclose(fields.apf_attractive_force(np.array([1.0, 1.0]), GOAL, K_AX), [400.0, -400.0])


def test_iapf_attraction_is_continuous_at_d0_and_constant_beyond():
    direction = np.array([0.6, 0.8])
    inside = fields.iapf_attractive_force(GOAL + (D0 - 1e-9) * direction, GOAL, K_AX, D0)
    outside = fields.iapf_attractive_force(GOAL + (D0 + 1e-9) * direction, GOAL, K_AX, D0)
    np.testing.assert_allclose(inside, outside, atol=1e-5)
    np.testing.assert_allclose(inside, -K_AX * D0 * direction, atol=1e-5)
    far = fields.iapf_attractive_force(GOAL + 10.0 * direction, GOAL, K_AX, D0)
    np.testing.assert_allclose(far, -K_AX * D0 * direction)
    u_in = fields.iapf_attractive_potential(GOAL + (D0 - 1e-9) * direction, GOAL, K_AX, D0)
    u_out = fields.iapf_attractive_potential(GOAL + (D0 + 1e-9) * direction, GOAL, K_AX, D0)
    assert u_in == pytest.approx(u_out, abs=1e-5) and u_in == pytest.approx(0.5 * K_AX * D0**2, rel=1e-6)


@pytest.mark.parametrize("kind", ["apf", "iapf"])
def test_repulsion_vanishes_continuously_at_rho0(kind):
    obstacle = np.array([[0.0, 0.0]])
    for rho in (RHO0 - 1e-7, RHO0 + 1e-7):
        x = np.array([rho, 0.0])
        if kind == "apf":
            force = fields.apf_repulsive_forces(x, obstacle, K_RX, RHO0)
            potential = fields.apf_repulsive_potential(x, obstacle, K_RX, RHO0)
        else:
            force = sum(fields.iapf_repulsive_forces(x, obstacle, GOAL, K_RX, RHO0, N))
            potential = fields.iapf_repulsive_potential(x, obstacle, GOAL, K_RX, RHO0, N)
        assert np.linalg.norm(force) < 1e-3 and potential < 1e-9


def test_iapf_repulsion_components_point_away_from_obstacle_and_toward_goal():
    x, obstacle, goal = np.array([1.0, 0.0]), np.array([[0.0, 0.0]]), np.array([1.0, 3.0])
    f3, f4 = fields.iapf_repulsive_forces(x, obstacle, goal, K_RX, RHO0, N)
    # rho = 1, rho_g = 3: F_rep3 = k (1 - 1/2) * 9 along +x, F_rep4 = n/2 k (1/2)^2 * 3 along +y
    np.testing.assert_allclose(f3[0], [K_RX * 0.5 * 9.0, 0.0])
    np.testing.assert_allclose(f4[0], [0.0, 0.5 * N * K_RX * 0.25 * 3.0])


def test_iapf_repulsion_vanishes_at_the_goal():
    goal = np.array([0.0, 1.5])
    f3, f4 = fields.iapf_repulsive_forces(goal, np.array([[0.0, 0.5]]), goal, K_RX, RHO0, N)
    assert np.all(f3 == 0.0) and np.all(f4 == 0.0)


def test_robot_on_an_obstacle_gets_a_finite_force():
    force = fields.apf_repulsive_forces(np.zeros(2), np.zeros((1, 2)), K_RX, RHO0)
    potential = fields.apf_repulsive_potential(np.zeros(2), np.zeros((1, 2)), K_RX, RHO0)
    assert np.all(np.isfinite(force)) and np.isfinite(potential)


def test_goal_motion_force_matches_velocity_and_acceleration_as_vectors():
    force = fields.goal_motion_force(np.array([0.2, 0.0]), np.zeros(2), np.array([0.0, 0.1]),
                                     np.array([0.05, 0.0]), 200.0, 200.0)
    np.testing.assert_allclose(force, [200.0 * -0.2 + 200.0 * 0.05, 200.0 * 0.1])


def moving_force(obstacle_xy, obstacle_velocity, robot_velocity=(0.0, 0.0), s_m=1.0):
    return fields.moving_obstacle_forces(np.zeros(2), np.array(robot_velocity), np.zeros(2),
                                         np.array([obstacle_xy]), np.array([obstacle_velocity]), np.zeros((1, 2)),
                                         1000.0, 1000.0, RHO0, s_m, 0.05)[0]


def test_approaching_obstacle_pushes_the_robot_away():
    force = moving_force((1.0, 0.0), (-0.3, 0.0))
    np.testing.assert_allclose(force, [-0.5 * 1000.0 * 0.3, 0.0])


def test_receding_static_or_distant_obstacles_give_no_motion_force():
    assert np.all(moving_force((1.0, 0.0), (0.3, 0.0)) == 0.0)
    assert np.all(moving_force((1.0, 0.0), (0.0, 0.0), robot_velocity=(0.2, 0.0)) == 0.0)
    assert np.all(moving_force((RHO0 + 0.1, 0.0), (-0.3, 0.0)) == 0.0)


def test_motion_force_fades_continuously_to_rho0():
    near_edge = moving_force((RHO0 - 1e-6, 0.0), (-0.3, 0.0))
    halfway = moving_force((1.5, 0.0), (-0.3, 0.0))
    assert np.linalg.norm(near_edge) < 1e-3
    np.testing.assert_allclose(halfway, [-0.5 * 1000.0 * 0.3 * 0.5, 0.0])


@pytest.mark.parametrize("x", random_points(25, seed=7))
def test_saturated_distance_factor_forces_are_negative_gradients(x):
    f3, f4 = fields.iapf_repulsive_forces(x, OBSTACLES, GOAL, K_RX, RHO0, N, saturation_m=D0)
    numeric = numeric_force(lambda p: fields.iapf_repulsive_potential(p, OBSTACLES, GOAL, K_RX, RHO0, N, D0), x)
    np.testing.assert_allclose((f3 + f4).sum(axis=0), numeric, rtol=1e-5, atol=1e-4)


def test_saturated_distance_factor_is_classic_beyond_d0_and_vanishes_at_the_goal():
    far = GOAL + np.array([-2.5, 0.3])
    f3, f4 = fields.iapf_repulsive_forces(far, OBSTACLES, GOAL, K_RX, RHO0, N, saturation_m=D0)
    np.testing.assert_allclose(f3, fields.apf_repulsive_forces(far, OBSTACLES, K_RX, RHO0), rtol=1e-12)
    assert np.all(f4 == 0.0)
    near = GOAL + np.array([-0.5, 0.0])
    obstacle = near + np.array([0.0, 0.7])
    f3, _ = fields.iapf_repulsive_forces(near, obstacle[None, :], GOAL, K_RX, RHO0, N, saturation_m=D0)
    classic = fields.apf_repulsive_forces(near, obstacle[None, :], K_RX, RHO0)
    np.testing.assert_allclose(f3, classic * (0.5 / D0) ** N, rtol=1e-12)
    f3, f4 = fields.iapf_repulsive_forces(GOAL, obstacle[None, :], GOAL, K_RX, RHO0, N, saturation_m=D0)
    assert np.all(f3 == 0.0) and np.all(f4 == 0.0)


def test_saturated_factor_is_continuous_at_d0():
    below, _ = fields.goal_distance_factor(D0 - 1e-9, N, D0)
    above, slope = fields.goal_distance_factor(D0 + 1e-9, N, D0)
    assert below == pytest.approx(1.0, abs=1e-8) and above == 1.0 and slope == 0.0
    assert fields.goal_distance_factor(3.0, N) == (9.0, 6.0)
