"""Declare a package's :class:`~iapf_common.parameters.ParameterSpec` rows on an rclpy node.

Nav2's ``ParameterHandler`` pattern: every parameter is declared with a descriptor (description, range,
read-only flag), the values are validated once with the cross-parameter rules, and later changes through
``ros2 param set`` go through the same validation and are refused with the same messages.
"""
from __future__ import annotations

from typing import Any, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from iapf_common.parameters import ParameterError, ParameterSpec, Rule, validate
from iapf_common.suggest import did_you_mean


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """A ROS parameter descriptor carrying the spec's description and range."""
    text = spec.description + (f" One of {list(spec.choices)}." if spec.choices else "")
    result = ParameterDescriptor(name=spec.name, description=text, read_only=spec.read_only)
    if spec.kind is float and (spec.min_value is not None or spec.max_value is not None):
        result.floating_point_range = [FloatingPointRange(
            from_value=float(spec.min_value if spec.min_value is not None else -1e308),
            to_value=float(spec.max_value if spec.max_value is not None else 1e308))]
    elif spec.kind is int and (spec.min_value is not None or spec.max_value is not None):
        result.integer_range = [IntegerRange(
            from_value=int(spec.min_value if spec.min_value is not None else -(2**63)),
            to_value=int(spec.max_value if spec.max_value is not None else 2**63 - 1), step=1)]
    return result


# Parameters every rclpy node takes besides its own: the sim clock switch and QoS overrides.
_FRAMEWORK_PARAMETERS = ("use_sim_time", "start_type_description_service")


def _reject_undeclared_overrides(node: Node, declared: set[str]) -> None:
    """A parameter given on the command line or in a params file that the node does not have is an error.

    rclpy keeps such overrides silently unused; a misspelt name would then run with the default.
    """
    given = getattr(node, "_parameter_overrides", {})
    unknown = sorted(name for name in given if name not in declared and name not in _FRAMEWORK_PARAMETERS
                     and not name.startswith("qos_overrides."))
    if unknown:
        raise ParameterError("invalid parameters:\n  " + "\n  ".join(
            f"{name}: unknown parameter{did_you_mean(name, declared)}" for name in unknown))


def declare_and_validate(node: Node, specs: Iterable[ParameterSpec], rules: Iterable[Rule] = ()) -> dict[str, Any]:
    """Declare every spec on ``node``, validate the values it was given, and guard later changes.

    Raises :class:`~iapf_common.parameters.ParameterError` when the start-up values are invalid; the node
    entry runner turns that into a clear log line and a refusal to start.
    """
    specs = list(specs)
    rules = list(rules)
    _reject_undeclared_overrides(node, {spec.name for spec in specs})
    for spec in specs:
        # Range checks are ours (validate), so rclpy's own range enforcement does not pre-empt our message.
        node.declare_parameter(spec.name, spec.default, ParameterDescriptor(
            description=descriptor(spec).description, read_only=spec.read_only,
            dynamic_typing=spec.kind is float))
    current = validate(specs, {spec.name: node.get_parameter(spec.name).value for spec in specs}, rules)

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
