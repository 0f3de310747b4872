"""The paper's Section 5 simulations reproduced headless, lidar/UWB/odometry in the loop (no ROS), with the
planner's ``paper`` profile (Table 1, constant V_rob; the claims are the paper's).

Runs APF and IAPF on the five paper scenarios through iapf_bringup.evaluation.evaluate (2 worker processes) and checks
the outcomes we measure. "Entering the safety range S" (Section 5.1) means: the smallest distance from the
robot centre to an obstacle surface (``min_surface_m``) drops below S_m = 1 m (Table 1).

Two paper claims do not hold with a unicycle and real sensing, and the tests say so rather than hide it:
* collinear_5_3: lidar noise and the body's turning break the exact symmetry, so classic APF slides round the
  column and reaches the goal (only the holonomic point model stalls, see tests/unit/iapf_planner); it does
  pass the column inside S, which IAPF does not.
* dynamic_5_4: IAPF's path is about as long as APF's (measured +6 %), not 31 % shorter.
"""
import numpy as np
import pytest

from iapf_bringup.evaluation.engine import cluster_engine
from iapf_bringup.evaluation.evaluate import PAPER_SCENARIOS, load_named, run_all
from iapf_bringup.headless import load_config

S_M = load_config(load_named(PAPER_SCENARIOS[0]), {"profile": "paper"}).planner["S_m"]


@pytest.fixture(scope="module")
def episodes():
    with cluster_engine(2) as engine:
        rows, tracks = run_all(PAPER_SCENARIOS, engine, progress=False, planner_overrides={"profile": "paper"})
    return {(row["world"], row["planner"]): (row, tracks[(row["world"], row["planner"])]) for row in rows}


def row(episodes, name, algorithm):
    return episodes[(name, algorithm)][0]


def final_xy(episodes, name, algorithm):
    return episodes[(name, algorithm)][1].poses[-1, :2]


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_iapf_reaches_the_goal_without_collision(episodes, name):
    iapf = row(episodes, name, "iapf")
    assert iapf["success"], iapf
    assert not iapf["collision"] and iapf["min_clearance_m"] > 0.3, iapf


def test_5_1_classic_apf_enters_the_safety_range_iapf_keeps_it(episodes):
    apf, iapf = row(episodes, "collision_5_1", "apf"), row(episodes, "collision_5_1", "iapf")
    assert apf["min_surface_m"] < S_M - 0.05, apf
    assert iapf["min_surface_m"] > S_M + 0.2, iapf


def test_5_2_classic_apf_misses_the_goal(episodes):
    apf = row(episodes, "goal_unreachable_5_2", "apf")
    assert apf["outcome"] == "timeout" and not apf["collision"], apf
    assert np.hypot(*(final_xy(episodes, "goal_unreachable_5_2", "apf") - [15.0, 0.0])) > 0.5


def test_5_3_collinear_apf_slides_past_inside_s_iapf_keeps_s(episodes):
    apf, iapf = row(episodes, "collinear_5_3", "apf"), row(episodes, "collinear_5_3", "iapf")
    assert apf["success"] and apf["min_surface_m"] < S_M, apf
    assert iapf["min_surface_m"] > S_M + 0.2, iapf


def test_5_3_classic_apf_stalls_in_the_u_trap(episodes):
    apf = row(episodes, "u_trap_5_3", "apf")
    assert apf["outcome"] == "timeout" and apf["oscillations"] > 30, apf  # 47 measured: it turns back and forth
    x_m, y_m = final_xy(episodes, "u_trap_5_3", "apf")
    assert 6.0 < x_m < 10.0 and abs(y_m) < 2.5, "APF ends inside the U"


def test_5_4_both_pursue_the_moving_goal_iapf_path_not_longer_than_10_percent(episodes):
    apf, iapf = row(episodes, "dynamic_5_4", "apf"), row(episodes, "dynamic_5_4", "iapf")
    assert apf["success"] and iapf["success"]
    assert iapf["path_length_m"] < 1.1 * apf["path_length_m"], (apf["path_length_m"], iapf["path_length_m"])
