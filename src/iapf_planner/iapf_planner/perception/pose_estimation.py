"""Robot pose in the map (UWB) frame from wheel odometry and UWB Tag0 fixes (Section 6.1 sensors).

The paper's robot locates itself with the UWB tag on its platform; a raw UWB fix is noisy (~0.1 m), which
would swamp Eq 17's displacement test (delta_p = 0.01 m) and the velocity terms of Eqs 19-26. We therefore
fuse: wheel odometry gives smooth relative motion, UWB removes its drift. The state is the REP-105
``map -> odom`` transform ``(t_x, t_y, theta)``, estimated by an extended Kalman filter:

    map_xy = t + R(theta) odom_xy,   map_yaw = theta + odom_yaw,   UWB fix z = map_xy + noise(cov_uwb)

Odometry drifts in heading as well as in position (yaw-rate bias, wheel slip in turns), and a heading error
rotates every scan point about the robot, so it must be estimated too: theta is observable from the UWB track
as the robot moves (the fix Jacobian's theta column is ``J R(theta) odom_xy``). Process noise enters at the
robot, not at the odom origin: a heading drift turns the map about the robot's current position, so it grows
theta's variance without inflating the position's. Velocity and acceleration are the odometry twist rotated
into map by the fused heading and its smoothed finite difference.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class PoseEstimate:
    """Fused pose and motion of the robot in the map frame."""

    xy: np.ndarray
    yaw_rad: float
    velocity_xy: np.ndarray
    accel_xy: np.ndarray


_J = np.array([[0.0, -1.0], [1.0, 0.0]])


def _rotation(theta_rad: float) -> np.ndarray:
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    return np.array([[c, -s], [s, c]])


@dataclass
class PoseEstimator:
    """Extended Kalman filter on the map->odom transform, fed by odometry and UWB fixes.

    ``offset_drift_mps`` and ``heading_drift_radps`` are the rates odometry may drift at in position and
    heading (process noise); ``accel_time_s`` the time constant of the first-order filter smoothing the
    acceleration estimate.
    """

    offset_drift_mps: float = 0.02
    heading_drift_radps: float = 0.005
    accel_time_s: float = 0.3
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    offset_cov: np.ndarray = field(default_factory=lambda: np.diag([1e2, 1e2, 0.0]))
    _odom_xy: np.ndarray | None = None
    _odom_yaw_rad: float = 0.0
    _v_forward_mps: float = 0.0
    _velocity_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    _accel_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    _last_odom_t_s: float | None = None
    _last_uwb_t_s: float | None = None

    @property
    def ready(self) -> bool:
        """True once odometry has arrived and one UWB fix has anchored the offset."""
        return self._odom_xy is not None and self._last_uwb_t_s is not None

    @property
    def heading_offset_rad(self) -> float:
        """theta of map->odom: the odometry's heading error as estimated so far."""
        return float(self.offset[2])

    def map_pose(self, odom_pose) -> tuple[float, float, float]:
        """An odom-frame pose ``(x_m, y_m, yaw_rad)`` in the map frame."""
        x_m, y_m, yaw_rad = odom_pose
        map_xy = self.offset[:2] + _rotation(self.offset[2]) @ (x_m, y_m)
        return float(map_xy[0]), float(map_xy[1]), float(yaw_rad + self.offset[2])

    def add_odometry(self, t_s: float, odom_xy, yaw_rad: float, v_forward_mps: float) -> None:
        """Odometry pose (odom frame) and forward speed at time ``t_s``."""
        self._odom_xy = np.asarray(odom_xy, dtype=float)
        self._odom_yaw_rad = float(yaw_rad)
        self._v_forward_mps = float(v_forward_mps)
        velocity = self._map_velocity()
        if self._last_odom_t_s is not None and t_s > self._last_odom_t_s:
            dt = t_s - self._last_odom_t_s
            raw_accel = (velocity - self._velocity_xy) / dt
            blend = dt / (self.accel_time_s + dt)
            self._accel_xy = self._accel_xy + blend * (raw_accel - self._accel_xy)
            self._add_process_noise(dt)
        self._velocity_xy = velocity
        self._last_odom_t_s = t_s

    def add_uwb_fix(self, t_s: float, fix_xy, fix_cov) -> None:
        """A UWB Tag0 position fix (map frame) with its 2x2 covariance; needs odometry first."""
        if self._odom_xy is None:
            return
        fix_xy = np.asarray(fix_xy, dtype=float)
        fix_cov = np.asarray(fix_cov, dtype=float)
        if not (np.isfinite(fix_xy).all() and np.isfinite(fix_cov).all()):
            return
        rotated = _rotation(self.offset[2]) @ self._odom_xy
        heading_column = _J @ rotated
        jacobian = np.array([[1.0, 0.0, heading_column[0]], [0.0, 1.0, heading_column[1]]])
        innovation = fix_xy - (self.offset[:2] + rotated)
        gain = self.offset_cov @ jacobian.T @ np.linalg.inv(jacobian @ self.offset_cov @ jacobian.T + fix_cov)
        self.offset = self.offset + gain @ innovation
        self.offset_cov = (np.eye(3) - gain @ jacobian) @ self.offset_cov
        self._last_uwb_t_s = t_s

    def estimate(self) -> PoseEstimate:
        """The current fused estimate (call only when :attr:`ready`)."""
        x_m, y_m, yaw_rad = self.map_pose((*self._odom_xy, self._odom_yaw_rad))
        return PoseEstimate(np.array([x_m, y_m]), yaw_rad, self._velocity_xy.copy(), self._accel_xy.copy())

    def _map_velocity(self) -> np.ndarray:
        yaw_rad = self._odom_yaw_rad + self.offset[2]
        return self._v_forward_mps * np.array([math.cos(yaw_rad), math.sin(yaw_rad)])

    def _add_process_noise(self, dt_s: float) -> None:
        """Drift over ``dt_s``; the heading part turns the map about the robot (see the module docstring)."""
        lever = np.eye(3)
        lever[:2, 2] = -_J @ _rotation(self.offset[2]) @ self._odom_xy
        drift = np.diag([self.offset_drift_mps**2, self.offset_drift_mps**2, self.heading_drift_radps**2]) * dt_s
        self.offset_cov = self.offset_cov + lever @ drift @ lever.T
