"""APF vs IAPF (vs IAPF + guidance vs DWA) on the paper's scenarios, the arena variants and seeded random
worlds (Table 2, Figures 9-18, 27).

The ``evaluate`` command, a front end of the episode harness (:mod:`iapf_bringup.evaluation.harness`: one headless closed
loop per episode, lidar, UWB and wheel odometry in the loop, the planner node's pipeline as controller; the
metrics are defined there). It runs every local planner of :data:`~iapf_bringup.headless.LOCAL_PLANNERS` side by
side on the same worlds (``--algorithms`` picks some): APF, IAPF, IAPF + global guidance on a grid of the scans
(``iapf_guided``) and on a grid seeded with the site map (``iapf_guided_map``, GUIDANCE.md; both with the
guidance grid over the world's bounds, as in the suite) and DWA. Writes a Table-2-style comparison as markdown
and CSV (:mod:`iapf_bringup.evaluation.report`) and one trajectory plot per scenario in the style of Figures 9-18
(:mod:`iapf_bringup.evaluation.plots`) into the output dir; ``--docs`` regenerates ``docs/results.md`` with a few of the
plots copied to ``docs/img/`` (:mod:`iapf_bringup.evaluation.pages`).

``--noise-seeds K ...`` runs every episode once more per noise seed K (the sensors' and the odometry's noise; the
config files' own seed runs as well): a chaotic run, such as the arena's, reaches or misses its goal by a
seed, so a rate over several seeds is the fairer comparison of two versions. The rates then count every run,
the table gains a ``noise_seed`` column and the plots show the config files' seed.

Usage: ``evaluate [--scenarios NAME ...] [--random N] [--algorithms apf iapf iapf_guided iapf_guided_map dwa] [--jobs 2 | --scheduler tcp://HOST:8786]
[--results FILE] [--out results] [--set NAME=VALUE] [--params-file FILE] [--noise-seeds K ...] [--docs]``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Optional, Sequence

from iapf_common.cli import UsageError, run_command, writable_dir
from iapf_common.paths import config_file
from iapf_common.suggest import did_you_mean
from sim_world.scenario import Scenario, ScenarioError, scenario_names

from iapf_bringup.evaluation.engine import Engine, add_engine_arguments, in_this_process, open_engine
from iapf_bringup.evaluation.harness import (Episode, Track, add_override_arguments, add_results_argument, overrides_of,
                                             run_episodes, tracks_of)
from iapf_bringup.headless import LOCAL_PLANNERS, load_config
from iapf_bringup.evaluation.pages import write_results, write_results_docs
from iapf_bringup.evaluation.report import success_rates
from iapf_bringup.evaluation.worlds import (ARENA_SCENARIOS, FAMILIES, PAPER_SCENARIOS, SET_LABELS, add_split_arguments,
                                 family_sets, load_world, solvable_random_seeds)

DEFAULT_SCENARIOS = PAPER_SCENARIOS + ARENA_SCENARIOS
PAPER_ALGORITHMS = ("apf", "iapf")
"""The paper's comparison (Table 2), the default of :func:`run_all`."""


def load_named(name: str) -> Scenario:
    """The world ``name`` (:func:`iapf_bringup.evaluation.worlds.load_world`: a file under config/scenarios/,
    ``random_<seed>`` or ``<generator>_<seed>``, e.g. ``dense_3``); UsageError naming ``--scenarios`` (with "did
    you mean") for an unknown name, ScenarioError for a bad file."""
    try:
        return load_world(name)
    except UsageError as error:
        raise UsageError(f"--scenarios {name}: no such scenario{did_you_mean(name, scenario_names())} "
                         f"({error.__cause__}; or random_<seed>)") from error


