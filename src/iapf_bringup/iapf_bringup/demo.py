"""``make demo``: the Section 6 experiment arena end to end, recorded, and turned into a Rerun trace.

Starts the whole graph as separate processes (sim_world, lidar_sim, uwb_sim, iapf_planner,
hybrid_leg_kinematics, bag_recorder) on the experiment arena (15.5 m x 25 m, start (10, 0), goal (5, 21),
0.5 m/s, a pedestrian at 0.3 m/s), records every topic to ``bags/<run>/`` (MCAP, rosbag2 layout), converts
the bag to ``bags/<run>.rrd`` and prints the outcome and how to open both.

The planner is the IAPF with the global guidance (Section 7's proposal, ``src/iapf_planner/GUIDANCE.md``), the
configuration this project recommends; ``--no-guidance`` runs the paper's IAPF alone, which in the arena is
on a knife edge (README, "Status": it reaches the goal headless and in-process, and in 6 of 10 process-graph
runs since the sensors joined the lockstep; the other 4 left the unwalled arena), ``--algorithm apf`` the
classic APF.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Sequence

from iapf_bringup.bags.bag_to_rrd import convert, how_to_open
from iapf_bringup.launch.launch_graph import guidance_overrides, run
from iapf_common.cli import run_command
from sim_world.scenario import ScenarioError


def _main(argv: Sequence[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="experiment_arena")
    parser.add_argument("--algorithm", choices=("apf", "iapf"), default="iapf")
    parser.add_argument("--no-guidance", action="store_true", help="the IAPF alone, without the global guidance")
    parser.add_argument("--record-dir", default="bags")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (none on a non-tty either)")
    args = parser.parse_args(argv)
    guided = args.algorithm == "iapf" and not args.no_guidance
    label = f"{args.algorithm}_guided" if guided else args.algorithm
    bag_name = f"{Path(args.scenario).stem}_{label}_{time.strftime('%Y%m%d-%H%M%S')}"
    summary = run(args.scenario, args.algorithm, record_dir=args.record_dir, bag_name=bag_name,
                  planner_overrides=guidance_overrides(args.scenario) if guided else None,
                  progress=False if args.no_progress else None)
    bag_dir = Path(args.record_dir) / bag_name
    rrd_path = Path(args.record_dir) / f"{bag_name}.rrd"
    print("\n=== demo outcome ===")
    print(json.dumps(summary, indent=2))
    if (bag_dir / "metadata.yaml").is_file():
        print(f"rerun trace: {convert(bag_dir, rrd_path)}")
        print(how_to_open(bag_dir, rrd_path))
    return summary["exit_code"]


def main(argv: Sequence[str] | None = None) -> int:
    """``make demo``; the exit code of the run (README, "Exit codes")."""
    return run_command("demo", _main, argv, input_errors=(ScenarioError,))


if __name__ == "__main__":
    sys.exit(main())
