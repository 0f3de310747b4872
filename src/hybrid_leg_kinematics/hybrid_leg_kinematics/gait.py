"""Foot mode: alternating-support stepping gait of the wheel leg and the foot leg (Section 2 of Tang et al.).

"The wheel of the wheeled leg comes into point contact with the ground alternately with the foot of the leg":
a cycle of ``step_period_s`` has two halves of ``T = step_period_s / 2``. In each half one leg supports (its
arch frame is fixed to the ground, so in the hip frame it moves back under the advancing hip) and the other
swings: its arch frame lifts, advances and lowers (minimum-jerk profiles; ``lift_fraction`` of the half each
for lifting and lowering, the rest for advancing in the hip's x, y and yaw).

Leg offsets are planar transforms ``o = (x, y, yaw)`` of the home arch pose, in the hip frame. With the twist
``xi_k`` latched at the start of half ``k`` (limited to ``max_stride_m`` and ``max_turn_rad`` per half by one
common factor), the swing leg lands at ``exp(+T/2 xi_k)`` and the support leg ends at ``exp(-T/2 xi_k)``, so the
hip moves by ``D_k = exp(T/2 xi_{k-1}) exp(T/2 xi_k)`` during the half at the constant body twist
``log(D_k) / T`` (equal to ``xi`` for a steady command). Offsets never leave ``exp(+-T/2 xi)`` of a limited xi,
which :func:`gait_violations` checks against the leg workspace. No pinocchio here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from iapf_common.frames import compose, constant_twist_pose, inverse, se2_exp, se2_log_twist

from hybrid_leg_kinematics.geometry import LEG_NAMES, RobotGeometry, pose_matrix
from hybrid_leg_kinematics.workspace import limit_margins

FIRST_SUPPORT = "foot"


@dataclass(frozen=True)
class GaitParams:
    """Timing and size of the stepping gait."""

    step_period_s: float
    lift_height_m: float
    lift_fraction: float
    max_stride_m: float
    max_turn_rad: float

    @classmethod
    def from_values(cls, values: Mapping[str, object]) -> "GaitParams":
        """From validated parameter values (``gait.*`` rows of :mod:`hybrid_leg_kinematics.params`)."""
        return cls(*(float(values[f"gait.{name}"]) for name in
                     ("step_period_s", "lift_height_m", "lift_fraction", "max_stride_m", "max_turn_rad")))

    @property
    def half_period_s(self) -> float:
        """Duration of one support phase."""
        return 0.5 * self.step_period_s


@dataclass(frozen=True)
class GaitTargets:
    """What the gait asks for at one instant."""

    arch_poses: dict[str, np.ndarray]   # 4x4, hip frame
    lift_m: dict[str, float]            # arch lift above its ground-contact height (0 for the support leg)
    support_leg: Optional[str]          # None at rest (both legs on the ground)
    body_v_mps: float
    body_omega_radps: float
    scale: float                        # < 1 when the stride/turn limit cut the commanded twist


def minimum_jerk(s: float) -> float:
    """0 -> 1 profile with zero velocity and acceleration at both ends; ``s`` outside [0, 1] saturates."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def limited_twist(v_mps: float, omega_radps: float, params: GaitParams) -> tuple[float, float, float]:
    """The command scaled so one half cycle stays within the stride and turn limits; returns (v, omega, scale)."""
    half = params.half_period_s
    limits = [1.0]
    if abs(v_mps) * half > params.max_stride_m:
        limits.append(params.max_stride_m / (abs(v_mps) * half))
    if abs(omega_radps) * half > params.max_turn_rad:
        limits.append(params.max_turn_rad / (abs(omega_radps) * half))
    scale = min(limits)
    return v_mps * scale, omega_radps * scale, scale


def arch_pose_from_offset(home_pose: np.ndarray, offset: np.ndarray, lift_m: float) -> np.ndarray:
    """Home arch pose moved by the planar offset (hip frame) and lifted by ``lift_m``."""
    return pose_matrix((offset[0], offset[1], lift_m), (0.0, 0.0, offset[2])) @ home_pose


def swing_profile(tau_s: float, params: GaitParams) -> tuple[float, float]:
    """(advance share 0..1, lift share 0..1) of the swing leg ``tau_s`` into the half cycle."""
    share = tau_s / params.half_period_s
    f = params.lift_fraction
    advance = minimum_jerk((share - f) / (1.0 - 2.0 * f))
    lift = minimum_jerk(share / f) if share < 0.5 else minimum_jerk((1.0 - share) / f)
    return advance, lift


