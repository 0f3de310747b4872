"""potential_map evaluates the planner's own potential (its forces are its negative gradient)."""
import numpy as np
import pytest

from iapf_planner.potential import fields
from iapf_planner.params import default_params
from iapf_planner.potential.planner import Planner, PlannerInput
from iapf_planner.potential.potential_map import potential_map


@pytest.mark.parametrize("algorithm", ["apf", "iapf"])
def test_the_force_the_planner_applies_is_minus_the_gradient_of_the_map(algorithm):
    params = default_params(profile="paper", algorithm=algorithm)
    goal, post = np.array([6.0, 0.0]), np.array([[2.0, 0.6]])
    robot = np.array([1.0, 0.1])
    h = 1e-5
    stencil = robot + np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
    u = potential_map(stencil, goal, post, params)
    gradient = np.array([u[0] - u[1], u[2] - u[3]]) / (2 * h)
    out = Planner(params).step(PlannerInput(0.0, robot, 0.0, np.zeros(2), np.zeros(2), goal, np.zeros(2),
                                            np.zeros(2), post))
    np.testing.assert_allclose(out.force_total_xy, -gradient, rtol=1e-5, atol=1e-6)


def test_map_shape_and_minimum_at_the_goal_without_obstacles():
    params = default_params(profile="paper")
    xs = np.linspace(-2.0, 2.0, 21)
    grid = np.stack(np.meshgrid(xs, xs), axis=-1)
    u = potential_map(grid, (0.0, 0.0), np.zeros((0, 2)), params)
    assert u.shape == (21, 21)
    assert np.unravel_index(np.argmin(u), u.shape) == (10, 10) and u.min() == 0.0
    assert u[10, 20] == pytest.approx(fields.iapf_attractive_potential(np.array([2.0, 0.0]), np.zeros(2), 200.0, 2.0))
