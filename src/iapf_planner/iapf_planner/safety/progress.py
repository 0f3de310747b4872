"""Progress checking and bounded recovery (safety layer, not in Tang et al., Sensors 2024).

The IAPF's own escape (Eq 17 and the virtual target of Section 4.3) handles local minima it can detect; this
is the outer guard for everything else (an unreachable goal, a blocked passage, a robot held by the
collision monitor). Nav2 ``SimpleProgressChecker`` semantics: the robot must move ``required_movement_radius_m``
away from a baseline position within ``movement_time_allowance_s``; whenever it does, the baseline moves to
where it is. Without that progress it is stuck, and a recovery runs: back off a short distance straight
(when the rear is clear), then the planner restarts (fresh virtual target and history). After
``max_recoveries`` recoveries without progress the goal has failed; a new goal clears the count.

Movement is not approach: a potential field can circle a walled-in goal for ever, moving all the time. The
:class:`GoalApproachChecker` fails such a goal as unreachable: the robot has not come ``required_approach_m``
closer than its best distance to a goal that stayed put (within ``required_approach_m``) for
``approach_time_allowance_s``. A goal that moves on restarts the allowance, so a chase is never failed.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

PROGRESS, WAITING, STUCK = "progress", "waiting", "stuck"


class ProgressChecker:
    """Nav2's simple progress checker on positions (m) and times (s)."""

    def __init__(self, required_movement_radius_m: float, movement_time_allowance_s: float):
        self.required_movement_radius_m = required_movement_radius_m
        self.movement_time_allowance_s = movement_time_allowance_s
        self.reset()

    def reset(self) -> None:
        """Forget the baseline: the next :meth:`update` starts a new allowance."""
        self._baseline_xy: np.ndarray | None = None
        self._baseline_t_s = 0.0

    def update(self, t_s: float, xy) -> str:
        """``progress`` when the robot left the radius (new baseline), ``stuck`` when the allowance ran out."""
        xy = np.asarray(xy, dtype=float)
        if self._baseline_xy is None:
            self._baseline_xy, self._baseline_t_s = xy, t_s
            return WAITING
        if float(np.hypot(*(xy - self._baseline_xy))) >= self.required_movement_radius_m:
            self._baseline_xy, self._baseline_t_s = xy, t_s
            return PROGRESS
        return STUCK if t_s - self._baseline_t_s > self.movement_time_allowance_s else WAITING


class GoalApproachChecker:
    """Unreachable-goal guard on positions (m) and times (s): no approach to a static goal for too long."""

    def __init__(self, required_approach_m: float, approach_time_allowance_s: float):
        self.required_approach_m = required_approach_m
        self.approach_time_allowance_s = approach_time_allowance_s
        self.reset()

    def reset(self) -> None:
        """Forget the best distance: the next :meth:`update` starts a new allowance (``best_t_s``: the time of
        the last approach, or of the restart)."""
        self._goal_xy: np.ndarray | None = None
        self._best_distance_m = np.inf
        self.best_t_s = 0.0

    def update(self, t_s: float, robot_xy, goal_xy) -> bool:
        """True when the allowance ran out without an approach of ``required_approach_m``."""
        goal_xy = np.asarray(goal_xy, dtype=float)
        if self._goal_xy is None or float(np.hypot(*(goal_xy - self._goal_xy))) > self.required_approach_m:
            self.reset()
            self._goal_xy = goal_xy
        distance_m = float(np.hypot(*(np.asarray(robot_xy, dtype=float) - goal_xy)))
        if distance_m <= self._best_distance_m - self.required_approach_m or np.isinf(self._best_distance_m):
            self._best_distance_m, self.best_t_s = distance_m, t_s
            return False
        return t_s - self.best_t_s > self.approach_time_allowance_s


@dataclass
class BackOff:
    """Drive straight backward at ``speed_mps`` until ``distance_m`` from ``start_xy`` or ``deadline_t_s``."""

    start_xy: np.ndarray
    distance_m: float
    speed_mps: float
    deadline_t_s: float

    def command_mps(self, t_s: float, xy) -> float | None:
        """The backward speed (negative), or None once the distance is covered or the time is up."""
        covered = float(np.hypot(*(np.asarray(xy, dtype=float) - self.start_xy))) >= self.distance_m
        return None if covered or t_s >= self.deadline_t_s else -self.speed_mps


class RecoverySupervisor:
    """Progress checker + bounded recoveries; ``stuck`` stays set from a detection until progress returns.
    The approach checker fails the goal as ``unreachable`` at once (a recovery does not bring a walled-in goal
    closer)."""

    def __init__(self, checker: ProgressChecker, approach: GoalApproachChecker, max_recoveries: int,
                 backoff_distance_m: float, backoff_speed_mps: float):
        self.checker = checker
        self.approach = approach
        self.max_recoveries = max_recoveries
        self.backoff_distance_m = backoff_distance_m
        self.backoff_speed_mps = backoff_speed_mps
        self.new_goal()

    def reconfigure(self, required_movement_radius_m: float, movement_time_allowance_s: float,
                    required_approach_m: float, approach_time_allowance_s: float, max_recoveries: int,
                    backoff_distance_m: float, backoff_speed_mps: float) -> None:
        """New allowances and recovery limits (a live parameter change); the baselines, the recoveries spent
        and a running back-off are kept."""
        self.checker.required_movement_radius_m = required_movement_radius_m
        self.checker.movement_time_allowance_s = movement_time_allowance_s
        self.approach.required_approach_m = required_approach_m
        self.approach.approach_time_allowance_s = approach_time_allowance_s
        self.max_recoveries = max_recoveries
        self.backoff_distance_m = backoff_distance_m
        self.backoff_speed_mps = backoff_speed_mps

    def new_goal(self) -> None:
        """A new goal: no recoveries spent, nothing failed."""
        self.recoveries = 0
        self.failed = False
        self.unreachable = False
        self.stuck = False
        self.pause()

    def pause(self) -> None:
        """The robot is held on purpose (faults, goal reached, goal blocked): no allowance runs, no back-off."""
        self.checker.reset()
        self.approach.reset()
        self.backoff: BackOff | None = None

    def backoff_command_mps(self, t_s: float, xy) -> float | None:
        """The back-off speed while one runs, else None (a finished back-off restarts the allowance)."""
        if self.backoff is None:
            return None
        v_mps = self.backoff.command_mps(t_s, xy)
        if v_mps is None:
            self.end_backoff()
        return v_mps

    def end_backoff(self) -> None:
        self.backoff = None
        self.checker.reset()

    def update(self, t_s: float, xy, goal_xy, rear_clear: Callable[[], bool]) -> bool:
        """Check progress after a planner step; True when a recovery starts now (the caller resets the planner).

        Sets :attr:`failed` instead when ``max_recoveries`` are spent, and with :attr:`unreachable` when the
        goal has not come closer for the approach allowance.
        """
        if self.approach.update(t_s, xy, goal_xy):
            self.failed = self.unreachable = True
            return False
        verdict = self.checker.update(t_s, xy)
        if verdict == PROGRESS:
            self.stuck = False
        if verdict != STUCK:
            return False
        self.stuck = True
        self.checker.reset()
        if self.recoveries >= self.max_recoveries:
            self.failed = True
            return False
        self.recoveries += 1
        if self.backoff_distance_m > 0.0 and rear_clear():
            duration_s = 2.0 * self.backoff_distance_m / self.backoff_speed_mps
            self.backoff = BackOff(np.asarray(xy, dtype=float), self.backoff_distance_m, self.backoff_speed_mps,
                                   t_s + duration_s)
        return True