class SteppingGait:
    """State machine of the alternating-support gait; :meth:`step` gives the targets at sim time ``t_s``."""

    def __init__(self, params: GaitParams, home_poses: Mapping[str, np.ndarray]):
        self.params = params
        self.home_poses = dict(home_poses)
        self._reset()

    def _reset(self) -> None:
        self._offsets = {leg: np.zeros(3) for leg in LEG_NAMES}
        self._support: Optional[str] = None
        self._half_start_s = 0.0
        self._xi_previous = (0.0, 0.0)
        self._xi = (0.0, 0.0)
        self._scale = 1.0

    @property
    def at_rest(self) -> bool:
        """Both legs on the ground at home, no step under way."""
        return self._support is None

    def _begin_half(self, t_s: float, support: str, v_mps: float, omega_radps: float) -> None:
        v_mps, omega_radps, self._scale = limited_twist(v_mps, omega_radps, self.params)
        self._xi_previous, self._xi = self._xi, (v_mps, omega_radps)
        self._support = support
        self._half_start_s = t_s

    def _finish_half(self) -> None:
        half = self.params.half_period_s
        swing = self._swing_leg()
        self._offsets[self._support] = se2_exp(*self._xi, -0.5 * half)
        self._offsets[swing] = se2_exp(*self._xi, 0.5 * half)

    def _swing_leg(self) -> str:
        return LEG_NAMES[1] if self._support == LEG_NAMES[0] else LEG_NAMES[0]

    def step(self, t_s: float, v_mps: float, omega_radps: float) -> GaitTargets:
        """Advance to ``t_s`` with the commanded twist (latched at each half-cycle start)."""
        if not (math.isfinite(t_s) and math.isfinite(v_mps) and math.isfinite(omega_radps)):
            raise ValueError(f"gait input must be finite, got t={t_s!r} v={v_mps!r} omega={omega_radps!r}")
        half = self.params.half_period_s
        if self._support is not None and t_s < self._half_start_s:
            self._reset()
        if self._support is None:
            if v_mps == 0.0 and omega_radps == 0.0:
                return self._targets(0.0)
            self._begin_half(t_s, FIRST_SUPPORT, v_mps, omega_radps)
        while t_s - self._half_start_s >= half:
            self._finish_half()
            if self._xi == (0.0, 0.0) and v_mps == 0.0 and omega_radps == 0.0:
                self._reset()
                return self._targets(0.0)
            self._begin_half(self._half_start_s + half, self._swing_leg(), v_mps, omega_radps)
        return self._targets(t_s - self._half_start_s)

    def _hip_displacement(self) -> np.ndarray:
        half = self.params.half_period_s
        return compose(se2_exp(*self._xi_previous, 0.5 * half), se2_exp(*self._xi, 0.5 * half))

    def _targets(self, tau_s: float) -> GaitTargets:
        if self._support is None:
            poses = {leg: self.home_poses[leg].copy() for leg in LEG_NAMES}
            return GaitTargets(poses, {leg: 0.0 for leg in LEG_NAMES}, None, 0.0, 0.0, 1.0)
        half = self.params.half_period_s
        displacement = self._hip_displacement()
        vx, _lateral, omega = se2_log_twist(displacement, half)
        hip_now = constant_twist_pose(displacement, tau_s / half)
        support_offset = compose(inverse(hip_now), self._offsets[self._support])
        swing = self._swing_leg()
        advance, lift_share = swing_profile(tau_s, self.params)
        start, end = self._offsets[swing], se2_exp(*self._xi, 0.5 * half)
        swing_offset = start + advance * (end - start)
        lift = self.params.lift_height_m * lift_share
        poses = {self._support: arch_pose_from_offset(self.home_poses[self._support], support_offset, 0.0),
                 swing: arch_pose_from_offset(self.home_poses[swing], swing_offset, lift)}
        return GaitTargets(poses, {self._support: 0.0, swing: lift}, self._support, vx, omega, self._scale)


def gait_violations(geometry: RobotGeometry, params: GaitParams, samples: int = 21) -> list[str]:
    """Workspace problems of the worst-case gait: every swing between the corner twists, sampled."""
    half = params.half_period_s
    corners = [(sv * params.max_stride_m / half, sw * params.max_turn_rad / half)
               for sv in (-1.0, 0.0, 1.0) for sw in (-1.0, 0.0, 1.0)]
    starts = np.array([se2_exp(*xi, -0.5 * half) for xi in corners])
    ends = np.array([se2_exp(*xi, 0.5 * half) for xi in corners])
    profile = np.array([swing_profile(tau, params) for tau in np.linspace(0.0, half, samples)])
    offsets = (starts[:, None, None, :] + profile[None, None, :, :1]
               * (ends[None, :, None, :] - starts[:, None, None, :])).reshape(-1, 3)
    lifts = np.broadcast_to(params.lift_height_m * profile[:, 1], (len(corners), len(corners), samples)).ravel()
    planar = np.zeros((len(offsets), 4, 4))
    cos, sin = np.cos(offsets[:, 2]), np.sin(offsets[:, 2])
    planar[:, 0, 0], planar[:, 0, 1], planar[:, 1, 0], planar[:, 1, 1] = cos, -sin, sin, cos
    planar[:, 2, 2] = planar[:, 3, 3] = 1.0
    planar[:, 0, 3], planar[:, 1, 3], planar[:, 2, 3] = offsets[:, 0], offsets[:, 1], lifts
    problems = []
    for leg_name, leg in geometry.legs.items():
        worst = float(limit_margins(leg, planar @ leg.home_pose).min())
        if worst < 0.0:
            problems.append(f"{leg_name} leg leaves its workspace in the worst-case gait (margin {worst:.4f}); "
                            f"reduce gait.max_stride_m, gait.max_turn_rad or gait.lift_height_m")
    return problems
