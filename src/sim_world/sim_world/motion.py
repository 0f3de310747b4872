"""Scripted motion of moving obstacles and moving goals (paper Section 5.4 and Section 6.3).

Section 5.4 moves the goal and the obstacles at constant speed (0.1 m/s, Table 1); Section 6.3 walks a
pedestrian back and forth along a fixed path at 0.3 m/s. Three exact, closed-form motions cover this:
:class:`StaticMotion`, :class:`LinearMotion` and :class:`BackAndForthMotion`; :class:`CircleMotion` (beyond
the paper) walks a loop at constant speed, a goal that a slower robot chases for as long as a soak runs, with a
non-zero acceleration for the Eq 23-26 terms. Every method takes a scalar
time or an array of times (s) and returns positions/velocities/accelerations with a trailing axis of 2
(map frame, m, m/s, m/s^2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Union

import numpy as np

from sim_world.geometry import as_point

TimeLike = Union[float, np.ndarray]


def _times(t_s: TimeLike) -> TimeLike:
    """``t_s`` checked finite: a Python float stays a float (the per-step case, no numpy overhead), anything
    else becomes a float array."""
    if isinstance(t_s, float):
        if not math.isfinite(t_s):
            raise ValueError(f"time must be finite, got {t_s!r}")
        return t_s
    times = np.asarray(t_s, dtype=float)
    if not np.all(np.isfinite(times)):
        raise ValueError(f"time must be finite, got {t_s!r}")
    return times


def _constant(vector: np.ndarray, t_s: TimeLike) -> np.ndarray:
    times = _times(t_s)
    return vector.copy() if isinstance(times, float) else np.broadcast_to(vector, times.shape + (2,)).copy()


class Motion(Protocol):
    """A trajectory in the plane."""

    def position(self, t_s: TimeLike) -> np.ndarray: ...

    def velocity(self, t_s: TimeLike) -> np.ndarray: ...

    def acceleration(self, t_s: TimeLike) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class StaticMotion:
    """Stays at ``position_xy``."""

    position_xy: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "position_xy", as_point(self.position_xy, "position"))

    def position(self, t_s: TimeLike) -> np.ndarray:
        return _constant(self.position_xy, t_s)

    def velocity(self, t_s: TimeLike) -> np.ndarray:
        return _constant(np.zeros(2), t_s)

    def acceleration(self, t_s: TimeLike) -> np.ndarray:
        return _constant(np.zeros(2), t_s)


@dataclass(frozen=True, eq=False)
class LinearMotion:
    """``start_xy + velocity_xy * t`` (constant velocity, m/s)."""

    start_xy: np.ndarray
    velocity_xy: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_xy", as_point(self.start_xy, "start"))
        object.__setattr__(self, "velocity_xy", as_point(self.velocity_xy, "velocity"))

    def position(self, t_s: TimeLike) -> np.ndarray:
        return self.start_xy + np.multiply.outer(_times(t_s), self.velocity_xy)

    def velocity(self, t_s: TimeLike) -> np.ndarray:
        return _constant(self.velocity_xy, t_s)

    def acceleration(self, t_s: TimeLike) -> np.ndarray:
        return _constant(np.zeros(2), t_s)


@dataclass(frozen=True, eq=False)
class BackAndForthMotion:
    """Walks from ``start_xy`` to ``end_xy`` and back at ``speed_mps``, forever (the paper's pedestrian).

    ``phase_s`` shifts the walk in time: at ``t`` it is where the walk starting at ``start_xy`` at t = 0 is at
    ``t + phase_s`` (0 = at ``start_xy`` heading for ``end_xy``; half a :attr:`period_s` = at ``end_xy``
    heading back). The turn at each end is instantaneous: the acceleration is zero everywhere except at the
    turning instants, where it is an impulse that is reported as zero. At a turning instant the velocity is
    that of the leg that starts there.
    """

    start_xy: np.ndarray
    end_xy: np.ndarray
    speed_mps: float
    phase_s: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_xy", as_point(self.start_xy, "start"))
        object.__setattr__(self, "end_xy", as_point(self.end_xy, "end"))
        if not (np.isfinite(self.speed_mps) and self.speed_mps > 0.0):
            raise ValueError(f"speed_mps must be finite and > 0, got {self.speed_mps!r}")
        if not np.isfinite(self.phase_s):
            raise ValueError(f"phase_s must be finite, got {self.phase_s!r}")
        length_m = float(np.hypot(*(self.end_xy - self.start_xy)))
        if length_m <= 0.0:
            raise ValueError("back-and-forth motion needs two distinct end points")
        object.__setattr__(self, "_length_m", length_m)
        object.__setattr__(self, "_direction_xy", (self.end_xy - self.start_xy) / length_m)

    @property
    def length_m(self) -> float:
        return self._length_m

    @property
    def period_s(self) -> float:
        """Time of one full out-and-back cycle."""
        return 2.0 * self.length_m / self.speed_mps

    def _phase_m(self, t_s: TimeLike) -> TimeLike:
        return (_times(t_s) + self.phase_s) * self.speed_mps % (2.0 * self._length_m)

    def position(self, t_s: TimeLike) -> np.ndarray:
        phase = self._phase_m(t_s)
        travelled = np.where(phase <= self._length_m, phase, 2.0 * self._length_m - phase)
        return self.start_xy + np.multiply.outer(travelled, self._direction_xy)

    def velocity(self, t_s: TimeLike) -> np.ndarray:
        sign = np.where(self._phase_m(t_s) < self._length_m, 1.0, -1.0)
        return np.multiply.outer(sign * self.speed_mps, self._direction_xy)

    def acceleration(self, t_s: TimeLike) -> np.ndarray:
        return _constant(np.zeros(2), t_s)


@dataclass(frozen=True, eq=False)
class CircleMotion:
    """Walks counterclockwise round the circle about ``center_xy`` through ``start_xy`` at ``speed_mps``,
    forever. The acceleration is the centripetal ``speed^2 / radius`` toward the centre."""

    start_xy: np.ndarray
    center_xy: np.ndarray
    speed_mps: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_xy", as_point(self.start_xy, "start"))
        object.__setattr__(self, "center_xy", as_point(self.center_xy, "center"))
        if not (np.isfinite(self.speed_mps) and self.speed_mps > 0.0):
            raise ValueError(f"speed_mps must be finite and > 0, got {self.speed_mps!r}")
        offset = self.start_xy - self.center_xy
        radius_m = float(np.hypot(*offset))
        if radius_m <= 0.0:
            raise ValueError("circle motion needs a start point off the centre")
        object.__setattr__(self, "_radius_m", radius_m)
        object.__setattr__(self, "_start_angle_rad", math.atan2(offset[1], offset[0]))

    @property
    def radius_m(self) -> float:
        return self._radius_m

    def _angle_rad(self, t_s: TimeLike) -> TimeLike:
        return self._start_angle_rad + _times(t_s) * self.speed_mps / self._radius_m

    @staticmethod
    def _unit(angle_rad: TimeLike) -> np.ndarray:
        return np.stack([np.cos(angle_rad), np.sin(angle_rad)], axis=-1)

    def position(self, t_s: TimeLike) -> np.ndarray:
        return self.center_xy + self._radius_m * self._unit(self._angle_rad(t_s))

    def velocity(self, t_s: TimeLike) -> np.ndarray:
        return self.speed_mps * self._unit(self._angle_rad(t_s) + 0.5 * math.pi)

    def acceleration(self, t_s: TimeLike) -> np.ndarray:
        return -(self.speed_mps ** 2 / self._radius_m) * self._unit(self._angle_rad(t_s))
