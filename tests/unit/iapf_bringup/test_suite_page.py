"""Pieces of the suite's results page: speed ratios from the figures of one run, the approach metric (no rclpy)."""
from types import SimpleNamespace

import numpy as np
import pytest

from iapf_bringup.evaluation import speed
from iapf_bringup.evaluation.harness import longest_no_approach_s
from iapf_bringup.evaluation.report import speed_section


def test_speed_section_reports_ratios_of_the_measured_figures():
    figures = speed.SpeedFigures(
        costs={360: {"apf": 0.1, "iapf": 0.12, "dwa": 5.0}}, throughput={1: 120.0, 2: 180.0}, throughput_worlds=6,
        ik_times_s=np.array([0.001, 0.003]), graph_scenario="u_trap_5_3", graph_sim_s=100.0, graph_wall_s=4.0,
        graph_outcome="goal_reached")
    text = speed_section(figures)
    assert "| 360 | 0.100 | 0.120 | 5.000 | 1.20 | 50.00 |" in text
    assert "Speed-up with 2 workers: 1.50x." in text
    assert "mean 2.00 ms, max 3.00 ms | 2.0% / 3.0% of the 100 ms control period" in text
    assert "u_trap_5_3 (goal_reached) | 100.0 sim s in 4.0 wall s | 25.0x real time" in text
    assert "120.0 worlds per min | 60.0x real time" in text  # 120 worlds x 30 sim s per 60 wall s


def test_ik_step_times_cover_every_step_and_solve():
    times_s = speed.ik_step_times_s(steps=5)
    assert times_s.shape == (5,) and np.all(times_s > 0.0)


def test_longest_no_approach_is_the_longest_wait_for_a_half_metre_approach_to_a_static_goal():
    times_s = 0.1 * np.arange(401)
    # 10 m from the goal: approach at 0.5 m/s for 10 s, circle at the 5 m reached for 20 s, then approach again
    distance_m = np.where(times_s <= 10.0, 10.0 - 0.5 * times_s, np.where(times_s <= 30.0, 5.0,
                                                                          5.0 - 0.5 * (times_s - 30.0)))
    angle = np.where((times_s > 10.0) & (times_s <= 30.0), 0.1 * (times_s - 10.0), 0.0)
    poses = np.column_stack([10.0 - distance_m * np.cos(angle), -distance_m * np.sin(angle), np.zeros_like(angle)])
    result = SimpleNamespace(times_s=times_s, poses=poses, goal_positions=np.tile([10.0, 0.0], (len(times_s), 1)))
    assert longest_no_approach_s(result, 0.5) == pytest.approx(20.0 + 1.0, abs=0.11)  # + 1 s to gain 0.5 m
    moving = SimpleNamespace(times_s=times_s, poses=np.zeros((len(times_s), 3)),
                             goal_positions=np.column_stack([10.0 + 0.2 * times_s, np.zeros_like(times_s)]))
    assert longest_no_approach_s(moving, 0.5) <= 2.5 + 1e-9  # a goal that moves on restarts the wait


def test_figures_drawn_in_the_docs_dir_itself_are_kept(tmp_path):
    """``--out`` = ``--docs-dir``: the plots are already in ``img/`` (copying a file onto itself raised
    shutil.SameFileError after every episode had run, and no page was written)."""
    from iapf_bringup.evaluation.pages import copy_figures
    images = tmp_path / "img"
    images.mkdir()
    (images / "suite_scores.png").write_bytes(b"png")
    copy_figures(["suite_scores.png"], images, tmp_path)
    assert (images / "suite_scores.png").read_bytes() == b"png"
    elsewhere = tmp_path / "out"
    elsewhere.mkdir()
    (elsewhere / "suite_scores.png").write_bytes(b"new")
    copy_figures(["suite_scores.png"], elsewhere, tmp_path)
    assert (images / "suite_scores.png").read_bytes() == b"new"
