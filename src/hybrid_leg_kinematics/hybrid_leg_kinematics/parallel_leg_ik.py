"""Closed-loop inverse and forward kinematics of the two 6-UPUR + 3P legs with Pinocchio (Section 2).

IK: the arch pose of each leg (relative to the hip) is fixed in the free-flyer coordinates, and the chain
coordinates (U, P, U, R of the 12 cylinders) are projected onto the loop constraints; the prismatic coordinates
are the main cylinder lengths. A pose outside the stroke/universal-joint limits is not solved as asked: the
result says so (``reachable=False`` and the violated limits) and carries the lengths of the nearest reachable
pose (:func:`hybrid_leg_kinematics.workspace.nearest_reachable_pose`). Auxiliary lengths for requested contact
heights come from the closed form of :func:`hybrid_leg_kinematics.geometry.auxiliary_lengths_m` and are limited
the same way (failure + nearest length in the stroke).

FK: the prismatic coordinates are fixed to given lengths and the arch free-flyer plus the other chain joints
are projected onto the constraints, starting from the last solution (the pose branch near it).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from hybrid_leg_kinematics.geometry import AUX_LIMIT_TOLERANCE_M, RobotGeometry, auxiliary_lengths_m, check_pose
from hybrid_leg_kinematics.pinocchio_model import (arch_pose, build_robot_model, set_arch_pose,
                                                   solve_closed_loops)
from hybrid_leg_kinematics.workspace import nearest_reachable_pose, pose_violations


@dataclass(frozen=True)
class LegIkResult:
    """IK of one leg. ``pose`` is the solved pose: the request when reachable, else the nearest reachable."""

    leg: str
    reachable: bool
    message: str
    requested_pose: np.ndarray
    pose: np.ndarray
    main_lengths_m: np.ndarray
    aux_lengths_m: Optional[np.ndarray]
    residual: float
    converged: bool

    @property
    def ok(self) -> bool:
        """Reachable as requested and the loops closed."""
        return self.reachable and self.converged


@dataclass(frozen=True)
class LegFkResult:
    """FK of one leg: arch pose for the given main lengths, loop residual and convergence."""

    leg: str
    pose: np.ndarray
    residual: float
    converged: bool


def _aux_lengths(leg, pose, contact_z_m) -> tuple[np.ndarray, list[str]]:
    lengths = auxiliary_lengths_m(leg, pose, contact_z_m)
    low, high = leg.aux_min_length_m - AUX_LIMIT_TOLERANCE_M, leg.aux_max_length_m + AUX_LIMIT_TOLERANCE_M
    problems = [f"auxiliary cylinder {j + 1} length {s:.4f} m outside [{leg.aux_min_length_m:.4f}, "
                f"{leg.aux_max_length_m:.4f}] m" for j, s in enumerate(lengths) if not low <= s <= high]
    return np.clip(lengths, leg.aux_min_length_m, leg.aux_max_length_m), problems


class ParallelLegIk:
    """IK/FK of both legs on one Pinocchio model; warm-starts from its previous solution."""

    def __init__(self, geometry: RobotGeometry, tolerance: float = 1e-12, max_iterations: int = 30):
        self.geometry = geometry
        self.robot = build_robot_model(geometry)
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self._q = self.robot.q_home.copy()

    @property
    def configuration(self) -> np.ndarray:
        """The full Pinocchio configuration of the last solve (a copy)."""
        return self._q.copy()

    def solve(self, poses: Mapping[str, np.ndarray],
              contact_z_m: Optional[Mapping[str, object]] = None) -> dict[str, LegIkResult]:
        """IK for each leg in ``poses`` (4x4 arch pose in the hip frame); ``contact_z_m[leg]`` (scalar or 3
        values, hip-frame z of the contact points) adds the auxiliary lengths. ValueError on bad input."""
        unknown = set(poses) - set(self.geometry.legs)
        if unknown or not poses:
            raise ValueError(f"poses must name legs among {sorted(self.geometry.legs)}, got {sorted(poses)}")
        contact_z_m = contact_z_m or {}
        legs = tuple(poses)
        targets, problems = {}, {}
        for leg_name in legs:
            leg = self.geometry.legs[leg_name]
            request = check_pose(poses[leg_name])
            problems[leg_name] = pose_violations(leg, request)
            targets[leg_name] = nearest_reachable_pose(leg, request) if problems[leg_name] else request
        solution = self._project(legs, targets)
        if not solution.converged:
            solution = self._project(legs, targets, restart=True)
        results = {}
        for leg_name in legs:
            leg = self.geometry.legs[leg_name]
            aux, aux_problems = (None, [])
            if leg_name in contact_z_m:
                aux, aux_problems = _aux_lengths(leg, targets[leg_name], contact_z_m[leg_name])
                self._q[self.robot.aux_q[leg_name]] = aux
            messages = problems[leg_name] + aux_problems
            if not solution.converged:
                messages.append(f"closed-loop IK residual {solution.residual:.2e} after {solution.iterations} "
                                f"iterations")
            results[leg_name] = LegIkResult(
                leg_name, not (problems[leg_name] or aux_problems), "; ".join(messages), np.asarray(poses[leg_name]),
                targets[leg_name], self._q[self.robot.main_q[leg_name]].copy(), aux, solution.residual,
                solution.converged)
        return results

    def forward(self, main_lengths_m: Mapping[str, np.ndarray]) -> dict[str, LegFkResult]:
        """Arch pose of each leg for its six main cylinder lengths [m]."""
        legs = tuple(main_lengths_m)
        q = self._q.copy()
        for leg_name in legs:
            lengths = np.asarray(main_lengths_m[leg_name], dtype=float)
            if lengths.shape != (6,) or not np.all(np.isfinite(lengths)) or lengths.min() <= 0.0:
                raise ValueError(f"{leg_name}: need six finite positive lengths, got {lengths!r}")
            q[self.robot.main_q[leg_name]] = lengths
        free_v = np.concatenate([np.concatenate([self.robot.arch_v[leg], self.robot.chain_v_without_prismatic[leg]])
                                 for leg in legs])
        solution = solve_closed_loops(self.robot, q, legs, free_v, self.tolerance, self.max_iterations)
        if solution.converged:
            self._q = solution.q
        return {leg: LegFkResult(leg, arch_pose(self.robot, solution.q, leg), solution.residual, solution.converged)
                for leg in legs}

    def _project(self, legs, targets, restart: bool = False):
        q = (self.robot.q_home if restart else self._q).copy()
        for leg_name in legs:
            set_arch_pose(self.robot, q, leg_name, targets[leg_name])
        free_v = np.concatenate([self.robot.chain_v[leg] for leg in legs])
        solution = solve_closed_loops(self.robot, q, legs, free_v, self.tolerance, self.max_iterations)
        if solution.converged:
            self._q = solution.q
        return solution
