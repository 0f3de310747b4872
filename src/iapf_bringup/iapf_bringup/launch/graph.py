"""The node graph of one run, described once and started either as processes or in-process.

This plays the role of a launch file (``launch`` is not available as a wheel): each :class:`NodeLaunch` names
the node, its Python entry module and class, its parameter file under ``config/`` and per-run parameter
overrides, and renders the ``--ros-args`` a ROS user would pass to ``ros2 run``.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

from iapf_common.lifecycle import ManagedNode, start
from iapf_common.params_files import section_matches, sections
from iapf_common.paths import config_dir
from iapf_common.robot import robot_file
from sim_world.scenario import load_scenario, resolve_scenario_path


@dataclass(frozen=True)
class NodeLaunch:
    """One node of the graph: ``module`` runs it as ``python -m``, ``node_class`` builds it in-process."""

    name: str
    module: str
    node_class: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    robot_file: Path | None = None
    """The robot description (``config/robots/<name>.yaml``) every node of the graph is given."""
    shared_params_file: str | None = None
    """A params file of the whole graph, read after the node's own (``launch_graph --params-file``)."""

    @property
    def params_file(self) -> Path:
        """``config/<name>.yaml``, the node's parameter file (installed by the node's package)."""
        return config_dir(self.module.partition(".")[0]) / f"{self.name}.yaml"

    def ros_args(self) -> list[str]:
        """The ``--ros-args`` section: the node's params file, the robot description, the graph's shared params
        file (when it has a section for the node), then ``-p name:=value`` for each override.

        The robot description (a ``/**`` section) goes after the node's file: placed first, rcl (Jazzy) lets the
        node's own file override the ``-p`` values (measured: ``-p scenario:=...`` was lost)."""
        args = ["--ros-args", "--params-file", str(self.params_file)]
        if self.robot_file is not None:
            args += ["--params-file", str(self.robot_file)]
        if self.shared_params_file is not None and self._reads(Path(self.shared_params_file)):
            args += ["--params-file", self.shared_params_file]
        args += ["-p", "use_sim_time:=true"]
        for name, value in self.overrides.items():
            args += ["-p", f"{name}:={_yaml_scalar(value)}"]
        return args

    def _reads(self, params_file: Path) -> bool:
        return any(section_matches(key, f"/{self.name}") for key in sections(params_file))

    def command(self, python: str) -> list[str]:
        """The process command line."""
        return [python, "-m", self.module, *self.ros_args()]

    def build(self, context, **node_kwargs):
        """Construct the node in this process on ``context``, parsing the same ``--ros-args``, and bring a
        managed node to active: configure, activate (:func:`iapf_common.lifecycle.start`; in a process run the
        node's entry point does it). A bad parameter raises the ParameterError of the failed configure."""
        module_name, class_name = self.node_class.split(":")
        node_type = getattr(importlib.import_module(module_name), class_name)
        node = node_type(context=context, cli_args=self.ros_args(), use_global_arguments=False, **node_kwargs)
        if isinstance(node, ManagedNode):
            try:
                start(node)
            except Exception:
                node.destroy_node()
                raise
        return node


def _yaml_scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_yaml_scalar(item) for item in value) + "]"
    return str(value)


def graph(
    scenario: str,
    algorithm: str = "iapf",
    drive: str = "joint_commands",
    record_dir: str | None = None,
    bag_name: str = "",
    planner_overrides: Mapping[str, Any] | None = None,
    sim_overrides: Mapping[str, Any] | None = None,
    rerun_rrd: str | None = None,
    robot: str | None = None,
) -> list[NodeLaunch]:
    """The nodes of a run of ``scenario`` (a name under config/scenarios or a path).

    ``robot`` names the robot description given to every node (a name under config/robots/ or a file; default
    the one the scenario is made for).
    ``drive`` selects how sim_world moves the robot: from the kinematics node's ``/joint_commands`` (the full
    chain) or directly from ``/cmd_vel`` (planner-only runs, no kinematics node). ``record_dir`` adds the
    MCAP recorder, writing ``<record_dir>/<bag_name>/`` (empty name: rosbag2's timestamped default).
    ``rerun_rrd`` adds the live Rerun bridge, saving to that .rrd file (a path ending in ``/``: a dated name there).
    """
    if drive not in ("joint_commands", "cmd_vel"):
        raise ValueError(f"drive must be 'joint_commands' or 'cmd_vel', got {drive!r}")
    nodes = [
        NodeLaunch("sim_world", "sim_world.sim_world_node", "sim_world.sim_world_node:SimWorldNode",
                   {"scenario": scenario, "drive": drive, **(sim_overrides or {})}),
        NodeLaunch("lidar_sim", "uwb_lidar_sim.lidar_node", "uwb_lidar_sim.lidar_node:LidarSimNode",
                   {"scenario": scenario}),
        NodeLaunch("uwb_sim", "uwb_lidar_sim.uwb_node", "uwb_lidar_sim.uwb_node:UwbSimNode",
                   {"scenario": scenario}),
        NodeLaunch("iapf_planner", "iapf_planner.planner_node", "iapf_planner.planner_node:PlannerNode",
                   {"algorithm": algorithm, **(planner_overrides or {})}),
    ]
    if drive == "joint_commands":
        nodes.append(NodeLaunch("hybrid_leg_kinematics", "hybrid_leg_kinematics.kinematics_node",
                                "hybrid_leg_kinematics.kinematics_node:KinematicsNode"))
    if record_dir is not None:
        nodes.append(NodeLaunch("bag_recorder", "iapf_bringup.bags.recorder_node",
                                "iapf_bringup.bags.recorder_node:BagRecorderNode",
                                {"output_dir": record_dir, "bag_name": bag_name}))
    if rerun_rrd is not None:
        nodes.append(NodeLaunch("rerun_bridge", "iapf_bringup.bags.rerun_bridge",
                                "iapf_bringup.bags.rerun_bridge:RerunBridgeNode", {"rrd_path": rerun_rrd}))
    description = robot_file(robot or load_scenario(resolve_scenario_path(scenario)).robot_description)
    nodes = [replace(node, robot_file=description) for node in nodes]
    # The world waits at t = 0 until every other node of the graph is up (sim_world's lockstep start).
    start_nodes = {"lockstep_start_nodes": [node.name for node in nodes[1:]]}
    return [replace(nodes[0], overrides={**start_nodes, **nodes[0].overrides}), *nodes[1:]]


def names(nodes: Sequence[NodeLaunch]) -> list[str]:
    """The node names, in start order."""
    return [node.name for node in nodes]
