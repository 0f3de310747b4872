"""The episode harness of the evaluation tools (``evaluate``, ``benchmark_suite``): an :class:`Episode` in, a
row of metrics and a :class:`Track` out.

An episode names a world (:func:`iapf_bringup.evaluation.worlds.load_world`), a local planner of
:data:`~iapf_bringup.headless.LOCAL_PLANNERS`, planner overrides, a noise seed and a time budget. It runs as one
headless closed loop (:func:`iapf_bringup.headless.run_headless`: lidar, UWB and wheel odometry in the loop, the
planner node's pipeline as controller; the guided planners get the guidance grid over the world's bounds,
:func:`~iapf_bringup.headless.grid_overrides`). :func:`run_episodes` runs many on an execution engine
(:mod:`iapf_bringup.evaluation.engine`: in this process or on a Dask cluster), optionally logging each finished
episode to an :class:`EpisodeLog` so that an interrupted run resumes without redoing finished episodes.

Row metrics (:func:`summarize`; :func:`sim_world.metrics.episode_metrics` plus ours):

* ``success``: the true robot centre came within the scenario's goal tolerance before the timeout (a collision
  ends the run); ``collision``: the body overlapped an obstacle (body clearance < 0); ``timeout``: the time
  budget was used up;
* ``min_clearance_m``: the smallest body clearance; ``min_surface_m``: the smallest distance from the robot
  *centre* to an obstacle surface; below ``S_m`` (Table 1: 1 m) the robot has entered the minimum safe
  collision range S (Section 5.1);
* ``path_length_m``, ``time_s`` (time to goal), ``duration_s``; ``compute_ms_mean`` / ``compute_ms_max``: the
  planner's compute time per step; ``oscillations``: turn-direction reversals above 0.1 rad/s;
  ``jerk_rms_mps3`` / ``command_jerk_rms_mps3``: RMS jerk of the actual and of the commanded linear velocity;
  ``pose_error_rms_m``: the fused pose estimate vs truth (RMS);
* guided runs only (NaN otherwise): ``guidance_pct``, the guidance's share of the control period (grid updates
  + replanning, wall time per step over the period), ``guidance_ms_max``, its longest step, and ``replans``;
* ``final_goal_m``: the final true distance to the goal; ``no_approach_s``: the longest time without a 0.5 m
  approach to the goal (:func:`longest_no_approach_s`: what the planner's unreachable-goal allowance must
  exceed); ``believed_reached``: the planner ended in mode ``reached`` (its fused UWB/odometry estimate within
  its tolerance); ``contact``: how the robot met the obstacle of a collision (:func:`sim_world.metrics.contact_kind`;
  empty without one).

A world's references (:func:`world_references`) add the columns that compare a run with the best one
(:func:`with_references`; :func:`run_suite` runs every solvable world of a set of worlds with each planner,
within :func:`time_budget_s`): ``shortest_m``, the shortest collision-free path of the robot disc on the static map
(grid Dijkstra, :func:`sim_world.metrics.shortest_path_length_m`, inflation = robot radius; inf: the world is
unsolvable); ``optimal_time_s`` (OT), that path at the robot's top speed; ``barn``, the BARN score
``success * OT / clip(AT, 2 OT, 8 OT)`` (:func:`sim_world.metrics.barn_score`); ``path_ratio``, the path length
over the shortest (successes only); ``explore_m``, the optimistic-exploration reference
(:func:`sim_world.metrics.optimistic_exploration_length_m`: an ideal robot with a noise-free lidar of the lidar
node's range that assumes unseen space free and replans, as the guidance does without a map) and
``explore_ratio``, the path length over it (successes only).
"""
from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from iapf_common.cli import name_value
from iapf_common.parameters import load_ros_params_file
from iapf_common.paths import config_file
from iapf_planner.safety.progress import GoalApproachChecker
from sim_world.metrics import (barn_score, contact_kind, episode_metrics, optimistic_exploration_length_m,
                               shortest_path_length_m)
from sim_world.runner import EpisodeResult
from sim_world.scenario import Scenario
from sim_world.world import World

from iapf_bringup.evaluation.engine import Engine, finished_outputs, in_this_process, parallel_map
from iapf_bringup.headless import (GUIDED_PLANNERS, LOCAL_PLANNERS, HeadlessRun, grid_overrides, load_config,
                                   run_headless)
