"""The results page's speed section: ratios computed from the figures of one run (no rclpy)."""
import numpy as np

from iapf_bringup import speed, suite


def test_speed_section_reports_ratios_of_the_measured_figures():
    figures = suite.SpeedFigures(
        costs={360: {"apf": 0.1, "iapf": 0.12, "dwa": 5.0}}, throughput={1: 120.0, 2: 180.0}, throughput_worlds=6,
        ik_times_s=np.array([0.001, 0.003]), graph_scenario="u_trap_5_3", graph_sim_s=100.0, graph_wall_s=4.0,
        graph_outcome="goal_reached")
    text = suite.speed_section(figures)
    assert "| 360 | 0.100 | 0.120 | 5.000 | 1.20 | 50.00 |" in text
    assert "Speed-up with 2 workers: 1.50x." in text
    assert "mean 2.00 ms, max 3.00 ms | 2.0% / 3.0% of the 100 ms control period" in text
    assert "u_trap_5_3 (goal_reached) | 100.0 sim s in 4.0 wall s | 25.0x real time" in text
    assert "120.0 worlds per min | 60.0x real time" in text  # 120 worlds x 30 sim s per 60 wall s


def test_ik_step_times_cover_every_step_and_solve():
    times_s = speed.ik_step_times_s(steps=5)
    assert times_s.shape == (5,) and np.all(times_s > 0.0)
