"""Geometry of the wheel-foot hybrid 6-UPUR + 3P parallel-leg robot (Tang et al., Sensors 2024, Section 2).

One hip platform carries two legs 180 degrees apart about its z axis. Each leg: six main cylinders from the
platform (upper universal joints ``a_i``) to three leg-fixing plates joined by the arch frame (lower joints
``b_i``, two per plate), and three auxiliary cylinders hanging from the arch frame along its -z axis (feet on
the foot leg; two drive wheels and the steerable guide wheel on the wheel leg). Main cylinder length is the
closed form ``l_i = || p + R b_i - a_i ||`` for the arch pose ``(R, p)`` in the hip frame.

Frames: hip = ``base_link`` (platform centre, x forward, z up, REP-103). Poses are 4x4 homogeneous arrays.
No pinocchio here: this module is shared with the simulator.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

PLATE_ANGLES_RAD = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])
LEG_NAMES = ("foot", "wheel")
AUX_LIMIT_TOLERANCE_M = 1e-12  # floating point slack on the auxiliary stroke ends


@dataclass(frozen=True)
class LegGeometry:
    """One 6-UPUR + 3P leg: attachment points, auxiliary mounts, limits and home pose."""

    name: str
    platform_points_m: np.ndarray   # (6, 3) upper joints a_i, hip frame
    arch_points_m: np.ndarray       # (6, 3) lower joints b_i, arch frame
    auxiliary_mounts_m: np.ndarray  # (3, 3) auxiliary cylinder tops, arch frame
    contact_offsets_m: np.ndarray   # (3,) rod end to ground contact (foot plate or wheel radius)
    home_pose: np.ndarray           # (4, 4) arch frame in the hip frame
    main_min_length_m: float
    main_max_length_m: float
    aux_min_length_m: float
    aux_max_length_m: float
    universal_max_angle_rad: float


@dataclass(frozen=True)
class TricycleGeometry:
    """Wheel-leg drive layout: drive axle on the body y axis through base_link, guide wheel ahead on x."""

    wheel_radius_m: float
    track_m: float
    guide_offset_m: float
    guide_wheel_radius_m: float


@dataclass(frozen=True)
class RobotGeometry:
    """The whole robot: platform size, the two legs, the wheel layout."""

    platform_size_m: tuple[float, float, float]
    legs: dict[str, LegGeometry]
    tricycle: TricycleGeometry

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> "RobotGeometry":
        """Build from validated ``geometry.*`` parameter values (see :mod:`hybrid_leg_kinematics.params`)."""
        g = {name[len("geometry."):]: value for name, value in values.items() if name.startswith("geometry.")}
        tricycle = TricycleGeometry(g["wheel_radius_m"], g["wheel_track_m"], g["guide_wheel_offset_m"],
                                    g["guide_wheel_radius_m"])
        home = pose_matrix((0.0, 0.0, -g["home_arch_depth_m"]))
        foot_mounts = _ring_points(g["foot_plate_radius_m"], g["foot_leg_yaw_rad"] + PLATE_ANGLES_RAD)
        wheel_mounts = np.array([[0.0, 0.5 * tricycle.track_m, 0.0], [0.0, -0.5 * tricycle.track_m, 0.0],
                                 [tricycle.guide_offset_m, 0.0, 0.0]])
        mounts = {"foot": (foot_mounts, np.full(3, g["foot_plate_thickness_m"])),
                  "wheel": (wheel_mounts, np.array([tricycle.wheel_radius_m, tricycle.wheel_radius_m,
                                                    tricycle.guide_wheel_radius_m]))}
        legs = {}
        for name in LEG_NAMES:
            platform_points, arch_points = stewart_attachment_points(
                g["platform_attachment_radius_m"], g["platform_attachment_half_angle_rad"],
                g["arch_attachment_radius_m"], g["arch_attachment_half_angle_rad"], g[f"{name}_leg_yaw_rad"])
            legs[name] = LegGeometry(
                name, platform_points, arch_points, mounts[name][0], mounts[name][1], home,
                g["main_cylinder_min_length_m"], g["main_cylinder_min_length_m"] + g["main_cylinder_stroke_m"],
                g["auxiliary_cylinder_min_length_m"],
                g["auxiliary_cylinder_min_length_m"] + g["auxiliary_cylinder_stroke_m"],
                g["universal_joint_max_angle_rad"])
        size = (g["platform_size_x_m"], g["platform_size_y_m"], g["platform_thickness_m"])
        return cls(size, legs, tricycle)


def _ring_points(radius_m: float, angles_rad: np.ndarray) -> np.ndarray:
    return np.stack([radius_m * np.cos(angles_rad), radius_m * np.sin(angles_rad), np.zeros_like(angles_rad)], 1)


def stewart_attachment_points(platform_radius_m: float, platform_half_angle_rad: float, arch_radius_m: float,
                              arch_half_angle_rad: float, yaw_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Upper ``a_i`` and lower ``b_i`` joint positions, (6, 3) each, cylinder ``i`` joining ``a_i`` to ``b_i``.

    Plate ``k`` sits at ``yaw + 120 k deg`` and carries two lower joints at ``+-arch_half_angle``; each goes up
    to the nearer joint of the upper pair midway between plates (at ``+-60 deg``), the Stewart zig-zag.
    """
    plate = yaw_rad + PLATE_ANGLES_RAD
    side = np.array([1.0, -1.0])
    arch_angles = (plate[:, None] + side * arch_half_angle_rad).ravel()
    platform_angles = (plate[:, None] + side * (np.pi / 3.0 - platform_half_angle_rad)).ravel()
    return _ring_points(platform_radius_m, platform_angles), _ring_points(arch_radius_m, arch_angles)


