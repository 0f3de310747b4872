"""SE(2): 2D rigid transforms of REP-105 frames, as there is no tf2 here: poses are ``(x_m, y_m, yaw_rad)``.

The one home of the stack's planar pose maths: composing and inverting poses, moving points between frames
(loops compiled with numba, ``@numba.njit(cache=True)``: they run on every scan and every control step, and at
200x real time the per-call overhead of numpy array expressions counted), the exponential and logarithm of a
constant body twist, and the quaternion <-> yaw conversions of ROS messages.
"""
from __future__ import annotations

import math

import numba
import numpy as np


def compose(parent_pose, child_offset) -> np.ndarray:
    """The pose of a child frame mounted at ``child_offset`` (in the parent frame) on a parent at ``parent_pose``.

    E.g. ``compose(base_link_in_map, laser_in_base_link)`` is the laser pose in map.
    """
    x_m, y_m, yaw_rad = (float(value) for value in parent_pose)
    dx_m, dy_m, dyaw_rad = (float(value) for value in child_offset)
    cos_yaw, sin_yaw = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([x_m + cos_yaw * dx_m - sin_yaw * dy_m, y_m + sin_yaw * dx_m + cos_yaw * dy_m,
                     math.remainder(yaw_rad + dyaw_rad, 2.0 * math.pi)])


def inverse(a) -> np.ndarray:
    """The inverse transform ``a^-1`` (``compose(a, inverse(a))`` is the identity)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2]])


def relative_pose(from_xyyaw, to_xyyaw) -> np.ndarray:
    """The pose ``to`` seen from the frame at ``from`` (both in one parent frame)."""
    fx, fy, fyaw = (float(v) for v in from_xyyaw)
    c, s = math.cos(fyaw), math.sin(fyaw)
    dx, dy = float(to_xyyaw[0]) - fx, float(to_xyyaw[1]) - fy
    return np.array([c * dx + s * dy, -s * dx + c * dy, math.remainder(float(to_xyyaw[2]) - fyaw, 2 * math.pi)])


def transform_points(pose_xyyaw, points_xy: np.ndarray) -> np.ndarray:
    """Points given in the frame at ``pose_xyyaw`` expressed in the parent frame."""
    x, y, yaw = (float(v) for v in pose_xyyaw)
    return _to_parent(np.ascontiguousarray(points_xy, dtype=float).reshape(-1, 2), x, y, math.cos(yaw), math.sin(yaw))


@numba.njit(cache=True)
def _to_parent(points, x, y, c, s):
    """:func:`transform_points` with the frame's cosine ``c`` and sine ``s`` of its yaw."""
    result = np.empty((len(points), 2))
    for i in range(len(points)):
        result[i, 0] = x + c * points[i, 0] - s * points[i, 1]
        result[i, 1] = y + s * points[i, 0] + c * points[i, 1]
    return result


def points_in_frame(pose_xyyaw, points_xy: np.ndarray) -> np.ndarray:
    """Parent-frame points expressed in the frame at ``pose_xyyaw`` (the inverse of :func:`transform_points`)."""
    x, y, yaw = (float(v) for v in pose_xyyaw)
    return _to_frame(np.ascontiguousarray(points_xy, dtype=float).reshape(-1, 2), x, y, math.cos(yaw), math.sin(yaw))


@numba.njit(cache=True)
def _to_frame(points, x, y, c, s):
    """:func:`points_in_frame` with the frame's cosine ``c`` and sine ``s`` of its yaw."""
    result = np.empty((len(points), 2))
    for i in range(len(points)):
        dx, dy = points[i, 0] - x, points[i, 1] - y
        result[i, 0] = c * dx + s * dy
        result[i, 1] = -s * dx + c * dy
    return result


def se2_exp(v_mps: float, omega_radps: float, duration_s: float) -> np.ndarray:
    """(x, y, yaw) reached after ``duration_s`` at the body twist ``(v, omega)`` from the origin."""
    angle = omega_radps * duration_s
    if abs(angle) < 1e-9:
        return np.array([v_mps * duration_s, 0.5 * v_mps * duration_s * angle, angle])
    radius = v_mps / omega_radps
    return np.array([radius * math.sin(angle), radius * (1.0 - math.cos(angle)), angle])


def se2_log_twist(displacement: np.ndarray, duration_s: float) -> tuple[float, float, float]:
    """Constant body twist ``(vx, vy, omega)`` that moves by ``displacement`` in ``duration_s``."""
    x, y, angle = displacement
    if abs(angle) < 1e-9:
        return x / duration_s, y / duration_s, angle / duration_s
    half = 0.5 * angle
    factor = half / math.tan(half)
    vx, vy = factor * x + half * y, -half * x + factor * y
    return vx / duration_s, vy / duration_s, angle / duration_s


def constant_twist_pose(displacement: np.ndarray, share: float) -> np.ndarray:
    """Pose after ``share`` of the constant-twist motion that ends at ``displacement``."""
    vx, vy, omega = se2_log_twist(displacement, 1.0)
    angle = omega * share
    if abs(omega) < 1e-9:
        return np.array([vx * share, vy * share, angle])
    s, c = math.sin(angle), math.cos(angle)
    return np.array([(vx * s - vy * (1.0 - c)) / omega, (vx * (1.0 - c) + vy * s) / omega, angle])


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rotation about z, rad) of a unit quaternion."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw_rad: float) -> tuple[float, float, float, float]:
    """The unit quaternion ``(x, y, z, w)`` of a rotation by ``yaw_rad`` about z."""
    return 0.0, 0.0, math.sin(0.5 * yaw_rad), math.cos(0.5 * yaw_rad)
