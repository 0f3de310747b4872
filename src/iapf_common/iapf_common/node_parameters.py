"""Declare a package's :class:`~iapf_common.parameters.ParameterSpec` rows on an rclpy node.

Nav2's ``ParameterHandler`` pattern: every parameter is declared with a descriptor (description, unit,
derivation rule, range, read-only when not live), the values are validated once with the cross-parameter
rules, and later changes through ``ros2 param set`` go through the same validation and are refused with the
same messages: ROS itself refuses a change of a parameter that is not live (read-only, with
:data:`FIXED_AT_START_UP` in the descriptor) and a value outside the descriptor's range; the on-set callback
refuses a wrong type and a broken cross-parameter rule. An accepted change updates the dict
:func:`declare_and_validate` returned; the node's post-set callback applies it in place.
A derived parameter (see :class:`~iapf_common.parameters.Derivation`) is declared with its derived value as
the default, so a value from a params file or ``-p`` wins, as for any other parameter.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping, Optional

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from iapf_common.parameters import ParameterError, ParameterSpec, Rule, validate
from iapf_common.robot import SHARED_PREFIXES
from iapf_common.suggest import did_you_mean


FIXED_AT_START_UP = "Fixed at start-up (not live): set it in the params file or with -p and restart the node."
"""The descriptor's ``additional_constraints`` of a parameter that is not live (ROS refuses a change: read-only)."""


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """A ROS parameter descriptor carrying the spec's documentation (description, unit, choices, derivation),
    its range (``floating_point_range`` / ``integer_range``, step 0: any value in it) and its live flag (not
    live = read-only), so ``ros2 param describe`` tells the truth."""
    result = ParameterDescriptor(name=spec.name, description=spec.documentation, read_only=not spec.live,
                                 additional_constraints="" if spec.live else FIXED_AT_START_UP,
                                 dynamic_typing=spec.kind is float)
    if spec.min_value is None and spec.max_value is None:
        return result
    if spec.kind is float:
        result.floating_point_range = [FloatingPointRange(
            from_value=float(spec.min_value if spec.min_value is not None else -1e308),
            to_value=float(spec.max_value if spec.max_value is not None else 1e308), step=0.0)]
    elif spec.kind is int:
        result.integer_range = [IntegerRange(
            from_value=int(spec.min_value if spec.min_value is not None else -(2**63)),
            to_value=int(spec.max_value if spec.max_value is not None else 2**63 - 1), step=0)]
    return result


# Parameters every rclpy node takes besides its own: the sim clock switch and QoS overrides; and the entry
# point's lifecycle switch (iapf_common.lifecycle.AUTOSTART_PARAMETER).
_FRAMEWORK_PARAMETERS = ("use_sim_time", "start_type_description_service", "autostart")


def given_values(node: Node, declared: set[str]) -> dict[str, Any]:
    """The values given to the node (params files, ``-p``, ``parameter_overrides``) for its own parameters.

    A given name the node does not have is an error (rclpy would keep it silently unused, and a misspelt name
    would run with the default), except rclpy's own and the shared robot description (``robot.*``, given to
    every node through a ``/**`` section) that a node not using it ignores.
    """
    given = getattr(node, "_parameter_overrides", {})
    unknown = sorted(name for name in given if name not in declared and name not in _FRAMEWORK_PARAMETERS
                     and not name.startswith(("qos_overrides.", *SHARED_PREFIXES)))
    if unknown:
        raise ParameterError("invalid parameters:\n  " + "\n  ".join(
            f"{name}: unknown parameter{did_you_mean(name, declared)}" for name in unknown))
    return {name: parameter.value for name, parameter in given.items() if name in declared}


def declare_and_validate(node: Node, specs: Iterable[ParameterSpec], rules: Iterable[Rule] = (),
                         resolve: Optional[Callable[[Mapping[str, Any]], Mapping[str, Any]]] = None
                         ) -> dict[str, Any]:
    """Validate the values ``node`` was given (after ``resolve``, e.g. a profile layered under them), declare
    every spec with its resolved value and descriptor, and guard later changes.

    Raises :class:`~iapf_common.parameters.ParameterError` when the start-up values are invalid; the node
    entry runner turns that into a clear log line and a refusal to start.
    """
    specs = list(specs)
    rules = list(rules)
    given = given_values(node, {spec.name for spec in specs})
    current = validate(specs, resolve(given) if resolve is not None else given, rules)
    for spec in specs:
        node.declare_parameter(spec.name, current[spec.name], descriptor(spec))

    def on_set(parameters) -> SetParametersResult:
        proposed = dict(current)
        proposed.update({p.name: p.value for p in parameters if p.name in current})
        try:
            accepted = validate(specs, proposed, rules)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        current.update(accepted)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return current
