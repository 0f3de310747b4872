"""The full node graph in one process (sim time, one executor): the robot reaches the goal from sensor data.

Runs the real nodes (sim_world, lidar_sim, uwb_sim, iapf_planner, hybrid_leg_kinematics) with the same
``--ros-args`` the launcher passes, on the paper's U-shaped trap (Section 5.3) and its dynamic scenario
(Section 5.4: moving goal and moving obstacles).
"""
import pytest

from iapf_bringup.launch.inprocess import run_in_process
from iapf_common.planner_status import GoalFailure

pytestmark = [pytest.mark.ros, pytest.mark.integration]


def assert_reached_without_collision(run):
    summary = run.summary
    assert summary is not None, "no episode end within the wall timeout"
    assert summary["outcome"] == "goal_reached", summary
    assert summary["collision_steps"] == 0 and summary["min_clearance_m"] > 0.0, summary


@pytest.mark.parametrize("scenario", ["u_trap_5_3", "dynamic_5_4"])
def test_iapf_reaches_the_goal_through_the_graph(scenario):
    run = run_in_process(scenario, algorithm="iapf", drive="joint_commands", wall_timeout_s=240)
    assert_reached_without_collision(run)
    planner_topics = run.subscribed_topics["iapf_planner"]
    assert "/sim/ground_truth" not in planner_topics
    assert {"/scan", "/odom", "/uwb/tag0/pose", "/goal_pose"} <= planner_topics


def test_classic_apf_is_trapped_in_the_u_through_the_graph():
    """The planner's progress checker gives up in the trap: the episode ends with its failure, not the timeout."""
    run = run_in_process("u_trap_5_3", algorithm="apf", drive="cmd_vel", wall_timeout_s=240)
    assert run.summary is not None and run.summary["outcome"] == "goal_failed", run.summary
    assert run.summary["planner_failure"] in set(GoalFailure), run.summary
    assert run.summary["sim_time_s"] < 200.0 and run.summary["collision_steps"] == 0


def test_guidance_seeded_from_the_map_topic_goes_round_the_trap_through_the_graph():
    """arena_variant_01 (the goal behind a U open toward the start): the planner node seeds its guidance grid
    from sim_world's /map and drives a path close to the shortest one."""
    from iapf_bringup.headless import grid_overrides
    from iapf_bringup.evaluation.harness import optimal_time_s
    from iapf_bringup.evaluation.worlds import load_world

    scenario = load_world("arena_variant_01")
    shortest_m, _ = optimal_time_s(scenario)
    overrides = {**grid_overrides(scenario), "guidance.enabled": True, "guidance.use_map": True}
    run = run_in_process("arena_variant_01", algorithm="iapf", drive="cmd_vel", planner_overrides=overrides,
                         wall_timeout_s=240)
    assert_reached_without_collision(run)
    assert "/map" in run.subscribed_topics["iapf_planner"]
    assert run.summary["path_length_m"] <= 1.15 * shortest_m, (run.summary, shortest_m)
