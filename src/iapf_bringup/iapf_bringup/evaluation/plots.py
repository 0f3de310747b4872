"""Figures of the evaluation tools (matplotlib, Agg): trajectories in the style of the paper's Figures 9-18 (APF
red, IAPF blue, IAPF + guidance dark cyan, with the map dark green, DWA purple) and the suite's bars of success
rate and BARN score per set.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

from sim_world.scenario import Scenario

from iapf_bringup.evaluation.harness import Track
from iapf_bringup.headless import LOCAL_PLANNERS, PLANNER_LABELS
from iapf_bringup.evaluation.report import aggregate
from iapf_bringup.evaluation.worlds import SET_LABELS, load_world

PLANNER_COLORS = {"apf": "red", "iapf": "blue", "iapf_guided": "darkcyan", "iapf_guided_map": "darkgreen",
                  "dwa": "purple"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _draw_shapes(axes, scenario: Scenario) -> None:
    from matplotlib.patches import Circle as CirclePatch, Polygon as PolygonPatch

    for shape in scenario.world.static_shapes:
        if hasattr(shape, "radius_m"):
            axes.add_patch(CirclePatch(shape.center_xy, shape.radius_m, color="0.3"))
        elif hasattr(shape, "vertices_xy"):
            axes.add_patch(PolygonPatch(shape.vertices_xy, closed=True, color="0.3"))
        else:
            axes.plot(*shape.points_xy.T, color="0.3", linewidth=2.5)


def plot_scenario(scenario: Scenario, tracks: dict[str, Track], path: Path, dpi: int = 100) -> None:
    """Figures 9-18 style: obstacles, each planner's path (:data:`PLANNER_COLORS`), start, goal, moving obstacle
    and goal paths over the longest track's times."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(6.0, 4.5))
    _draw_shapes(axes, scenario)
    longest = max(tracks.values(), key=lambda track: len(track.times_s))
    for index, obstacle in enumerate(scenario.world.moving_obstacles):
        path_xy = np.array([obstacle.motion.position(t) for t in longest.times_s])
        axes.plot(*path_xy.T, color="goldenrod", linestyle=":", label="moving obstacle" if index == 0 else None)
        axes.add_patch(plt.Circle(path_xy[-1], obstacle.radius_m, color="goldenrod", alpha=0.5))
    goals = longest.goals_xy
    if np.ptp(goals, axis=0).max() > 1e-6:
        axes.plot(*goals.T, color="green", linestyle="--", label="goal path")
    for planner, color in PLANNER_COLORS.items():
        if planner in tracks:
            axes.plot(*tracks[planner].poses[:, :2].T, color=color, label=PLANNER_LABELS[planner])
    start = scenario.robot.start_pose
    axes.plot(start[0], start[1], "ks", label="start")
    axes.plot(*goals[0], "g*", markersize=12, label="goal")
    bounds = scenario.world.bounds
    axes.set_xlim(bounds.x_min_m, bounds.x_max_m)
    axes.set_ylim(bounds.y_min_m, bounds.y_max_m)
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_title(scenario.name)
    axes.legend(loc="best", fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=dpi)
    plt.close(figure)


def plot_trajectories(tracks: dict[tuple[str, str], Track], names: Sequence[str], out_dir: Path,
                      prefix: str = "") -> list[str]:
    """One :func:`plot_scenario` of each world of ``names`` that was run (``tracks`` by (world, planner)), as
    ``out_dir/<prefix><name>.png``; returns the file names."""
    written = []
    for name in names:
        by_planner = {planner: track for (world, planner), track in tracks.items() if world == name}
        if by_planner:
            file_name = f"{prefix}{name}.png"
            plot_scenario(load_world(name), by_planner, out_dir / file_name)
            written.append(file_name)
    return written


def plot_scores(rows: Sequence[dict[str, Any]], sets: dict[str, list[str]], path: Path) -> None:
    """Grouped bars per set: success rate and BARN score of each planner (:func:`iapf_bringup.evaluation.report.aggregate`)."""
    plt = _pyplot()
    names = [name for name in sets if any(row["set"] == name for row in rows)]
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
    width = 0.8 / len(LOCAL_PLANNERS)
    for index, planner in enumerate(LOCAL_PLANNERS):
        stats = [aggregate(rows, name, planner) for name in names]
        x = np.arange(len(names)) + (index - 0.5 * (len(LOCAL_PLANNERS) - 1)) * width
        top.bar(x, [s["success_pct"] for s in stats], width, color=PLANNER_COLORS[planner],
                label=PLANNER_LABELS[planner])
        bottom.bar(x, [s["barn"] for s in stats], width, color=PLANNER_COLORS[planner])
    top.set_ylabel("success (%)")
    bottom.set_ylabel("BARN score (max 0.5)")
    bottom.set_xticks(np.arange(len(names)), [SET_LABELS[name] for name in names], rotation=20, ha="right",
                      fontsize=8)
    top.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
