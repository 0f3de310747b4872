"""Entry runner shared by every node's ``main``: ``--ros-args`` handling, clean shutdown, refusal to start.

``run_node(MyNode)`` behaves like an ``ros2 run`` target: it passes ``sys.argv`` (with ``--ros-args``,
``--params-file``, ``-r`` remaps, ``-p`` overrides) to rclpy, spins until Ctrl-C or ``SIGTERM``, and exits
with status 2 and one clear log line when the node's parameters are invalid, or when a ``--params-file`` holds
no section for the node (:mod:`iapf_common.params_files`). A managed node (:mod:`iapf_common.lifecycle`) is
configured and activated before it spins (Nav2's lifecycle manager ``autostart``), so a bad parameter fails its
configure with the same line and status; ``--ros-args -p autostart:=false`` leaves it unconfigured, for the
standard lifecycle services (``/<node>/change_state``) to drive. ``-h`` / ``--help`` prints the node's usage and ROS
parameters and exits 0 without starting anything. A node that sets ``exit_status`` (e.g. a recorder that lost
messages) exits with it.
"""
from __future__ import annotations

import sys
from typing import Callable, Optional, Sequence, Union

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy._rclpy_pybind11 import RCLError

from iapf_common.cli import EXIT_USAGE, node_help, one_line, wants_help
from iapf_common.lifecycle import autostart, start
from iapf_common.parameters import ParameterError, ParameterSpec, load_ros_params_file
from iapf_common.params_files import check_node_sections, params_files
from iapf_common.paths import config_dir

EXIT_BAD_PARAMETERS = EXIT_USAGE
Specs = Union[Sequence[ParameterSpec], Callable[[], Sequence[ParameterSpec]]]


def help_text(make_node: Callable[..., Node], name: str, parameters: Specs) -> str:
    """The node's ``--help``: usage, the first paragraph of its module docstring, its parameters."""
    specs = parameters() if callable(parameters) else parameters
    params_file = config_dir(make_node.__module__.partition(".")[0]) / f"{name}.yaml"
    file_values = load_ros_params_file(params_file, name) if params_file.is_file() else {}
    description = sys.modules[make_node.__module__].__doc__ or ""
    return node_help(name, description, list(specs), file_values, params_file if params_file.is_file() else None)


def run_node(make_node: Callable[..., Node], args: Optional[Sequence[str]] = None, name: str = "",
             parameters: Specs = ()) -> int:
    """Create the node from the command line, spin it, and return the process exit status."""
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        print(help_text(make_node, name or getattr(make_node, "__name__", "node"), parameters), end="")
        return 0
    logger = rclpy.logging.get_logger(name or getattr(make_node, "__name__", "node"))
    try:
        rclpy.init(args=argv)
    except RCLError as error:
        logger.fatal(f"refusing to start: bad command line or parameter file: {error}")
        return EXIT_BAD_PARAMETERS
    status = 0
    node = None
    spinning = False
    try:
        node = make_node()
        if autostart(node, getattr(node, "_parameter_overrides", {})):
            start(node)
        check_node_sections(params_files(argv), node.get_fully_qualified_name())
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spinning = True
        executor.spin()
    except ParameterError as error:
        logger.fatal(f"{'stopping' if spinning else 'refusing to start'}: {one_line(str(error))}")
        status = EXIT_BAD_PARAMETERS
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
            status = status or getattr(node, "exit_status", 0)
        rclpy.try_shutdown()
    return status


def main_for(make_node: Callable[..., Node], name: str = "", parameters: Specs = ()) -> Callable[[], None]:
    """A ``console_scripts`` ``main`` for ``make_node`` (``name``: the node's name, for ``--help`` and its
    params file under ``config/``; ``parameters``: its specs, or a function returning them)."""
    def main() -> None:
        sys.exit(run_node(make_node, name=name, parameters=parameters))
    return main
