"""Periodic instants of sim time counted from t = 0, so every node of a run agrees on them.

A sensor sampling at ``rate_hz``, the planner's control step and sim_world's lockstep all ask the same
question at each sim step ``t``: "does one of the instants ``k * period`` (k >= 1) fall in (previous t, t]?".
rclpy timers answer it from the moment the timer was created, which differs between processes and runs; here
the instants are anchored at t = 0 and counted in integer nanoseconds (``period`` truncated to whole
nanoseconds, as rclpy does), so a node that starts late or is restarted keeps the same phase.
"""
from __future__ import annotations


def seconds_to_ns(t_s: float) -> int:
    """Sim time in whole nanoseconds (the stamps' resolution)."""
    return int(round(t_s * 1e9))


class PeriodicSchedule:
    """``due(t_ns)``: True at the first sim step at or after each instant ``k * period_s`` (k >= 1)."""

    def __init__(self, period_s: float):
        self.period_ns = int(period_s * 1e9)
        if self.period_ns <= 0:
            raise ValueError(f"period must be positive, got {period_s!r} s")
        self._index = 0

    def due(self, t_ns: int) -> bool:
        """Whether an instant fell in (previous call's t, ``t_ns``]; a clock that went back restarts the count
        there (not due)."""
        index = t_ns // self.period_ns
        due = index > self._index
        self._index = index
        return due
