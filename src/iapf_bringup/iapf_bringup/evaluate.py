"""APF vs IAPF (vs IAPF + guidance vs DWA) on the paper's scenarios, the arena variants and seeded random
worlds (Table 2, Figures 9-18, 27).

Every episode is a headless closed loop (:mod:`iapf_bringup.headless`: lidar, UWB and wheel odometry in the
loop, the planner node's pipeline as controller). The command line runs every local planner of
:data:`~iapf_bringup.headless.LOCAL_PLANNERS` side by side on the same worlds (``--algorithms`` picks some):
APF, IAPF, IAPF + global guidance on a grid of the scans (``iapf_guided``) and on a grid seeded with the site
map (``iapf_guided_map``, GUIDANCE.md; both with the guidance grid over the world's bounds,
:func:`~iapf_bringup.headless.grid_overrides`, as in the suite) and DWA. Writes a Table-2-style comparison as markdown and CSV and one
trajectory plot per scenario in the style of Figures 9-18 (APF red, IAPF blue, IAPF + guidance dark cyan, with
the map dark green, DWA purple) into the output dir; ``--docs`` regenerates ``docs/results.md``
with a few of the plots copied to ``docs/img/``.

Metrics (per episode, :func:`sim_world.metrics.episode_metrics` plus two of ours):

* ``success``: the true robot centre came within the scenario's goal tolerance before the timeout;
* ``collision``: the body overlapped an obstacle (body clearance < 0);
* ``min_surface_m``: smallest distance from the robot *centre* to an obstacle surface; below ``S_m``
  (Table 1: 1 m) the robot has entered the minimum safe collision range S (Section 5.1);
* path length, time to goal, mean planner compute time per step, oscillation count (turn-direction
  reversals above 0.1 rad/s), and the fused pose error (estimate vs truth, RMS).

Usage: ``evaluate [--scenarios NAME ...] [--random N] [--algorithms apf iapf iapf_guided iapf_guided_map dwa] [--jobs 2]
[--out results] [--set NAME=VALUE] [--docs]``.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import shutil
import sys
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from iapf_common.cli import UsageError, name_value, run_command, writable_dir
from iapf_common.paths import config_file
from iapf_common.suggest import did_you_mean
from sim_world.metrics import episode_metrics
from sim_world.random_worlds import random_scenario
from sim_world.scenario import Scenario, ScenarioError, load_scenario, scenario_names
from sim_world.world import free_space_connected

from iapf_bringup.batch import parallel_map
from iapf_bringup.worlds import FAMILIES, add_split_arguments, family_sets, is_generated, load_world
from iapf_bringup.headless import (GUIDED_PLANNERS, LOCAL_PLANNERS, PLANNER_LABELS, HeadlessRun, grid_overrides,
                                   load_config, run_headless)

PAPER_SCENARIOS = ("collision_5_1", "goal_unreachable_5_2", "collinear_5_3", "u_trap_5_3", "dynamic_5_4")
ARENA_SCENARIOS = ("experiment_arena",) + tuple(f"arena_variant_{i:02d}" for i in range(1, 11))
DEFAULT_SCENARIOS = PAPER_SCENARIOS + ARENA_SCENARIOS
ALGORITHMS = LOCAL_PLANNERS
"""What the command line compares by default: every local planner."""
PAPER_ALGORITHMS = ("apf", "iapf")
"""The paper's comparison (Table 2), the default of :func:`run_all`."""
PLANNER_COLORS = {"apf": "red", "iapf": "blue", "iapf_guided": "darkcyan", "iapf_guided_map": "darkgreen",
                  "dwa": "purple"}
RANDOM_WORLD_VALUES = {"timeout_s": 150.0}
RANDOM_PLANNER_OVERRIDES = {"robot_speed_mps": 0.5}
"""Random worlds run at the experiment's 0.5 m/s (Section 6.3) with a 150 s budget (>= 3.7x the time a
straight 20 m crossing takes), so a stalled run costs 1500 steps, not 3000."""
SOLVABLE_INFLATION_M = 1.0
"""A random world is kept when a disc of radius S (Table 1: 1 m) joins start and goal through static free
space: a path keeping the minimum safe collision distance from every surface exists."""
DOC_FIGURES = ("collision_5_1", "goal_unreachable_5_2", "collinear_5_3", "u_trap_5_3", "dynamic_5_4",
               "experiment_arena")
COLUMNS = ("scenario", "algorithm", "outcome", "success", "collision", "min_clearance_m", "min_surface_m",
           "path_length_m", "time_to_goal_s", "duration_s", "compute_ms_mean", "compute_ms_max",
           "oscillations", "pose_error_rms_m")


