"""Start the whole graph for a scenario as separate processes, like ``ros2 launch`` would.

Each node runs as ``python -m <module> --ros-args --params-file config/<node>.yaml -p ...`` in its own
process group, on a ROS domain claimed for this run with localhost-only discovery (parallel runs never meet).
Everything the command line names is checked first (scenario, parameters, the recording's directory and
bag name): a problem is one line and exit code 2 before any node starts. The run ends when sim_world ends the
episode (goal reached, collision, out of bounds, timeout, or the planner declaring the goal failed); the other
nodes then get SIGINT, as ``ros2 launch`` sends on Ctrl-C. A node's exit is reported at once; a required node
(every node, unless ``--respawn`` names it) that dies ends the episode, as ``ros2 launch`` users know from
``on_exit=Shutdown()``; a respawned node is started again with the same command line. The episode summary is
printed, with every node's exit code; the exit code says how the run ended (README, "Exit codes").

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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

from iapf_common.cli import (EXIT_GOAL_FAILED, EXIT_GOAL_NOT_REACHED, EXIT_NODE_FAILED, EXIT_OK, EXIT_USAGE,
                             UsageError, run_command, writable_dir, writable_file)
from iapf_common.dds import DomainClaim, isolated_environment
from iapf_common.parameters import load_ros_params_file, validate
from iapf_common.params_files import check_graph_sections
from iapf_common.paths import config_file
from iapf_common.suggest import did_you_mean
from iapf_bringup.launch.graph import NodeLaunch, graph
from iapf_bringup.launch.graph_probe import GroundTruthProbe, TruthSample
from iapf_bringup.headless import grid_overrides, load_config
from iapf_bringup.bags.recorder import default_bag_name
from sim_world.params import SIM_WORLD_PARAMETERS, SIM_WORLD_RULES
from sim_world.scenario import Scenario, ScenarioError, load_scenario, resolve_scenario_path

POLL_PERIOD_S = 0.1
OUTCOME_EXIT_CODES = {"goal_reached": EXIT_OK, "goal_failed": EXIT_GOAL_FAILED}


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


def exit_description(code: int) -> str:
    """``exit code 2`` / ``exit code -9, SIGKILL`` (a negative code is the signal that ended the process)."""
    if code < 0:
        try:
            return f"exit code {code}, {signal.Signals(-code).name}"
        except ValueError:
            return f"exit code {code}"
    return f"exit code {code}"


def episode_graph(scenario: str, summary_path: Path, algorithm: str = "iapf", drive: str = "joint_commands",
                  record_dir: str | None = None, bag_name: str = "", planner_overrides: Mapping[str, Any] | None = None,
                  sim_overrides: Mapping[str, Any] | None = None, rerun_rrd: str | None = None,
                  robot: str | None = None) -> list[NodeLaunch]:
    """The graph of one episode as processes: the scenario's planner overrides (then ``planner_overrides``),
    sim_world writing its summary to ``summary_path`` and shutting down at the episode end; ``robot`` the robot
    description (default the scenario's)."""
    path = resolve_scenario_path(scenario)
    return graph(str(path), algorithm, drive, record_dir, bag_name,
                 planner_overrides={**load_scenario(path).planner_overrides, **(planner_overrides or {})},
                 sim_overrides={"summary_path": str(summary_path), "shutdown_on_episode_end": True,
                                **(sim_overrides or {})}, rerun_rrd=rerun_rrd, robot=robot)


def guidance_overrides(scenario: str) -> dict[str, Any]:
    """Planner values of IAPF + global guidance with its grid laid over ``scenario``'s bounds (as the suite and
    the evaluation run it: the bounds' edge is a wall to the global path)."""
    return {"guidance.enabled": True, **grid_overrides(load_scenario(resolve_scenario_path(scenario)))}


def recording_bag_name(record_dir: str, bag_name: str) -> str:
    """The bag name a recording will use (rosbag2's dated default for ``""``), once ``record_dir`` is known to be
    writable and holds no bag of that name: UsageError otherwise, before anything starts (``ros2 bag record``
    refuses an existing output directory too)."""
    name = bag_name or default_bag_name()
    directory = writable_dir(record_dir, "--record-dir")
    if (directory / name).exists():
        raise UsageError(f"bag {directory / name} exists: choose another --bag-name (a bag is never overwritten)")
    return name


def check_inputs(scenario: str, planner_overrides: Mapping[str, Any], sim_overrides: Mapping[str, Any],
                 robot: str | None = None) -> Scenario:
    """Load the scenario and validate the values this run gives the planner and sim_world (ScenarioError,
    FileNotFoundError or ParameterError naming the problem), so a typo fails before any process starts."""
    loaded = load_scenario(resolve_scenario_path(scenario))
    load_config(loaded, planner_overrides, robot=robot)
    sim_file = load_ros_params_file(config_file("sim_world.yaml", "sim_world"), "sim_world")
    validate(SIM_WORLD_PARAMETERS, {**sim_file, **sim_overrides}, SIM_WORLD_RULES)
    return loaded


@dataclass
class NodeExit:
    """A node's exit as the launcher saw it: when (wall s since the start) and with which code."""

    name: str
    code: int
    wall_s: float
    respawned: bool = False


@dataclass
class Supervision:
    """How the supervision loop ended: the exit of a required node (None: sim_world ended the episode), or the
    wall timeout."""

    failure: Optional[NodeExit] = None
    timed_out: bool = False


class GraphSupervisor:
    """Starts the nodes, reports every exit at once, restarts the ``respawn`` ones, and ends the run when
    sim_world exits (the episode end) or a required node dies."""

    def __init__(self, nodes: Sequence[NodeLaunch], env: dict[str, str], sink, respawn: Sequence[str] = (),
                 respawn_delay_s: float = 1.0):
        self.nodes = {node.name: node for node in nodes}
        unknown = sorted(set(respawn) - set(self.nodes) - {"sim_world"})
        if unknown or "sim_world" in respawn:
            names = sorted(set(self.nodes) - {"sim_world"})
            raise UsageError(f"--respawn {' '.join(unknown) or 'sim_world'}: not a respawnable node of this graph "
                             f"(have {', '.join(names)}){did_you_mean((unknown or [''])[0], names)}")
        self.env, self.sink, self.respawn, self.respawn_delay_s = env, sink, set(respawn), respawn_delay_s
        self.processes: dict[str, subprocess.Popen] = {}
        self._started = time.monotonic()
        self._restart_at: dict[str, float] = {}

    def start(self) -> None:
        self.processes = start(list(self.nodes.values()), self.env, self.sink)

    def _report(self, text: str) -> None:
        self.sink.write(f"launch_graph: {text}\n")
        self.sink.flush()

    def watch(self, wall_timeout_s: float, on_poll=lambda: None) -> Supervision:
        """Until sim_world exits, a required node dies or ``wall_timeout_s`` passes."""
        seen = Supervision()
        deadline = self._started + wall_timeout_s
        while True:
            for name, process in list(self.processes.items()):
                if name in self._restart_at or process.poll() is None:
                    continue
                event = NodeExit(name, process.returncode, time.monotonic() - self._started, name in self.respawn)
                if name == "sim_world":  # the episode's end (a non-zero code is reported with the summary)
                    return seen
                self._report(f"{name} exited ({exit_description(event.code)}) at {event.wall_s:.1f} s"
                             + ("; respawning it" if event.respawned and event.code != EXIT_USAGE else ""))
                if not event.respawned or event.code == EXIT_USAGE:
                    seen.failure = event
                    return seen
                self._restart_at[name] = time.monotonic() + self.respawn_delay_s
            for name, at in list(self._restart_at.items()):
                if time.monotonic() >= at:
                    del self._restart_at[name]
                    self.processes[name] = start_node(self.nodes[name], self.env, self.sink)
            on_poll()
            if time.monotonic() >= deadline:
                seen.timed_out = True
                return seen
            try:
                self.processes["sim_world"].wait(POLL_PERIOD_S)
            except subprocess.TimeoutExpired:
                pass

    def stop(self) -> None:
        stop(self.processes)

    def exit_codes(self) -> dict[str, int]:
        return {name: process.returncode for name, process in self.processes.items()}


class Progress:
    """Sim time and the true distance to the goal on a progress bar (tqdm on ``file``, stderr by default; off
    for a non-tty or ``enabled=False``); ``latest()`` gives the newest ground-truth sample (or None)."""

    def __init__(self, scenario: Scenario, latest: Callable[[], Optional[TruthSample]], enabled: Optional[bool],
                 file=None):
        from tqdm import tqdm

        file = file or sys.stderr
        self.bar = tqdm(total=round(scenario.timeout_s), unit="sim s", desc="episode", file=file,
                        disable=(not file.isatty()) if enabled is None else not enabled,
                        bar_format="{desc}: {n:.1f}/{total} sim s |{bar}| {postfix} [{elapsed}]")
        self.world = scenario.world
        self.latest = latest

    def write(self, text: str) -> None:
        """A line of node output, above the bar."""
        if self.bar.disable:
            sys.stdout.write(text)
        else:
            self.bar.write(text.rstrip("\n"), file=sys.stdout)

    def flush(self) -> None:
        sys.stdout.flush()

    def update(self) -> None:
        latest = self.latest()
        if latest is None:
            return
        goal_x, goal_y = self.world.goal_position(latest.t_s)
        self.bar.n = min(latest.t_s, self.bar.total)
        self.bar.set_postfix_str(f"goal {((latest.x_m - goal_x) ** 2 + (latest.y_m - goal_y) ** 2) ** 0.5:.2f} m")

    def close(self) -> None:
        self.bar.close()


def _summary(summary_path: Path, supervision: Supervision, exit_codes: dict[str, int]) -> dict:
    """sim_world's summary (an ``aborted`` one when the run was ended early), the node exit codes, the exit
    code of the run."""
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {"outcome": "no_summary"}
    summary["node_exit_codes"] = exit_codes
    failed = {name: code for name, code in exit_codes.items() if code != 0}
    if supervision.failure is not None:
        event = supervision.failure
        summary["outcome"] = f"node_failed: {event.name} ({exit_description(event.code)})"
    elif supervision.timed_out:
        summary["outcome"] = "wall_timeout"
    exit_code = OUTCOME_EXIT_CODES.get(summary["outcome"], EXIT_GOAL_NOT_REACHED)
    if supervision.failure is not None or failed:
        exit_code = EXIT_USAGE if EXIT_USAGE in failed.values() else EXIT_NODE_FAILED
    summary["exit_code"] = exit_code
    return summary


def run(scenario: str, algorithm: str = "iapf", drive: str = "joint_commands", record_dir: str | None = "bags",
        bag_name: str = "", real_time_factor: float = 0.0, wall_timeout_s: float = 600.0, sink=None,
        domain_id: int | None = None, planner_overrides: Mapping[str, Any] | None = None,
        rerun_rrd: str | None = None, respawn: Sequence[str] = (), respawn_delay_s: float = 1.0,
        params_file: str | None = None, progress: Optional[bool] = False, trajectory: str | None = None,
        sim_overrides: Mapping[str, Any] | None = None, robot: str | None = None) -> dict:
    """Run one episode of ``scenario`` through the process graph and return sim_world's summary with
    ``node_exit_codes`` and ``exit_code`` (README, "Exit codes").

    The inputs are checked before anything starts (UsageError, ScenarioError, ParameterError, FileNotFoundError).
    ``domain_id`` None claims a free ROS domain for the run; a caller that holds one (to watch the run) passes it.
    ``planner_overrides`` go over the scenario's planner values (e.g. :func:`guidance_overrides`).
    ``rerun_rrd`` also runs the live Rerun bridge, saving to that .rrd (see :func:`iapf_bringup.launch.graph.graph`).
    ``respawn``: nodes restarted ``respawn_delay_s`` after they exit (every other node is required).
    ``params_file``: a params file shared by the graph (each node also reads its own section of it, after its
    config file); a section that matches no node is refused. ``progress``: the progress bar (None: on a tty).
    ``trajectory``: sim_world writes the true pose at every step there (CSV). ``sim_overrides``: more sim_world
    values (e.g. ``{"lockstep": False}``). ``robot``: the robot description every node gets (a name under
    config/robots/ or a file; default the scenario's).
    """
    overrides = {**load_scenario(resolve_scenario_path(scenario)).planner_overrides, **(planner_overrides or {})}
    sim_values = {"real_time_factor": real_time_factor, **(sim_overrides or {}),
                  **({"trajectory_path": str(Path(trajectory).resolve())} if trajectory else {})}
    loaded = check_inputs(scenario, overrides, sim_values, robot)
    if record_dir is not None:
        bag_name = recording_bag_name(record_dir, bag_name)
    claim = DomainClaim() if domain_id is None else None
    domain_id = claim.domain_id if claim else domain_id
    try:
        with tempfile.TemporaryDirectory() as scratch:
            summary_path = Path(scratch) / "summary.json"
            nodes = episode_graph(scenario, summary_path, algorithm, drive, record_dir, bag_name, planner_overrides,
                                  sim_overrides=sim_values, rerun_rrd=rerun_rrd, robot=robot)
            if params_file is not None:
                check_graph_sections(Path(params_file), [f"/{node.name}" for node in nodes])
                nodes = [replace(node, shared_params_file=params_file) for node in nodes]
            return _launch(nodes, loaded, summary_path, domain_id, wall_timeout_s, sink, respawn, respawn_delay_s,
                           progress)
    finally:
        if claim:
            claim.release()


def _launch(nodes, loaded: Scenario, summary_path: Path, domain_id: int, wall_timeout_s: float, sink, respawn,
            respawn_delay_s: float, progress: Optional[bool]) -> dict:
    probe = GroundTruthProbe(domain_id) if (sys.stderr.isatty() if progress is None else progress) else None
    shown = Progress(loaded, lambda: probe.observation.latest if probe else None, progress)
    sink = sink or shown
    supervisor = GraphSupervisor(nodes, isolated_environment(domain_id), sink, respawn, respawn_delay_s)
    sink.write(f"launch_graph: {len(nodes)} nodes on ROS_DOMAIN_ID={domain_id}: "
               f"{', '.join(node.name for node in nodes)}\n")
    try:
        supervisor.start()
        supervision = supervisor.watch(wall_timeout_s, shown.update)
        if supervision.timed_out:
            sink.write(f"launch_graph: no episode end within {wall_timeout_s} s of wall time\n")
    finally:
        shown.close()
        if probe is not None:
            probe.close()
        supervisor.stop()
    exit_codes = supervisor.exit_codes()
    for name, code in exit_codes.items():
        if code == EXIT_USAGE:
            raise UsageError(f"{name} refused to start ({exit_description(code)}): see its 'refusing to start' "
                             "line above")
    return _summary(summary_path, supervision, exit_codes)


def _main(argv: Sequence[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="launch_graph", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="experiment_arena", help="name under config/scenarios or a path")
    parser.add_argument("--algorithm", choices=("apf", "iapf"), default="iapf")
    parser.add_argument("--guidance", action="store_true",
                        help="IAPF + global guidance (guidance.enabled, grid over the scenario's bounds)")
    parser.add_argument("--drive", choices=("joint_commands", "cmd_vel"), default="joint_commands")
    parser.add_argument("--robot", default=None, metavar="NAME",
                        help="robot description under config/robots/ (or a file) given to every node; default: "
                             "the one the scenario is made for")
    parser.add_argument("--record-dir", default="bags", help="MCAP output directory")
    parser.add_argument("--bag-name", default="", help="bag directory name (default: rosbag2_<date>-<time>); "
                        "an existing bag is refused")
    parser.add_argument("--no-record", action="store_true", help="do not start the recorder")
    parser.add_argument("--rerun", metavar="RRD", default=None,
                        help="also run the live Rerun bridge, saving to this .rrd (ending in /: a dated name there)")
    parser.add_argument("--real-time-factor", type=float, default=0.0, help="0 runs as fast as the graph allows")
    parser.add_argument("--wall-timeout-s", type=float, default=600.0)
    parser.add_argument("--respawn", nargs="+", default=[], metavar="NODE",
                        help="restart these nodes when they exit (every other node is required: its exit ends "
                             "the episode)")
    parser.add_argument("--respawn-delay", type=float, default=1.0, metavar="S", help="wall s before a respawn")
    parser.add_argument("--params-file", default=None, metavar="FILE",
                        help="a params file shared by the graph: each node reads its section after its own "
                             "config file; a section matching no node is refused")
    parser.add_argument("--trajectory", default=None, metavar="CSV",
                        help="write the robot's true pose at every step there (two runs compare step by step)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (none on a non-tty either)")
    args = parser.parse_args(argv)
    if args.trajectory:
        writable_file(args.trajectory, "--trajectory")
    if args.guidance and args.algorithm != "iapf":
        parser.error("--guidance guides the IAPF: use it with --algorithm iapf")
    summary = run(args.scenario, args.algorithm, args.drive, None if args.no_record else args.record_dir,
                  args.bag_name, args.real_time_factor, args.wall_timeout_s,
                  planner_overrides=guidance_overrides(args.scenario) if args.guidance else None, rerun_rrd=args.rerun,
                  respawn=args.respawn, respawn_delay_s=args.respawn_delay, params_file=args.params_file,
                  progress=False if args.no_progress else None, trajectory=args.trajectory, robot=args.robot)
    print(json.dumps(summary, indent=2))
    return summary["exit_code"]


def main(argv: Sequence[str] | None = None) -> int:
    """The ``launch_graph`` command: its exit code (README, "Exit codes"); input errors are one line."""
    return run_command("launch_graph", _main, argv, input_errors=(ScenarioError,))


if __name__ == "__main__":
    sys.exit(main())
