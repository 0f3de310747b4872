"""The benchmark suite: APF, IAPF, IAPF + global guidance (without and with the site map) and DWA side by
side on the same seeded worlds.

Scenario sets (:func:`suite_sets`): the paper's five simulations (Section 5), the arena and its ten variants
(Section 6.4), and seeded worlds from :mod:`sim_world.random_worlds`: static clutter, U/C traps, corridors,
crowds of moving pedestrians, and for the global guidance (Section 7) mazes, nested traps (traps inside
traps, in clutter) and dead-end corridors (random sets run at the experiment's 0.5 m/s, Section 6.3).
Every world is first checked for a collision-free path of the robot disc on the static map (grid Dijkstra,
:func:`sim_world.metrics.shortest_path_length_m`, inflation = robot radius); a world without one is listed
as ``unsolvable`` and not run. The time budget of a world is at least :data:`BUDGET_FACTOR` times the
shortest path at the cruise speed plus :data:`BUDGET_SLACK_S` (its own timeout when that is longer).

Each (world, planner) pair is one headless closed loop (:func:`iapf_bringup.headless.run_headless`: lidar,
UWB and odometry in the loop, the planner node's pipeline with APF, IAPF, IAPF + guidance, IAPF + guidance
seeded with the site map or DWA as local planner). Per run:
success, collision, timeout, path length, time, minimum body clearance, oscillations, RMS jerk of the actual
and the commanded linear velocity, and the BARN score ``success * OT / clip(AT, 2 OT, 8 OT)`` with OT the
shortest path length over the robot's top speed (:func:`sim_world.metrics.barn_score`), the path length
over the shortest path length (``path_ratio``), the path length over the optimistic-exploration reference
(``explore_ratio``: :func:`sim_world.metrics.optimistic_exploration_length_m`, an ideal robot with a
noise-free lidar of the lidar node's range that assumes unseen space free and replans, as the guidance does
without a map), the final true distance to the goal (``final_goal_m``), the longest time without a 0.5 m
approach to the goal (``no_approach_s``, :func:`longest_no_approach_s`: what the planner's unreachable-goal
allowance must exceed) and whether the planner believed it had reached the goal at the end (``believed_reached``: its fused
UWB/odometry estimate within its tolerance), and for the guided runs the guidance's share of the control
period (grid updates + replanning, wall time per step over 0.1 s) and its replan count. The speed section
times one planner step at 360 and 1440 obstacle points, the batch throughput with 1 and 2 workers (and from it
the headless real-time factor), the IK of both legs per control step, and one in-process run of the whole node
graph (its real-time factor), all in the same run.

Usage: ``benchmark_suite [--quick] [--jobs 2] [--seeds N] [--planners ...] [--out results/suite] [--docs-dir
docs]``; writes ``<docs-dir>/benchmarks.md`` and ``<docs-dir>/img/suite_*.png``. The benchmark families
(:data:`iapf_bringup.worlds.FAMILIES`: dense clutter, with moving cylinders, crossing traffic):
``benchmark_suite --families dense crossing_slow [--split training|held_out] [--limit N] [--planners ...]``
writes ``<docs-dir>/families_<split>.md`` with each collision split by how the robot met the obstacle.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from iapf_common.cli import run_command, writable_dir
from iapf_common.paths import config_file
from iapf_planner.dwa import DwaLimits, DwaParams, DwaPlanner
from iapf_planner.params import default_params
from iapf_planner.planner import Planner, PlannerInput
from iapf_planner.progress import GoalApproachChecker
from sim_world.metrics import (barn_score, contact_kind, episode_metrics, optimistic_exploration_length_m,
                               shortest_path_length_m)
from sim_world.scenario import Scenario
from sim_world.world import World

from iapf_bringup import speed
from iapf_bringup.batch import parallel_map
from iapf_bringup.worlds import FAMILIES, add_split_arguments, family_sets, load_world
from iapf_bringup.evaluate import ARENA_SCENARIOS, PAPER_SCENARIOS, plot_scenario
from iapf_bringup.headless import (GUIDED_PLANNERS, LOCAL_PLANNERS, PLANNER_LABELS, grid_overrides, load_config,
                                   run_headless)

PLANNERS = LOCAL_PLANNERS
STEP_PLANNERS = ("apf", "iapf", "dwa")
"""Local planners timed alone in the speed section (IAPF + guidance steps the IAPF; the guidance's own cost
is measured in the episodes, column ``guidance_pct``)."""
GRID_RESOLUTION_M = 0.1
BUDGET_FACTOR = 3.0
BUDGET_SLACK_S = 30.0
"""Time budget >= BUDGET_FACTOR x shortest path / cruise speed + BUDGET_SLACK_S (room for a detour)."""
RANDOM_SETS = ("clutter", "traps", "corridor", "crowd", "maze", "nested", "dead_end")
SET_LABELS = {"paper": "paper scenarios (Sec. 5)", "arena": "arena + 10 variants (Sec. 6.4)",
              "clutter": "random clutter", "traps": "random U/C traps", "corridor": "corridors",
              "crowd": "crowds (moving pedestrians)", "maze": "mazes (5 x 5 cells of 3 m)",
              "nested": "nested U/C traps in clutter", "dead_end": "dead-end corridors"}
PLOT_WORLDS = ("u_trap_5_3", "corridor_0", "crowd_0", "trap_c_1", "maze_0", "nested_u_0", "dead_end_0")


def suite_sets(seeds: int, quick: bool = False) -> dict[str, list[str]]:
    """World names per set; ``seeds`` worlds per random set (traps alternate U and C). ``quick``: one paper
    scenario, one arena variant and one world per random set."""
    if quick:
        return {"paper": ["collision_5_1"], "arena": ["arena_variant_08"], "clutter": ["clutter_0"],
                "traps": ["trap_u_0"], "corridor": ["corridor_0"], "crowd": ["crowd_0"], "maze": ["maze_0"],
                "nested": ["nested_u_0"], "dead_end": ["dead_end_0"]}
    return {"paper": list(PAPER_SCENARIOS), "arena": list(ARENA_SCENARIOS),
            "clutter": [f"clutter_{seed}" for seed in range(seeds)],
            "traps": [f"trap_{'uc'[seed % 2]}_{seed}" for seed in range(seeds)],
            "corridor": [f"corridor_{seed}" for seed in range(seeds)],
            "crowd": [f"crowd_{seed}" for seed in range(seeds)],
            "maze": [f"maze_{seed}" for seed in range(seeds)],
            "nested": [f"nested_{'uc'[seed % 2]}_{seed}" for seed in range(seeds)],
            "dead_end": [f"dead_end_{seed}" for seed in range(seeds)]}


def optimal_time_s(scenario: Scenario) -> tuple[float, float]:
    """``(shortest path length m, optimal time s)`` of the robot disc from start to the goal at t = 0 on the
    static map, at the robot's maximum speed (as BARN: the platform's top speed, not a planner's cruising
    speed); ``inf`` both when no path exists."""
    length = shortest_path_length_m(scenario.world, scenario.robot.start_pose[:2], scenario.world.goal_position(0.0),
                                    scenario.robot.radius_m, GRID_RESOLUTION_M)
    return length, length / scenario.robot.limits.max_speed_mps


def exploration_reference_m(scenario: Scenario) -> float:
    """The optimistic-exploration reference length (m) of ``scenario``: an ideal robot with a noise-free lidar of
    ``lidar_sim``'s ``range_max_m`` (config/lidar_sim.yaml) on the grid of :func:`optimal_time_s`."""
    from iapf_common.parameters import load_ros_params_file

    range_m = float(load_ros_params_file(config_file("lidar_sim.yaml"), "lidar_sim")["range_max_m"])
    return optimistic_exploration_length_m(scenario.world, scenario.robot.start_pose[:2],
                                           scenario.world.goal_position(0.0), scenario.robot.radius_m, range_m,
                                           GRID_RESOLUTION_M)