def random_world(seed: int) -> Scenario:
    """The seeded random world ``seed`` as evaluated here (speed and budget of RANDOM_* above)."""
    scenario = random_scenario({**RANDOM_WORLD_VALUES, "seed": int(seed)})
    return dataclasses.replace(scenario, planner_overrides={**scenario.planner_overrides,
                                                             **RANDOM_PLANNER_OVERRIDES})


def solvable(scenario: Scenario) -> bool:
    """Start and goal joined through static free space inflated by :data:`SOLVABLE_INFLATION_M`."""
    return free_space_connected(scenario.world, scenario.robot.start_pose[:2], scenario.world.goal_position(0.0),
                                SOLVABLE_INFLATION_M)


def solvable_random_seeds(count: int, first_seed: int = 0) -> tuple[list[int], int]:
    """Seeds ``first_seed .. first_seed + count - 1`` whose worlds are solvable, and how many were dropped."""
    kept = [seed for seed in range(first_seed, first_seed + count) if solvable(random_world(seed))]
    return kept, count - len(kept)


def load_named(name: str) -> Scenario:
    """A scenario by file name under config/scenarios/, ``random_<seed>``, or a generated world
    ``<generator>_<seed>`` (:func:`iapf_bringup.worlds.load_world`, e.g. ``dense_3``); UsageError (with "did you
    mean") for an unknown name, ScenarioError for a bad file."""
    prefix, _, seed = name.partition("_")
    if prefix == "random" and seed.isdigit():
        return random_world(int(seed))
    if is_generated(name):
        return load_world(name)
    try:
        return load_scenario(config_file(f"scenarios/{name}.yaml"))
    except FileNotFoundError as error:
        raise UsageError(f"--scenarios {name}: no such scenario{did_you_mean(name, scenario_names())} "
                         f"({error}; or random_<seed>)") from error


def summarize(name: str, algorithm: str, run: HeadlessRun) -> dict[str, Any]:
    """One table row of an episode (see the module docstring for the metric definitions)."""
    metrics = episode_metrics(run.result)
    errors = run.pose_errors_m()
    return {
        "scenario": name, "algorithm": algorithm, "outcome": metrics.outcome,
        "success": metrics.success, "collision": metrics.collision,
        "min_clearance_m": metrics.min_clearance_m,
        "min_surface_m": metrics.min_clearance_m + run.result.robot_radius_m,
        "path_length_m": metrics.path_length_m, "time_to_goal_s": metrics.time_to_goal_s,
        "duration_s": metrics.duration_s,
        "compute_ms_mean": 1e3 * metrics.mean_compute_time_s, "compute_ms_max": 1e3 * metrics.max_compute_time_s,
        "oscillations": metrics.oscillation_count,
        "pose_error_rms_m": float(np.sqrt(np.nanmean(errors**2))) if np.any(np.isfinite(errors)) else math.nan,
    }


def _episode(task: tuple[str, str, dict[str, Any]]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    name, algorithm, planner_overrides = task
    scenario = load_named(name)
    grid = grid_overrides(scenario) if algorithm in GUIDED_PLANNERS else {}
    run = run_headless(scenario, algorithm, {**grid, **planner_overrides})
    track = {"poses": run.result.poses, "goals": run.result.goal_positions, "times_s": run.result.times_s}
    return summarize(name, algorithm, run), track


def run_all(names: Sequence[str], jobs: int = 1, progress: bool = True,
            planner_overrides: Optional[dict[str, Any]] = None, algorithms: Sequence[str] = PAPER_ALGORITHMS):
    """Rows and tracks of every (scenario, algorithm) pair, in input order; ``jobs`` worker processes;
    ``planner_overrides`` go over the config file and the scenario's overrides; ``algorithms`` from
    :data:`~iapf_bringup.headless.LOCAL_PLANNERS` (ValueError for another)."""
    unknown = [a for a in algorithms if a not in LOCAL_PLANNERS]
    if unknown:
        raise ValueError(f"algorithms must be among {LOCAL_PLANNERS}, got {unknown}")
    tasks = [(name, algorithm, dict(planner_overrides or {})) for name in names for algorithm in algorithms]
    outputs = parallel_map(_episode, tasks, jobs, progress, "episodes")
    rows = [row for row, _ in outputs]
    tracks = {(row["scenario"], row["algorithm"]): track for row, track in outputs}
    return rows, tracks


def success_rates(rows: Sequence[dict[str, Any]], names: Sequence[str],
                  algorithms: Sequence[str] = PAPER_ALGORITHMS) -> dict[str, dict[str, float]]:
    """Per algorithm over ``names``: success and collision rates (fractions) and the episode count."""
    wanted = set(names)
    rates = {}
    for algorithm in algorithms:
        chosen = [row for row in rows if row["algorithm"] == algorithm and row["scenario"] in wanted]
        count = len(chosen)
        rates[algorithm] = {
            "episodes": count,
            "success": sum(row["success"] for row in chosen) / count if count else math.nan,
            "collision": sum(row["collision"] for row in chosen) / count if count else math.nan,
        }
    return rates


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.2f}"
    return str(value)


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    header = "| " + " | ".join(COLUMNS) + " |"
    rule = "|" + "---|" * len(COLUMNS)
    return "\n".join([header, rule] + ["| " + " | ".join(_cell(row[c]) for c in COLUMNS) + " |" for row in rows])


