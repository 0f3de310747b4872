"""Planner parameters: the paper profile is Table 1, the rest derives from the robot description by the
documented rules unless set, range and cross-rule rejection, the shipped YAML file."""
import re

import pytest

from iapf_common.parameters import ParameterError, load_ros_params_file
from iapf_common.paths import config_file
from iapf_common.robot import load_robot_values
from iapf_planner.params import PLANNER_PARAMETERS, PlannerParams, default_params, planner_values, profile_values

TABLE_1 = dict(rho0_m=2.0, k_ax=200.0, k_av=200.0, k_aa=200.0, k_rx=1000.0, k_rv=1000.0, k_ra=1000.0, d0_m=2.0,
               n=2.0, R0_m=2.5, S_m=1.0, robot_radius_m=0.5, robot_speed_mps=0.2, delta_f=0.02, delta_p_m=0.01)
GEOMETRY = ("S_m", "rho0_m", "R0_m", "d0_m", "obstacle_resolution_m", "goal_tolerance_m", "stop_zone_margin_m",
            "slowdown_zone_margin_m")


def test_the_paper_profile_is_table_1_with_the_constant_v_rob():
    params = default_params(profile="paper")
    assert {name: getattr(params, name) for name in TABLE_1} == TABLE_1
    assert params.speed_mode == "constant" and not params.stopping_bound_enabled
    assert params.algorithm == "iapf" and params.control_period_s == 0.1


def test_the_wheel_foot_robot_derives_table_1_geometry_and_regulates_up_to_its_top_speed():
    derived, paper = default_params(), default_params(profile="paper")
    assert {name: getattr(derived, name) for name in GEOMETRY} == {name: getattr(paper, name) for name in GEOMETRY}
    assert (derived.k_rx, derived.k_rv, derived.k_av) == (1000.0, 1000.0, 200.0)
    assert derived.speed_mode == "regulated" and derived.stopping_bound_enabled
    assert derived.robot_speed_mps == derived.robot.max_speed_mps == 1.0


@pytest.mark.parametrize("radius_m", [0.15, 0.3, 0.8])
def test_every_derived_parameter_follows_its_documented_rule(radius_m):
    values = planner_values({"robot.radius_m": radius_m})
    s_m = 2.0 * radius_m
    expected = {"S_m": s_m, "rho0_m": 2.0 * s_m, "R0_m": 2.5 * s_m, "d0_m": 2.0 * s_m,
                "obstacle_resolution_m": 0.5 * s_m, "goal_tolerance_m": 0.1 * s_m, "stop_zone_margin_m": 0.1 * s_m,
                "slowdown_zone_margin_m": 0.3 * s_m, "k_rx": 1000.0 * s_m**4, "k_rv": 1000.0 * s_m,
                "k_ra": 1000.0 * s_m, "k_av": 200.0 * s_m, "k_aa": 200.0 * s_m, "guidance.grid_resolution_m": 0.1 * s_m,
                "guidance.lookahead_m": 2.0 * s_m, "proximity_slowdown_m": 0.5 * s_m,
                "required_movement_radius_m": 0.5 * s_m, "backoff_distance_m": 0.3 * s_m}
    assert {name: values[name] for name in expected} == pytest.approx(expected, rel=1e-12)
    for spec in PLANNER_PARAMETERS:
        if spec.derived is not None:
            assert spec.derived.rule in spec.documentation


def test_the_limits_come_from_the_robot_description():
    compact = load_robot_values("compact")
    params = default_params(**compact)
    assert params.robot_radius_m == 0.3 and params.robot_speed_mps == 2.0
    assert (params.max_turn_rate_radps, params.max_linear_accel_mps2, params.max_angular_accel_radps2) == (3.0, 2.0,
                                                                                                          8.0)


def test_explicit_values_win_over_the_derivation_and_the_profile():
    values = planner_values({"robot.radius_m": 0.3, "S_m": 0.4})
    assert (values["S_m"], values["rho0_m"], values["R0_m"]) == pytest.approx((0.4, 0.8, 1.0))
    values = planner_values({"robot.radius_m": 0.3, "rho0_m": 1.0})
    assert (values["S_m"], values["rho0_m"], values["R0_m"]) == pytest.approx((0.6, 1.0, 1.25))
    values = planner_values({"profile": "paper", "robot_speed_mps": 0.5, "S_m": 0.9})
    assert (values["robot_speed_mps"], values["S_m"], values["rho0_m"]) == (0.5, 0.9, 2.0)


