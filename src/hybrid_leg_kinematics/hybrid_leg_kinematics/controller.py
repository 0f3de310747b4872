"""Twist -> joint commands of the wheel-foot robot (Section 2 of Tang et al.): wheel mode, foot mode, switching.

Wheel mode: the wheel leg stands at its home pose with its auxiliary cylinders set for ``body_height_m``, the
foot leg's auxiliary cylinders are retracted (feet up), and the tricycle mapping drives the wheels. Foot mode:
the wheels are locked and the stepping gait moves both arch frames, solved by the closed-loop IK every control
step; the auxiliary cylinders hold the body height. A switch to foot mode first lowers the feet
(``mode_switch_duration_s``); a switch to wheel mode first finishes the gait at rest, then raises the feet.
A new ``body_height_m`` (already validated against the auxiliary stroke) is reached along a minimum-jerk ramp
of ``mode_switch_duration_s`` from the height commanded at that moment, in any mode.
A command older than ``cmd_vel_timeout_s`` counts as zero. No rclpy here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Optional

import numpy as np

from iapf_common.parameters import validate

from hybrid_leg_kinematics.gait import GaitParams, SteppingGait, minimum_jerk
from hybrid_leg_kinematics.geometry import LEG_NAMES, RobotGeometry, auxiliary_rod_ends_m
from hybrid_leg_kinematics.joint_names import (AUX_CYLINDERS, GUIDE_STEERING, GUIDE_WHEEL, JOINT_NAMES,
                                               LEFT_DRIVE_WHEEL, MAIN_CYLINDERS, RIGHT_DRIVE_WHEEL)
from hybrid_leg_kinematics.parallel_leg_ik import ParallelLegIk
from hybrid_leg_kinematics.configuration import RULES
from hybrid_leg_kinematics.params import PARAMETERS
from hybrid_leg_kinematics.tricycle import wheel_command_from_twist

_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}


@dataclass(frozen=True)
class ControlOutput:
    """One control step: joint commands in :data:`JOINT_NAMES` order, leg poses and the resulting body twist."""

    t_s: float
    positions: np.ndarray
    velocities: np.ndarray
    arch_poses: dict[str, np.ndarray]
    main_segments_m: dict[str, np.ndarray]   # (6, 2, 3) upper and lower joint of each main cylinder
    rod_ends_m: dict[str, np.ndarray]        # (3, 3) auxiliary rod ends (foot plates, wheel centres)
    body_v_mps: float
    body_omega_radps: float
    mode: str                                # "wheel", "foot", "to_foot", "to_wheel"
    support_leg: Optional[str]
    warnings: tuple[str, ...]


class KinematicsController:
    """Stateful core of the kinematics node; feed commands with :meth:`set_command`, call :meth:`step`."""

    def __init__(self, values: Mapping[str, Any]):
        self.values = dict(values)
        self.geometry = RobotGeometry.from_values(values)
        self.ik = ParallelLegIk(self.geometry, values["ik.tolerance"], values["ik.max_iterations"])
        self._ik_key: tuple | None = None
        self._ik_results: dict = {}
        self.gait = SteppingGait(GaitParams.from_values(values),
                                 {leg: g.home_pose for leg, g in self.geometry.legs.items()})
        self.state = values["mode"]
        self.requested_mode = values["mode"]
        self._command = (0.0, 0.0)
        self._command_t_s: Optional[float] = None
        self._transition_start_s = 0.0
        self._previous_t_s: Optional[float] = None
        self._positions = np.zeros(len(JOINT_NAMES))
        self._steering_rad = 0.0
        self._body_height_m = values["body_height_m"]
        self._height_ramp = (0.0, self._body_height_m, self._body_height_m)  # (start t, from, to)

    def update_values(self, values: Mapping[str, Any]) -> None:
        """Take runtime parameter changes (mode, body height, timeout, wheel speed limits), validated with the
        node's schema and rules: ParameterError (nothing changed) for an unknown name, an out-of-range value or
        a body height the auxiliary stroke cannot hold."""
        self.values = validate(PARAMETERS, {**self.values, **values}, RULES)
        self.requested_mode = self.values["mode"]

    def set_command(self, t_s: float, v_mps: float, omega_radps: float) -> None:
        """Latest /cmd_vel (sim time of arrival); NaN/inf are refused with ValueError."""
        if not (np.isfinite(v_mps) and np.isfinite(omega_radps)):
            raise ValueError(f"cmd_vel must be finite, got v={v_mps!r} omega={omega_radps!r}")
        self._command = (float(v_mps), float(omega_radps))
        self._command_t_s = float(t_s)

    def command_at(self, t_s: float) -> tuple[float, float]:
        """The command in force at ``t_s``: zero when none arrived within ``cmd_vel_timeout_s``."""
        if self._command_t_s is None or t_s - self._command_t_s > self.values["cmd_vel_timeout_s"]:
            return 0.0, 0.0
        return self._command

    def _body_height_at(self, t_s: float) -> float:
        """Commanded hip height at ``t_s``: ramps to a changed ``body_height_m`` (a clock going back ends it)."""
        target_m = self.values["body_height_m"]
        if target_m != self._height_ramp[2]:
            self._height_ramp = (t_s, self._body_height_m, target_m)
        start_s, from_m, to_m = self._height_ramp
        elapsed_s = t_s - start_s
        share = 1.0 if elapsed_s < 0.0 else minimum_jerk(elapsed_s / self.values["mode_switch_duration_s"])
        self._body_height_m = from_m + share * (to_m - from_m)
        return self._body_height_m

    def _advance_state(self, t_s: float) -> None:
        switch_s = self.values["mode_switch_duration_s"]
        if self.state == "wheel" and self.requested_mode == "foot":
            self.state, self._transition_start_s = "to_foot", t_s
        elif self.state == "foot" and self.requested_mode == "wheel" and self.gait.at_rest:
            self.state, self._transition_start_s = "to_wheel", t_s
        elif self.state in ("to_foot", "to_wheel") and t_s - self._transition_start_s >= switch_s:
            self.state = "foot" if self.state == "to_foot" else "wheel"

    def _feet_down_share(self, t_s: float) -> float:
        share = minimum_jerk((t_s - self._transition_start_s) / self.values["mode_switch_duration_s"])
        return {"wheel": 0.0, "foot": 1.0, "to_foot": share, "to_wheel": 1.0 - share}[self.state]

    def step(self, t_s: float) -> ControlOutput:
        """Joint commands at sim time ``t_s``."""
        if not np.isfinite(t_s):
            raise ValueError(f"time must be finite, got {t_s!r}")
        self._advance_state(t_s)
        v_mps, omega_radps = self.command_at(t_s)
        warnings = []
        positions = self._positions.copy()
        wheel_speeds = np.zeros(3)
        support = None
        if self.state == "foot":
            want_wheel = self.requested_mode == "wheel"
            targets = self.gait.step(t_s, 0.0 if want_wheel else v_mps, 0.0 if want_wheel else omega_radps)
            poses, lifts, support = targets.arch_poses, targets.lift_m, targets.support_leg
            body = (targets.body_v_mps, targets.body_omega_radps)
            if targets.scale < 1.0:
                warnings.append(f"gait stride/turn limit: command scaled by {targets.scale:.3f}")
        else:
            poses = {leg: g.home_pose for leg, g in self.geometry.legs.items()}
            lifts = {leg: 0.0 for leg in LEG_NAMES}
            body = (0.0, 0.0)
            if self.state == "wheel":
                wheel = wheel_command_from_twist(v_mps, omega_radps, self.geometry.tricycle,
                                                 self.values["max_drive_wheel_speed_radps"],
                                                 self.values["max_guide_wheel_speed_radps"], self._steering_rad)
                wheel_speeds = np.array([wheel.left_radps, wheel.right_radps, wheel.guide_radps])
                self._steering_rad = wheel.steering_rad
                body = (wheel.v_mps, wheel.omega_radps)
                if wheel.scale < 1.0:
                    warnings.append(f"wheel speed limit: command scaled by {wheel.scale:.3f}")
        ground_z_m = -self._body_height_at(t_s)
        contact_z = {leg: ground_z_m + lifts[leg] for leg in LEG_NAMES}
        results = self._solve_ik(poses, contact_z)
        aux = {leg: results[leg].aux_lengths_m for leg in LEG_NAMES}
        foot_raised = self.geometry.legs["foot"].aux_min_length_m
        aux["foot"] = foot_raised + self._feet_down_share(t_s) * (aux["foot"] - foot_raised)
        for leg, result in results.items():
            if not result.ok:
                warnings.append(f"{leg} leg IK: {result.message}")
            if result.converged:
                self._write_cylinders(positions, leg, result.main_lengths_m, aux[leg])
        dt_s = 0.0 if self._previous_t_s is None else t_s - self._previous_t_s
        for name, speed in zip((LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL, GUIDE_WHEEL), wheel_speeds):
            positions[_INDEX[name]] += speed * max(dt_s, 0.0)
        positions[_INDEX[GUIDE_STEERING]] = self._steering_rad
        velocities = (positions - self._positions) / dt_s if dt_s > 0.0 else np.zeros_like(positions)
        for name, speed in zip((LEFT_DRIVE_WHEEL, RIGHT_DRIVE_WHEEL, GUIDE_WHEEL), wheel_speeds):
            velocities[_INDEX[name]] = speed
        self._positions, self._previous_t_s = positions, t_s
        segments = {leg: self._main_segments(leg, results[leg].pose) for leg in LEG_NAMES}
        rod_ends = {leg: auxiliary_rod_ends_m(self.geometry.legs[leg], results[leg].pose, aux[leg])
                    for leg in LEG_NAMES}
        return ControlOutput(t_s, positions.copy(), velocities, {leg: r.pose for leg, r in results.items()},
                             segments, rod_ends, body[0], body[1], self.state, support, tuple(warnings))

    def _solve_ik(self, poses: dict, contact_z: dict) -> dict:
        """IK of both legs; the previous solution is reused while the targets stay the same (wheel mode
        holds the legs at their home poses, so driving costs no IK)."""
        key = tuple((leg, poses[leg].tobytes(), float(contact_z[leg])) for leg in LEG_NAMES)
        if self._ik_key != key:
            self._ik_key, self._ik_results = key, self.ik.solve(poses, contact_z)
        return self._ik_results

    def _write_cylinders(self, positions, leg, main_lengths_m, aux_lengths_m) -> None:
        geometry = self.geometry.legs[leg]
        for name, length in zip(MAIN_CYLINDERS[leg], main_lengths_m):
            positions[_INDEX[name]] = length - geometry.main_min_length_m
        for name, length in zip(AUX_CYLINDERS[leg], aux_lengths_m):
            positions[_INDEX[name]] = length - geometry.aux_min_length_m

    def _main_segments(self, leg: str, pose: np.ndarray) -> np.ndarray:
        geometry = self.geometry.legs[leg]
        lower = geometry.arch_points_m @ pose[:3, :3].T + pose[:3, 3]
        return np.stack([geometry.platform_points_m, lower], axis=1)
