"""Controller core: wheel mode joint commands, stale command, mode switch both ways, foot mode IK, body height."""
import numpy as np
import pytest

from iapf_common.parameters import ParameterError, validate

from hybrid_leg_kinematics.controller import KinematicsController
from hybrid_leg_kinematics.gait import minimum_jerk
from hybrid_leg_kinematics.geometry import body_height_range_m
from hybrid_leg_kinematics.joint_names import AUX_CYLINDERS, CYLINDERS, JOINT_NAMES
from hybrid_leg_kinematics.configuration import RULES
from hybrid_leg_kinematics.params import PARAMETERS

INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}
AUX_NAMES = AUX_CYLINDERS["foot"] + AUX_CYLINDERS["wheel"]


def make_controller(**values):
    return KinematicsController(validate(PARAMETERS, values, RULES))


def test_joint_names_are_eighteen_cylinders_three_wheels_and_the_steering():
    assert len(CYLINDERS) == 18 and len(JOINT_NAMES) == 22 and len(set(JOINT_NAMES)) == 22


def test_wheel_mode_maps_the_twist_and_stops_on_a_stale_command():
    controller = make_controller()
    controller.set_command(0.0, 0.4, 0.0)
    controller.step(0.0)
    out = controller.step(0.1)
    assert out.velocities[INDEX["left_drive_wheel"]] == pytest.approx(0.4 / 0.08)
    assert out.positions[INDEX["left_drive_wheel"]] == pytest.approx(0.5)
    assert (out.body_v_mps, out.body_omega_radps) == pytest.approx((0.4, 0.0))
    assert out.positions[INDEX["foot_aux_cylinder_1"]] == pytest.approx(0.0)      # feet raised
    assert out.positions[INDEX["wheel_aux_cylinder_1"]] == pytest.approx(0.785 - 0.48 - 0.08 - 0.15)
    assert out.positions[INDEX["foot_main_cylinder_1"]] == pytest.approx(0.5302 - 0.40, abs=1e-4)
    stale = controller.step(0.7)
    assert stale.velocities[INDEX["left_drive_wheel"]] == 0.0 and stale.body_v_mps == 0.0


def test_switch_to_foot_lowers_the_feet_then_steps_and_back():
    controller = make_controller(mode_switch_duration_s=1.0)
    controller.update_values({"mode": "foot"})
    t, modes = 0.0, []
    for _ in range(60):
        controller.set_command(t, 0.1, 0.0)
        out = controller.step(t)
        modes.append(out.mode)
        assert not any("IK" in w for w in out.warnings), out.warnings
        assert out.velocities[INDEX["left_drive_wheel"]] == 0.0
        t += 0.1
    assert modes[0] == "to_foot" and modes[-1] == "foot"
    assert out.positions[INDEX["foot_aux_cylinder_1"]] == pytest.approx(0.785 - 0.48 - 0.02 - 0.15)
    assert out.body_v_mps == pytest.approx(0.1)
    controller.update_values({"mode": "wheel"})
    for _ in range(60):
        controller.set_command(t, 0.1, 0.0)
        out = controller.step(t)
        t += 0.1
    assert out.mode == "wheel"
    assert out.positions[INDEX["foot_aux_cylinder_1"]] == pytest.approx(0.0)
    assert out.velocities[INDEX["left_drive_wheel"]] == pytest.approx(0.1 / 0.08)


def test_foot_mode_commands_match_the_closed_form_lengths():
    from hybrid_leg_kinematics.geometry import main_cylinder_lengths_m

    controller = make_controller(mode="foot")
    for k in range(25):
        controller.set_command(0.1 * k, 0.1, 0.1)
        out = controller.step(0.1 * k)
    for leg in ("foot", "wheel"):
        lengths = main_cylinder_lengths_m(controller.geometry.legs[leg], out.arch_poses[leg])
        commanded = np.array([out.positions[INDEX[f"{leg}_main_cylinder_{i}"]] for i in range(1, 7)]) + 0.40
        assert np.abs(commanded - lengths).max() < 1e-9
    assert np.all(np.isfinite(out.velocities))


def test_non_finite_command_is_refused():
    with pytest.raises(ValueError, match="finite"):
        make_controller().set_command(0.0, float("nan"), 0.0)


def contact_z(controller, out, leg):
    """Hip-frame z of the leg's ground contacts (rod ends less the foot plate / wheel radius)."""
    return out.rod_ends_m[leg][:, 2] - controller.geometry.legs[leg].contact_offsets_m