def _references(name: str) -> tuple[float, float, float]:
    """``(shortest m, optimal time s, exploration reference m)`` of the world ``name`` (all inf: unsolvable)."""
    scenario = load_world(name)
    shortest_m, optimal_s = optimal_time_s(scenario)
    return (shortest_m, optimal_s, exploration_reference_m(scenario) if math.isfinite(shortest_m) else math.inf)


def cruise_speed_mps(scenario: Scenario) -> float:
    """The planner's cruising speed in ``scenario``: the planner file, the scenario's robot description and its
    overrides resolved as a headless run resolves them."""
    return float(load_config(scenario).planner["robot_speed_mps"])


def time_budget_s(scenario: Scenario, shortest_m: float) -> float:
    """The episode budget: the scenario's timeout, at least BUDGET_FACTOR x the shortest path at the cruise
    speed + BUDGET_SLACK_S."""
    return max(scenario.timeout_s, BUDGET_FACTOR * shortest_m / cruise_speed_mps(scenario) + BUDGET_SLACK_S)


def longest_no_approach_s(result, approach_m: float) -> float:
    """The longest time (s) the robot went without coming ``approach_m`` closer to the goal than its best
    distance (the planner's unreachable-goal check, :class:`~iapf_planner.progress.GoalApproachChecker`, on the
    true poses): what ``approach_time_allowance_s`` must exceed for the run to keep its goal."""
    checker, longest_s = GoalApproachChecker(approach_m, math.inf), 0.0
    for t_s, xy, goal_xy in zip(result.times_s, result.poses[:, :2], result.goal_positions):
        checker.update(float(t_s), xy, goal_xy)
        longest_s = max(longest_s, float(t_s) - checker.best_t_s)
    return longest_s


