"""The whole node graph in this process: one private Context, one executor, sim time, real nodes.

What integration tests and the in-process benchmark run: the nodes of :func:`iapf_bringup.launch.graph.graph`, built
with the same ``--ros-args`` (params files, overrides) as the process launcher, the managed nodes configured
and activated as they are built (:meth:`~iapf_bringup.launch.graph.NodeLaunch.build`), spun on one executor
(rclpy's EventsExecutor by default) until sim_world ends the episode.
"""
from __future__ import annotations

import gc
import os
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Optional

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor

from iapf_bringup.launch.graph import graph
from sim_world.scenario import load_scenario, resolve_scenario_path


EXECUTORS = {"events": EventsExecutor, "single": SingleThreadedExecutor}


@dataclass
class InProcessRun:
    """The outcome of a run: sim_world's episode summary (None on a wall timeout), the timing, the (destroyed)
    node objects for inspecting their state, and each node's subscribed topics as they were during the run."""

    summary: Optional[dict]
    sim_time_s: float
    wall_time_s: float
    nodes: dict
    subscribed_topics: dict

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def run_in_process(scenario: str, algorithm: str = "iapf", drive: str = "joint_commands",
                   record_dir: str | None = None, bag_name: str = "", planner_overrides: Mapping[str, Any] | None = None,
                   sim_overrides: Mapping[str, Any] | None = None, wall_timeout_s: float = 300.0,
                   observe: Callable[[dict], None] | None = None,
                   node_overrides: Mapping[str, Mapping[str, Any]] | None = None,
                   tamper: Mapping[str, Mapping[str, Callable[[Any], Any]]] | None = None,
                   executor: str = "events") -> InProcessRun:
    """Run one episode of ``scenario`` through the real nodes in this process.

    ``record_dir`` adds the recorder, writing ``<record_dir>/<bag_name>/`` (empty name: rosbag2's timestamped
    default). ``observe(nodes)`` is called after every executor turn (tests use it to watch topics or inject faults).
    ``node_overrides`` maps a node name to parameter overrides (e.g. ``{"uwb_sim": {"dropout_probability": 0.3}}``).
    ``tamper`` maps a node name and a topic to ``edit(message) -> message or None``, applied to every message
    that node receives on that topic before its callback (None drops it): fault injection between nodes.
    The ROS domain is this process's ``ROS_DOMAIN_ID`` (isolate it first, as the test suite does).
    ``executor``: ``"events"`` (rclpy's C++ EventsExecutor, about twice as fast) or ``"single"`` (the
    SingleThreadedExecutor, which serves ready callbacks in a fixed node order: a recording made with it
    replays closer to its own commands, see tests/integration/test_record_replay.py).
    """
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {sorted(EXECUTORS)}, got {executor!r}")
    path = resolve_scenario_path(scenario)
    overrides = {**load_scenario(path).planner_overrides, **(planner_overrides or {})}
    launches = graph(str(path), algorithm, drive, record_dir, bag_name, planner_overrides=overrides,
                     sim_overrides=sim_overrides)
    launches = [replace(launch, overrides={**launch.overrides, **(node_overrides or {}).get(launch.name, {})})
                for launch in launches]
    # An earlier run's nodes hold its DDS participant (~25 MB) through reference cycles (rclpy entities and
    # callbacks) that only a full collection frees; collect them before starting another graph.
    gc.collect()
    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "0")))
    nodes: dict = {}
    try:
        for launch in launches:
            nodes[launch.name] = launch.build(context)
        for name, edits in (tamper or {}).items():
            _tamper_subscriptions(nodes[name], edits)
        executor = EXECUTORS[executor](context=context)
        for node in nodes.values():
            executor.add_node(node)
        sim = nodes["sim_world"]
        started = time.monotonic()
        while sim.outcome is None and time.monotonic() - started < wall_timeout_s:
            executor.spin_once(timeout_sec=0.1)
            if observe is not None:
                observe(nodes)
        wall_s = time.monotonic() - started
        topics = {name: {sub.topic_name for sub in node.subscriptions} for name, node in nodes.items()}
        return InProcessRun(sim.summary, sim.t_s, wall_s, nodes, topics)
    finally:
        for node in nodes.values():
            node.destroy_node()
        context.try_shutdown()


def _tamper_subscriptions(node, edits: Mapping[str, Callable[[Any], Any]]) -> None:
    """Route ``node``'s messages on each topic of ``edits`` through its edit function (None drops it)."""
    for subscription in node.subscriptions:
        edit = edits.get(subscription.topic_name)
        if edit is not None:
            subscription.callback = _edited(subscription.callback, edit)


def _edited(callback: Callable[[Any], None], edit: Callable[[Any], Any]) -> Callable[[Any], None]:
    def deliver(message) -> None:
        edited = edit(message)
        if edited is not None:
            callback(edited)
    return deliver