def test_body_height_change_at_runtime_ramps_and_the_support_leg_stands_at_the_new_height():
    controller = make_controller(mode="foot")
    t = 0.0
    for _ in range(30):
        controller.set_command(t, 0.1, 0.0)
        controller.step(t)
        t += 0.1
    controller.update_values({"body_height_m": 0.75})
    change_s, outputs = t, []
    for _ in range(40):
        controller.set_command(t, 0.1, 0.0)
        outputs.append(controller.step(t))
        t += 0.1
    mid = outputs[10]  # 1.0 s into the 2.0 s minimum-jerk ramp: half way
    assert mid.t_s == pytest.approx(change_s + 1.0)
    assert contact_z(controller, mid, mid.support_leg) == pytest.approx(np.full(3, -0.5 * (0.785 + 0.75)),
                                                                        abs=1e-12)
    assert controller.values["body_height_m"] == 0.75
    feet = [INDEX[f"foot_aux_cylinder_{j}"] for j in (1, 2, 3)]
    steps = np.abs(np.diff([out.positions[feet] for out in outputs], axis=0)).max()
    assert 0.003 < steps < 1.875 * 0.035 / 20  # 35 mm over 20 steps; minimum-jerk peak rate = 1.875 x mean
    settled = [out for out in outputs if out.t_s >= change_s + 2.0]
    assert {out.support_leg for out in settled} == {"foot", "wheel"}
    for out in settled:
        assert not out.warnings, out.warnings
        assert contact_z(controller, out, out.support_leg) == pytest.approx(np.full(3, -0.75), abs=1e-12)
        swing = "wheel" if out.support_leg == "foot" else "foot"
        lift = out.arch_poses[swing][2, 3] + 0.48
        assert contact_z(controller, out, swing) == pytest.approx(np.full(3, -0.75 + lift), abs=1e-12)
        lengths = controller.geometry.legs["foot"].aux_min_length_m + out.positions[feet]
        assert lengths == pytest.approx(np.full(3, 0.75 - 0.48 - 0.02), abs=1e-12)  # level arch: h - depth - plate
    for _ in range(40):  # come to rest at home: closed-form lengths of all six auxiliary cylinders
        out = controller.step(t)
        t += 0.1
    assert out.support_leg is None and controller.gait.at_rest
    extension = {name: out.positions[INDEX[name]] for name in AUX_NAMES}
    assert [extension[f"foot_aux_cylinder_{j}"] for j in (1, 2, 3)] == pytest.approx(
        [0.75 - 0.48 - 0.02 - 0.15] * 3, abs=1e-12)
    assert [extension[f"wheel_aux_cylinder_{j}"] for j in (1, 2, 3)] == pytest.approx(
        [0.75 - 0.48 - 0.08 - 0.15, 0.75 - 0.48 - 0.08 - 0.15, 0.75 - 0.48 - 0.05 - 0.15], abs=1e-12)


def test_body_height_the_auxiliary_stroke_cannot_hold_is_refused_with_the_reason():
    controller = make_controller(mode="foot")
    before = controller.step(0.0)
    for height in (0.70, 0.81):
        reason = r"auxiliary lengths .* \(the auxiliary stroke holds 0\.71\.\.0\.8 m\)"
        with pytest.raises(ParameterError, match=reason):
            controller.update_values({"body_height_m": height})
    with pytest.raises(ParameterError, match="below the minimum"):
        controller.update_values({"body_height_m": 0.05})
    assert controller.values["body_height_m"] == 0.785
    after = controller.step(3.0)
    assert after.positions == pytest.approx(before.positions, abs=1e-15)
    assert body_height_range_m(controller.geometry) == pytest.approx((0.71, 0.80), abs=1e-12)
    for height in (0.80, 0.71):  # the range ends are admitted
        controller.update_values({"body_height_m": height})
        assert controller.values["body_height_m"] == height


def test_a_clock_going_back_during_a_height_ramp_ends_the_ramp_at_the_new_height():
    controller = make_controller()
    controller.step(10.0)
    controller.update_values({"body_height_m": 0.72})
    start = controller.step(10.5).positions[INDEX["wheel_aux_cylinder_1"]]  # the ramp starts at the next step
    assert start == pytest.approx(0.785 - 0.48 - 0.08 - 0.15, abs=1e-12)
    assert controller.step(11.0).positions[INDEX["wheel_aux_cylinder_1"]] == pytest.approx(
        start - minimum_jerk(0.25) * (0.785 - 0.72), abs=1e-12)
    restarted = controller.step(1.0)  # e.g. the simulation was restarted
    assert restarted.positions[INDEX["wheel_aux_cylinder_1"]] == pytest.approx(0.72 - 0.48 - 0.08 - 0.15, abs=1e-12)