def rates_table(groups: dict[str, dict[str, dict[str, float]]]) -> str:
    """Success and collision rate per set (rows) and algorithm (column pairs, in the groups' order)."""
    algorithms = list(next(iter(groups.values()))) if groups else []
    header = "".join(f" {PLANNER_LABELS[a]} success | {PLANNER_LABELS[a]} collision |" for a in algorithms)
    lines = ["| set | episodes |" + header, "|---|---|" + "---|---|" * len(algorithms)]
    for label, rates in groups.items():
        cells = "".join(f" {100 * rates[a]['success']:.0f} % | {100 * rates[a]['collision']:.0f} % |"
                        for a in algorithms)
        lines.append(f"| {label} | {rates[algorithms[0]]['episodes']} |" + cells)
    return "\n".join(lines)


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def _draw_shapes(axes, scenario: Scenario) -> None:
    from matplotlib.patches import Circle as CirclePatch, Polygon as PolygonPatch

    for shape in scenario.world.static_shapes:
        if hasattr(shape, "radius_m"):
            axes.add_patch(CirclePatch(shape.center_xy, shape.radius_m, color="0.3"))
        elif hasattr(shape, "vertices_xy"):
            axes.add_patch(PolygonPatch(shape.vertices_xy, closed=True, color="0.3"))
        else:
            axes.plot(*shape.points_xy.T, color="0.3", linewidth=2.5)


def plot_scenario(scenario: Scenario, tracks: dict[str, dict[str, np.ndarray]], path: Path, dpi: int = 100) -> None:
    """Figures 9-18 style: obstacles, APF path red, IAPF path blue (DWA purple), start, goal, moving obstacle
    and goal paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6.0, 4.5))
    _draw_shapes(axes, scenario)
    longest = max(tracks.values(), key=lambda track: len(track["times_s"]))
    times = longest["times_s"]
    for index, obstacle in enumerate(scenario.world.moving_obstacles):
        path_xy = np.array([obstacle.motion.position(t) for t in times])
        axes.plot(*path_xy.T, color="goldenrod", linestyle=":", label="moving obstacle" if index == 0 else None)
        axes.add_patch(plt.Circle(path_xy[-1], obstacle.radius_m, color="goldenrod", alpha=0.5))
    goals = longest["goals"]
    if np.ptp(goals, axis=0).max() > 1e-6:
        axes.plot(*goals.T, color="green", linestyle="--", label="goal path")
    for algorithm, color in PLANNER_COLORS.items():
        if algorithm in tracks:
            axes.plot(*tracks[algorithm]["poses"][:, :2].T, color=color, label=PLANNER_LABELS[algorithm])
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


def write_outputs(rows, tracks, names, out_dir: Path, rates_groups, dropped: Optional[int]) -> str:
    """CSV, markdown and PNGs into ``out_dir``; returns the markdown."""
    images = out_dir / "img"
    images.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out_dir / "results.csv")
    for name in names:
        plot_scenario(load_named(name), {a: tracks[(name, a)] for a in LOCAL_PLANNERS if (name, a) in tracks},
                      images / f"{name}.png")
    text = [rates_table(rates_groups), ""]
    if dropped is not None:
        text.append(f"Random worlds dropped as unsolvable (no free path for a disc of radius "
                    f"{SOLVABLE_INFLATION_M} m): {dropped}.\n")
    text.append(markdown_table(rows))
    markdown = "\n".join(text) + "\n"
    (out_dir / "results.md").write_text(markdown)
    return markdown


DOCS_HEADER = """# Results: APF vs IAPF, headless closed loop

Generated by `evaluate {arguments}` (module `iapf_bringup.evaluate`); do not edit by hand.

