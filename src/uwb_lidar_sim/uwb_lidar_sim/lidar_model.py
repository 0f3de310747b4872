"""Simulated Delta-1A 2D lidar (paper Section 6.4: the obstacle points of the experiments come from it).

A full 360 degree scan of ``beam_count`` equally spaced beams, cast from the laser mount pose against the
world geometry at one instant (the scan stamp). Each return gets Gaussian range noise with a standard
deviation proportional to the range. Readings follow REP-117: a return closer than ``range_min_m`` is
``-inf``, no return within ``range_max_m`` is ``+inf``; every finite reading lies in
``[range_min_m, range_max_m]``.

The per-beam post-processing (no-hit coding, noise, REP-117 coding) is loops compiled with numba
(``@numba.njit(cache=True)``): at 200x real time (500 us per closed-loop step) the per-call overhead of the
dozen numpy array operations it takes on a 360-beam scan counted. The noise draws stay numpy's generator.

Pure core: numpy, numba and iapf_common (no rclpy). The geometry is anything with ``raycast(origin_xy (2,),
angles_rad (B,), max_range_m) -> (B,)`` (``sim_world.geometry``), or that function itself; a non-finite
distance or one at or beyond ``max_range_m`` means "no hit".
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Union

import numba
import numpy as np

from iapf_common.frames import compose
from iapf_common.parameters import parameter

RaycastFn = Callable[[np.ndarray, np.ndarray, float], np.ndarray]


@dataclass(frozen=True)
class LidarConfig:
    """Sensor model parameters, declared here once: these fields are the ``lidar_sim`` parameters of the same
    names (:data:`uwb_lidar_sim.params.LIDAR_PARAMETERS`), their defaults the declared defaults."""

    rate_hz: float = parameter(6.0, "Scan rate in sim time (Delta-1A: about 6 Hz); at most one scan per sim "
                               "step.", min_value=0.1, max_value=50.0, unit="Hz", live=False)
    beam_count: int = parameter(360, "Beams per 360 degree scan (360: one per degree).", min_value=4,
                                max_value=4096, live=False)
    range_min_m: float = parameter(0.15, "Closest measurable range; closer returns are -inf (REP-117).",
                                   min_value=0.0, max_value=10.0, unit="m", live=False)
    range_max_m: float = parameter(5.0, "Farthest measurable range; no return within it is +inf (REP-117).",
                                   min_value=0.1, max_value=100.0, unit="m", live=False)
    range_noise_fraction: float = parameter(0.01, "Range noise stddev as a fraction of the range.", min_value=0.0,
                                            max_value=0.2, live=False)
    mount_x_m: float = parameter(0.0, "Laser position along base_link x.", min_value=-5.0, max_value=5.0,
                                 unit="m", live=False)
    mount_y_m: float = parameter(0.0, "Laser position along base_link y.", min_value=-5.0, max_value=5.0,
                                 unit="m", live=False)
    mount_yaw_rad: float = parameter(0.0, "Laser yaw relative to base_link.", min_value=-math.pi,
                                     max_value=math.pi, unit="rad", live=False)



@dataclass(frozen=True)
class ScanMetadata:
    """The ``sensor_msgs/LaserScan`` fields that describe the scan rather than its readings."""

    angle_min_rad: float
    angle_max_rad: float
    angle_increment_rad: float
    time_increment_s: float
    scan_time_s: float
    range_min_m: float
    range_max_m: float


def scan_metadata(config: LidarConfig) -> ScanMetadata:
    """Beams start at -pi and step CCW by 2*pi/beam_count; the last beam stops one step short of +pi.

    ``time_increment_s`` is 0 because the model measures every beam at the stamp instant (no rotation skew).
    """
    increment = 2.0 * math.pi / config.beam_count
    return ScanMetadata(
        angle_min_rad=-math.pi,
        angle_max_rad=-math.pi + (config.beam_count - 1) * increment,
        angle_increment_rad=increment,
        time_increment_s=0.0,
        scan_time_s=1.0 / config.rate_hz,
        range_min_m=config.range_min_m,
        range_max_m=config.range_max_m,
    )


def beam_angles_rad(metadata: ScanMetadata) -> np.ndarray:
    """Beam directions in the laser frame, shape (beam_count,)."""
    count = int(round((metadata.angle_max_rad - metadata.angle_min_rad) / metadata.angle_increment_rad)) + 1
    return metadata.angle_min_rad + metadata.angle_increment_rad * np.arange(count)


def laser_pose_in_map(config: LidarConfig, robot_pose: np.ndarray) -> np.ndarray:
    """The laser pose ``(x_m, y_m, yaw_rad)`` in the map frame for a robot (base_link) pose in the map."""
    return compose(_checked_pose(robot_pose), (config.mount_x_m, config.mount_y_m, config.mount_yaw_rad))


def _checked_pose(robot_pose: np.ndarray) -> np.ndarray:
    pose = np.asarray(robot_pose, dtype=float)
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ValueError(f"robot pose must be finite (x_m, y_m, yaw_rad), got {robot_pose!r}")
    return pose


def _raycast_function(geometry: Union[Any, RaycastFn]) -> RaycastFn:
    raycast = getattr(geometry, "raycast", geometry)
    if not callable(raycast):
        raise TypeError(f"geometry must provide raycast(origin, angles, max_range_m), got {type(geometry).__name__}")
    return raycast


class LidarModel:
    """One simulated lidar: fixed beams and metadata, its own seeded noise generator."""

    def __init__(self, config: LidarConfig, seed: int = 0):
        self.config = config
        self.metadata = scan_metadata(config)
        self.beam_angles_rad = beam_angles_rad(self.metadata)
        self._rng = np.random.default_rng(seed)

    def true_ranges_m(self, geometry: Union[Any, RaycastFn], robot_pose: np.ndarray) -> np.ndarray:
        """Noise-free distance along each beam to the first hit, ``+inf`` when nothing is within range_max."""
        laser_pose = laser_pose_in_map(self.config, robot_pose)
        max_range_m = self.config.range_max_m
        distances = np.asarray(
            _raycast_function(geometry)(laser_pose[:2], laser_pose[2] + self.beam_angles_rad, max_range_m),
            dtype=float)
        if distances.shape != self.beam_angles_rad.shape:
            raise ValueError(f"raycast returned shape {distances.shape}, expected {self.beam_angles_rad.shape}")
        return _hit_ranges(distances.reshape(-1), float(max_range_m))

    def scan(self, geometry: Union[Any, RaycastFn], robot_pose: np.ndarray) -> np.ndarray:
        """One scan's ranges (REP-117 coded), shape (beam_count,)."""
        return self.encode(self.add_noise(self.true_ranges_m(geometry, robot_pose)))

    def add_noise(self, true_ranges_m: np.ndarray) -> np.ndarray:
        """Gaussian noise with stddev ``range_noise_fraction * range``; ``+inf`` stays ``+inf``."""
        true_ranges_m = np.asarray(true_ranges_m, dtype=float)
        noise = self._rng.standard_normal(true_ranges_m.shape) * self.config.range_noise_fraction
        return _noisy_ranges(true_ranges_m.reshape(-1), noise.reshape(-1)).reshape(true_ranges_m.shape)

    def encode(self, measured_m: np.ndarray) -> np.ndarray:
        """REP-117: below range_min -> ``-inf``, beyond range_max -> ``+inf``, otherwise the reading."""
        measured_m = np.asarray(measured_m, dtype=float)
        return _rep117(measured_m.reshape(-1), float(self.config.range_min_m),
                       float(self.config.range_max_m)).reshape(measured_m.shape)


