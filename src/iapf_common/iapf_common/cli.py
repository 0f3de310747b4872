"""What every console script of the stack shares: exit codes, one-line errors, "did you mean", Ctrl-C, and the
``--help`` of a node (its ROS parameters with defaults, ranges and descriptions).

Exit codes (README, "Exit codes"):

=====  ===================================================================================================
0      success
1      the data could not be used: a bag that cannot be read; a re-run that differs from its recording
2      bad input: an unknown name, a bad option or parameter value, an unreadable or unwritable path, a
       recording that cannot start, a node that refused to start
3      the episode ended without reaching the goal (timeout, collision, out of bounds)
4      a node failed: a required node died during the episode, or a node ended with an error
5      the planner declared the goal failed (``failure`` in ``/iapf/status``, e.g. a goal inside an obstacle)
130    interrupted (Ctrl-C, SIGINT)
=====  ===================================================================================================

No rclpy here: the offline tools use it too.
"""
from __future__ import annotations

import re
import sys
import textwrap
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence

from iapf_common.parameters import ParameterError, ParameterSpec

EXIT_OK = 0
EXIT_DATA = 1
EXIT_USAGE = 2
EXIT_GOAL_NOT_REACHED = 3
EXIT_NODE_FAILED = 4
EXIT_GOAL_FAILED = 5
EXIT_INTERRUPTED = 130


class UsageError(ValueError):
    """Bad input to a command (an option value, a name, a path): one line, exit code 2."""


def one_line(message: str) -> str:
    """A multi-line message (e.g. ``invalid parameters:\\n  a: ...\\n  b: ...``) as one line."""
    lines = [line.strip() for line in str(message).splitlines() if line.strip()]
    if len(lines) > 1 and lines[0].endswith(":"):
        return f"{lines[0]} {'; '.join(lines[1:])}"
    return "; ".join(lines)


def run_command(prog: str, main: Callable[[Optional[Sequence[str]]], int], argv: Optional[Sequence[str]] = None,
                input_errors: tuple[type[BaseException], ...] = ()) -> int:
    """``main(argv)``'s exit status; an input error (:class:`UsageError`, ParameterError, ``input_errors``,
    FileNotFoundError) is one ``prog: error: ...`` line and 2, Ctrl-C one line and 130, never a traceback."""
    try:
        return main(argv)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (UsageError, ParameterError, FileNotFoundError, *input_errors) as error:
        print(f"{prog}: error: {one_line(str(error))}", file=sys.stderr)
        return EXIT_USAGE


def command_main(prog: str, main: Callable[[Optional[Sequence[str]]], int],
                 input_errors: tuple[type[BaseException], ...] = ()) -> Callable[[], None]:
    """A ``console_scripts`` entry point running ``main`` through :func:`run_command`."""
    def entry() -> None:
        sys.exit(run_command(prog, main, None, input_errors))
    return entry


def name_value(text: str) -> tuple[str, Any]:
    """An argparse ``type`` for ``NAME=VALUE`` with a YAML value (``--set robot_speed_mps=0.5``)."""
    import argparse

    import yaml

    name, separator, value = text.partition("=")
    if not separator or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name, yaml.safe_load(value)


def writable_file(path: str | Path, what: str = "output") -> Path:
    """``path`` once its directory exists (created) and a file can be created there; UsageError otherwise.

    Checked before long work starts, so a bad ``-o`` is one line at once, not a traceback at the end.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "ab"):
            pass
    except OSError as error:
        raise UsageError(f"{what} {path}: cannot write there ({error.strerror or error})") from error
    return path


def writable_dir(path: str | Path, what: str = "output directory") -> Path:
    """``path`` created if missing and writable; UsageError otherwise."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".iapf_write_probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise UsageError(f"{what} {path}: cannot write there ({error.strerror or error})") from error
    return path


def plain_text(docstring: str) -> str:
    """A reST docstring paragraph as plain text: roles (``:class:`~a.b.C```) become ``C``, literals lose
    their backquotes, lines are joined."""
    text = re.sub(r":\w+:`~?(?:[\w.]*\.)?([^`]+)`", r"\1", docstring)
    return " ".join(text.replace("``", "").split())


def wants_help(argv: Sequence[str]) -> bool:
    """``-h`` / ``--help`` among the program's own arguments (before any ``--ros-args``)."""
    own = list(argv[1:])
    if "--ros-args" in own:
        own = own[:own.index("--ros-args")]
    return "-h" in own or "--help" in own


def _range(spec: ParameterSpec) -> str:
    if spec.choices is not None:
        return f"one of {list(spec.choices)}"
    if spec.min_value is None and spec.max_value is None:
        return ""
    low = "-inf" if spec.min_value is None else repr(spec.min_value)
    high = "inf" if spec.max_value is None else repr(spec.max_value)
    return f"[{low}, {high}]"


def node_help(prog: str, description: str, specs: Sequence[ParameterSpec],
              file_values: Mapping[str, Any], params_file: Optional[Path]) -> str:
    """The ``--help`` text of a node: usage, what it does, and every ROS parameter with its default, range,
    live flag ("fixed at start-up" when not live) and description (and the value the node's params file
    sets, where it differs)."""
    lines = [f"usage: {prog} [-h] [--ros-args [--params-file FILE] [-p NAME:=VALUE] [-r FROM:=TO] ...]", ""]
    summary = plain_text((description or "").strip().split("\n\n")[0])
    lines += textwrap.wrap(summary, 100) + [""]
    lines += textwrap.wrap("Runs until Ctrl-C or SIGTERM. Invalid parameters, unknown parameter names and a params "
                           "file without a section for the node make it refuse to start (exit code 2).", 100)
    where = f"; run values: {params_file}" if params_file is not None else ""
    lines += ["", f"ROS parameters (name = default [range]{where}):"]
    for spec in specs:
        head = f"  {spec.name} = {spec.default!r}"
        extras = [text for text in (_range(spec), "" if spec.live else "fixed at start-up") if text]
        if spec.name in file_values and file_values[spec.name] != spec.default:
            extras.append(f"params file: {file_values[spec.name]!r}")
        lines.append(head + (f"  ({'; '.join(extras)})" if extras else ""))
        lines += textwrap.wrap(spec.documentation, 96, initial_indent="      ", subsequent_indent="      ")
    return "\n".join(lines) + "\n"
