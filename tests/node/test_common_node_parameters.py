"""declare_and_validate on a live node: descriptors, start-up refusal, runtime changes through validation."""
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from iapf_common.node_parameters import FIXED_AT_START_UP, declare_and_validate
from iapf_common.parameters import ParameterError, ParameterSpec

SPECS = [
    ParameterSpec("rho0_m", 2.0, "Obstacle influence distance.", min_value=0.1, max_value=10.0),
    ParameterSpec("S_m", 1.0, "Safety distance.", min_value=0.0),
    ParameterSpec("mode", "wheel", "Locomotion mode.", choices=("wheel", "foot")),
    ParameterSpec("beam_count", 360, "Beams per scan.", min_value=4, max_value=4096, live=False),
]


def s_below_rho0(values):
    return None if values["S_m"] < values["rho0_m"] else "S_m must be smaller than rho0_m"


def make_node(ros_context, **overrides):
    return Node("param_probe", context=ros_context, parameter_overrides=[
        Parameter(name, value=value) for name, value in overrides.items()])


def test_values_and_descriptors(ros_context):
    node = make_node(ros_context, rho0_m=3)
    values = declare_and_validate(node, SPECS, [s_below_rho0])
    assert values == {"rho0_m": 3.0, "S_m": 1.0, "mode": "wheel", "beam_count": 360}
    description = node.describe_parameter("mode").description
    assert "Locomotion mode." in description and "foot" in description
    rho0 = node.describe_parameter("rho0_m")
    assert [(r.from_value, r.to_value, r.step) for r in rho0.floating_point_range] == [(0.1, 10.0, 0.0)]
    assert not rho0.read_only and not rho0.integer_range
    beams = node.describe_parameter("beam_count")
    assert [(r.from_value, r.to_value, r.step) for r in beams.integer_range] == [(4, 4096, 0)]
    assert beams.read_only and beams.additional_constraints == FIXED_AT_START_UP
    node.destroy_node()


def test_invalid_start_values_refuse_to_start(ros_context):
    node = make_node(ros_context, S_m=5.0)
    with pytest.raises(ParameterError, match="S_m must be smaller than rho0_m"):
        declare_and_validate(node, SPECS, [s_below_rho0])
    node.destroy_node()


def test_runtime_changes_are_validated(ros_context):
    node = make_node(ros_context)
    values = declare_and_validate(node, SPECS, [s_below_rho0])
    rejected = node.set_parameters([Parameter("rho0_m", value=0.5)])[0]
    assert not rejected.successful and "S_m must be smaller" in rejected.reason
    assert node.get_parameter("rho0_m").value == 2.0
    accepted = node.set_parameters([Parameter("mode", value="foot")])[0]
    assert accepted.successful and values["mode"] == "foot"
    out_of_range = node.set_parameters([Parameter("rho0_m", value=20.0)])[0]
    assert not out_of_range.successful and "out of range" in out_of_range.reason and values["rho0_m"] == 2.0
    fixed = node.set_parameters([Parameter("beam_count", value=720)])[0]
    assert not fixed.successful and "read-only" in fixed.reason and values["beam_count"] == 360
    node.destroy_node()


def test_a_parameter_the_node_does_not_have_is_refused(ros_context):
    node = make_node(ros_context, rho0_mm=3.0)
    with pytest.raises(ParameterError, match="rho0_mm: unknown parameter"):
        declare_and_validate(node, SPECS, [s_below_rho0])
    node.destroy_node()
