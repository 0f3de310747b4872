"""Start the whole graph for a scenario as separate processes, like ``ros2 launch`` would.

Each node runs as ``python -m <module> --ros-args --params-file config/<node>.yaml -p ...`` in its own
process group, on a ROS domain claimed for this run with localhost-only discovery (parallel runs never meet).
The run ends when sim_world ends the episode (goal reached, collision or timeout); the other nodes then get
SIGINT, as ``ros2 launch`` sends on Ctrl-C. The episode summary sim_world writes is printed, with every
node's exit code.

    launch_graph --scenario experiment_arena --algorithm iapf --record-dir bags
    launch_graph --scenario experiment_arena --guidance --no-record     # IAPF + global guidance (Section 7)
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from iapf_common.dds import DomainClaim, isolated_environment
from iapf_bringup.graph import NodeLaunch, graph
from iapf_bringup.headless import grid_overrides
from sim_world.scenario import load_scenario, resolve_scenario_path

EXIT_GOAL_NOT_REACHED = 3


def _pump(name: str, stream, sink) -> None:
    for line in stream:
        sink.write(f"[{name}] {line}")
        sink.flush()


def start_node(node: NodeLaunch, env: dict[str, str], sink=sys.stdout,
               prefix: Sequence[str] = ()) -> subprocess.Popen:
    """Start one node as a process in a session of its own, its output prefixed with its name.

    ``prefix`` goes before the command (e.g. ``ip netns exec NS`` to run the node in a network namespace);
    starting a node again after it died is a restart with the same command line.
    """
    process = subprocess.Popen([*prefix, *node.command(sys.executable)], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, start_new_session=True)
    threading.Thread(target=_pump, args=(node.name, process.stdout, sink), daemon=True).start()
    return process


def start(nodes: Sequence[NodeLaunch], env: dict[str, str], sink=sys.stdout,
          prefix: Sequence[str] = ()) -> dict[str, subprocess.Popen]:
    """Start every node as a process (:func:`start_node`); returns name -> process."""
    return {node.name: start_node(node, env, sink, prefix) for node in nodes}


def stop(processes: dict[str, subprocess.Popen], grace_s: float = 10.0) -> None:
    """SIGINT every running process group, then SIGKILL what is left after ``grace_s``."""
    for process in processes.values():
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGINT)
    deadline = time.monotonic() + grace_s
    for process in processes.values():
        try:
            process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def episode_graph(scenario: str, summary_path: Path, algorithm: str = "iapf", drive: str = "joint_commands",
                  record_dir: str | None = None, bag_name: str = "", planner_overrides: Mapping[str, Any] | None = None,
                  sim_overrides: Mapping[str, Any] | None = None, rerun_rrd: str | None = None) -> list[NodeLaunch]:
    """The graph of one episode as processes: the scenario's planner overrides (then ``planner_overrides``),
    sim_world writing its summary to ``summary_path`` and shutting down at the episode end."""
    path = resolve_scenario_path(scenario)
    return graph(str(path), algorithm, drive, record_dir, bag_name,
                 planner_overrides={**load_scenario(path).planner_overrides, **(planner_overrides or {})},
                 sim_overrides={"summary_path": str(summary_path), "shutdown_on_episode_end": True,
                                **(sim_overrides or {})}, rerun_rrd=rerun_rrd)


def guidance_overrides(scenario: str) -> dict[str, Any]:
    """Planner values of IAPF + global guidance with its grid laid over ``scenario``'s bounds (as the suite and
    the evaluation run it: the bounds' edge is a wall to the global path)."""
    return {"guidance_enabled": True, **grid_overrides(load_scenario(resolve_scenario_path(scenario)))}


def run(scenario: str, algorithm: str = "iapf", drive: str = "joint_commands", record_dir: str | None = "bags",
        bag_name: str = "", real_time_factor: float = 0.0, wall_timeout_s: float = 600.0, sink=sys.stdout,
        domain_id: int | None = None, planner_overrides: Mapping[str, Any] | None = None,
        rerun_rrd: str | None = None) -> dict:
    """Run one episode of ``scenario`` through the process graph and return sim_world's summary.

    ``domain_id`` None claims a free ROS domain for the run; a caller that holds one (to watch the run) passes it.
    ``planner_overrides`` go over the scenario's planner values (e.g. :func:`guidance_overrides`).
    ``rerun_rrd`` also runs the live Rerun bridge, saving to that .rrd (see :func:`iapf_bringup.graph.graph`).
    """
    claim = DomainClaim() if domain_id is None else None
    domain_id = claim.domain_id if claim else domain_id
    with tempfile.TemporaryDirectory() as scratch:
        summary_path = Path(scratch) / "summary.json"
        nodes = episode_graph(scenario, summary_path, algorithm, drive, record_dir, bag_name, planner_overrides,
                              sim_overrides={"real_time_factor": real_time_factor}, rerun_rrd=rerun_rrd)
        env = isolated_environment(domain_id)
        sink.write(f"launch_graph: {len(nodes)} nodes on ROS_DOMAIN_ID={domain_id}: "
                   f"{', '.join(node.name for node in nodes)}\n")
        processes = start(nodes, env, sink)
        try:
            processes["sim_world"].wait(wall_timeout_s)
        except subprocess.TimeoutExpired:
            sink.write(f"launch_graph: no episode end within {wall_timeout_s} s of wall time\n")
        finally:
            stop(processes)
            if claim:
                claim.release()
        if not summary_path.is_file():
            raise RuntimeError("sim_world wrote no episode summary; see its log above")
        summary = json.loads(summary_path.read_text())
        summary["node_exit_codes"] = {name: process.returncode for name, process in processes.items()}
        return summary


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="experiment_arena", help="name under config/scenarios or a path")
    parser.add_argument("--algorithm", choices=("apf", "iapf"), default="iapf")
    parser.add_argument("--guidance", action="store_true",
                        help="IAPF + global guidance (guidance_enabled, grid over the scenario's bounds)")
    parser.add_argument("--drive", choices=("joint_commands", "cmd_vel"), default="joint_commands")
    parser.add_argument("--record-dir", default="bags", help="MCAP output directory")
    parser.add_argument("--bag-name", default="", help="bag directory name (default: rosbag2_<date>-<time>)")
    parser.add_argument("--no-record", action="store_true", help="do not start the recorder")
    parser.add_argument("--rerun", metavar="RRD", default=None,
                        help="also run the live Rerun bridge, saving to this .rrd (ending in /: a dated name there)")
    parser.add_argument("--real-time-factor", type=float, default=0.0, help="0 runs as fast as the graph allows")
    parser.add_argument("--wall-timeout-s", type=float, default=600.0)
    args = parser.parse_args(argv)
    if args.guidance and args.algorithm != "iapf":
        parser.error("--guidance guides the IAPF: use it with --algorithm iapf")
    summary = run(args.scenario, args.algorithm, args.drive, None if args.no_record else args.record_dir,
                  args.bag_name, args.real_time_factor, args.wall_timeout_s,
                  planner_overrides=guidance_overrides(args.scenario) if args.guidance else None, rerun_rrd=args.rerun)
    print(json.dumps(summary, indent=2))
    sys.exit(0 if summary.get("reached_goal") else EXIT_GOAL_NOT_REACHED)


if __name__ == "__main__":
    main()
