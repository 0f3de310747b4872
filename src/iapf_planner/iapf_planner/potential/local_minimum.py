"""Local-minimum detection, Eq 17 of Section 4.3, with positions sampled every control period.

The robot is in a local minimum when any of these holds:

1. Force balance (Eq 17, first line, read as the resultant, relative): ``|F_att + F_rep| <= delta_f |F_att|``.
   Table 1's ``delta_f = 0.02`` is tiny against forces of hundreds, so it is a fraction of the attraction.
2. Two-period oscillation (Eq 17, second line): ``|P_i - P_(i-2)| <= delta_p``.
3. No progress (added): the net displacement over the last ``window_steps`` samples is below
   ``progress_ratio`` times the distance ``V_rob`` could cover in them. It catches oscillations with
   periods longer than two steps, which a unicycle that turns around produces.

Positions enter the history (tests 2 and 3) only when the robot translated at least half of ``V_rob * dt``
since the previous sample: a unicycle turning in place is not oscillating, while a point robot that steps
back and forth is. Every test needs a non-zero repulsion: without obstacles in range, the attraction alone
has no minimum but the goal (Eq 13).
"""
from __future__ import annotations

from collections import deque

import numpy as np


class LocalMinimumDetector:
    """Stateful Eq 17 test over the robot's recent positions."""

    def __init__(self, delta_f: float, delta_p_m: float, window_steps: int, progress_ratio: float,
                 step_distance_m: float):
        self._window_steps = window_steps
        self.set_thresholds(delta_f, delta_p_m, progress_ratio, step_distance_m)
        self._positions: deque[np.ndarray] = deque(maxlen=window_steps + 1)
        self._last_xy = None

    def set_thresholds(self, delta_f: float, delta_p_m: float, progress_ratio: float,
                       step_distance_m: float) -> None:
        """Set the thresholds (a live parameter change), keeping the position history."""
        self._delta_f = delta_f
        self._delta_p_m = delta_p_m
        self._min_progress_m = progress_ratio * self._window_steps * step_distance_m
        self._min_step_m = 0.5 * step_distance_m

    def reset(self) -> None:
        self._positions.clear()
        self._last_xy = None

    def observe(self, position_xy: np.ndarray) -> None:
        """The robot position of this control period; kept when the robot translated since the last one."""
        position = np.array(position_xy, dtype=float)
        if self._last_xy is not None and np.linalg.norm(position - self._last_xy) >= self._min_step_m:
            self._positions.append(position)
        self._last_xy = position

    def forces_balanced(self, force_att_xy: np.ndarray, force_rep_xy: np.ndarray) -> bool:
        """Eq 17, first condition (relative reading)."""
        resultant = np.linalg.norm(np.asarray(force_att_xy) + np.asarray(force_rep_xy))
        return bool(resultant <= self._delta_f * np.linalg.norm(force_att_xy))

    def oscillating(self) -> bool:
        """Eq 17, second condition: back where the robot was two samples ago."""
        if len(self._positions) < 3:
            return False
        return bool(np.linalg.norm(self._positions[-1] - self._positions[-3]) <= self._delta_p_m)

    def stalled(self) -> bool:
        """Added window test: little net displacement over ``window_steps`` moving samples."""
        if len(self._positions) <= self._window_steps:
            return False
        return bool(np.linalg.norm(self._positions[-1] - self._positions[0]) < self._min_progress_m)

    def detected(self, force_att_xy: np.ndarray, force_rep_xy: np.ndarray) -> bool:
        """Any of the three conditions, with obstacles repelling."""
        if not (force_rep_xy[0] or force_rep_xy[1]):
            return False
        return self.forces_balanced(force_att_xy, force_rep_xy) or self.oscillating() or self.stalled()
