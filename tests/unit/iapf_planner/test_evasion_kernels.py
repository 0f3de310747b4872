"""Evasion kernels: the compiled speed caps of the primitives against the per-primitive loop they replaced."""
import math

import numpy as np

from iapf_planner.safety.collision_monitor import free_distance_m, stopping_speed_mps
from iapf_planner.safety.evasion import (EvasionLimits, _advance, _cap_speeds, _nearest_first, first_contacts,
                                        times_to_collision)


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
                               velocity_uncertainty_mps=rng.uniform(0.0, 0.3), static_radius_m=rng.uniform(0.2, 0.7))
        primitives = np.vstack([[rng.uniform(-1.0, 2.0), rng.uniform(-2.0, 2.0)], limits.primitives()])
        count = int(rng.integers(0, 80))
        points, velocity = rng.uniform(-6.0, 6.0, (count, 2)), rng.uniform(-1.5, 1.5, (count, 2))
        still = rng.uniform(-6.0, 6.0, (int(rng.integers(0, 80)), 2))
        v_mps, omega_radps = rng.uniform(-0.5, 2.0), rng.uniform(-1.0, 1.0)
        expected = times_to_collision(primitives, v_mps, omega_radps, points, velocity, limits, still)[0]
        got = first_contacts(primitives, v_mps, omega_radps, points, velocity, limits, still)
        np.testing.assert_array_equal(got, expected, err_msg=str(trial))
        contacts += int(np.isfinite(got).sum())
    assert 0 < contacts < 40 * len(primitives)


def test_rollouts_until_the_first_free_primitive_agree_with_all_of_them():
    rng = np.random.default_rng(5)
    found = 0
    for trial in range(40):
        limits = EvasionLimits(radius_m=0.5, max_speed_mps=1.0, max_accel_mps2=1.0, max_decel_mps2=1.0,
                               max_turn_rate_radps=2.0, max_angular_accel_radps2=4.0, horizon_s=4.0)
        primitives = limits.primitives()[rng.permutation(len(limits.primitives()))]
        points, velocity = rng.uniform(-4.0, 4.0, (30, 2)), rng.uniform(-1.0, 1.0, (30, 2))
        still = rng.uniform(-4.0, 4.0, (int(rng.integers(0, 60)), 2))
        every = first_contacts(primitives, 0.3, 0.0, points, velocity, limits, still)
        until = first_contacts(primitives, 0.3, 0.0, points, velocity, limits, still, until_free=True)
        free = np.flatnonzero(np.isinf(every))
        if len(free) == 0:
            np.testing.assert_array_equal(until, every)
            continue
        found += 1
        first = free[0]
        np.testing.assert_array_equal(until[:first + 1], every[:first + 1])
        assert np.isnan(until[first + 1:]).all()
    assert 0 < found < 40


def every_point_every_step(primitives, v0, w0, points, velocity, still, limits):
    """Times to collision and smallest gaps, every point looked at every step (what the bounds skip)."""
    all_points = np.vstack([points, still])
    all_velocity = np.vstack([velocity, np.zeros_like(still)])
    radius = np.r_[np.full(len(points), limits.radius_m), np.full(len(still), limits.static_contact_m)]
    growth = np.r_[np.full(len(points), limits.velocity_uncertainty_mps), np.zeros(len(still))]
    ttc, clearance = np.full(len(primitives), np.inf), np.full(len(primitives), np.inf)
    for k, (target_v, target_yaw) in enumerate(primitives):
        v, w, x, y, yaw = v0, w0, 0.0, 0.0, 0.0
        for n in range(1, int(math.ceil(limits.horizon_s / limits.step_s - 1e-9)) + 1):
            v, w, x, y, yaw = _advance(target_v, target_yaw, v, w, x, y, yaw, limits.max_accel_mps2,
                                       limits.max_decel_mps2, limits.max_turn_rate_radps,
                                       limits.max_angular_accel_radps2, limits.heading_gain, limits.step_s)
            t = n * limits.step_s
            moved = all_points + all_velocity * t
            gap = np.min(np.sqrt((moved[:, 0] - x) ** 2 + (moved[:, 1] - y) ** 2) - (radius + growth * t),
                         initial=np.inf)
            clearance[k] = min(clearance[k], gap)
            if gap < 0.0 and ttc[k] == np.inf:
                ttc[k] = t
    return ttc, clearance


def test_times_to_collision_equal_every_point_at_every_step():
    rng = np.random.default_rng(21)
    for trial in range(25):
        limits = EvasionLimits(radius_m=rng.uniform(0.3, 0.7), max_speed_mps=rng.uniform(0.3, 2.0),
                               max_accel_mps2=1.0, max_decel_mps2=2.0, max_turn_rate_radps=rng.uniform(0.5, 3.0),
                               max_angular_accel_radps2=3.0, horizon_s=rng.uniform(1.0, 5.0),
                               velocity_uncertainty_mps=rng.uniform(0.0, 0.3), static_radius_m=rng.uniform(0.2, 0.7))
        primitives = np.vstack([[0.0, 0.0], limits.primitives()])
        count = int(rng.integers(0, 40))
        points, velocity = rng.uniform(-6.0, 6.0, (count, 2)), rng.uniform(-1.5, 1.5, (count, 2))
        still = rng.uniform(-6.0, 6.0, (int(rng.integers(0, 60)), 2))
        v_mps, omega_radps = rng.choice([0.0, rng.uniform(-0.5, 2.0)]), rng.uniform(-1.0, 1.0)
        ttc, clearance = times_to_collision(primitives, v_mps, omega_radps, points, velocity, limits, still)
        expected_ttc, expected_clearance = every_point_every_step(primitives, v_mps, omega_radps, points, velocity,
                                                                  still, limits)
        np.testing.assert_array_equal(ttc, expected_ttc, err_msg=str(trial))
        np.testing.assert_allclose(clearance, expected_clearance, rtol=0.0, atol=1e-12, err_msg=str(trial))