@numba.njit(cache=True)
def _hit_ranges(distances_m, max_range_m):
    """``+inf`` where a raycast distance is non-finite or at least ``max_range_m`` (no hit), else the distance
    floored at 0."""
    result = np.empty(len(distances_m))
    for beam in range(len(distances_m)):
        distance = distances_m[beam]
        if not math.isfinite(distance) or distance >= max_range_m:
            result[beam] = math.inf
        else:
            result[beam] = max(distance, 0.0)
    return result


@numba.njit(cache=True)
def _noisy_ranges(true_ranges_m, noise):
    """``true * (1 + noise)`` per finite true range (``noise`` already scaled by the range fraction), else
    ``+inf``."""
    result = np.empty(len(true_ranges_m))
    for beam in range(len(true_ranges_m)):
        true_m = true_ranges_m[beam]
        result[beam] = true_m * (1.0 + noise[beam]) if math.isfinite(true_m) else math.inf
    return result


@numba.njit(cache=True)
def _rep117(measured_m, range_min_m, range_max_m):
    """REP-117 coding: ``-inf`` below ``range_min_m``, ``+inf`` beyond ``range_max_m``, else the reading."""
    result = np.empty(len(measured_m))
    for beam in range(len(measured_m)):
        reading = measured_m[beam]
        if reading < range_min_m:
            result[beam] = -math.inf
        elif reading > range_max_m:
            result[beam] = math.inf
        else:
            result[beam] = reading
    return result
