"""Pinocchio closed-loop IK/FK against the closed form, round trips, limits and the constraint Jacobian."""
import numpy as np
import pinocchio as pin
import pytest

from hybrid_leg_kinematics.configuration import load_robot_geometry
from hybrid_leg_kinematics.geometry import main_cylinder_lengths_m, pose_matrix
from hybrid_leg_kinematics.parallel_leg_ik import ParallelLegIk
from hybrid_leg_kinematics.pinocchio_model import build_robot_model, loop_residual
from hybrid_leg_kinematics.workspace import nearest_reachable_pose, pose_violations

GEOMETRY = load_robot_geometry()


@pytest.fixture(scope="module")
def ik():
    return ParallelLegIk(GEOMETRY)


def random_poses(count, seed=7):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform([-0.06, -0.06, -0.52], [0.06, 0.06, -0.44], (count, 3))
    rpy = rng.uniform(-0.12, 0.12, (count, 3))
    return [pose_matrix(p, r) for p, r in zip(xyz, rpy)]


def grid_poses():
    return [pose_matrix((x, y, z), (0.0, pitch, yaw)) for x in (-0.04, 0.0, 0.04) for y in (-0.04, 0.04)
            for z in (-0.51, -0.45) for pitch in (-0.06, 0.06) for yaw in (-0.1, 0.1)]


def test_model_has_twelve_upur_chains_eighteen_cylinders_and_the_wheels():
    robot = build_robot_model(GEOMETRY)
    assert sum(len(c) for c in robot.constraints.values()) == 12
    assert robot.model.nv == 2 * 6 + 12 * 6 + 6 + 4
    assert sum(len(v) for v in robot.main_q.values()) + sum(len(v) for v in robot.aux_q.values()) == 18
    pin.forwardKinematics(robot.model, robot.data, robot.q_home)
    assert np.abs(loop_residual(robot, ("foot", "wheel"))).max() < 1e-14


def test_constraint_jacobian_is_minus_the_residual_derivative():
    robot = build_robot_model(GEOMETRY)
    rng = np.random.default_rng(3)
    q = pin.integrate(robot.model, robot.q_home, 1e-6 * rng.standard_normal(robot.model.nv))
    pin.computeJointJacobians(robot.model, robot.data, q)
    loop_residual(robot, ("foot",))  # updates the constraint datas the Jacobian reads
    jacobian = pin.getConstraintsJacobian(robot.model, robot.data, robot.constraints["foot"],
                                          robot.constraint_datas["foot"])
    numeric = np.zeros_like(jacobian)
    for k in range(robot.model.nv):
        dv = np.zeros(robot.model.nv)
        dv[k] = 1e-6
        sides = []
        for sign in (1.0, -1.0):
            pin.forwardKinematics(robot.model, robot.data, pin.integrate(robot.model, q, sign * dv))
            sides.append(loop_residual(robot, ("foot",)))
        numeric[:, k] = (sides[0] - sides[1]) / 2e-6
    assert np.abs(jacobian).max() > 0.5
    assert np.abs(jacobian + numeric).max() < 1e-5


def test_ik_agrees_with_the_closed_form_below_a_nanometre(ik):
    for foot_pose, wheel_pose in zip(random_poses(20, seed=1), random_poses(20, seed=2)):
        results = ik.solve({"foot": foot_pose, "wheel": wheel_pose})
        for leg, pose in (("foot", foot_pose), ("wheel", wheel_pose)):
            assert results[leg].ok, results[leg].message
            closed_form = main_cylinder_lengths_m(GEOMETRY.legs[leg], pose)
            assert np.abs(results[leg].main_lengths_m - closed_form).max() < 1e-9


@pytest.mark.parametrize("leg", ["foot", "wheel"])
def test_forward_kinematics_round_trip_over_a_grid(ik, leg):
    poses = grid_poses()
    assert len(poses) == 48
    for pose in poses:
        assert not pose_violations(GEOMETRY.legs[leg], pose)
        lengths = ik.solve({leg: pose})[leg].main_lengths_m
        assert np.abs(lengths - main_cylinder_lengths_m(GEOMETRY.legs[leg], pose)).max() < 1e-9
        ik.solve({leg: GEOMETRY.legs[leg].home_pose})  # FK starts from home, not from the IK solution
        fk = ik.forward({leg: lengths})[leg]
        assert fk.converged
        assert np.abs(fk.pose - pose).max() < 1e-9


def test_out_of_reach_pose_fails_clearly_with_the_nearest_reachable_pose(ik):
    request = pose_matrix((0.30, 0.0, -0.46))
    result = ik.solve({"foot": request})["foot"]
    assert not result.reachable and not result.ok
    assert "length" in result.message and "> max" in result.message
    assert np.all(np.isfinite(result.pose)) and np.all(np.isfinite(result.main_lengths_m))
    leg = GEOMETRY.legs["foot"]
    assert not pose_violations(leg, result.pose)
    assert np.abs(result.main_lengths_m - main_cylinder_lengths_m(leg, result.pose)).max() < 1e-9
    assert result.main_lengths_m.max() <= leg.main_max_length_m + 1e-9
    distance = np.linalg.norm(result.pose[:3, 3] - request[:3, 3])
    assert distance < np.linalg.norm(leg.home_pose[:3, 3] - request[:3, 3])
    assert 0.05 < distance < 0.2


def test_nearest_reachable_pose_lies_on_the_workspace_boundary():
    leg = GEOMETRY.legs["wheel"]
    request = pose_matrix((0.0, 0.0, -0.75))
    nearest = nearest_reachable_pose(leg, request)
    assert not pose_violations(leg, nearest)
    assert main_cylinder_lengths_m(leg, nearest).max() == pytest.approx(leg.main_max_length_m, abs=1e-6)
    assert nearest[:2, 3] == pytest.approx([0.0, 0.0], abs=1e-5)


def test_auxiliary_stroke_violation_is_reported_not_hidden(ik):
    result = ik.solve({"wheel": GEOMETRY.legs["wheel"].home_pose}, {"wheel": -1.5})["wheel"]
    assert not result.reachable and "auxiliary cylinder" in result.message
    assert result.aux_lengths_m == pytest.approx(np.full(3, GEOMETRY.legs["wheel"].aux_max_length_m))


def test_bad_requests_raise_value_error(ik):
    with pytest.raises(ValueError):
        ik.solve({"foot": np.full((4, 4), np.nan)})
    with pytest.raises(ValueError):
        ik.solve({"arm": np.eye(4)})
    with pytest.raises(ValueError):
        ik.forward({"foot": np.ones(5)})