def summarize_run(set_name: str, name: str, planner: str, run, optimal_s: float,
                  shortest_m: float = math.nan, explore_m: float = math.nan,
                  world: Optional[World] = None) -> dict[str, Any]:
    """One row of a run (see the module docstring for the metrics); ``path_ratio`` (path length over
    ``shortest_m``) and ``explore_ratio`` (over ``explore_m``) of a success only, guidance cost and replans of a
    guided run only (NaN otherwise); ``contact`` how a collision happened in ``world``
    (:func:`sim_world.metrics.contact_kind`; empty without a collision or a world)."""
    metrics = episode_metrics(run.result)
    time_s = metrics.time_to_goal_s
    guided = len(run.guidance_times_s) > 0
    dt_s = run.config.planner["control_period_s"]
    return {
        "set": set_name, "world": name, "planner": planner, "outcome": metrics.outcome,
        "success": metrics.success, "collision": metrics.collision, "timeout": metrics.outcome == "timeout",
        "path_length_m": metrics.path_length_m, "time_s": time_s, "min_clearance_m": metrics.min_clearance_m,
        "oscillations": metrics.oscillation_count, "jerk_rms_mps3": metrics.jerk_rms_mps3,
        "command_jerk_rms_mps3": metrics.command_jerk_rms_mps3, "optimal_time_s": optimal_s,
        "barn": barn_score(metrics.success, optimal_s, time_s),
        "compute_ms_mean": 1e3 * metrics.mean_compute_time_s,
        "shortest_m": shortest_m,
        "path_ratio": metrics.path_length_m / shortest_m if metrics.success else math.nan,
        "explore_m": explore_m,
        "explore_ratio": metrics.path_length_m / explore_m if metrics.success else math.nan,
        "guidance_pct": 100.0 * float(np.mean(run.guidance_times_s)) / dt_s if guided else math.nan,
        "guidance_ms_max": 1e3 * float(np.max(run.guidance_times_s)) if guided else math.nan,
        "replans": float(run.replans) if guided else math.nan,
        "final_goal_m": float(np.hypot(*(run.result.poses[-1, :2] - run.result.goal_positions[-1]))),
        "no_approach_s": longest_no_approach_s(run.result, run.config.planner["required_approach_m"]),
        "believed_reached": bool(run.modes) and run.modes[-1] == "reached",
        "contact": contact_kind(run.result, world) if world is not None else "",
    }


def _episode(task: tuple[str, str, str, float, float, float, Optional[float]]) -> tuple[dict[str, Any], np.ndarray]:
    set_name, name, planner, shortest_m, optimal_s, explore_m, timeout_s = task
    scenario = load_world(name)
    overrides = grid_overrides(scenario) if planner in GUIDED_PLANNERS else None
    run = run_headless(scenario, planner, overrides, timeout_s=timeout_s)
    return (summarize_run(set_name, name, planner, run, optimal_s, shortest_m, explore_m, scenario.world),
            run.result.poses)


@dataclasses.dataclass
class SuiteResult:
    """Rows of every run, the unsolvable worlds per set, the trajectories by (world, planner), wall time."""

    rows: list[dict[str, Any]]
    unsolvable: dict[str, list[str]]
    tracks: dict[tuple[str, str], np.ndarray]
    wall_s: float


def run_suite(sets: dict[str, list[str]], planners: Sequence[str] = PLANNERS, jobs: int = 1,
              progress: bool = True, timeout_s: Optional[float] = None) -> SuiteResult:
    """Every solvable world of ``sets`` with every planner, each within :func:`time_budget_s` (``timeout_s``
    overrides it)."""
    started = time.perf_counter()
    worlds = [(set_name, name) for set_name, names in sets.items() for name in names]
    references = parallel_map(_references, [name for _, name in worlds], jobs, progress, "references")
    tasks, unsolvable = [], {}
    for (set_name, name), (shortest_m, optimal_s, explore_m) in zip(worlds, references):
        if math.isinf(optimal_s):
            unsolvable.setdefault(set_name, []).append(name)
            continue
        budget_s = timeout_s if timeout_s is not None else time_budget_s(load_world(name), shortest_m)
        tasks += [(set_name, name, planner, shortest_m, optimal_s, explore_m, budget_s) for planner in planners]
    outputs = parallel_map(_episode, tasks, jobs, progress, "suite")
    rows = [row for row, _ in outputs]
    tracks = {(row["world"], row["planner"]): poses for row, poses in outputs}
    return SuiteResult(rows, unsolvable, tracks, time.perf_counter() - started)


def _mean(values) -> float:
    values = [value for value in values if math.isfinite(value)]
    return float(np.mean(values)) if values else math.nan


def aggregate(rows: Sequence[dict[str, Any]], set_name: str, planner: str) -> dict[str, Any]:
    """Per set and planner: rates over all runs, path length, time and path ratio (mean and largest) over the
    successful runs, the mean and the worst of the per-run minimum clearances, mean oscillations, jerk, BARN
    score and guidance share of the control period over all runs."""
    chosen = [row for row in rows if row["set"] == set_name and row["planner"] == planner]
    won = [row for row in chosen if row["success"]]
    count = len(chosen)

    def rate(key):
        return 100.0 * sum(row[key] for row in chosen) / count if count else math.nan

    clearances = [row["min_clearance_m"] for row in chosen]
    return {
        "runs": count, "success_pct": rate("success"), "collision_pct": rate("collision"),
        "timeout_pct": rate("timeout"), "path_length_m": _mean(row["path_length_m"] for row in won),
        "time_s": _mean(row["time_s"] for row in won), "min_clearance_mean_m": _mean(clearances),
        "min_clearance_worst_m": float(min(clearances)) if clearances else math.nan,
        "oscillations": _mean(row["oscillations"] for row in chosen),
        "jerk_rms_mps3": _mean(row["jerk_rms_mps3"] for row in chosen),
        "barn": _mean(row["barn"] for row in chosen),
        "path_ratio": _mean(row["path_ratio"] for row in won),
        "path_ratio_max": max((row["path_ratio"] for row in won), default=math.nan),
        "guidance_pct": _mean(row["guidance_pct"] for row in chosen),
    }


