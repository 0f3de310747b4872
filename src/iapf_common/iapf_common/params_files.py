"""Which sections of a ROS parameter file a node reads, so a misspelt section is an error, not silence.

rcl gives a node the ``ros__parameters`` of every top-level key that matches its fully qualified name
(``iapf_planner``, ``/iapf_planner``, ``/ns/iapf_planner``, wildcards ``*`` for one name and ``**`` for any
number, ``/**`` for every node) and ignores every other key. A section for another node is normal in a file
shared by a graph, but a node given a file with no section for it runs on its defaults, and
``iapf_planer:`` would go unnoticed. So:

* a node refuses to start when a ``--params-file`` it was given holds no section for it (with a "did you
  mean" among the file's sections): :func:`check_node_sections`;
* a launcher refuses a params file shared by the graph that has a section matching none of its nodes:
  :func:`check_graph_sections`.

No rclpy here.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import yaml

from iapf_common.parameters import ParameterError
from iapf_common.suggest import did_you_mean


def params_files(argv: Sequence[str]) -> list[Path]:
    """The ``--params-file`` arguments inside the ``--ros-args`` sections of a command line."""
    files, in_ros_args = [], False
    tokens = iter(argv)
    for token in tokens:
        if token == "--ros-args":
            in_ros_args = True
        elif token == "--":
            in_ros_args = False
        elif in_ros_args and token == "--params-file":
            files.append(Path(next(tokens, "")))
    return files


def sections(path: Path) -> list[str]:
    """The top-level keys of a params file (ParameterError for an unreadable or malformed file)."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(f"cannot read parameter file {path}: {error}") from error
    if not isinstance(document, Mapping):
        raise ParameterError(f"parameter file {path}: top level must be a mapping of node names")
    return [str(key) for key in document]


def _pattern(key: str) -> re.Pattern:
    """rcl's node-name match of a section key: ``**`` any names, ``*`` one name, a bare name in the root."""
    parts = [".*" if part == "**" else "[^/]*" if part == "*" else re.escape(part)
             for part in key.strip("/").split("/")]
    return re.compile("/".join(parts).replace(".*/", "(?:.*/)?"))


def section_matches(key: str, node_fqn: str) -> bool:
    """Whether the params-file section ``key`` applies to the node ``node_fqn`` (e.g. ``/iapf_planner``)."""
    return bool(_pattern(key).fullmatch(node_fqn.strip("/")))


def check_node_sections(files: Iterable[Path], node_fqn: str) -> None:
    """ParameterError when a params file given to the node holds no section that applies to it."""
    for path in files:
        keys = sections(path)
        if not any(section_matches(key, node_fqn) for key in keys):
            name = node_fqn.rsplit("/", 1)[-1]
            raise ParameterError(f"parameter file {path} has no section for node {node_fqn} (it has "
                                 f"{', '.join(keys) or 'none'}){did_you_mean(name, [k.strip('/') for k in keys])}")


def check_graph_sections(path: Path, node_fqns: Sequence[str]) -> None:
    """ParameterError when a params file shared by a graph has a section that matches none of its nodes."""
    for key in sections(path):
        if not any(section_matches(key, fqn) for fqn in node_fqns):
            names = [fqn.strip("/") for fqn in node_fqns]
            raise ParameterError(f"parameter file {path}: section {key!r} matches no node of the graph "
                                 f"({', '.join(names)}){did_you_mean(key.strip('/'), names)}")
