"""Symmetric dynamic virtual target point, Section 4.3 Steps 1-3 (Figures 6-8).

Step 1: on a local minimum (Eq 17) count the obstacles within rho0 among those within R0.
Step 2 (one obstacle): draw the two tangents from the robot to the safety circle of radius S around it; the
virtual target is the robot mirrored through the tangent point T, ``2 T - X``, recomputed every step.
Step 3 (two or more): sort the obstacles within R0 by angle around the robot, start from the closest
(benchmark X_om) and grow the trap array on both angular sides while the neighbour gap is below 2 rho0; the
virtual target is the mirror through the outer tangent point of an end member, on the side whose tangent
segment is free of obstacles. The array grows as obstacles beyond the chosen end enter rho0.

Choices of this implementation (README.md): the side is kept once chosen (hysteresis, so it never flips);
when both sides are free, the one closer to the goal direction wins. The real goal is restored when the
segment robot -> goal keeps a clearance of at least S from every current obstacle and every remembered trap
member. Inside the safety circle (no tangent exists) the target is ``2 S`` ahead along the circle's tangent.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

LEFT = 1
"""Pass on the left: the tangent rotated counter-clockwise from the robot->obstacle line."""
RIGHT = -1


def _rotate(vector: np.ndarray, angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * vector[0] - s * vector[1], s * vector[0] + c * vector[1]])


def tangent_point(robot_xy: np.ndarray, center_xy: np.ndarray, radius_m: float, side: int) -> Optional[np.ndarray]:
    """Tangent point on the circle (center, radius) seen from the robot, on ``side``; None inside the circle."""
    to_center = np.asarray(center_xy, float) - np.asarray(robot_xy, float)
    distance = float(np.hypot(*to_center))
    if distance <= radius_m:
        return None
    tangent_length = math.sqrt(distance**2 - radius_m**2)
    direction = _rotate(to_center / distance, side * math.asin(radius_m / distance))
    return np.asarray(robot_xy, float) + tangent_length * direction


def mirrored_target(robot_xy: np.ndarray, center_xy: np.ndarray, radius_m: float, side: int) -> np.ndarray:
    """Step 2: the robot mirrored through the tangent point, ``2 T - X``."""
    robot_xy = np.asarray(robot_xy, float)
    tangent = tangent_point(robot_xy, center_xy, radius_m, side)
    if tangent is not None:
        return 2.0 * tangent - robot_xy
    away = robot_xy - np.asarray(center_xy, float)
    norm = float(np.hypot(*away))
    radial = away / norm if norm > 0.0 else np.array([1.0, 0.0])
    return robot_xy + 2.0 * radius_m * _rotate(radial, -side * math.pi / 2.0)


def segment_clearance(a_xy: np.ndarray, b_xy: np.ndarray, points_xy: np.ndarray) -> float:
    """Smallest distance from ``points_xy`` (K, 2) to the segment a-b; inf without points."""
    if len(points_xy) == 0:
        return math.inf
    a_xy, b_xy = np.asarray(a_xy, float), np.asarray(b_xy, float)
    ab = b_xy - a_xy
    length_sq = float(ab @ ab)
    along = np.zeros(len(points_xy)) if length_sq == 0.0 else np.clip((points_xy - a_xy) @ ab / length_sq, 0.0, 1.0)
    nearest = a_xy[None, :] + along[:, None] * ab[None, :]
    return float(np.min(np.hypot(*(points_xy - nearest).T)))


def trap_members(robot_xy: np.ndarray, obstacles_xy: np.ndarray, rho0_m: float) -> np.ndarray:
    """Step 3: indices of the trap array, ordered by increasing angle (clockwise end first).

    Starts at the obstacle closest to the robot and grows on both angular sides while the gap between
    angular neighbours is below ``2 rho0``. When every gap is below it (the robot is surrounded), the ring is
    cut at the widest angular opening.
    """
    count = len(obstacles_xy)
    if count == 0:
        return np.zeros(0, dtype=int)
    offsets = obstacles_xy - np.asarray(robot_xy, float)[None, :]
    angles = np.arctan2(offsets[:, 1], offsets[:, 0])
    order = np.argsort(angles)
    if count == 1:
        return order
    ordered = obstacles_xy[order]
    gaps = np.hypot(*(np.roll(ordered, -1, axis=0) - ordered).T)
    joined = gaps < 2.0 * rho0_m
    if np.all(joined):
        angular_gaps = np.mod(np.roll(angles[order], -1) - angles[order], 2.0 * math.pi)
        first = (int(np.argmax(angular_gaps)) + 1) % count
        return order[np.roll(np.arange(count), -first)]
    benchmark = int(np.argmin(np.hypot(*offsets[order].T)))
    last = benchmark
    while joined[last]:
        last = (last + 1) % count
    first = benchmark
    while joined[(first - 1) % count]:
        first = (first - 1) % count
    return order[np.arange(first, first + (last - first) % count + 1) % count]


class VirtualTarget:
    """Stateful virtual target: which mode, which side, which obstacles make the trap."""

    def __init__(self, rho0_m: float, safety_m: float, resolution_m: float):
        self._rho0_m = rho0_m
        self._safety_m = safety_m
        self._gate_m = resolution_m
        self.reset()

    def reset(self) -> None:
        self.mode = "goal"
        self.side = LEFT
        self._members = np.zeros((0, 2))

    @property
    def trap_xy(self) -> np.ndarray:
        """The remembered trap array (K, 2), clockwise end first; the single obstacle in Step 2."""
        return self._members.copy()

    @property
    def active(self) -> bool:
        return self.mode != "goal"

    def _end_member(self) -> np.ndarray:
        return self._members[-1] if self.side == LEFT else self._members[0]

    def _blocked(self, robot_xy: np.ndarray, goal_xy: np.ndarray, obstacles_xy: np.ndarray) -> bool:
        known = np.vstack([obstacles_xy, self._members])
        return segment_clearance(robot_xy, goal_xy, known) < self._safety_m

    def _choose_side(self, robot_xy: np.ndarray, goal_xy: np.ndarray, obstacles_xy: np.ndarray,
                     ends: dict[int, np.ndarray]) -> int:
        """The side whose tangent segment is free of other obstacles; closer to the goal direction on a tie."""
        goal_heading = math.atan2(goal_xy[1] - robot_xy[1], goal_xy[0] - robot_xy[0])
        scores = []
        for side, end in ends.items():
            target = mirrored_target(robot_xy, end, self._safety_m, side)
            others = obstacles_xy[np.hypot(*(obstacles_xy - end).T) > self._gate_m]
            free = segment_clearance(robot_xy, target, others) >= self._safety_m
            heading = math.atan2(target[1] - robot_xy[1], target[0] - robot_xy[0])
            deviation = abs(math.remainder(heading - goal_heading, 2.0 * math.pi))
            scores.append((not free, deviation, -side, side))
        return min(scores)[-1]

    def engage(self, robot_xy: np.ndarray, goal_xy: np.ndarray, obstacles_xy: np.ndarray) -> None:
        """Steps 1-3 on a detected local minimum; ``obstacles_xy`` are those within R0."""
        if len(obstacles_xy) == 0 or self.mode == "virtual_trap":
            return
        near = np.hypot(*(obstacles_xy - robot_xy[None, :]).T) <= self._rho0_m
        near_count = int(np.count_nonzero(near))
        if near_count == 0 or not self._blocked(robot_xy, goal_xy, obstacles_xy):
            return
        if near_count == 1:
            if self.mode == "goal":
                single = obstacles_xy[near]
                self._members = single
                self.side = self._choose_side(robot_xy, goal_xy, obstacles_xy, {LEFT: single[0], RIGHT: single[0]})
                self.mode = "virtual_single"
            return
        previous_mode = self.mode
        self._members = obstacles_xy[trap_members(robot_xy, obstacles_xy, self._rho0_m)]
        if previous_mode == "goal":
            self.side = self._choose_side(robot_xy, goal_xy, obstacles_xy,
                                          {LEFT: self._members[-1], RIGHT: self._members[0]})
        self.mode = "virtual_trap"

    def _refresh_members(self, obstacles_xy: np.ndarray) -> None:
        """Follow members that moved (tracked obstacles) to the nearest current obstacle within the gate."""
        if len(obstacles_xy) == 0:
            return
        distances = np.hypot(*(self._members[:, None, :] - obstacles_xy[None, :, :]).transpose(2, 0, 1))
        nearest = np.argmin(distances, axis=1)
        close = distances[np.arange(len(self._members)), nearest] <= self._gate_m
        self._members[close] = obstacles_xy[nearest[close]]

    def _grow_trap(self, robot_xy: np.ndarray, obstacles_xy: np.ndarray) -> None:
        """Append obstacles entering rho0 beyond the chosen end member, within 2 rho0 of it."""
        while True:
            end = self._end_member()
            known = np.min(np.hypot(*(obstacles_xy[:, None, :] - self._members[None, :, :]).transpose(2, 0, 1)),
                           axis=1) <= self._gate_m
            offsets = obstacles_xy - robot_xy[None, :]
            entering = np.hypot(*offsets.T) <= self._rho0_m
            linked = np.hypot(*(obstacles_xy - end[None, :]).T) < 2.0 * self._rho0_m
            end_angle = math.atan2(end[1] - robot_xy[1], end[0] - robot_xy[0])
            turn = np.remainder(np.arctan2(offsets[:, 1], offsets[:, 0]) - end_angle + math.pi, 2.0 * math.pi)
            beyond = self.side * (turn - math.pi)
            candidates = np.flatnonzero(~known & entering & linked & (beyond > 0.0))
            if candidates.size == 0:
                return
            chosen = obstacles_xy[candidates[np.argmin(beyond[candidates])]][None, :]
            self._members = (np.vstack([self._members, chosen]) if self.side == LEFT
                             else np.vstack([chosen, self._members]))

    def target(self, robot_xy: np.ndarray, goal_xy: np.ndarray, obstacles_xy: np.ndarray) -> np.ndarray:
        """The point the attraction pulls to this step: the real goal or the mirrored virtual target."""
        if not self.active:
            return np.asarray(goal_xy, float)
        self._refresh_members(obstacles_xy)
        if self.mode == "virtual_trap" and len(obstacles_xy):
            self._grow_trap(robot_xy, obstacles_xy)
        if not self._blocked(robot_xy, goal_xy, obstacles_xy):
            self.reset()
            return np.asarray(goal_xy, float)
        return mirrored_target(robot_xy, self._end_member(), self._safety_m, self.side)