def ring_points(count: int, rng: np.random.Generator) -> np.ndarray:
    """A lidar-like ring of walls 1.2-2.4 m around the origin (as benchmarks/bench_planner.py)."""
    angles = np.linspace(-np.pi, np.pi, count, endpoint=False)
    ranges = 1.8 + 0.6 * np.sin(3.0 * angles) + rng.normal(0.0, 0.01, count)
    return np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])


def _step_planner(planner: str):
    params = default_params(algorithm="iapf" if planner == "dwa" else planner)
    if planner == "dwa":
        return DwaPlanner(DwaParams.from_values({}), DwaLimits.from_planner_params(params))
    return Planner(params)


def step_costs_ms(point_counts: Sequence[int] = (360, 1440), steps: int = 200) -> dict[int, dict[str, float]]:
    """Median wall time (ms) of one step of each planner on a ring of ``count`` points, per count."""
    rng = np.random.default_rng(0)
    costs = {}
    for count in point_counts:
        points = ring_points(count, rng)
        costs[count] = {}
        for planner in STEP_PLANNERS:
            stepper, times = _step_planner(planner), []
            for k in range(steps):
                inputs = PlannerInput(0.1 * k, np.zeros(2), 0.0, np.array([0.2, 0.0]), np.zeros(2),
                                      np.array([20.0, 1.0]), np.zeros(2), np.zeros(2), points,
                                      np.zeros_like(points), np.zeros_like(points))
                began = time.perf_counter()
                stepper.step(inputs)
                times.append(time.perf_counter() - began)
            costs[count][planner] = 1e3 * float(np.median(times))
    return costs


THROUGHPUT_WORLDS = ("corridor_0", "corridor_1", "crowd_0", "crowd_1", "clutter_0", "clutter_1")
THROUGHPUT_SIM_S = 30.0
GRAPH_SCENARIO = "u_trap_5_3"


def throughput_worlds_per_min(jobs: int, names: Sequence[str] = THROUGHPUT_WORLDS) -> float:
    """Worlds per wall minute: each of ``names`` run for :data:`THROUGHPUT_SIM_S` sim seconds with IAPF."""
    tasks = [("throughput", name, "iapf", math.nan, 1.0, math.nan, THROUGHPUT_SIM_S) for name in names]
    began = time.perf_counter()
    parallel_map(_episode, tasks, jobs, False, "throughput")
    return 60.0 * len(names) / (time.perf_counter() - began)


def _cell(value: Any, digits: int = 2) -> str:
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value)


SUMMARY_COLUMNS = ("runs", "success_pct", "collision_pct", "timeout_pct", "path_length_m", "time_s",
                   "path_ratio", "path_ratio_max", "min_clearance_mean_m", "min_clearance_worst_m", "oscillations",
                   "jerk_rms_mps3", "barn", "guidance_pct")
RUN_COLUMNS = ("set", "world", "planner", "outcome", "path_length_m", "shortest_m", "path_ratio", "explore_m",
               "explore_ratio", "time_s",
               "optimal_time_s", "min_clearance_m", "oscillations", "jerk_rms_mps3", "command_jerk_rms_mps3", "barn",
               "compute_ms_mean", "guidance_pct", "guidance_ms_max", "replans", "final_goal_m", "no_approach_s",
               "believed_reached", "contact")


def approach_margin(rows: Sequence[dict[str, Any]]) -> str:
    """The longest ``no_approach_s`` of a successful run per planner, against the planner's allowance."""
    allowance_s = default_params().approach_time_allowance_s
    parts = []
    for planner in dict.fromkeys(row["planner"] for row in rows):
        won = [row for row in rows if row["planner"] == planner and row["success"]]
        if won:
            worst = max(won, key=lambda row: row["no_approach_s"])
            parts.append(f"{PLANNER_LABELS[planner]} {worst['no_approach_s']:.1f} s ({worst['world']})")
    return (f"Longest time without a 0.5 m approach to the goal in a successful run (the unreachable-goal "
            f"check fails a goal after {allowance_s:.0f} s of it): " + "; ".join(parts) + ".")


def summary_table(result: SuiteResult, sets: dict[str, list[str]]) -> str:
    lines = ["| set | planner | " + " | ".join(SUMMARY_COLUMNS) + " |", "|---|---|" + "---|" * len(SUMMARY_COLUMNS)]
    for set_name in sets:
        for planner in PLANNERS:
            stats = aggregate(result.rows, set_name, planner)
            if stats["runs"]:
                lines.append(f"| {SET_LABELS[set_name]} | {PLANNER_LABELS[planner]} | "
                             + " | ".join(_cell(stats[c], 3 if c == "barn" else 2) for c in SUMMARY_COLUMNS) + " |")
    return "\n".join(lines)