from iapf_bringup.evaluation.worlds import load_world

GRID_RESOLUTION_M = 0.1
"""Cell size of the reference grids (shortest path, exploration reference)."""
BUDGET_FACTOR = 3.0
BUDGET_SLACK_S = 30.0
"""Time budget >= BUDGET_FACTOR x shortest path / cruise speed + BUDGET_SLACK_S (room for a detour)."""


@dataclass(frozen=True)
class Episode:
    """One headless closed loop: the world by name, the local planner, planner overrides (over the config file,
    the scenario's overrides and the guidance grid), the noise seed (None: the config files') and the time
    budget (None: the scenario's timeout)."""

    world: str
    planner: str
    planner_overrides: Mapping[str, Any] = field(default_factory=dict)
    seed: Optional[int] = None
    timeout_s: Optional[float] = None


@dataclass(frozen=True)
class Track:
    """The trajectory of an episode, as the plots draw it: true poses (T, 3), goal positions (T, 2), times (T,)."""

    poses: np.ndarray
    goals_xy: np.ndarray
    times_s: np.ndarray


@dataclass(frozen=True)
class EpisodeOutput:
    """A finished episode: its spec, its row (``world``, ``planner`` and the :func:`summarize` metrics) and its
    track."""

    episode: Episode
    row: dict[str, Any]
    track: Track


def longest_no_approach_s(result: EpisodeResult, approach_m: float) -> float:
    """The longest time (s) the robot went without coming ``approach_m`` closer to the goal than its best
    distance (the planner's unreachable-goal check, :class:`~iapf_planner.safety.progress.GoalApproachChecker`, on the
    true poses): what ``approach_time_allowance_s`` must exceed for the run to keep its goal."""
    checker, longest_s = GoalApproachChecker(approach_m, math.inf), 0.0
    for t_s, xy, goal_xy in zip(result.times_s, result.poses[:, :2], result.goal_positions):
        checker.update(float(t_s), xy, goal_xy)
        longest_s = max(longest_s, float(t_s) - checker.best_t_s)
    return longest_s


def summarize(run: HeadlessRun, world: World) -> dict[str, Any]:
    """The metrics of one episode in ``world`` (see the module docstring)."""
    metrics = episode_metrics(run.result)
    errors = run.pose_errors_m()
    guided = len(run.guidance_times_s) > 0
    dt_s = run.config.planner["control_period_s"]
    return {
        "outcome": metrics.outcome, "success": metrics.success, "collision": metrics.collision,
        "timeout": metrics.outcome == "timeout", "min_clearance_m": metrics.min_clearance_m,
        "min_surface_m": metrics.min_clearance_m + run.result.robot_radius_m,
        "path_length_m": metrics.path_length_m, "time_s": metrics.time_to_goal_s, "duration_s": metrics.duration_s,
        "compute_ms_mean": 1e3 * metrics.mean_compute_time_s, "compute_ms_max": 1e3 * metrics.max_compute_time_s,
        "oscillations": metrics.oscillation_count, "jerk_rms_mps3": metrics.jerk_rms_mps3,
        "command_jerk_rms_mps3": metrics.command_jerk_rms_mps3,
        "pose_error_rms_m": float(np.sqrt(np.nanmean(errors**2))) if np.any(np.isfinite(errors)) else math.nan,
        "guidance_pct": 100.0 * float(np.mean(run.guidance_times_s)) / dt_s if guided else math.nan,
        "guidance_ms_max": 1e3 * float(np.max(run.guidance_times_s)) if guided else math.nan,
        "replans": float(run.replans) if guided else math.nan,
        "final_goal_m": float(np.hypot(*(run.result.poses[-1, :2] - run.result.goal_positions[-1]))),
        "no_approach_s": longest_no_approach_s(run.result, run.config.planner["required_approach_m"]),
        "believed_reached": bool(run.modes) and run.modes[-1] == "reached",
        "contact": contact_kind(run.result, world),
    }


def episode_row(episode: Episode) -> dict[str, Any]:
    """Run ``episode`` and keep its row alone (what a parameter study needs: no track crosses the network)."""
    return run_episode(episode).row


