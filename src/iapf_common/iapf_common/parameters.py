"""Parameter schemas: one declaration per parameter, validated once, shared by nodes and headless runs.

A package declares its parameters once, as the typed fields of a frozen dataclass made with
:func:`parameter` (default, description, range, unit, whether it may change while the node runs (``live``),
and optionally a :class:`Derivation`: a default computed from other parameters by a documented rule, e.g. the
robot description) and :func:`group` (a nested dataclass whose names share a prefix, ``robot.radius_m``).
The dataclass is then the configuration its core takes: its field defaults are the declared defaults, there
is no second copy. :func:`parameter_specs` turns the class into :class:`ParameterSpec` rows, :func:`build`
turns validated values into an instance. Cross-parameter rules are functions, most of them made by the
factories :func:`less_than` (``a < b``), :func:`at_most` (``min <= max``), :func:`greater_than`,
:func:`at_least`. The ROS node declares the rows with descriptors (:mod:`iapf_common.node_parameters`); the
headless tools read the same ROS parameter YAML files with :func:`load_ros_params_file`. Bad values are
rejected with every problem listed, never clamped.

A parameter that is not ``live`` is fixed once the node has started (topic wiring, periods, sizes, the
algorithm, state that a change would invalidate): its ROS descriptor is read-only and a change is refused.

Precedence of a value: given explicitly (a params file, ``-p``, an override) > derived (when the spec has a
derivation) > the declared default.

No rclpy import here: this module is used by pure cores and tests too.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, TypeVar

import yaml

from iapf_common.suggest import did_you_mean

Rule = Callable[[Mapping[str, Any]], Optional[str]]
"""A cross-parameter rule: returns a message when the values break it, else None."""


class ParameterError(ValueError):
    """Raised when parameter values or a parameter file are invalid; the message lists every problem."""


@dataclass(frozen=True)
class Derivation:
    """A default computed from other parameters: ``rule`` is the documented formula (``"2 x robot.radius_m"``),
    ``compute(values)`` evaluates it on the values resolved so far (parameters declared earlier)."""

    rule: str
    compute: Callable[[Mapping[str, Any]], Any]


def proportional(source: str, factor: float) -> Derivation:
    """The default ``factor x source``."""
    return Derivation(f"{factor:g} x {source}", lambda values: factor * values[source])


def same_as(source: str) -> Derivation:
    """The default ``source``'s value."""
    return Derivation(source, lambda values: values[source])


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: its name (dotted for nested YAML keys), default, description and admissible values;
    ``live``: the running node applies a change in place (else a change is refused, the value is fixed at
    start-up); ``derived`` computes the default from other parameters (see :class:`Derivation`)."""

    name: str
    default: Any
    description: str
    min_value: Optional[float] = None
    max_value: Optional[float] = None
    choices: Optional[Sequence[Any]] = None
    live: bool = True
    unit: str = ""
    derived: Optional[Derivation] = None

    @property
    def documentation(self) -> str:
        """The description with the unit, the admissible values and the derivation rule, for descriptors,
        ``--help`` and generated docs."""
        parts = [self.description]
        if self.unit:
            parts.append(f"Unit: {self.unit}.")
        if self.choices is not None:
            parts.append(f"One of {list(self.choices)}.")
        if self.derived is not None:
            parts.append(f"Default derived: {self.derived.rule}.")
        return " ".join(parts)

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
    """Resolve every parameter (given value > derived default > declared default) and check every value and
    rule.

    Derived defaults are computed in declaration order, each from the values resolved before it. Returns the
    complete parameter dict. Raises :class:`ParameterError` naming every unknown key, out-of-range value
    (given or derived), wrong type and broken cross-parameter rule at once.
    """
    by_name = {spec.name: spec for spec in specs}
    problems = []
    if not allow_unknown:
        problems += [f"{name}: unknown parameter{did_you_mean(name, by_name)}" for name in values
                     if name not in by_name]
    merged: dict[str, Any] = {}
    for name, spec in by_name.items():
        if name in values:
            value, origin = values[name], ""
        elif spec.derived is not None:
            value, origin = spec.derived.compute(merged), f" (derived: {spec.derived.rule})"
        else:
            merged[name] = spec.default
            continue
        problem = spec.check(value)
        if problem:
            problems.append(problem + origin)
            merged[name] = spec.default
        else:
            merged[name] = spec.coerce(value)
    if not problems:
        problems += [message for rule in rules if (message := rule(merged))]
    if problems:
        raise ParameterError("invalid parameters:\n  " + "\n  ".join(problems))
    return merged


def _compare(a: str, b: str, holds: Callable[[Any, Any], bool], relation: str, why: str) -> Rule:
    def rule(values: Mapping[str, Any]) -> Optional[str]:
        if holds(values[a], values[b]):
            return None
        return f"{a} ({values[a]}) must {relation} {b} ({values[b]})" + (f": {why}" if why else "")
    rule.__name__ = f"{a}_{relation.replace(' ', '_')}_{b}"
    rule.__doc__ = f"``{a}`` must {relation} ``{b}``" + (f" ({why})" if why else "") + "."
    return rule


def less_than(a: str, b: str, why: str = "") -> Rule:
    """The rule ``a < b`` ("a (1.0) must be smaller than b (0.5): why")."""
    return _compare(a, b, lambda x, y: x < y, "be smaller than", why)


def greater_than(a: str, b: str, why: str = "") -> Rule:
    """The rule ``a > b``."""
    return _compare(a, b, lambda x, y: x > y, "be greater than", why)


def at_most(a: str, b: str, why: str = "") -> Rule:
    """The rule ``a <= b`` (e.g. a ``min`` and its ``max``: "a must not exceed b")."""
    return _compare(a, b, lambda x, y: x <= y, "not exceed", why)


def at_least(a: str, b: str, why: str = "") -> Rule:
    """The rule ``a >= b``."""
    return _compare(a, b, lambda x, y: x >= y, "not be smaller than", why)


# Declaration as dataclass fields --------------------------------------------------------------------------

_SPEC_KEY = "iapf_parameter"
_GROUP_KEY = "iapf_parameter_group"
ParameterSet = TypeVar("ParameterSet")


def parameter(default: Any, description: str, *, min_value: Optional[float] = None,
              max_value: Optional[float] = None, choices: Optional[Sequence[Any]] = None, unit: str = "",
              live: bool = True, derived: Optional[Derivation] = None) -> Any:
    """A dataclass field declaring one parameter (its name is the field's name, its type the default's)."""
    spec = ParameterSpec("", default, description, min_value, max_value, choices, live, unit, derived)
    return dataclasses.field(default=default, metadata={_SPEC_KEY: spec})


def group(cls: type, prefix: str) -> Any:
    """A dataclass field holding the parameters of ``cls``, named ``prefix + field name`` (``"robot."``)."""
    return dataclasses.field(default_factory=cls, metadata={_GROUP_KEY: prefix})


def parameter_specs(cls: type, prefix: str = "") -> list[ParameterSpec]:
    """The :class:`ParameterSpec` rows of a declared dataclass, in declaration order (groups expanded)."""
    specs = []
    for item in dataclasses.fields(cls):
        if _GROUP_KEY in item.metadata:
            specs += parameter_specs(item.default_factory, prefix + item.metadata[_GROUP_KEY])
        else:
            specs.append(dataclasses.replace(item.metadata[_SPEC_KEY], name=prefix + item.name))
    return specs


def build(cls: type[ParameterSet], values: Mapping[str, Any], prefix: str = "") -> ParameterSet:
    """An instance of the declared dataclass from validated ``values`` (every name present)."""
    names = [spec.name for spec in parameter_specs(cls, prefix)]
    missing = [name for name in names if name not in values]
    if missing:
        raise ValueError(f"{cls.__name__}: missing {missing}; pass the dict validate() returned")
    arguments = {}
    for item in dataclasses.fields(cls):
        if _GROUP_KEY in item.metadata:
            arguments[item.name] = build(item.default_factory, values, prefix + item.metadata[_GROUP_KEY])
        else:
            arguments[item.name] = values[prefix + item.name]
    return cls(**arguments)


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


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """ROS-style dotted parameter names to nested YAML mappings, as the params files write them (the inverse
    of :func:`flatten`)."""
    tree: dict[str, Any] = {}
    for name, value in flat.items():
        *groups, leaf = name.split(".")
        node = tree
        for group in groups:
            node = node.setdefault(group, {})
        node[leaf] = value
    return tree


def load_ros_params_file(path: str | Path, node_name: Optional[str]) -> dict[str, Any]:
    """Read the ``ros__parameters`` of ``node_name`` (and of the ``/**`` wildcard) from a ROS params file;
    ``node_name`` None reads the wildcard section alone (a robot description).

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


def parameter_table(specs: Iterable[ParameterSpec], values: Optional[Mapping[str, Any]] = None) -> str:
    """A markdown table of the parameters: name, default (or the value in ``values``: a derived default for a
    given robot), range or choices, unit, live (changeable while the node runs) and the description with the
    derivation rule."""
    rows = ["| name | default | range | unit | live | meaning |", "|---|---|---|---|---|---|"]
    for spec in specs:
        value = spec.default if values is None else values[spec.name]
        if spec.choices is not None:
            admissible = " / ".join(str(choice) for choice in spec.choices)
        elif spec.min_value is not None or spec.max_value is not None:
            admissible = f"{_number(spec.min_value)} .. {_number(spec.max_value)}"
        else:
            admissible = ""
        meaning = spec.description + (f" **Derived:** {spec.derived.rule}." if spec.derived else "")
        live = "yes" if spec.live else "no"
        rows.append(f"| `{spec.name}` | {_number(value)} | {admissible} | {spec.unit} | {live} | {meaning} |")
    return "\n".join(rows) + "\n"


def _number(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