def runs_table(rows: Sequence[dict[str, Any]]) -> str:
    lines = ["| " + " | ".join(RUN_COLUMNS) + " |", "|" + "---|" * len(RUN_COLUMNS)]
    lines += ["| " + " | ".join(_cell(row[c], 3 if c == "barn" else 2) for c in RUN_COLUMNS) + " |" for row in rows]
    return "\n".join(lines)


GUIDANCE_PATH_RATIO_TARGET = 1.15
"""The issue's target: IAPF + guidance paths at most 15 % longer than the shortest grid path."""
LOCALISATION_MISS_M = 0.5
"""A failed run that ended within this of the goal with the planner in mode ``reached`` stopped at the goal
as its fused pose estimate saw it: a localisation miss (true distance > the scenario's tolerance)."""


def guidance_section(rows: Sequence[dict[str, Any]], sets: dict[str, list[str]]) -> str:
    """IAPF + guidance against the issue's target per set and over all: successes, collisions and localisation
    misses (:data:`LOCALISATION_MISS_M`) of the solvable worlds run, path ratio (mean, largest, share within
    :data:`GUIDANCE_PATH_RATIO_TARGET`), the exploration reference over the shortest path and the path over
    the exploration reference (means), guidance share of the control period (mean) and its largest single
    step (ms)."""
    lines = ["| planner | set | worlds | success | collisions | stopped by the goal, believed reached | "
             "path_ratio mean | path_ratio max | within 1.15 | explore_ref / shortest mean | "
             "explore_ratio mean | guidance_pct mean | guidance step max ms | replans mean |",
             "|---|" + "---|" * 13]
    groups = [(SET_LABELS[name], [r for r in rows if r["set"] == name]) for name in sets] + [("all", list(rows))]
    for planner in GUIDED_PLANNERS:
        for label, group in groups:
            guided = [r for r in group if r["planner"] == planner]
            if guided:
                lines.append(_guidance_row(PLANNER_LABELS[planner], label, guided))
    return "\n".join(lines)


def _guidance_row(planner_label: str, set_label: str, guided: Sequence[dict[str, Any]]) -> str:
    won = [r for r in guided if r["success"]]
    within = sum(r["path_ratio"] <= GUIDANCE_PATH_RATIO_TARGET for r in won)
    localised = sum(not r["success"] and r["believed_reached"] and r["final_goal_m"] < LOCALISATION_MISS_M
                    for r in guided)
    return (f"| {planner_label} | {set_label} | {len(guided)} | {len(won)} ({100.0 * len(won) / len(guided):.1f} %) | "
            f"{sum(r['collision'] for r in guided)} | {localised} | "
            f"{_cell(_mean(r['path_ratio'] for r in won), 3)} | "
            f"{_cell(max((r['path_ratio'] for r in won), default=math.nan), 3)} | {within} of {len(won)} | "
            f"{_cell(_mean(r['explore_m'] / r['shortest_m'] for r in guided), 3)} | "
            f"{_cell(_mean(r['explore_ratio'] for r in won), 3)} | "
            f"{_cell(_mean(r['guidance_pct'] for r in guided))} | "
            f"{_cell(max(r['guidance_ms_max'] for r in guided), 1)} | "
            f"{_cell(_mean(r['replans'] for r in guided), 1)} |")


@dataclasses.dataclass
class SpeedFigures:
    """The speed measurements of one suite run (see :func:`measure_speed`)."""

    costs: dict[int, dict[str, float]]
    throughput: dict[int, float]
    throughput_worlds: int
    ik_times_s: np.ndarray
    graph_scenario: str
    graph_sim_s: float
    graph_wall_s: float
    graph_outcome: str


def measure_speed(quick: bool) -> SpeedFigures:
    """Planner step costs, batch throughput, IK cost and the in-process graph's real-time factor, in one go."""
    costs = step_costs_ms(steps=50 if quick else 200)
    names = THROUGHPUT_WORLDS[:2] if quick else THROUGHPUT_WORLDS
    throughput = {jobs: throughput_worlds_per_min(jobs, names) for jobs in (1, 2)}
    ik_times_s = speed.ik_step_times_s(100 if quick else 600)
    graph = speed.in_process_graph_run(GRAPH_SCENARIO)
    outcome = graph.summary["outcome"] if graph.summary else "wall timeout"
    return SpeedFigures(costs, throughput, len(names), ik_times_s, GRAPH_SCENARIO, graph.sim_time_s,
                        graph.wall_time_s, outcome)