def rotation_matrix_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (np.cos(roll_rad), np.sin(roll_rad), np.cos(pitch_rad), np.sin(pitch_rad),
                              np.cos(yaw_rad), np.sin(yaw_rad))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def pose_matrix(xyz_m=(0.0, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 homogeneous pose from a translation and roll-pitch-yaw."""
    pose = np.eye(4)
    pose[:3, :3] = rotation_matrix_rpy(*rpy_rad)
    pose[:3, 3] = xyz_m
    return pose


def check_pose(pose: np.ndarray) -> np.ndarray:
    """``pose`` as a float (4, 4) rigid transform; ValueError for wrong shape, NaN/inf or a non-rotation."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (4, 4):
        raise ValueError(f"pose must be a 4x4 homogeneous matrix, got shape {pose.shape}")
    if not np.all(np.isfinite(pose)):
        raise ValueError("pose contains NaN or inf")
    rotation = pose[:3, :3]
    if (np.abs(rotation @ rotation.T - np.eye(3)).max() > 1e-6 or np.linalg.det(rotation) < 0.0
            or np.abs(pose[3] - (0.0, 0.0, 0.0, 1.0)).max() > 1e-12):
        raise ValueError("pose is not a rigid transform (rotation not orthonormal or bottom row not 0 0 0 1)")
    return pose


def cylinder_vectors_m(leg: LegGeometry, poses: np.ndarray) -> np.ndarray:
    """Vectors ``p + R b_i - a_i`` from upper to lower joint, hip frame; poses (..., 4, 4) -> (..., 6, 3)."""
    poses = np.asarray(poses, dtype=float)
    lower = np.einsum("...jk,ik->...ij", poses[..., :3, :3], leg.arch_points_m) + poses[..., None, :3, 3]
    return lower - leg.platform_points_m


def main_cylinder_lengths_m(leg: LegGeometry, poses: np.ndarray) -> np.ndarray:
    """Closed-form main cylinder lengths ``l_i = || p + R b_i - a_i ||``; poses (..., 4, 4) -> (..., 6)."""
    return np.linalg.norm(cylinder_vectors_m(leg, poses), axis=-1)


def universal_joint_angles_rad(leg: LegGeometry, poses: np.ndarray) -> np.ndarray:
    """Angle of each main cylinder to the platform normal (upper) and arch normal (lower): (..., 6, 2)."""
    poses = np.asarray(poses, dtype=float)
    vectors = cylinder_vectors_m(leg, poses)
    down = np.array([0.0, 0.0, -1.0])
    arch_down = -poses[..., None, :3, 2]

    def angle(u, w):
        return np.arctan2(np.linalg.norm(np.cross(u, w), axis=-1), np.sum(u * w, axis=-1))

    return np.stack([angle(vectors, down), angle(vectors, arch_down)], axis=-1)


def auxiliary_lengths_m(leg: LegGeometry, pose: np.ndarray, contact_z_m) -> np.ndarray:
    """Auxiliary cylinder lengths putting each contact point at height ``contact_z_m`` (hip frame z).

    The rod runs along the arch's -z axis from mount ``c_j``: end ``= p + R c_j - s_j R e_z``; the contact is
    ``contact_offset`` straight below the end (foot plate thickness, wheel radius). ``contact_z_m`` is a scalar
    or one value per auxiliary cylinder; the result is not limited (compare with the stroke).
    """
    pose = check_pose(pose)
    rotation, position = pose[:3, :3], pose[:3, 3]
    mount_z = position[2] + leg.auxiliary_mounts_m @ rotation[2]
    return (mount_z - leg.contact_offsets_m - np.asarray(contact_z_m, dtype=float)) / rotation[2, 2]


def auxiliary_rod_ends_m(leg: LegGeometry, pose: np.ndarray, aux_lengths_m: np.ndarray) -> np.ndarray:
    """Rod-end (foot plate top, wheel centre) positions (3, 3) in the hip frame."""
    pose = np.asarray(pose, dtype=float)
    mounts = leg.auxiliary_mounts_m - np.outer(aux_lengths_m, (0.0, 0.0, 1.0))
    return mounts @ pose[:3, :3].T + pose[:3, 3]


def body_height_range_m(geometry: RobotGeometry) -> tuple[float, float]:
    """Hip heights above flat ground ``(low, high)`` that every auxiliary cylinder of both legs holds within its
    stroke with the legs at home (the gait keeps the arch frames level, so this holds throughout foot mode).

    The length at home is affine in the height: ``s_j(h) = s_j(0) + h / R_zz``. ``low > high`` when no height
    fits.
    """
    lows, highs = [], []
    for leg in geometry.legs.values():
        base = auxiliary_lengths_m(leg, leg.home_pose, 0.0)
        per_metre = 1.0 / leg.home_pose[2, 2]
        lows.append(((leg.aux_min_length_m - base) / per_metre).max())
        highs.append(((leg.aux_max_length_m - base) / per_metre).min())
    return float(max(lows)), float(min(highs))