def run_episode(episode: Episode) -> EpisodeOutput:
    """Run ``episode`` (in whichever process the engine chose)."""
    scenario = load_world(episode.world)
    grid = grid_overrides(scenario) if episode.planner in GUIDED_PLANNERS else {}
    run = run_headless(scenario, episode.planner, {**grid, **episode.planner_overrides}, seed=episode.seed,
                       timeout_s=episode.timeout_s)
    row = {"world": episode.world, "planner": episode.planner, **summarize(run, scenario.world)}
    return EpisodeOutput(episode, row, Track(run.result.poses, run.result.goal_positions, run.result.times_s))


class EpisodeLog:
    """Finished episodes as JSON lines, one per episode appended (and flushed) as it finishes, so that an
    interrupted run resumes where it stopped: :meth:`finished` reads back what earlier runs wrote, keyed by
    the episode (a line torn by the interruption is skipped and its episode runs again)."""

    def __init__(self, path: Path):
        self.path = Path(path)

    @staticmethod
    def key(episode: Episode) -> str:
        return json.dumps(dataclasses.asdict(episode), sort_keys=True)

    def finished(self) -> dict[str, EpisodeOutput]:
        outputs = {}
        if not self.path.exists():
            return outputs
        for line in self.path.read_text().splitlines():
            try:
                record = json.loads(line)
                episode = Episode(**record["episode"])
                track = Track(**{name: np.array(values, dtype=float) for name, values in record["track"].items()})
            except (json.JSONDecodeError, KeyError, TypeError):
                continue
            outputs[self.key(episode)] = EpisodeOutput(episode, record["row"], track)
        return outputs

    def append(self, output: EpisodeOutput) -> None:
        track = {name: values.tolist() for name, values in dataclasses.asdict(output.track).items()}
        record = {"episode": dataclasses.asdict(output.episode), "row": output.row, "track": track}
        with self.path.open("ab+") as log:
            torn = log.tell() > 0 and log.seek(-1, 2) >= 0 and log.read(1) != b"\n"
            log.write(("\n" if torn else "").encode() + json.dumps(record, default=_plain).encode() + b"\n")
            log.flush()


def _plain(value: Any) -> Any:
    """numpy scalars as Python numbers (JSON)."""
    return value.item()


def run_episodes(episodes: Sequence[Episode], engine: Engine = in_this_process, progress: bool = False,
                 label: str = "episodes", log: Optional[Path] = None) -> list[EpisodeOutput]:
    """Every episode on ``engine``, in input order, with a progress bar labelled ``label``; with ``log``, the
    episodes an :class:`EpisodeLog` there already holds are not run again, and each finished one is added."""
    store = EpisodeLog(log) if log is not None else None
    done = store.finished() if store is not None else {}
    outputs = [done.get(EpisodeLog.key(episode)) for episode in episodes]
    pending = [index for index, output in enumerate(outputs) if output is None]
    for index, output in finished_outputs(run_episode, [episodes[i] for i in pending], engine, progress, label,
                                          done=len(episodes) - len(pending)):
        outputs[pending[index]] = output
        if store is not None:
            store.append(output)
    return outputs


def tracks_of(outputs: Sequence[EpisodeOutput]) -> dict[tuple[str, str], Track]:
    """The tracks by (world, planner)."""
    return {(output.episode.world, output.episode.planner): output.track for output in outputs}


@dataclass(frozen=True)
class WorldReferences:
    """The best runs a world allows (m, s; see the module docstring); all inf when it is unsolvable."""

    shortest_m: float
    optimal_time_s: float
    explore_m: float = math.nan

    @property
    def solvable(self) -> bool:
        return not math.isinf(self.optimal_time_s)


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

    range_m = float(load_ros_params_file(config_file("lidar_sim.yaml", "uwb_lidar_sim"), "lidar_sim")["range_max_m"])
    return optimistic_exploration_length_m(scenario.world, scenario.robot.start_pose[:2],
                                           scenario.world.goal_position(0.0), scenario.robot.radius_m, range_m,
                                           GRID_RESOLUTION_M)


def world_references(name: str) -> WorldReferences:
    """The references of the world ``name`` (the exploration reference of a solvable world only)."""
    scenario = load_world(name)
    shortest_m, optimal_s = optimal_time_s(scenario)
    return WorldReferences(shortest_m, optimal_s,
                           exploration_reference_m(scenario) if math.isfinite(shortest_m) else math.inf)