def run_all(names: Sequence[str], engine: Engine = in_this_process, progress: bool = True,
            planner_overrides: Optional[dict[str, Any]] = None, algorithms: Sequence[str] = PAPER_ALGORITHMS,
            log: Optional[Path] = None, noise_seeds: Sequence[int] = ()
            ) -> tuple[list[dict[str, Any]], dict[tuple[str, str], Track]]:
    """Rows and tracks (by (world, planner), the config files' noise seed) of every (scenario, algorithm) pair,
    rows in input order, on ``engine``; ``planner_overrides`` go over the config file and the scenario's
    overrides; ``algorithms`` from :data:`~iapf_bringup.headless.LOCAL_PLANNERS` (ValueError for another);
    ``log``: the episode log to resume from and add to (:class:`~iapf_bringup.evaluation.harness.EpisodeLog`);
    ``noise_seeds``: each pair also runs with each of these seeds, after the config files' seed, and its rows
    then carry ``noise_seed`` ("config" for the files' seed)."""
    unknown = [a for a in algorithms if a not in LOCAL_PLANNERS]
    if unknown:
        raise ValueError(f"algorithms must be among {LOCAL_PLANNERS}, got {unknown}")
    episodes = [Episode(name, algorithm, dict(planner_overrides or {}), seed) for name in names
                for algorithm in algorithms for seed in (None, *noise_seeds)]
    outputs = run_episodes(episodes, engine, progress, "episodes", log)
    rows = [output.row for output in outputs]
    if noise_seeds:
        rows = [{**row, "noise_seed": "config" if output.episode.seed is None else output.episode.seed}
                for row, output in zip(rows, outputs)]
    return rows, tracks_of([output for output in outputs if output.episode.seed is None])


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
    parser.add_argument("--algorithms", nargs="+", default=list(LOCAL_PLANNERS), choices=LOCAL_PLANNERS,
                        help="local planners to compare side by side (default: all)")
    add_engine_arguments(parser)
    add_results_argument(parser)
    parser.add_argument("--out", type=Path, default=Path("results"), help="output directory")
    parser.add_argument("--docs", action="store_true", help="also regenerate docs/results.md and docs/img/")
    add_override_arguments(parser)
    parser.add_argument("--noise-seeds", nargs="+", type=int, default=[], metavar="K",
                        help="also run every episode with each of these noise seeds (sensors and odometry; the "
                             "config files' seed runs as well); the rates count every run")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    overrides = overrides_of(args)
    families = family_sets(args.families, args.split, args.limit)
    names = list(args.scenarios) + [name for members in families.values() for name in members]
    for name in names:  # every input checked before the first episode: one line, exit code 2
        load_config(load_named(name), overrides)
    writable_dir(args.out, "--out")
    dropped = None
    random_names: list[str] = []
    if args.random > 0:
        seeds, dropped = solvable_random_seeds(args.random)
        random_names = [f"random_{seed}" for seed in seeds]
    with open_engine(args.jobs, args.scheduler) as engine:
        rows, tracks = run_all(names + random_names, engine, not args.no_progress, overrides, args.algorithms,
                               args.results, args.noise_seeds)
    groups = {}
    for label, members in ((SET_LABELS["paper"], PAPER_SCENARIOS), (SET_LABELS["arena"], ARENA_SCENARIOS),
                           (f"random worlds ({len(random_names)} solvable)", random_names),
                           *((FAMILIES[family].label, members) for family, members in families.items())):
        if set(members) & set(names + random_names):
            groups[label] = success_rates(rows, members, args.algorithms)
    args.out.mkdir(parents=True, exist_ok=True)
    plotted = list(args.scenarios) + [members[0] for members in families.values() if members]
    markdown = write_results(rows, tracks, plotted, args.out, groups, dropped)
    print(markdown)
    if args.docs:
        arguments = " ".join(sys.argv[1:] if argv is None else argv)
        write_results_docs(markdown, args.out, config_file("iapf_planner.yaml", "iapf_planner").parents[1] / "docs", names,
                           arguments)
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``evaluate`` command: 0, or one line and 2 for bad input, 130 on Ctrl-C."""
    return run_command("evaluate", _main, argv, input_errors=(ScenarioError,))


if __name__ == "__main__":
    sys.exit(main())
