"""Parameter schemas: one declaration per parameter, validated once, shared by nodes and headless runs.

A package lists its parameters as :class:`ParameterSpec` rows (name, default, range, description) and its
cross-parameter rules as functions. The ROS node declares them with descriptors built from the same rows
(:mod:`iapf_common.node_parameters`); the headless tools read the same ROS parameter YAML files with
:func:`load_ros_params_file`. Bad values are rejected with every problem listed, never clamped.

No rclpy import here: this module is used by pure cores and tests too.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence

import yaml

from iapf_common.suggest import did_you_mean

Rule = Callable[[Mapping[str, Any]], Optional[str]]
"""A cross-parameter rule: returns a message when the values break it, else None."""


class ParameterError(ValueError):
    """Raised when parameter values or a parameter file are invalid; the message lists every problem."""


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: its name (dotted for nested YAML keys), default, description and admissible values."""

    name: str
    default: Any
    description: str
    min_value: Optional[float] = None
    max_value: Optional[float] = None
    choices: Optional[Sequence[Any]] = None
    read_only: bool = False

    @property
    def kind(self) -> type:
        """The Python type of the parameter, taken from its default (bool, int, float, str, list)."""
        return type(self.default)

    def check(self, value: Any) -> Optional[str]:
        """Return a message when ``value`` is not admissible for this parameter, else None."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            return f"{self.name}: expected {kind.__name__}, got {type(value).__name__} {value!r}"
        if kind is float and not math.isfinite(value):
            return f"{self.name}: must be finite, got {value!r}"
        if self.min_value is not None and value < self.min_value:
            return f"{self.name}: {value!r} is below the minimum {self.min_value!r}"
        if self.max_value is not None and value > self.max_value:
            return f"{self.name}: {value!r} is above the maximum {self.max_value!r}"
        if self.choices is not None and value not in self.choices:
            return f"{self.name}: {value!r} is not one of {list(self.choices)!r}"
        return None

    def coerce(self, value: Any) -> Any:
        """The value in this parameter's type (ints given for floats become floats)."""
        return float(value) if self.kind is float else value


def validate(
    specs: Iterable[ParameterSpec],
    values: Mapping[str, Any],
    rules: Iterable[Rule] = (),
    allow_unknown: bool = False,
) -> dict[str, Any]:
    """Merge ``values`` over the defaults and check every value and rule.

    Returns the complete parameter dict. Raises :class:`ParameterError` naming every unknown key,
    out-of-range value, wrong type and broken cross-parameter rule at once.
    """
    by_name = {spec.name: spec for spec in specs}
    problems = []
    if not allow_unknown:
        problems += [f"{name}: unknown parameter{did_you_mean(name, by_name)}" for name in values
                     if name not in by_name]
    merged = {name: spec.default for name, spec in by_name.items()}
    for name, value in values.items():
        spec = by_name.get(name)
        if spec is None:
            continue
        problem = spec.check(value)
        if problem:
            problems.append(problem)
        else:
            merged[name] = spec.coerce(value)
    if not problems:
        problems += [message for rule in rules if (message := rule(merged))]
    if problems:
        raise ParameterError("invalid parameters:\n  " + "\n  ".join(problems))
    return merged


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested YAML mappings to ROS-style dotted parameter names."""
    flat = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def load_ros_params_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """Read the ``ros__parameters`` of ``node_name`` (and of the ``/**`` wildcard) from a ROS params file.

    Follows the layout ``ros2 run ... --ros-args --params-file`` reads: ``node_name: ros__parameters: {...}``,
    the node name optionally with a leading ``/`` or namespace. Raises :class:`ParameterError` for a missing,
    unreadable or malformed file.
    """
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(f"cannot read parameter file {path}: {error}") from error
    if not isinstance(document, Mapping):
        raise ParameterError(f"parameter file {path}: top level must be a mapping of node names")
    values: dict[str, Any] = {}
    for key, section in document.items():
        name = str(key).lstrip("/").split("/")[-1]
        if key not in ("/**", "**") and name != node_name:
            continue
        if not isinstance(section, Mapping) or not isinstance(section.get("ros__parameters"), Mapping):
            raise ParameterError(f"parameter file {path}: '{key}' must hold a 'ros__parameters' mapping")
        values.update(flatten(section["ros__parameters"]))
    values.pop("use_sim_time", None)
    return values
