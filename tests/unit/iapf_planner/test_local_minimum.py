"""Eq 17 local-minimum detection: force balance, two-period oscillation, added no-progress window."""
import numpy as np

from iapf_planner.potential.local_minimum import LocalMinimumDetector

STEP_M = 0.02  # V_rob * dt of Table 1 at 0.1 s
ATT = np.array([400.0, 0.0])


def detector():
    return LocalMinimumDetector(delta_f=0.02, delta_p_m=0.01, window_steps=30, progress_ratio=0.25,
                                step_distance_m=STEP_M)


def test_force_balance_is_relative_to_the_attraction():
    d = detector()
    assert d.detected(ATT, np.array([-395.0, 0.0]))   # |F_sum| = 5 <= 0.02 * 400
    assert not d.detected(ATT, np.array([-380.0, 0.0]))  # 20 > 8


def test_two_period_oscillation_is_detected():
    d = detector()
    for k in range(6):
        d.observe(np.array([STEP_M * (k % 2), 0.0]))
    assert d.oscillating()
    assert d.detected(ATT, np.array([-100.0, 0.0]))


def test_straight_motion_is_not_a_local_minimum():
    d = detector()
    for k in range(60):
        d.observe(np.array([STEP_M * k, 0.0]))
        assert not d.detected(ATT, np.array([-100.0, 50.0]))


def test_turning_in_place_is_not_a_local_minimum():
    d = detector()
    for _ in range(60):
        d.observe(np.array([1.0, 1.0]))
    assert not d.oscillating() and not d.stalled()


def test_slow_oscillation_is_caught_by_the_window():
    d = detector()
    radius = 16 * STEP_M / (2 * np.pi)   # circling a 16-step loop: never back within delta_p after 2 steps
    detections = []
    for k in range(80):
        angle = 2 * np.pi * k / 16
        d.observe(radius * np.array([np.cos(angle), np.sin(angle)]))
        detections.append(d.detected(ATT, np.array([-100.0, 0.0])))
        assert not d.oscillating()
    assert not any(detections[:30]) and all(detections[31:])


def test_no_repulsion_means_no_local_minimum():
    d = detector()
    for k in range(6):
        d.observe(np.array([STEP_M * (k % 2), 0.0]))
    assert not d.detected(np.zeros(2), np.zeros(2))
