"""The benchmark suite: APF, IAPF, IAPF + global guidance (without and with the site map) and DWA side by
side on the same seeded worlds.

Scenario sets (:func:`suite_sets`): the paper's five simulations (Section 5), the arena and its ten variants
(Section 6.4), and seeded worlds from :mod:`sim_world.random_worlds`: static clutter, U/C traps, corridors,
crowds of moving pedestrians, and for the global guidance (Section 7) mazes, nested traps (traps inside
traps, in clutter) and dead-end corridors (random sets run at the experiment's 0.5 m/s, Section 6.3).
Every world is first checked for a collision-free path of the robot disc on the static map (grid Dijkstra,
:func:`sim_world.metrics.shortest_path_length_m`, inflation = robot radius); a world without one is listed
as ``unsolvable`` and not run. The time budget of a world is at least
:data:`~iapf_bringup.evaluation.harness.BUDGET_FACTOR` times the shortest path at the cruise speed plus
:data:`~iapf_bringup.evaluation.harness.BUDGET_SLACK_S` (its own timeout when that is longer;
:func:`iapf_bringup.evaluation.harness.run_suite`).

Each (world, planner) pair is one episode of the harness (:mod:`iapf_bringup.evaluation.harness`: a headless closed loop
with lidar, UWB and odometry in the loop and the planner node's pipeline with APF, IAPF, IAPF + guidance, IAPF +
guidance seeded with the site map or DWA as local planner), which defines the metrics of a run: success,
collision, timeout, path length, time, minimum body clearance, oscillations, RMS jerk, the BARN score, the path
ratios over the shortest path and over the optimistic-exploration reference, the final distance to the goal,
the longest time without approaching it, whether the planner believed it had reached it, and the guidance's
share of the control period and replan count. The speed section (:func:`iapf_bringup.evaluation.speed.measure_speed`)
times one planner step at 360 and 1440 obstacle points, the batch throughput with 1 and 2 workers (and from it
the headless real-time factor), the IK of both legs per control step, and one in-process run of the whole node
graph (its real-time factor), all in the same run. Tables: :mod:`iapf_bringup.evaluation.report`; pages:
:mod:`iapf_bringup.evaluation.pages`.

Usage: ``benchmark_suite [--quick] [--jobs 2 | --scheduler tcp://HOST:8786] [--results FILE] [--seeds N] [--planners ...] [--out results/suite] [--docs-dir
docs]``; writes ``<docs-dir>/benchmarks.md`` and ``<docs-dir>/img/suite_*.png``. The benchmark families
(:data:`iapf_bringup.evaluation.worlds.FAMILIES`: dense clutter, with moving cylinders, crossing traffic):
``benchmark_suite --families dense crossing_slow [--split training|held_out] [--limit N] [--planners ...]``
writes ``<docs-dir>/families_<split>.md`` with each collision split by how the robot met the obstacle.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

from iapf_common.cli import run_command, writable_dir
from iapf_common.paths import config_file

from iapf_bringup.evaluation.engine import add_engine_arguments, open_engine
from iapf_bringup.evaluation.harness import add_override_arguments, add_results_argument, overrides_of, run_suite
from iapf_bringup.headless import LOCAL_PLANNERS
from iapf_bringup.evaluation.pages import write_family_page, write_suite_page
from iapf_bringup.evaluation.report import family_table, guidance_section, speed_section, summary_table
from iapf_bringup.evaluation.speed import measure_speed
from iapf_bringup.evaluation.worlds import ARENA_SCENARIOS, FAMILIES, PAPER_SCENARIOS, add_split_arguments, family_sets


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


def _run_families(args, command: str) -> int:
    sets = family_sets(args.families, args.split, args.limit)
    with open_engine(args.jobs, args.scheduler) as engine:
        result = run_suite(sets, args.planners, engine, not args.no_progress, log=args.results,
                           planner_overrides=overrides_of(args))
    page = write_family_page(result, sets, args.split, args.docs_dir, command)
    print(family_table(result.rows, sets))
    print(f"wrote {page} ({result.wall_s / 60.0:.1f} min)")
    return 0


def _main(argv: Optional[Sequence[str]]) -> int:
    parser = argparse.ArgumentParser(prog="benchmark_suite", description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one world per set (a smoke run)")
    parser.add_argument("--seeds", type=int, default=10, help="worlds per random set (default 10)")
    add_engine_arguments(parser)
    add_results_argument(parser)
    parser.add_argument("--out", type=Path, default=Path("results/suite"), help="output directory (plots)")
    parser.add_argument("--docs-dir", type=Path, default=config_file("iapf_planner.yaml", "iapf_planner").parents[1] / "docs",
                        help="where benchmarks.md and img/suite_*.png go (default: the repository's docs/)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--families", nargs="+", metavar="FAMILY",
                        help=f"run these benchmark families instead of the suite ({', '.join(FAMILIES)}); "
                             "writes <docs-dir>/families_<split>.md")
    add_split_arguments(parser)
    add_override_arguments(parser)
    parser.add_argument("--planners", nargs="+", default=list(LOCAL_PLANNERS), choices=LOCAL_PLANNERS,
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
    with open_engine(args.jobs, args.scheduler) as engine:
        result = run_suite(sets, args.planners, engine, not args.no_progress, log=args.results,
                           planner_overrides=overrides_of(args))
    figures = measure_speed(args.quick)
    result.wall_s = time.perf_counter() - began
    page = write_suite_page(result, sets, figures, args.docs_dir, args.out, command.strip())
    print(summary_table(result.rows, sets))
    print(guidance_section(result.rows, sets))
    print(speed_section(figures))
    print(f"wrote {page} ({result.wall_s / 60.0:.1f} min)")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The ``benchmark_suite`` command: 0, or one line and 2 for bad input, 130 on Ctrl-C."""
    return run_command("benchmark_suite", _main, argv)


if __name__ == "__main__":
    sys.exit(main())
