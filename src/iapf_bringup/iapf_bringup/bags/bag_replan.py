"""``bag_replan BAG``: re-run the planner of a recorded run deterministically and diff its commands.

No DDS and no clock: the recorded inputs (``/odom``, ``/uwb/tag0/pose``, ``/goal_pose``, ``/uwb/tag1/pose``,
``/scan``, and ``/map`` with ``guidance.use_map``) go through the planner node's own code, the
:class:`~iapf_planner.inputs.InputQueue` that orders them and the
:class:`~iapf_planner.pipeline.NavigationPipeline`, and the pipeline steps at the sim time of every recorded
``/iapf/status`` (the recorded planner's steps) on every input stamped at or before it, in stamp order. Each
step's twist is compared with the recorded one (the ``cmd`` the status names, which is what went out on
``/cmd_vel``; the ``/cmd_vel`` stream itself is checked against those), bit for bit. The same bag and parameters
give the same re-run every time (it is plain arithmetic, no threads).

Where they differ, the summary says why, per topic: a step at which the recorded planner had stepped on another
sample of a topic than the stamp order gives (its status lists the stamps it used) is a step where the live
graph delivered that input late (a lockstep miss) or not at all; a step that differs with the same inputs after
such a step carries the earlier difference in the planner's state; one with the same inputs and no earlier
difference means the parameters or the code are not the recording's.

Parameters: ``config/iapf_planner.yaml``, the planner overrides of the scenario recorded on ``/sim/scenario``,
the algorithm the recorded status names (with guidance on when it reported guidance, with the grid over the
scenario's bounds as ``launch_graph --guidance`` sets it), then ``--params-file`` and ``--set NAME=VALUE``.
Exit status 0 when every command is identical, 1 when some differ, 2 for bad input.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np
import yaml
from mcap_ros2._dynamic import generate_dynamic

from iapf_common.cli import EXIT_DATA, EXIT_OK, UsageError, name_value, run_command
from iapf_common.parameters import ParameterError, load_ros_params_file, validate
from iapf_common.paths import config_file
from iapf_bringup.bags.bag_reader import BagReadError, iter_bag
from iapf_bringup.headless import grid_overrides
from iapf_planner.inputs import CONVERTERS, InputQueue, Reading, site_map_from_message
from iapf_planner.params import PLANNER_PARAMETERS, PLANNER_RULES, PlannerParams
from iapf_planner.pipeline import NavigationPipeline
from sim_world.scenario import ScenarioError, scenario_from_mapping

INPUT_TOPICS = {"/odom": "odom", "/uwb/tag0/pose": "tag0", "/goal_pose": "goal", "/uwb/tag1/pose": "tag1",
                "/scan": "scan"}
STATUS_TOPIC, CMD_TOPIC, MAP_TOPIC, SCENARIO_TOPIC = "/iapf/status", "/cmd_vel", "/map", "/sim/scenario"


@dataclass
class RecordedStep:
    """A step of the recorded planner: its sim time, its twist and the input stamps it used (None: unknown)."""

    t_ns: int
    cmd: Optional[tuple[float, float]]
    input_stamps_ns: Optional[dict[str, Optional[int]]]
    algorithm: str = ""
    guidance: str = "off"


@dataclass
class Recording:
    """What a re-run needs from a bag: the inputs in file order, the recorded steps, /cmd_vel, /sim/scenario."""

    readings: list[Reading] = field(default_factory=list)
    steps: list[RecordedStep] = field(default_factory=list)
    cmd_vel: list[tuple[float, float]] = field(default_factory=list)
    scenario: Optional[dict] = None
    site_map: Any = None
    truncated: list[str] = field(default_factory=list)


def _step_from_status(message) -> RecordedStep:
    values = {kv.key: kv.value for kv in message.status[0].values} if message.status else {}
    stamp = message.header.stamp
    stamps = json.loads(values["input_stamps"]) if "input_stamps" in values else None
    return RecordedStep(
        stamp.sec * 1_000_000_000 + stamp.nanosec,
        tuple(json.loads(values["cmd"])) if "cmd" in values else None,
        None if stamps is None else {t: None if s is None else int(round(s * 1e9)) for t, s in stamps.items()},
        values.get("algorithm", ""), values.get("guidance", "off"))


def read_recording(bag: str | Path) -> Recording:
    """Decode (with the definitions stored in the bag, no message packages needed) what a re-run needs."""
    recording = Recording()
    decoders: dict[str, Callable[[bytes], Any]] = {}
    wanted = [*INPUT_TOPICS, STATUS_TOPIC, CMD_TOPIC, MAP_TOPIC, SCENARIO_TOPIC]
    for message in iter_bag(bag, wanted, recording.truncated):
        decode = decoders.get(message.type_name)
        if decode is None:
            decode = decoders[message.type_name] = generate_dynamic(message.type_name,
                                                                     message.schema_text)[message.type_name]
        decoded = decode(message.data)
        if message.topic in INPUT_TOPICS:
            recording.readings.append(CONVERTERS[INPUT_TOPICS[message.topic]](decoded))
        elif message.topic == STATUS_TOPIC:
            recording.steps.append(_step_from_status(decoded))
        elif message.topic == CMD_TOPIC:
            recording.cmd_vel.append((decoded.linear.x, decoded.angular.z))
        elif message.topic == MAP_TOPIC:
            recording.site_map = site_map_from_message(decoded)
        elif recording.scenario is None:
            recording.scenario = yaml.safe_load(decoded.data)
    if not recording.steps:
        raise UsageError(f"bag {bag} holds no {STATUS_TOPIC}: the planner's steps were not recorded")
    return recording


def planner_values(recording: Recording, params_file: Optional[Path] = None,
                   overrides: Optional[Mapping[str, Any]] = None) -> dict[str, Any]:
    """The planner parameters of the re-run (module docstring), validated."""
    values = load_ros_params_file(config_file("iapf_planner.yaml", "iapf_planner"), "iapf_planner")
    first = recording.steps[0]
    if recording.scenario is not None:
        try:
            scenario = scenario_from_mapping(recording.scenario, SCENARIO_TOPIC)
        except ScenarioError as error:
            raise UsageError(f"the recorded {SCENARIO_TOPIC} is not a valid scenario: {error}") from error
        values.update(scenario.planner_overrides)
        if any(step.guidance != "off" for step in recording.steps):
            values.update({"guidance.enabled": True, **grid_overrides(scenario)})
    if first.algorithm:
        values["algorithm"] = first.algorithm
    if params_file is not None:
        values.update(load_ros_params_file(params_file, "iapf_planner"))
    values.update(overrides or {})
    return validate(PLANNER_PARAMETERS, values, PLANNER_RULES)


@dataclass
class Replan:
    """The re-run next to the recording, per recorded step."""

    times_s: np.ndarray
    recorded: np.ndarray           # (N, 2) v, omega as recorded (NaN when the bag does not say)
    replanned: np.ndarray          # (N, 2) v, omega of the re-run
    stale_topics: list[dict[str, tuple[Optional[int], Optional[int]]]]  # per step: topic -> (recorded, re-run)
    cmd_vel_matches: Optional[bool]
    values: dict[str, Any]

    @property
    def identical(self) -> np.ndarray:
        return np.all(self.recorded == self.replanned, axis=1)


def replan(recording: Recording, values: Mapping[str, Any]) -> Replan:
    """Step a fresh pipeline at every recorded step on the inputs stamped at or before it."""
    pipeline = NavigationPipeline(PlannerParams.from_values(values))
    if recording.site_map is not None and values["guidance.enabled"] and values["guidance.use_map"]:
        pipeline.on_map(recording.site_map)
    queue = InputQueue()
    pending = sorted(recording.readings, key=lambda reading: reading.t_ns)
    topics = {kind: topic for topic, kind in INPUT_TOPICS.items()}
    fed = 0
    replanned, stale = [], []
    for step in recording.steps:
        while fed < len(pending) and pending[fed].t_ns <= step.t_ns:
            queue.add(pending[fed])
            fed += 1
        queue.apply(pipeline)
        result = pipeline.step(step.t_ns * 1e-9)
        replanned.append((float(result.cmd_v_mps), float(result.cmd_omega_radps)))
        ours = {topics[kind]: t_ns for kind, t_ns in queue.stamps_ns.items()}
        theirs = step.input_stamps_ns or {}
        stale.append({topic: (theirs[topic], ours.get(topic)) for topic in theirs
                      if topic in ours and theirs[topic] != ours[topic]})
    recorded = np.array([step.cmd if step.cmd is not None else (np.nan, np.nan) for step in recording.steps])
    if all(step.cmd is None for step in recording.steps):  # a bag from before the status named its twist
        recorded = np.array(recording.cmd_vel[-len(recording.steps):], dtype=float).reshape(-1, 2)
    named = [step.cmd for step in recording.steps if step.cmd is not None]
    cmd_vel_matches = None if not named else [tuple(c) for c in recording.cmd_vel] == [tuple(c) for c in named]
    return Replan(np.array([step.t_ns * 1e-9 for step in recording.steps]), recorded,
                  np.array(replanned, dtype=float).reshape(-1, 2), stale, cmd_vel_matches, dict(values))


def summary(result: Replan) -> str:
    """Where and why the re-run differs from the recording, per topic."""
    identical = result.identical
    count = len(identical)
    lines = [f"bag_replan: {count} steps re-run, {int(identical.sum())} commands bit-identical to the recording, "
             f"{count - int(identical.sum())} differ"]
    if result.cmd_vel_matches is not None:
        lines.append(f"  {CMD_TOPIC} {'is' if result.cmd_vel_matches else 'is NOT'} the sequence of commands the "
                     "recorded statuses name" + ("" if result.cmd_vel_matches else " (the recorder lost some)"))
    differing = np.flatnonzero(~identical)
    if len(differing) == 0:
        return "\n".join(lines)
    deviation = np.abs(result.recorded - result.replanned)[differing]
    lines.append(f"  first difference at t={result.times_s[differing[0]]:.3f} s; largest |dv| "
                 f"{np.nanmax(deviation[:, 0]):.4g} m/s, |domega| {np.nanmax(deviation[:, 1]):.4g} rad/s")
    by_topic: dict[str, list[int]] = {}
    for index, stale in enumerate(result.stale_topics):
        for topic in stale:
            by_topic.setdefault(topic, []).append(index)
    for topic, steps in sorted(by_topic.items()):
        first = steps[0]
        theirs, ours = result.stale_topics[first][topic]
        lines.append(f"  {topic}: at {len(steps)} steps the recorded planner stepped on another sample than the "
                     f"stamp order gives (first at t={result.times_s[first]:.3f} s: it had {_s(theirs)}, the re-run "
                     f"{_s(ours)}): that input reached it late or not at all")
    first_input = min((steps[0] for steps in by_topic.values()), default=None)
    unexplained = [i for i in differing if not result.stale_topics[i] and (first_input is None or i < first_input)]
    carried = [i for i in differing if not result.stale_topics[i] and i not in unexplained]
    if carried:
        lines.append(f"  {len(carried)} steps differ on the same inputs after such a step: the planner state "
                     "carries the earlier difference")
    if unexplained:
        lines.append(f"  {len(unexplained)} steps differ on the same inputs with no input difference before them "
                     f"(first at t={result.times_s[unexplained[0]]:.3f} s): the parameters or the code are not "
                     "the recording's (see --set, --params-file)")
    return "\n".join(lines)


def _s(t_ns: Optional[int]) -> str:
    return "none" if t_ns is None else f"{t_ns * 1e-9:.3f} s"


def _main(argv: Optional[Sequence[str]]) -> int:
    parser = argparse.ArgumentParser(prog="bag_replan", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="bag directory or .mcap file")
    parser.add_argument("--params-file", type=Path, default=None,
                        help="a ROS params file with an iapf_planner section, over the defaults above")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=name_value,
                        help="planner parameter override (YAML value), e.g. --set robot_speed_mps=0.5")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="also write every step (time, recorded and re-run twist, stale topics) as JSON")
    args = parser.parse_args(argv)
    recording = read_recording(args.bag)
    for note in recording.truncated:
        print(f"bag_replan: warning: {note}; re-running what is readable", file=sys.stderr)
    result = replan(recording, planner_values(recording, args.params_file, dict(args.set)))
    print(summary(result))
    if args.json is not None:
        args.json.write_text(json.dumps({"steps": [
            {"t_s": t, "recorded": list(r), "replanned": list(p), "stale_topics": sorted(s)}
            for t, r, p, s in zip(result.times_s.tolist(), result.recorded.tolist(), result.replanned.tolist(),
                                  result.stale_topics)]}, indent=1))
    return EXIT_OK if result.identical.all() else EXIT_DATA


def main(argv: Optional[Sequence[str]] = None) -> int:
    return run_command("bag_replan", _main, argv, input_errors=(BagReadError, ParameterError, OSError))


if __name__ == "__main__":
    sys.exit(main())
