"""The graph's ``--ros-args`` reach the nodes as written: the node's file, the robot description, then ``-p``
overrides that win over both (rcl lets a file given after a ``/**`` file override ``-p``; the order avoids it)."""
import pytest

from iapf_bringup.launch.graph import graph

pytestmark = pytest.mark.ros


def test_overrides_win_over_the_params_files_and_every_node_gets_the_robot(ros_context):
    launches = {launch.name: launch for launch in graph("u_trap_5_3", "iapf", "cmd_vel", robot="compact",
                                                       planner_overrides={"robot_speed_mps": 0.7})}
    sim = launches["sim_world"].build(ros_context)
    planner = launches["iapf_planner"].build(ros_context)
    try:
        assert sim.values["scenario"] == "u_trap_5_3" and sim.values["drive"] == "cmd_vel"
        assert sim.values["lockstep_start_nodes"] == ["lidar_sim", "uwb_sim", "iapf_planner"]
        assert sim.scenario.robot.radius_m == pytest.approx(0.3)
        assert planner.values["robot.radius_m"] == pytest.approx(0.3) and planner.values["S_m"] == pytest.approx(0.6)
        assert planner.values["robot_speed_mps"] == pytest.approx(0.7)
    finally:
        sim.destroy_node()
        planner.destroy_node()
