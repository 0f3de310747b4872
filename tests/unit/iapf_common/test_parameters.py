"""ParameterSpec validation and ROS parameter file loading (no rclpy)."""
import math

import pytest

from iapf_common.parameters import ParameterError, ParameterSpec, flatten, load_ros_params_file, nest, validate

SPECS = [
    ParameterSpec("rho0_m", 2.0, "influence distance", min_value=0.1, max_value=10.0),
    ParameterSpec("S_m", 1.0, "safety distance", min_value=0.0),
    ParameterSpec("algorithm", "iapf", "planner", choices=("apf", "iapf")),
    ParameterSpec("seed", 7, "rng seed", min_value=0),
    ParameterSpec("nested.flag", True, "a nested flag"),
]


def s_below_rho0(values):
    return None if values["S_m"] < values["rho0_m"] else "S_m must be smaller than rho0_m"


def test_defaults_fill_missing_values_and_ints_become_floats():
    values = validate(SPECS, {"rho0_m": 3})
    assert values == {"rho0_m": 3.0, "S_m": 1.0, "algorithm": "iapf", "seed": 7, "nested.flag": True}
    assert isinstance(values["rho0_m"], float)


@pytest.mark.parametrize("values, fragment", [
    ({"rho0_m": 0.0}, "below the minimum"),
    ({"rho0_m": 11.0}, "above the maximum"),
    ({"rho0_m": math.nan}, "must be finite"),
    ({"algorithm": "dwa"}, "not one of"),
    ({"seed": 1.5}, "expected int"),
    ({"seed": True}, "expected int"),
    ({"bogus": 1}, "unknown parameter"),
    ({"S_m": 2.5}, "S_m must be smaller than rho0_m"),
])
def test_invalid_values_are_rejected_with_a_clear_message(values, fragment):
    with pytest.raises(ParameterError, match=fragment):
        validate(SPECS, values, [s_below_rho0])


def test_every_problem_is_listed_at_once():
    with pytest.raises(ParameterError) as error:
        validate(SPECS, {"rho0_m": -1.0, "algorithm": "x", "bogus": 0})
    message = str(error.value)
    assert "rho0_m" in message and "algorithm" in message and "bogus" in message


def test_flatten_gives_ros_dotted_names():
    assert flatten({"a": {"b": 1, "c": {"d": 2}}, "e": 3}) == {"a.b": 1, "a.c.d": 2, "e": 3}
    assert nest({"a.b": 1, "a.c.d": 2, "e": 3}) == {"a": {"b": 1, "c": {"d": 2}}, "e": 3}


def test_load_ros_params_file_reads_node_and_wildcard_sections(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    use_sim_time: true\n    seed: 3\n"
        "/ns/planner:\n  ros__parameters:\n    rho0_m: 2.5\n    nested: {flag: false}\n"
        "other:\n  ros__parameters:\n    rho0_m: 9.0\n")
    assert load_ros_params_file(path, "planner") == {"seed": 3, "rho0_m": 2.5, "nested.flag": False}


@pytest.mark.parametrize("text", ["planner: [1, 2\n", "- a\n- b\n", "planner:\n  params: {}\n"])
def test_malformed_parameter_files_raise_parameter_error(tmp_path, text):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ParameterError, match="bad.yaml"):
        load_ros_params_file(path, "planner")


def test_missing_file_raises_parameter_error(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_ros_params_file(tmp_path / "absent.yaml", "planner")