Every episode runs the node graph's loop headless (`iapf_bringup.headless`): the Delta-1A lidar model
(6 Hz, 360 beams, 1 % range noise) gives the obstacle points, UWB Tag0/Tag1 fixes (3 anchors, 10 Hz) and
drifting wheel odometry give the fused pose, and `iapf_planner.pipeline.NavigationPipeline` plans at 10 Hz.
Parameters are the run values in `config/*.yaml` (the scenario's `planner_overrides` on top). The planner
never sees ground truth; outcomes are judged on ground truth.

Definitions: `success` = true centre within the scenario's goal tolerance before its timeout;
`collision` = body clearance < 0; `min_surface_m` = smallest distance from the robot centre to an obstacle
surface, below S = 1 m the robot entered the minimum safe collision range (Section 5.1);
`oscillations` = turn-direction reversals above 0.1 rad/s; `compute_ms` = planner pipeline time per step;
`pose_error_rms_m` = fused pose estimate vs truth.

"""


def write_docs(markdown: str, out_dir: Path, docs_dir: Path, names: Sequence[str], arguments: str) -> None:
    images = docs_dir / "img"
    images.mkdir(parents=True, exist_ok=True)
    figures = [name for name in DOC_FIGURES if name in names]
    for name in figures:
        shutil.copyfile(out_dir / "img" / f"{name}.png", images / f"{name}.png")
    gallery = "\n".join(f"![{name}](img/{name}.png)" for name in figures)
    (docs_dir / "results.md").write_text(DOCS_HEADER.format(arguments=arguments) + markdown + "\n## Trajectories "
                                         "(APF red, IAPF blue, IAPF + guidance dark cyan, DWA purple)\n\n"
                                         + gallery + "\n")


def _main(argv: Optional[Sequence[str]]) -> int:
    parser = argparse.ArgumentParser(prog="evaluate", description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenarios", nargs="*", default=list(DEFAULT_SCENARIOS),
                        help="scenario names under config/scenarios/ (default: the paper's five, the arena and "
                             "its ten variants)")
    parser.add_argument("--random", type=int, default=0, metavar="N",
                        help="add N seeded random worlds (seeds 0..N-1), keeping the solvable ones")
    parser.add_argument("--families", nargs="+", default=[], metavar="FAMILY",
                        help=f"add the worlds of these benchmark families ({', '.join(FAMILIES)})")
    add_split_arguments(parser)
    parser.add_argument("--algorithms", nargs="+", default=list(ALGORITHMS), choices=LOCAL_PLANNERS,
                        help="local planners to compare side by side (default: all)")
    parser.add_argument("--jobs", type=int, default=1, choices=(1, 2), help="worker processes")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output directory")
    parser.add_argument("--docs", action="store_true", help="also regenerate docs/results.md and docs/img/")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=name_value,
                        help="planner parameter override (YAML value), e.g. --set distance_factor=power")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    families = family_sets(args.families, args.split, args.limit)
    names = list(args.scenarios) + [name for members in families.values() for name in members]
    for name in names:  # every input checked before the first episode: one line, exit code 2
        load_config(load_named(name), dict(args.set))
    writable_dir(args.out, "--out")
    dropped = None
    random_names: list[str] = []
    if args.random > 0:
        seeds, dropped = solvable_random_seeds(args.random)
        random_names = [f"random_{seed}" for seed in seeds]
    rows, tracks = run_all(names + random_names, args.jobs, not args.no_progress, dict(args.set), args.algorithms)
    groups = {}
    for label, members in (("paper scenarios (Sec. 5)", PAPER_SCENARIOS), ("arena + 10 variants (Sec. 6.4)",
                                                                           ARENA_SCENARIOS),
                           (f"random worlds ({len(random_names)} solvable)", random_names),
                           *((FAMILIES[family].label, members) for family, members in families.items())):
        if set(members) & set(names + random_names):
            groups[label] = success_rates(rows, members, args.algorithms)
    args.out.mkdir(parents=True, exist_ok=True)
    plotted = list(args.scenarios) + [members[0] for members in families.values() if members]
    markdown = write_outputs(rows, tracks, plotted, args.out, groups, dropped)
    print(markdown)
    if args.docs:
        arguments = " ".join(sys.argv[1:] if argv is None else argv)
        write_docs(markdown, args.out, config_file("iapf_planner.yaml").parents[1] / "docs", names, arguments)
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``evaluate`` command: 0, or one line and 2 for bad input, 130 on Ctrl-C."""
    return run_command("evaluate", _main, argv, input_errors=(ScenarioError,))


if __name__ == "__main__":
    sys.exit(main())