def test_yaml_file_sets_the_parameters_neither_derived_nor_pinned_by_the_paper_profile():
    """A value in the file would win over ``-p profile:=paper``, so the file leaves the profile's parameters
    (and the derived ones) commented out; with the file, the paper profile still gets its values."""
    values = load_ros_params_file(config_file("iapf_planner.yaml", "iapf_planner"), "iapf_planner")
    paper = profile_values("paper")
    independent = {spec.name for spec in PLANNER_PARAMETERS if spec.derived is None
                   and not spec.name.startswith("robot.") and spec.name not in paper}
    assert set(values) == independent
    assert PlannerParams.from_values(planner_values(values)) == default_params()
    with_paper = planner_values({**values, "profile": "paper"})
    assert all(with_paper[name] == value for name, value in paper.items())


@pytest.mark.parametrize("overrides, message", [
    (dict(rho0_m=-1.0), "rho0_m: -1.0 is below the minimum"),
    (dict(algorithm="rrt"), "algorithm: 'rrt' is not one of"),
    (dict(k_rx=float("nan")), "k_rx: must be finite"),
    (dict(local_minimum_window_steps=2.5), "local_minimum_window_steps: expected int"),
    (dict(R0_m=2.0), "R0_m (2.0) must be greater than rho0_m (2.0): paper: R0 > rho0"),
    (dict(S_m=2.0, R0_m=3.0, rho0_m=2.0), "S_m (2.0) must be smaller than rho0_m (2.0)"),
    ({"robot.radius_m": 0.3, "S_m": 0.25}, "robot.radius_m (0.3) must be smaller than S_m (0.25)"),
    (dict(obstacle_resolution_m=1.5), "obstacle_resolution_m (1.5) must not exceed S_m"),
    (dict(goal_tolerance_m=1.0), "goal_tolerance_m (1.0) must be smaller than S_m"),
    (dict(robot_speed_mps=1.5), "robot_speed_mps (1.5) must not exceed robot.max_speed_mps (1.0)"),
    ({"robot.radius_m": 20.0}, "robot.radius_m: 20.0 is above the maximum"),
    (dict(profile="papers"), "profile: 'papers' is not one of ['robot', 'paper'] (did you mean 'paper'?)"),
    (dict(rho0_mm=2.0), "rho0_mm: unknown parameter (did you mean 'rho0_m'?)"),
])
def test_bad_values_are_rejected_with_a_clear_message(overrides, message):
    with pytest.raises(ParameterError) as error:
        planner_values(overrides)
    assert message in str(error.value)


def test_a_derived_value_out_of_range_names_its_rule():
    with pytest.raises(ParameterError, match=r"obstacle_resolution_m: 6.0 is above the maximum 5.0 \(derived: 0.5 x "
                                             r"S_m\)"):
        planner_values({"S_m": 12.0})


def test_from_values_needs_the_validated_dict():
    with pytest.raises(ValueError, match="missing"):
        PlannerParams.from_values({"algorithm": "apf"})


def test_the_parameter_page_is_generated_from_the_declaration():
    from iapf_planner import param_docs
    assert param_docs.main(["--check"]) == 0, "run: python -m iapf_planner.param_docs"


GUIDANCE_RENAMES = [(f"guidance_{name}", f"guidance.{name}") for name in
                    ("enabled", "use_map", "lookahead_m", "clearance_penalty", "replan_period_s")] + \
                   [(f"grid_{name}", f"guidance.grid_{name}") for name in ("width_m", "resolution_m", "log_odds_hit")]


@pytest.mark.parametrize("old, new", GUIDANCE_RENAMES)
def test_a_guidance_parameter_under_its_old_flat_name_is_refused_with_its_namespaced_name(old, new):
    with pytest.raises(ParameterError, match=re.escape(f"{old}: unknown parameter (did you mean '{new}'?)")):
        planner_values({old: 1.0})
    assert new in planner_values({})
