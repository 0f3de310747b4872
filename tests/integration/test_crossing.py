"""One non-reacting pedestrian against the robot's route, headless (lidar, UWB and odometry in the loop; the
wheel-foot robot at the crossing family's 0.5 m/s): overtaking from behind, head-on, and crossing at right
angles. The IAPF with its default evasion reaches the goal without contact in each (issue 12)."""
import numpy as np
import pytest

from sim_world.motion import LinearMotion, StaticMotion
from sim_world.scenario import RobotConfig, Scenario
from sim_world.world import Bounds, MovingObstacle, World

from iapf_bringup.headless import run_headless

ROBOT_SPEED_MPS = 0.5
START_XY, GOAL_XY = np.array([2.0, 12.0]), np.array([22.0, 12.0])
MEET_S = 20.0
"""When the robot, at its cruise speed, is about halfway (x = 12)."""


def one_pedestrian(start_xy, velocity_xy) -> Scenario:
    walker = MovingObstacle("pedestrian", 0.3, LinearMotion(np.array(start_xy, float), np.array(velocity_xy, float)))
    world = World([], [walker], StaticMotion(GOAL_XY), Bounds(0.0, 24.0, 0.0, 24.0))
    return Scenario("one_pedestrian", "one pedestrian against the route", world,
                    RobotConfig((*START_XY, 0.0), 0.5), 0.1, 120.0, 0.3, {"robot_speed_mps": ROBOT_SPEED_MPS})


ENCOUNTERS = {
    "overtaking from behind": ((-2.0, 12.0), (0.9, 0.0)),
    "head-on": ((22.0, 12.0), (-0.5, 0.0)),
    "crossing at right angles": ((12.0, 12.0 - 0.5 * MEET_S), (0.0, 0.5)),
}


@pytest.mark.parametrize("encounter", ENCOUNTERS)
def test_the_iapf_gets_out_of_a_pedestrians_way(encounter):
    scenario = one_pedestrian(*ENCOUNTERS[encounter])
    walker = scenario.world.moving_obstacles[0]
    result = run_headless(scenario, "iapf").result
    assert result.outcome == "goal_reached" and result.collision_steps == 0, result.outcome
    gaps_m = [np.hypot(*(walker.motion.position(t) - pose[:2])) - 0.8 for t, pose in zip(result.times_s,
                                                                                        result.poses)]
    assert min(gaps_m) > 0.0
    assert min(gaps_m) < 3.0, "the pedestrian never came near: the encounter did not happen"


def test_without_the_evasion_the_pedestrian_from_behind_hits_the_robot():
    result = run_headless(one_pedestrian(*ENCOUNTERS["overtaking from behind"]), "iapf",
                          {"evasion_enabled": False}).result
    assert result.outcome == "collision"
