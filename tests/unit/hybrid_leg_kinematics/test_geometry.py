"""Geometry file, attachment points, closed-form lengths, universal joint angles, auxiliary lengths."""
import math

import numpy as np
import pytest

from iapf_common.parameters import ParameterError, load_ros_params_file, validate
from iapf_common.paths import config_file

from hybrid_leg_kinematics.configuration import GEOMETRY_RULES, RULES, load_robot_geometry
from hybrid_leg_kinematics.geometry import (auxiliary_lengths_m, auxiliary_rod_ends_m, check_pose,
                                            main_cylinder_lengths_m, pose_matrix, universal_joint_angles_rad)
from hybrid_leg_kinematics.params import GEOMETRY_PARAMETERS, PARAMETERS


@pytest.fixture(scope="module")
def geometry():
    return load_robot_geometry()


def test_geometry_file_matches_parameter_defaults():
    values = load_ros_params_file(config_file("robot_geometry.yaml", "hybrid_leg_kinematics"), "hybrid_leg_kinematics")
    defaults = {spec.name: spec.default for spec in GEOMETRY_PARAMETERS}
    assert set(values) == set(defaults)
    for name, value in values.items():
        assert value == pytest.approx(defaults[name], abs=1e-15), name


def test_node_parameter_file_validates():
    values = load_ros_params_file(config_file("hybrid_leg_kinematics.yaml", "hybrid_leg_kinematics"),
                                  "hybrid_leg_kinematics")
    assert validate(PARAMETERS, values, RULES)["mode"] == "wheel"


def test_attachment_points_lie_on_their_circles_and_legs_are_180_degrees_apart(geometry):
    foot, wheel = geometry.legs["foot"], geometry.legs["wheel"]
    assert np.allclose(np.linalg.norm(foot.platform_points_m[:, :2], axis=1), 0.40)
    assert np.allclose(np.linalg.norm(foot.arch_points_m[:, :2], axis=1), 0.32)
    rotate_pi = np.diag([-1.0, -1.0, 1.0])
    assert np.allclose(wheel.platform_points_m @ rotate_pi.T, foot.platform_points_m)
    assert np.allclose(wheel.arch_points_m @ rotate_pi.T, foot.arch_points_m)
    assert np.abs(foot.platform_points_m[:, :2]).max() < 0.5  # inside the 1 m x 1 m platform


def test_home_lengths_are_equal_and_inside_the_stroke(geometry):
    for leg in geometry.legs.values():
        lengths = main_cylinder_lengths_m(leg, leg.home_pose)
        assert np.ptp(lengths) < 1e-12
        assert leg.main_min_length_m < lengths[0] < leg.main_max_length_m
        assert lengths[0] == pytest.approx(0.5302, abs=1e-4)


def test_closed_form_length_matches_the_definition(geometry):
    leg = geometry.legs["foot"]
    pose = pose_matrix((0.03, -0.02, -0.5), (0.1, -0.05, 0.2))
    expected = [np.linalg.norm(pose[:3, 3] + pose[:3, :3] @ b - a)
                for a, b in zip(leg.platform_points_m, leg.arch_points_m)]
    assert np.allclose(main_cylinder_lengths_m(leg, pose), expected, atol=1e-15)
    batch = np.stack([pose, leg.home_pose])
    assert main_cylinder_lengths_m(leg, batch).shape == (2, 6)


def test_universal_joint_angle_is_zero_for_a_vertical_cylinder(geometry):
    leg = geometry.legs["foot"]
    offset = leg.platform_points_m[0] - leg.arch_points_m[0]
    pose = pose_matrix((offset[0], offset[1], -0.5))
    assert universal_joint_angles_rad(leg, pose)[0] == pytest.approx([0.0, 0.0], abs=1e-12)


def test_auxiliary_lengths_reach_the_requested_contact_height(geometry):
    wheel = geometry.legs["wheel"]
    lengths = auxiliary_lengths_m(wheel, wheel.home_pose, -0.785)
    assert lengths == pytest.approx([0.785 - 0.48 - 0.08, 0.785 - 0.48 - 0.08, 0.785 - 0.48 - 0.05])
    tilted = pose_matrix((0.0, 0.0, -0.48), (0.1, 0.05, 0.3))
    lengths = auxiliary_lengths_m(wheel, tilted, -0.785)
    contact_z = auxiliary_rod_ends_m(wheel, tilted, lengths)[:, 2] - wheel.contact_offsets_m
    assert contact_z == pytest.approx(np.full(3, -0.785), abs=1e-12)


@pytest.mark.parametrize("bad", [np.eye(3), np.full((4, 4), np.nan), np.diag([1.0, 1.0, -1.0, 1.0]),
                                 pose_matrix() * 2.0])
def test_bad_poses_are_refused(bad):
    with pytest.raises(ValueError):
        check_pose(bad)


def test_geometry_whose_home_pose_is_out_of_stroke_is_rejected():
    with pytest.raises(ParameterError, match="home pose out of the workspace"):
        validate(GEOMETRY_PARAMETERS, {"geometry.main_cylinder_min_length_m": 0.6}, GEOMETRY_RULES)


def test_body_height_outside_the_auxiliary_stroke_is_rejected():
    with pytest.raises(ParameterError, match="auxiliary lengths"):
        validate(PARAMETERS, {"body_height_m": 1.2}, RULES)


def test_legs_are_perpendicular_to_the_platform_at_home(geometry):
    for leg in geometry.legs.values():
        assert np.allclose(leg.home_pose[:3, :3], np.eye(3))
        assert leg.home_pose[2, 3] == pytest.approx(-0.48)
    assert math.isclose(geometry.tricycle.track_m, 0.56)