def with_references(row: Mapping[str, Any], references: WorldReferences) -> dict[str, Any]:
    """``row`` with the reference columns of its world's ``references`` (see the module docstring)."""
    success, path_m = row["success"], row["path_length_m"]
    return {**row, "shortest_m": references.shortest_m, "optimal_time_s": references.optimal_time_s,
            "barn": barn_score(success, references.optimal_time_s, row["time_s"]),
            "path_ratio": path_m / references.shortest_m if success else math.nan,
            "explore_m": references.explore_m,
            "explore_ratio": path_m / references.explore_m if success else math.nan}


def add_override_arguments(parser) -> None:
    """The ``--params-file`` and ``--set`` options of the tools (argparse ``parser``); :func:`overrides_of`
    reads them."""
    parser.add_argument("--params-file", type=Path, metavar="FILE",
                        help="planner parameters of a ROS parameter file (node iapf_planner, e.g. tune's "
                             "tuned.yaml) over the config file")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=name_value,
                        help="a planner parameter (YAML value) over the config file and --params-file, e.g. "
                             "--set distance_factor=power")


def add_results_argument(parser) -> None:
    """The ``--results FILE`` option: the :class:`EpisodeLog` a run resumes from and adds to."""
    parser.add_argument("--results", type=Path, metavar="FILE",
                        help="episode log (JSON lines): episodes it holds are not run again, each finished one is "
                             "added as it finishes, so an interrupted run started again redoes none")


def overrides_of(args) -> dict[str, Any]:
    """The planner overrides of parsed ``--params-file`` and ``--set`` options (ParameterError for an unreadable
    file)."""
    from_file = load_ros_params_file(args.params_file, "iapf_planner") if args.params_file else {}
    return {**from_file, **dict(args.set)}


def cruise_speed_mps(scenario: Scenario) -> float:
    """The planner's cruising speed in ``scenario``: the planner file, the scenario's robot description and its
    overrides resolved as a headless run resolves them."""
    return float(load_config(scenario).planner["robot_speed_mps"])


def time_budget_s(scenario: Scenario, shortest_m: float) -> float:
    """The episode budget: the scenario's timeout, at least BUDGET_FACTOR x the shortest path at the cruise
    speed + BUDGET_SLACK_S."""
    return max(scenario.timeout_s, BUDGET_FACTOR * shortest_m / cruise_speed_mps(scenario) + BUDGET_SLACK_S)


@dataclass
class SuiteResult:
    """Rows of every run (``set`` and the reference columns added), the unsolvable worlds per set, the tracks by
    (world, planner), wall time."""

    rows: list[dict[str, Any]]
    unsolvable: dict[str, list[str]]
    tracks: dict[tuple[str, str], Track]
    wall_s: float


def run_suite(sets: dict[str, list[str]], planners: Sequence[str] = LOCAL_PLANNERS, engine: Engine = in_this_process,
              progress: bool = True, timeout_s: Optional[float] = None, log: Optional[Path] = None,
              planner_overrides: Optional[Mapping[str, Any]] = None) -> SuiteResult:
    """Every solvable world of ``sets`` with every planner, each within :func:`time_budget_s` (``timeout_s``
    overrides it), on ``engine`` (``log``: the :class:`EpisodeLog` to resume from and add to;
    ``planner_overrides`` go to every episode)."""
    started = time.perf_counter()
    worlds = [(set_name, name) for set_name, names in sets.items() for name in names]
    references = parallel_map(world_references, [name for _, name in worlds], engine, progress, "references")
    episodes, contexts, unsolvable = [], [], {}
    for (set_name, name), world in zip(worlds, references):
        if not world.solvable:
            unsolvable.setdefault(set_name, []).append(name)
            continue
        budget_s = timeout_s if timeout_s is not None else time_budget_s(load_world(name), world.shortest_m)
        episodes += [Episode(name, planner, dict(planner_overrides or {}), timeout_s=budget_s) for planner in planners]
        contexts += [(set_name, world)] * len(planners)
    outputs = run_episodes(episodes, engine, progress, "suite", log)
    rows = [{"set": set_name, **with_references(output.row, world)}
            for output, (set_name, world) in zip(outputs, contexts)]
    return SuiteResult(rows, unsolvable, tracks_of(outputs), time.perf_counter() - started)