def speed_section(figures: SpeedFigures) -> str:
    costs, throughput = figures.costs, figures.throughput
    lines = ["| points | " + " | ".join(f"{p.upper()} ms" for p in STEP_PLANNERS) + " | "
             + " | ".join(f"{p.upper()}/APF" for p in STEP_PLANNERS[1:]) + " |",
             "|---|" + "---|" * (2 * len(STEP_PLANNERS) - 1)]
    for count, by_planner in costs.items():
        lines.append(f"| {count} | " + " | ".join(f"{by_planner[p]:.3f}" for p in STEP_PLANNERS) + " | "
                     + " | ".join(f"{by_planner[p] / by_planner['apf']:.2f}" for p in STEP_PLANNERS[1:]) + " |")
    lines += ["", "| workers | worlds per minute |", "|---|---|"]
    lines += [f"| {jobs} | {rate:.1f} |" for jobs, rate in throughput.items()]
    if 1 in throughput and 2 in throughput:
        lines += ["", f"Speed-up with 2 workers: {throughput[2] / throughput[1]:.2f}x."]
    ik_ms, period_ms = 1e3 * figures.ik_times_s, 1e3 * speed.CONTROL_PERIOD_S
    headless_rtf = throughput[1] * THROUGHPUT_SIM_S / 60.0
    lines += ["", "| what | measured | ratio |", "|---|---|---|",
              f"| IK of both legs per control step (Pinocchio, closed loops, {len(ik_ms)} foot-mode steps) | "
              f"mean {ik_ms.mean():.2f} ms, max {ik_ms.max():.2f} ms | {ik_ms.mean() / period_ms:.1%} / "
              f"{ik_ms.max() / period_ms:.1%} of the {period_ms:.0f} ms control period |",
              f"| whole node graph in one process, {figures.graph_scenario} ({figures.graph_outcome}) | "
              f"{figures.graph_sim_s:.1f} sim s in {figures.graph_wall_s:.1f} wall s | "
              f"{figures.graph_sim_s / figures.graph_wall_s:.1f}x real time |",
              f"| headless closed loop, 1 worker (the throughput run, pool start-up included) | "
              f"{THROUGHPUT_SIM_S:.0f} sim s per world, {throughput[1]:.1f} worlds per min | "
              f"{headless_rtf:.1f}x real time |"]
    return "\n".join(lines)


def plot_scores(result: SuiteResult, sets: dict[str, list[str]], path: Path) -> None:
    """Grouped bars per set: success rate and BARN score of each planner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from iapf_bringup.evaluate import PLANNER_COLORS

    names = [name for name in sets if any(row["set"] == name for row in result.rows)]
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
    width = 0.8 / len(PLANNERS)
    for index, planner in enumerate(PLANNERS):
        stats = [aggregate(result.rows, name, planner) for name in names]
        x = np.arange(len(names)) + (index - 0.5 * (len(PLANNERS) - 1)) * width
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


def plot_trajectories(result: SuiteResult, out_dir: Path) -> list[str]:
    """One trajectory plot per :data:`PLOT_WORLDS` world that was run; returns the file names."""
    written = []
    for name in PLOT_WORLDS:
        tracks = {planner: {"poses": poses, "goals": None, "times_s": None}
                  for (world, planner), poses in result.tracks.items() if world == name}
        if not tracks:
            continue
        scenario = load_world(name)
        longest = max(len(track["poses"]) for track in tracks.values())
        times = scenario.dt_s * np.arange(longest)
        for track in tracks.values():
            track["times_s"], track["goals"] = times, scenario.world.goal_position(times)
        file_name = f"suite_{name}.png"
        plot_scenario(scenario, tracks, out_dir / file_name)
        written.append(file_name)
    return written


PAGE_HEADER = """# Benchmarks: APF vs IAPF vs IAPF + guidance (scans only / with the site map) vs DWA (benchmark suite)

Generated by `{command}` (module `iapf_bringup.suite`) in {wall_min:.1f} min wall time on this machine
(2 shared cores); do not edit by hand.

Every run is the node graph's loop headless (`iapf_bringup.headless`): lidar (Delta-1A model, 6 Hz, 360
beams), UWB and wheel odometry in the loop, `iapf_planner.pipeline.NavigationPipeline` fusing the pose and
turning scans into obstacle points, and the local planner chosen per run: classic APF (Eqs 1-8), IAPF
(the paper's method, `config/iapf_planner.yaml`), IAPF + guidance (the same IAPF attracted to a carrot on a
global path over an online occupancy grid of the scans while the goal is out of clear sight, Section 7's
proposal, `src/iapf_planner/GUIDANCE.md`; `guidance_enabled: true`, the grid laid over the world's bounds,
its edge a wall to the global path), IAPF + guidance + map (the same, the grid seeded at the start with the
site map sim_world publishes on `/map`, as Nav2's static layer: `guidance_use_map: true`) or DWA (Fox,
Burgard, Thrun, "The dynamic window approach to collision avoidance", IEEE RAM 1997; `iapf_planner.dwa`,
default parameters, the same speed, turn-rate and acceleration limits as APF/IAPF).
All five see the same seeded worlds with the same sensor noise; only IAPF + guidance + map is given the map.
The planner runs its default profile, every parameter derived from the world's robot description (the
wheel-foot robot: up to 1 m/s in the paper scenarios, regulated; the arena at its 0.5 m/s, the random sets at
0.5 m/s). The dense-clutter and crossing-traffic families (`benchmark_suite --families ...`) have their own
pages: [families_held_out.md](families_held_out.md).
Time budget per world: its scenario timeout, at least 3 x shortest path / cruise speed + 30 s.

