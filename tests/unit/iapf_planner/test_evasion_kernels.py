"""Evasion kernels: the compiled speed caps of the primitives against the per-primitive loop they replaced."""
import math

import numpy as np

from iapf_planner.safety.collision_monitor import free_distance_m, stopping_speed_mps
from iapf_planner.safety.evasion import EvasionLimits, _cap_speeds, _nearest_first, first_contacts, times_to_collision


def capped_by_loop(primitives, static_points_base, limits, decel_mps2, reaction_time_s):
    """The array code: each moving primitive's speed capped by the stopping bound along its first twist's arc."""
    primitives = primitives.copy()
    for row in primitives:
        if row[0]:
            free_m = free_distance_m(static_points_base, limits.radius_m, row[0], limits.first_twist(row)[1])
            row[0] = math.copysign(min(abs(row[0]), stopping_speed_mps(free_m, decel_mps2, reaction_time_s)), row[0])
    return primitives


def test_speed_caps_equal_the_per_primitive_loop():
    rng = np.random.default_rng(8)
    capped_seen = False
    for trial in range(60):
        limits = EvasionLimits(radius_m=rng.uniform(0.2, 0.6), max_speed_mps=rng.uniform(0.3, 2.0),
                               max_accel_mps2=1.0, max_decel_mps2=2.0, max_turn_rate_radps=rng.uniform(0.5, 3.0),
                               max_angular_accel_radps2=3.0, horizon_s=3.0, heading_gain=rng.uniform(0.5, 3.0))
        primitives = np.vstack([[rng.uniform(-1.0, 2.0), rng.uniform(-2.0, 2.0)], limits.primitives()])
        points = rng.uniform(-3.0, 3.0, (int(rng.integers(0, 300)), 2))
        decel, reaction = rng.uniform(0.5, 3.0), rng.uniform(0.0, 0.3)
        expected = capped_by_loop(primitives, points, limits, decel, reaction)
        got = primitives.copy()
        _cap_speeds(got, *_nearest_first(points), limits.radius_m, limits.heading_gain, limits.max_turn_rate_radps, decel, reaction)
        np.testing.assert_array_equal(got, expected, err_msg=str(trial))
        capped_seen |= bool(np.any(np.abs(got[:, 0]) < np.abs(primitives[:, 0])))
    assert capped_seen


def test_first_contacts_equal_the_full_rollouts():
    rng = np.random.default_rng(11)
    contacts = 0
    for trial in range(40):
        limits = EvasionLimits(radius_m=rng.uniform(0.3, 0.7), max_speed_mps=rng.uniform(0.3, 2.0),
                               max_accel_mps2=1.0, max_decel_mps2=2.0, max_turn_rate_radps=rng.uniform(0.5, 3.0),
                               max_angular_accel_radps2=3.0, horizon_s=rng.uniform(1.0, 5.0),
                               velocity_uncertainty_mps=rng.uniform(0.0, 0.3))
        primitives = np.vstack([[rng.uniform(-1.0, 2.0), rng.uniform(-2.0, 2.0)], limits.primitives()])
        count = int(rng.integers(0, 80))
        points, velocity = rng.uniform(-6.0, 6.0, (count, 2)), rng.uniform(-1.5, 1.5, (count, 2))
        v_mps, omega_radps = rng.uniform(-0.5, 2.0), rng.uniform(-1.0, 1.0)
        expected = times_to_collision(primitives, v_mps, omega_radps, points, velocity, limits)[0]
        got = first_contacts(primitives, v_mps, omega_radps, points, velocity, limits)
        np.testing.assert_array_equal(got, expected, err_msg=str(trial))
        contacts += int(np.isfinite(got).sum())
    assert 0 < contacts < 40 * len(primitives)
