"""A gap of 2 r + 0.15 m between thin cylinders, headless (lidar, UWB and odometry in the loop, the compact
robot's derived parameters): IAPF + guidance and the IAPF alone pass it without collision, the paper's
unweighted field does not."""
import numpy as np
import pytest

from sim_world.geometry import Circle, Wall
from sim_world.motion import StaticMotion
from sim_world.scenario import RobotConfig, Scenario
from sim_world.world import Bounds, World

from iapf_bringup.headless import grid_overrides, run_headless

RADIUS_M, CYLINDER_M = 0.3, 0.075


def gap_world(gap_m: float = 2.0 * RADIUS_M + 0.15) -> Scenario:
    """A row of touching cylinders across a 4 m wide walled corridor at x = 3, one gap of ``gap_m`` between
    surfaces at y = 2.1; start at (1, 2.0), goal at (6.5, 2.2)."""
    offset = 0.5 * gap_m + CYLINDER_M
    ys = [y for y in np.arange(0.0, 4.0 + 1e-9, 2.0 * CYLINDER_M) if abs(y - 2.1) >= offset - 1e-9]
    cylinders = [Circle(np.array([3.0, y]), CYLINDER_M) for y in ys]
    world = World(cylinders, [], StaticMotion(np.array([6.5, 2.2])), Bounds(0.0, 8.0, 0.0, 4.0, walls=True))
    robot = RobotConfig((1.0, 2.0, 0.0), RADIUS_M)
    return Scenario("narrow_gap", "one gap of 2 r + 0.15 m", world, robot, 0.1, 60.0, 0.3, {},
                    robot_description="compact")


@pytest.mark.parametrize("planner", ["iapf_guided", "iapf"])
def test_the_iapf_passes_a_gap_of_two_radii_plus_15_cm(planner):
    scenario = gap_world()
    grid = grid_overrides(scenario) if planner == "iapf_guided" else {}
    result = run_headless(scenario, planner, grid).result
    assert result.outcome == "goal_reached" and result.collision_steps == 0
    assert result.poses[-1, 0] > 3.0 and float(np.min(result.clearances_m)) > 0.0


def test_without_threat_weighting_the_field_closes_the_gap():
    result = run_headless(gap_world(), "iapf", {"threat_weighting": False}, timeout_s=40.0).result
    assert result.outcome == "timeout" and float(np.max(result.poses[:, 0])) < 3.0
