"""Benchmark suite, quick subset: DWA and IAPF in an empty corridor, APF in the U-trap, BARN rows, unsolvable
worlds (headless closed loops with lidar, UWB and odometry in the loop)."""
import math

import numpy as np
import pytest

from sim_world.geometry import Wall
from sim_world.motion import StaticMotion
from sim_world.robot import RobotLimits
from sim_world.scenario import RobotConfig, Scenario
from sim_world.world import Bounds, World

from iapf_bringup.evaluation import harness
from iapf_bringup.evaluation.harness import WorldReferences, summarize, with_references
from iapf_bringup.headless import run_headless
from iapf_bringup.evaluation.worlds import load_world


@pytest.fixture(scope="module")
def corridor_runs():
    scenario = load_world("corridor_empty_0")
    references = WorldReferences(*harness.optimal_time_s(scenario))
    return {planner: with_references(summarize(run_headless(scenario, planner), scenario.world), references)
            for planner in ("iapf", "dwa")}


@pytest.mark.parametrize("planner", ["iapf", "dwa"])
def test_dwa_and_iapf_reach_the_goal_in_an_empty_corridor(corridor_runs, planner):
    row = corridor_runs[planner]
    assert row["outcome"] == "goal_reached" and not row["collision"]
    assert row["min_clearance_m"] > 0.05
    # 18 m from start to goal: the path stays close to straight, the time close to (18 - 0.3) m / 0.5 m/s
    assert 17.5 <= row["path_length_m"] <= 19.5
    assert 35.0 <= row["time_s"] <= 50.0


def test_barn_score_of_a_run_follows_the_formula(corridor_runs):
    for row in corridor_runs.values():
        assert row["optimal_time_s"] == pytest.approx(17.8, abs=0.2)  # 18 m at the robot's 1 m/s, cells snapped
        expected = row["optimal_time_s"] / np.clip(row["time_s"], 2 * row["optimal_time_s"], 8 * row["optimal_time_s"])
        assert row["barn"] == pytest.approx(expected)
        assert 0.125 <= row["barn"] <= 0.5


def test_apf_stays_in_the_u_trap_and_iapf_gets_out():
    scenario = load_world("u_trap_5_3")
    apf = run_headless(scenario, "apf", timeout_s=120.0).result
    assert apf.outcome == "timeout"
    x, y = apf.poses[-1, :2]
    assert 6.0 <= x <= 10.0 and abs(y) <= 2.5, "APF should still sit inside the U (plates at x = 7..10, |y| = 2.5)"
    iapf = run_headless(scenario, "iapf", timeout_s=150.0).result
    assert iapf.outcome == "goal_reached"


def test_unsolvable_worlds_are_labelled_and_not_run(monkeypatch):
    walled = Wall([[7.0, -1.5], [7.0, 1.5], [10.0, 1.5], [10.0, -1.5], [7.0, -1.5]])
    world = World([walled], [], StaticMotion([8.5, 0.0]), Bounds(0.0, 12.0, -5.0, 5.0))
    scenario = Scenario("walled_goal", "goal inside a closed box", world,
                        RobotConfig((1.0, 0.0, 0.0), 0.5, RobotLimits()), 0.1, 30.0, 0.3, {})
    assert math.isinf(harness.optimal_time_s(scenario)[1])
    monkeypatch.setattr(harness, "load_world", lambda name: scenario)
    result = harness.run_suite({"traps": ["walled_goal"]}, progress=False)
    assert result.unsolvable == {"traps": ["walled_goal"]}
    assert result.rows == []
