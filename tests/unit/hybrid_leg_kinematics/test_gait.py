"""Stepping gait: support leg fixed in the world, lift-advance-lower swing, realised twist, limits, rest."""
import numpy as np
import pytest

from iapf_common.parameters import ParameterError, validate

from iapf_common.frames import compose, se2_exp

from hybrid_leg_kinematics.gait import GaitParams, SteppingGait, gait_violations
from hybrid_leg_kinematics.configuration import RULES, load_robot_geometry
from hybrid_leg_kinematics.params import PARAMETERS

GEOMETRY = load_robot_geometry()
PARAMS = GaitParams(step_period_s=2.0, lift_height_m=0.04, lift_fraction=0.25, max_stride_m=0.12,
                    max_turn_rad=0.2)
HOME_Z = -0.48


def make_gait():
    return SteppingGait(PARAMS, {leg: g.home_pose for leg, g in GEOMETRY.legs.items()})


def planar(pose):
    return np.array([pose[0, 3], pose[1, 3], np.arctan2(pose[1, 0], pose[0, 0])])


def run(gait, v, omega, t_end, dt=0.01):
    """Integrate the hip in the world with the gait's body twist; returns per-step records."""
    hip = np.zeros(3)
    records = []
    for t in np.arange(0.0, t_end, dt):
        targets = gait.step(float(t), v, omega)
        records.append((float(t), hip.copy(), targets))
        hip = compose(hip, se2_exp(targets.body_v_mps, targets.body_omega_radps, dt))
    return records


def test_steady_command_is_realised_after_the_first_half_cycle():
    records = run(make_gait(), 0.08, 0.1, 6.0)
    later = [r for r in records if r[0] >= 1.0]
    assert all(r[2].body_v_mps == pytest.approx(0.08) for r in later)
    assert all(r[2].body_omega_radps == pytest.approx(0.1) for r in later)
    assert records[50][2].body_v_mps == pytest.approx(0.04)  # first half: from rest, half the stride


def test_support_leg_stays_fixed_in_the_world():
    records = run(make_gait(), 0.1, 0.15, 4.0)
    for support in ("foot", "wheel"):
        for start in (0.0, 1.0, 2.0, 3.0):
            phase = [r for r in records if start + 0.02 <= r[0] < start + 0.98 and r[2].support_leg == support]
            if not phase:
                continue
            world = [compose(hip, planar(t.arch_poses[support])) for _, hip, t in phase]
            assert np.ptp(np.array(world), axis=0).max() < 2e-3  # Euler integration of the hip at 10 ms


def test_legs_alternate_and_the_swing_leg_lifts_advances_and_lowers():
    records = run(make_gait(), 0.1, 0.0, 2.0)
    supports = [r[2].support_leg for r in records]
    assert supports[10] == "foot" and supports[110] == "wheel"
    swing = [(t, targets.arch_poses["wheel"]) for t, _, targets in records if t < 1.0]
    heights = np.array([pose[2, 3] - HOME_Z for _, pose in swing])
    assert heights[0] == pytest.approx(0.0, abs=1e-12)
    assert heights.max() == pytest.approx(0.04)
    assert heights[-1] == pytest.approx(0.0, abs=1e-4)
    x = np.array([pose[0, 3] for _, pose in swing])
    lifted = heights > 0.04 - 1e-9
    assert x[:20].max() == pytest.approx(0.0, abs=1e-6)          # lift before advancing
    assert x[lifted].min() < 0.01 and x[lifted].max() > 0.04       # advance while lifted
    assert x[-1] == pytest.approx(0.05, abs=1e-3)                   # lands at +T/2 v


def test_stride_limit_scales_the_command():
    gait = make_gait()
    targets = gait.step(0.0, 0.5, 0.0)
    assert targets.scale == pytest.approx(0.12 / 0.5)
    records = run(make_gait(), 0.5, 0.0, 3.0)
    assert records[-1][2].body_v_mps == pytest.approx(0.12)


def test_zero_command_brings_the_gait_to_rest_at_home():
    gait = make_gait()
    for t in np.arange(0.0, 3.0, 0.1):
        gait.step(float(t), 0.1, 0.0)
    t = 3.0
    while not gait.at_rest and t < 10.0:
        targets = gait.step(t, 0.0, 0.0)
        t += 0.1
    assert gait.at_rest and t < 6.0
    targets = gait.step(t, 0.0, 0.0)
    for leg, pose in targets.arch_poses.items():
        assert np.allclose(pose, GEOMETRY.legs[leg].home_pose)


def test_gait_outside_the_workspace_is_rejected():
    assert not gait_violations(GEOMETRY, PARAMS)
    assert gait_violations(GEOMETRY, GaitParams(2.0, 0.04, 0.25, 0.4, 0.2))
    with pytest.raises(ParameterError, match="worst-case gait"):
        validate(PARAMETERS, {"gait.max_stride_m": 0.4}, RULES)


def test_non_finite_input_is_refused():
    with pytest.raises(ValueError, match="finite"):
        make_gait().step(0.0, float("inf"), 0.0)