Metrics: `success` = true centre within the goal tolerance before the timeout without collision (a
collision ends the run); `timeout` = time budget used up; path length and time are means over the
successful runs; `min_clearance` = smallest body clearance of a run (mean over runs / worst run);
`oscillations` = turn-direction reversals above 0.1 rad/s; `jerk_rms_mps3` = RMS second difference of the
actual linear velocity over dt^2 (per run, `command_jerk` of the commanded one); `barn` = BARN score

    score = success * OT / clip(AT, 2 * OT, 8 * OT)

(Perille et al., "Benchmarking Metric Ground Navigation", IEEE SSRR 2020; BARN Challenge at ICRA 2022,
Xiao et al., arXiv:2208.10473) with AT the time to goal and OT = shortest collision-free path length of
the robot disc / the robot's top speed (`RobotLimits.max_speed_mps` = 1 m/s, as BARN uses the platform's
top speed; the planners cruise at 0.2 or 0.5 m/s, so a straight run at 0.5 m/s scores about 0.5 and one
at 0.2 m/s about 0.2). The shortest path is an 8-connected grid Dijkstra
(`scipy.sparse.csgraph.dijkstra`, 0.1 m cells) on the static map inflated by the robot radius (0.5 m), to
the goal's position at t = 0; moving obstacles are ignored for OT. A success scores between 0.125 and 0.5.
A world without such a path is `unsolvable`: listed, not run, not counted as a failure. `path_ratio` =
path length / that shortest path (successful runs; mean and largest); it is a known-map bound, which all
but IAPF + guidance + map reach by exploring an unknown map with a 5 m lidar. `guidance_pct` = wall time of the guidance (grid updates of the
step's scans + replanning + target choice) per control step over the 0.1 s period, mean over all steps.
`final_goal_m` = true distance to the goal at the end; `no_approach_s` = the longest time without a 0.5 m
approach to the goal (true poses; the planner fails a goal as unreachable after `approach_time_allowance_s`
of that); `believed_reached` = the planner ended in mode
`reached` (its fused UWB/odometry pose within its 0.1 m tolerance): a failure with both (< 0.5 m) is a
localisation miss (UWB NLOS bias through walls), not a navigation failure, and is still counted as failed.

"""


def write_page(result: SuiteResult, sets: dict[str, list[str]], speed_figures: SpeedFigures, docs_dir: Path,
               out_dir: Path, command: str) -> Path:
    images = docs_dir / "img"
    images.mkdir(parents=True, exist_ok=True)
    out_images = out_dir / "img"
    out_images.mkdir(parents=True, exist_ok=True)
    plot_scores(result, sets, out_images / "suite_scores.png")
    figures = ["suite_scores.png"] + plot_trajectories(result, out_images)
    for figure in figures:
        shutil.copyfile(out_images / figure, images / figure)
    worlds = sum(len(names) for names in sets.values())
    unsolvable = "; ".join(f"{SET_LABELS[s]}: {', '.join(n)}" for s, n in result.unsolvable.items()) or "none"
    text = [PAGE_HEADER.format(command=command, wall_min=result.wall_s / 60.0),
            f"{worlds} worlds, {len(result.rows)} runs. Unsolvable worlds (not run): {unsolvable}.\n",
            "## Per set and planner\n", summary_table(result, sets), "", approach_margin(result.rows), "",
            "![scores](img/suite_scores.png)\n",
            "## IAPF + guidance (scans only / with the site map) against the target\n",
            "Target (issue \"Global guidance for the IAPF\"): success in >= 98 % of the solvable worlds, no "
            "collision, path at most 15 % longer than the shortest grid path.\n", guidance_section(result.rows, sets),
            "", "## Planner speed\n",
            "Median wall time of one planner step on a lidar-like ring of points (all within R0), and headless "
            f"worlds per wall minute ({speed_figures.throughput_worlds} worlds, {THROUGHPUT_SIM_S:.0f} s of sim time "
            "each, IAPF) with 1 and 2 worker processes; then the IK cost and the real-time factors, measured "
            "in the same run.\n", speed_section(speed_figures), "",
            "## Trajectories (APF red, IAPF blue, IAPF + guidance dark cyan, with the map dark green, DWA "
            "purple)\n",
            "\n".join(f"![{f}](img/{f})" for f in figures[1:]), "",
            "## Every run\n", runs_table(result.rows), ""]
    page = docs_dir / "benchmarks.md"
    page.write_text("\n".join(text))
    return page


CONTACT_KINDS = ("toward", "away", "stopped", "static")


def family_table(rows: Sequence[dict[str, Any]], sets: dict[str, list[str]]) -> str:
    """Per family and planner: runs, success and collision rates, collisions by how the robot met the obstacle
    (:func:`sim_world.metrics.contact_kind`), timeouts, mean BARN score, mean path ratio and time of the
    successes, worst minimum clearance."""
    lines = ["| family | planner | runs | success % | collision % | contacts toward / away / stopped / static | "
             "timeout % | BARN mean | path_ratio mean | time_s mean | min clearance worst m |",
             "|---|---|" + "---|" * 9]
    for set_name in sets:
        for planner in PLANNERS:
            chosen = [row for row in rows if row["set"] == set_name and row["planner"] == planner]
            if not chosen:
                continue
            stats = aggregate(rows, set_name, planner)
            contacts = " / ".join(str(sum(row["contact"] == kind for row in chosen)) for kind in CONTACT_KINDS)
            lines.append(f"| {FAMILIES[set_name].label} | {PLANNER_LABELS[planner]} | {stats['runs']} | "
                         f"{_cell(stats['success_pct'], 1)} | {_cell(stats['collision_pct'], 1)} | {contacts} | "
                         f"{_cell(stats['timeout_pct'], 1)} | {_cell(stats['barn'], 3)} | "
                         f"{_cell(stats['path_ratio'])} | {_cell(stats['time_s'])} | "
                         f"{_cell(stats['min_clearance_worst_m'])} |")
    return "\n".join(lines)


FAMILY_PAGE_HEADER = """# Benchmark families, {split} seeds

Generated by `{command}` (module `iapf_bringup.suite`) in {wall_min:.1f} min wall time on this machine
(2 shared cores); do not edit by hand. Families and seed splits: `iapf_bringup.worlds.FAMILIES`; defaults are
chosen on the `training` seeds and reported on the disjoint `held_out` seeds. Each run is the headless closed
loop (lidar, UWB and odometry in the loop) with the default planner parameters derived from the world's robot
description; nothing is tuned per world or family. A collision ends a run. Contacts: the robot's velocity at the
first contact had a component toward the moving obstacle (`toward`), away from it (`away`), the robot was below
0.05 m/s (`stopped`), or the obstacle hit was static (`static`).
"""


def write_family_page(result: SuiteResult, sets: dict[str, list[str]], split: str, docs_dir: Path,
                      command: str) -> Path:
    """``<docs_dir>/families_<split>.md``: the family table and every run."""
    worlds = sum(len(names) for names in sets.values())
    unsolvable = "; ".join(f"{s}: {', '.join(n)}" for s, n in result.unsolvable.items()) or "none"
    text = [FAMILY_PAGE_HEADER.format(split=split, command=command, wall_min=result.wall_s / 60.0),
            f"{worlds} worlds, {len(result.rows)} runs. Unsolvable worlds (not run): {unsolvable}.\n",
            family_table(result.rows, sets), "", "## Every run\n", runs_table(result.rows), ""]
    page = docs_dir / f"families_{split}.md"
    page.write_text("\n".join(text))
    return page


def _run_families(args, command: str) -> int:
    sets = family_sets(args.families, args.split, args.limit)
    result = run_suite(sets, args.planners, args.jobs, not args.no_progress)
    page = write_family_page(result, sets, args.split, args.docs_dir, command)
    print(family_table(result.rows, sets))
    print(f"wrote {page} ({result.wall_s / 60.0:.1f} min)")
    return 0


def _main(argv: Optional[Sequence[str]]) -> int:
    parser = argparse.ArgumentParser(prog="benchmark_suite", description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one world per set (a smoke run)")
    parser.add_argument("--seeds", type=int, default=10, help="worlds per random set (default 10)")
    parser.add_argument("--jobs", type=int, default=1, choices=(1, 2), help="worker processes")
    parser.add_argument("--out", type=Path, default=Path("results/suite"), help="output directory (plots)")
    parser.add_argument("--docs-dir", type=Path, default=config_file("iapf_planner.yaml").parents[1] / "docs",
                        help="where benchmarks.md and img/suite_*.png go (default: the repository's docs/)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--families", nargs="+", metavar="FAMILY",
                        help=f"run these benchmark families instead of the suite ({', '.join(FAMILIES)}); "
                             "writes <docs-dir>/families_<split>.md")
    add_split_arguments(parser)
    parser.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS,
                        help="planners to run (default: all)")
    args = parser.parse_args(argv)
    if args.seeds < 1 or (args.limit is not None and args.limit < 1):
        parser.error("--seeds and --limit must be >= 1")
    writable_dir(args.out, "--out")  # checked before the hour of runs, not after it
    writable_dir(args.docs_dir, "--docs-dir")
    command = "benchmark_suite " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.families:
        return _run_families(args, command.strip())
    began = time.perf_counter()
    sets = suite_sets(args.seeds, args.quick)
    result = run_suite(sets, args.planners, args.jobs, not args.no_progress)
    figures = measure_speed(args.quick)
    result.wall_s = time.perf_counter() - began
    page = write_page(result, sets, figures, args.docs_dir, args.out, command.strip())
    print(summary_table(result, sets))
    print(guidance_section(result.rows, sets))
    print(speed_section(figures))
    print(f"wrote {page} ({result.wall_s / 60.0:.1f} min)")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``benchmark_suite`` command: 0, or one line and 2 for bad input, 130 on Ctrl-C."""
    return run_command("benchmark_suite", _main, argv)


if __name__ == "__main__":
    sys.exit(main())
