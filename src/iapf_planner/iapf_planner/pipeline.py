"""From sensor readings to a twist: the planner node's whole pipeline as plain numpy, shared with headless runs.

Section 6.1's data flow: wheel odometry and the UWB Tag0 fix give the robot pose (fused,
:mod:`iapf_planner.perception.pose_estimation`); the lidar scan becomes map-frame obstacle points
(:func:`iapf_planner.perception.scan.scan_to_points`) whose motion the tracker estimates, the UWB Tag1 (pedestrian) giving
its points the tag's velocity and acceleration; goal and Tag1 velocity/acceleration come from their successive
positions; the planner (:class:`iapf_planner.potential.planner.Planner`) turns this into a twist. The safety layer (not in
the paper, see the package README "Safety layer") wraps it: watchdogs stop the robot at once when a sensor goes
stale or sends unusable data, the collision monitor (:mod:`iapf_planner.safety.collision_monitor`) limits the twist from
the raw scan, and the progress checker (:mod:`iapf_planner.safety.progress`) runs bounded recoveries and fails a goal
that cannot be reached, as does a goal inside an obstacle. The ROS node only converts messages into these calls,
so a headless run and the node compute the same thing from the same readings.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from iapf_common.frames import compose, points_in_frame, relative_pose, se2_exp
from iapf_common.planner_status import Fault, FaultCode, GoalFailure, PlannerMode
from iapf_planner.safety.collision_monitor import (CLEAR, EVADE, STOP, CollisionZones, StoppingBound, limit_twist,
                                            points_in_sector, raw_scan_points_base)
from iapf_planner.safety.evasion import EvasionLimits, evasive_twist
from iapf_planner.guidance.global_guidance import GlobalGuidance, GuidanceResult
from iapf_planner.guidance.occupancy_grid import SiteMap
from iapf_planner.params import PlannerParams
from iapf_planner.potential.planner import Planner, PlannerInput, PlannerOutput
from iapf_planner.perception.pose_estimation import PoseEstimate, PoseEstimator
from iapf_planner.safety.progress import GoalApproachChecker, ProgressChecker, RecoverySupervisor
from iapf_planner.perception.scan import scan_to_points
from iapf_planner.perception.tracking import Confirmation, ObstacleTracker, TrackedPoints, Viewpoint, assign_tag_motion


@dataclass
class PointMotion:
    """Velocity and acceleration of a point from its successive positions (first-order smoothed differences)."""

    smoothing_s: float
    xy: np.ndarray | None = None
    velocity_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    accel_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))
    t_s: float | None = None

    def add(self, t_s: float, xy) -> None:
        """A position sample at ``t_s``; samples at the same or an earlier time only replace the position."""
        xy = np.asarray(xy, dtype=float)
        if self.xy is not None and self.t_s is not None and t_s > self.t_s:
            dt = t_s - self.t_s
            blend = dt / (self.smoothing_s + dt)
            velocity = self.velocity_xy + blend * ((xy - self.xy) / dt - self.velocity_xy)
            self.accel_xy = self.accel_xy + blend * ((velocity - self.velocity_xy) / dt - self.accel_xy)
            self.velocity_xy = velocity
        self.xy, self.t_s = xy, t_s


@dataclass(frozen=True)
class ScanReading:
    """A laser scan as the node receives it (REP-117 ranges, radians, metres).

    ``angle_max_rad``, when given, must agree with ``angle_min_rad + (N - 1) * angle_increment_rad``.
    """

    t_s: float
    ranges_m: np.ndarray
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float
    range_max_m: float
    angle_max_rad: float | None = None


def scan_problem(scan: ScanReading, max_invalid_ratio: float) -> str | None:
    """Why ``scan`` cannot be used (None when it can): shape, angle fields, limits, too many NaN beams.

    A negative increment (a laser mounted upside down) is valid when the angle fields agree with it.
    """
    ranges = np.asarray(scan.ranges_m, dtype=float)
    if ranges.ndim != 1 or ranges.size == 0:
        return f"ranges must be a non-empty 1-D array, got shape {ranges.shape}"
    scalars = (scan.angle_min_rad, scan.angle_increment_rad, scan.range_min_m, scan.range_max_m)
    if not all(math.isfinite(value) for value in scalars):
        return f"angle_min, angle_increment, range_min and range_max must be finite, got {scalars!r}"
    if ranges.size > 1 and scan.angle_increment_rad == 0.0:
        return f"angle_increment is 0 for {ranges.size} beams"
    if not 0.0 <= scan.range_min_m < scan.range_max_m:
        return f"need 0 <= range_min ({scan.range_min_m}) < range_max ({scan.range_max_m})"
    span_rad = scan.angle_increment_rad * (ranges.size - 1)
    if abs(span_rad) > 2.0 * math.pi + abs(scan.angle_increment_rad):
        return f"{ranges.size} beams of {scan.angle_increment_rad} rad cover more than one turn"
    if scan.angle_max_rad is not None:
        expected = scan.angle_min_rad + span_rad
        if not math.isfinite(scan.angle_max_rad) or abs(expected - scan.angle_max_rad) > abs(
                scan.angle_increment_rad) + 1e-6:
            return (f"angle fields disagree with {ranges.size} ranges: angle_min + (N-1) * increment = "
                    f"{expected:.4f} rad, angle_max = {scan.angle_max_rad}")
    invalid = int(np.count_nonzero(np.isnan(ranges)))
    if invalid > max_invalid_ratio * ranges.size:
        return f"{invalid} of {ranges.size} beams are NaN (invalid measurements)"
    return None


def covariance_problem(covariance_xy) -> str | None:
    """Why a 2x2 position covariance cannot weigh a fix (None when it is finite, symmetric, positive definite)."""
    covariance = np.asarray(covariance_xy, dtype=float)
    if covariance.shape != (2, 2) or not np.isfinite(covariance).all():
        return f"covariance must be a finite 2x2 matrix, got {covariance.tolist()!r}"
    (xx, xy), (yx, yy) = covariance.tolist()
    if not (_close(xy, yx) and _close(yx, xy)) or 0.5 * (xx + yy) - math.hypot(0.5 * (xx - yy), yx) <= 0.0:
        return f"covariance must be symmetric positive definite, got {covariance.tolist()!r}"
    return None


def _close(value: float, reference: float) -> bool:
    """``np.isclose``'s test (relative 1e-5, absolute 1e-8) on two floats, without its array overhead."""
    return abs(value - reference) <= 1e-8 + 1e-5 * abs(reference)


@dataclass(frozen=True)
class PipelineResult:
    """A step's twist; ``output`` is None when the planner did not run (held, failed or backing off).

    ``status`` (human-readable): ``ok``, ``stuck`` (a recovery ran and no progress since), ``hold`` (faults),
    ``waiting_for_goal`` or ``failed: <why>`` (``failure`` says why as a code); ``collision_monitor``:
    ``clear``, ``slowdown``, ``stop`` (for the direction of travel) or ``disabled``; ``recoveries`` spent on the
    current goal.
    """

    cmd_v_mps: float
    cmd_omega_radps: float
    output: PlannerOutput | None
    faults: tuple[Fault, ...]
    robot_xy: np.ndarray | None
    status: str = "ok"
    collision_monitor: str = CLEAR
    recoveries: int = 0
    guidance: GuidanceResult | None = None
    failure: GoalFailure | None = None

    @property
    def mode(self) -> PlannerMode:
        """The planner's mode, else ``recovery`` (backing off), ``failed``, ``hold`` or ``waiting_for_goal``."""
        if self.output is not None:
            return PlannerMode(self.output.mode)
        if self.failure is not None:
            return PlannerMode.FAILED
        return PlannerMode.RECOVERY if self.status == "stuck" else PlannerMode(self.status)


ODOM_HISTORY_LENGTH = 200
"""Odometry samples kept to place scans at their stamps (10 s at the sim's 20 Hz odometry)."""


class NavigationPipeline:
    """Sensor readings in (``on_*``), one twist per :meth:`step`.

    Unusable readings are dropped and counted in :attr:`rejections` (``last_rejection`` says why); a rejected
    scan holds the robot until the next valid one. A step earlier than the previous one (the clock jumped
    back) clears every reading and all planner history, so nothing stamped in the old timeline drives it.
    """

    def __init__(self, params: PlannerParams, make_planner: Callable[[PlannerParams], Any] = Planner):
        """``make_planner(params)`` builds the local planner (default the APF/IAPF :class:`Planner`; anything
        with ``step(PlannerInput)`` and ``reset()`` fits, e.g. the DWA peer of the benchmark suite)."""
        self.params = params
        self._make_planner = make_planner
        p = params
        self._laser_mount = (p.laser_x_m, p.laser_y_m, p.laser_yaw_rad)
        self.rejections: dict[str, int] = {}
        self.last_rejection = ""
        self.clock_jumps = 0
        self.guidance = (GlobalGuidance(p.guidance, p.robot_radius_m, p.S_m) if p.guidance.enabled
                         else None)
        self._configure_limits()
        self._reset_history()

    def _configure_limits(self) -> None:
        """The collision zones and the evasion limits: parameters only, no state."""
        p = self.params
        stopping = (StoppingBound(p.robot.max_decel_mps2, p.stopping_reaction_time_s) if p.stopping_bound_enabled
                    else None)
        self._zones = CollisionZones(p.robot_radius_m, p.stop_zone_margin_m, p.slowdown_zone_margin_m,
                                     p.slowdown_ratio, p.zone_half_angle_rad, p.zone_min_points, stopping)
        self._evasion = (EvasionLimits(p.robot_radius_m + p.evasion_margin_m, p.evasion_max_speed_mps,
                                       p.max_linear_accel_mps2, p.max_linear_decel_mps2, p.max_turn_rate_radps,
                                       p.max_angular_accel_radps2, p.evasion_horizon_s,
                                       velocity_uncertainty_mps=p.evasion_velocity_uncertainty_mps,
                                       heading_gain=p.heading_gain, step_s=p.control_period_s,
                                       static_radius_m=p.robot_radius_m + p.stop_zone_margin_m,
                                       takeover_s=p.evasion_takeover_s)
                         if p.evasion_enabled else None)

    def reconfigure(self, params: PlannerParams) -> None:
        """Apply a live parameter change in place (the Nav2 way): the pose estimate, the tracks, the goal and
        Tag1 motion, the recovery count, the guidance grid and path and the planner's virtual target are kept;
        the new gains, speeds, limits and thresholds take effect at the next step. Only the live parameters
        (``live`` in :mod:`iapf_planner.params`; the node refuses the others) may differ from the current
        ones; the planner must have ``reconfigure(params)`` (:class:`~iapf_planner.potential.planner.Planner` has)."""
        self.params = p = params
        self._configure_limits()
        self.planner.reconfigure(p)
        self.recovery.reconfigure(p.required_movement_radius_m, p.movement_time_allowance_s, p.required_approach_m,
                                  p.approach_time_allowance_s, p.max_recoveries, p.backoff_distance_m,
                                  p.backoff_speed_mps)
        if self.guidance is not None:
            self.guidance.reconfigure(p.guidance)

    def _reset_history(self) -> None:
        p = self.params
        self.planner = self._make_planner(p)
        self.pose = PoseEstimator(offset_drift_mps=p.odom_drift_mps, heading_drift_radps=p.odom_heading_drift_radps,
                                  accel_time_s=p.motion_smoothing_s)
        self.tracker = ObstacleTracker(p.tracker_cluster_distance_m, p.tracker_gate_m, p.tracker_smoothing,
                                       p.tracker_max_extent_m, Confirmation(
                                           p.tracker_confirm_scans, p.tracker_confirm_speed_mps,
                                           p.tracker_confirm_straightness, p.tracker_free_tolerance_m,
                                           p.tracker_free_tolerance_per_m, p.tracker_free_fraction))
        self.goal = PointMotion(p.motion_smoothing_s)
        self.tag1 = PointMotion(p.motion_smoothing_s)
        self.recovery = RecoverySupervisor(
            ProgressChecker(p.required_movement_radius_m, p.movement_time_allowance_s),
            GoalApproachChecker(p.required_approach_m, p.approach_time_allowance_s),
            p.max_recoveries, p.backoff_distance_m, p.backoff_speed_mps)
        self._points_xy = np.zeros((0, 2))
        self._points_velocity_xy = np.zeros((0, 2))
        self._points_accel_xy = np.zeros((0, 2))
        self._raw_points_base = np.zeros((0, 2))
        self._odom_pose: np.ndarray | None = None
        self._odom_history: deque[np.ndarray] = deque(maxlen=ODOM_HISTORY_LENGTH)
        self._scan_odom_pose: np.ndarray | None = None
        self._scan_rejected = ""
        self._times = {"scan": None, "pose": None, "odom": None}
        self._last_step_t_s: float | None = None
        self._last_goal_xy: np.ndarray | None = None
        self._held = True
        self._last_twist = (0.0, 0.0)
        if self.guidance is not None:
            self.guidance.reset()

    def on_map(self, site_map: SiteMap) -> str | None:
        """Seed the guidance grid with a site map (``guidance.use_map``); why it was not used, else None."""
        if self.guidance is None or not self.params.guidance.use_map:
            return "site map not used: guidance.enabled and guidance.use_map must both be true"
        self.guidance.set_map(site_map)
        return None

    def _reject(self, source: str, reason: str) -> str:
        self.rejections[source] = self.rejections.get(source, 0) + 1
        self.last_rejection = f"{source}: {reason}"
        return reason

    # Inputs -----------------------------------------------------------------------------------------------

    def on_odometry(self, t_s: float, odom_xy, yaw_rad: float, v_forward_mps: float) -> None:
        values = np.array([t_s, *np.asarray(odom_xy, dtype=float).reshape(-1), yaw_rad, v_forward_mps], dtype=float)
        if values.shape != (5,) or not np.isfinite(values).all():
            self._reject("odom", f"non-finite or malformed odometry {values.tolist()!r}")
            return
        self.pose.add_odometry(t_s, values[1:3], float(yaw_rad), float(v_forward_mps))
        self._odom_pose = values[1:4]
        self._odom_history.append(values)
        self._times["odom"] = t_s

    def _odom_pose_at(self, t_s: float) -> np.ndarray | None:
        """The odometry pose ``(x, y, yaw)`` at ``t_s``: the newest sample at or before it, moved on to ``t_s`` at
        that sample's forward speed and the yaw rate since the sample before it (None before any odometry; the
        oldest kept sample when all are later).

        A scan is placed with the pose of its own stamp, not the latest one, and only from samples up to that
        stamp, so the obstacle points do not depend on whether the scan or that instant's odometry was delivered
        first (replays re-run exactly). The extrapolation matters while turning: at 2 rad/s the 0.1 s between
        odometry samples turn the scan by 11 degrees, and every static cluster then sweeps around the robot.
        """
        history = self._odom_history
        index = len(history) - 1
        while index > 0 and history[index][0] > t_s + 1e-9:
            index -= 1
        if index < 0:
            return None
        sample_t_s, x_m, y_m, yaw_rad, v_mps = history[index]
        if sample_t_s > t_s or index == 0 or not sample_t_s > history[index - 1][0]:
            return history[index][1:4]
        before_t_s, before_yaw_rad = history[index - 1][0], history[index - 1][3]
        omega_radps = math.remainder(yaw_rad - before_yaw_rad, 2.0 * math.pi) / (sample_t_s - before_t_s)
        return compose((x_m, y_m, yaw_rad), se2_exp(v_mps, omega_radps, t_s - sample_t_s))

    def on_tag0_fix(self, t_s: float, xy, covariance_xy) -> None:
        if not (math.isfinite(t_s) and np.isfinite(xy).all()):
            self._reject("tag0", f"non-finite fix {np.asarray(xy).tolist()!r} at t={t_s}")
            return
        problem = covariance_problem(covariance_xy)
        if problem:
            self._reject("tag0", problem)
            return
        self.pose.add_uwb_fix(t_s, xy, covariance_xy)
        if self.pose.ready:
            self._times["pose"] = t_s

    def on_goal(self, t_s: float, xy) -> None:
        if math.isfinite(t_s) and np.isfinite(xy).all():
            self.goal.add(t_s, xy)
        else:
            self._reject("goal", f"non-finite goal {np.asarray(xy).tolist()!r} at t={t_s}: keeping the last goal")

    def on_tag1_fix(self, t_s: float, xy) -> None:
        if math.isfinite(t_s) and np.isfinite(xy).all():
            self.tag1.add(t_s, xy)
        else:
            self._reject("tag1", f"non-finite fix {np.asarray(xy).tolist()!r} at t={t_s}")

    def on_scan(self, scan: ScanReading) -> str | None:
        """Raw points for the collision monitor, map-frame obstacle points (once a pose estimate exists) and
        their tracked motion. Returns why the scan was rejected (None when used); NaN/inf ranges within
        ``scan_max_invalid_ratio`` are just no returns."""
        problem = scan_problem(scan, self.params.scan_max_invalid_ratio)
        if problem is None and not math.isfinite(scan.t_s):
            problem = f"non-finite stamp {scan.t_s}"
        if problem:
            self._scan_rejected = self._reject("scan", problem)
            return problem
        self._scan_rejected = ""
        self._raw_points_base = raw_scan_points_base(scan.ranges_m, scan.angle_min_rad, scan.angle_increment_rad,
                                                     scan.range_min_m, scan.range_max_m, self._laser_mount)
        self._scan_odom_pose = self._odom_pose_at(scan.t_s)
        self._times["scan"] = scan.t_s
        if not self.pose.ready:
            self._points_xy = self._points_velocity_xy = self._points_accel_xy = np.zeros((0, 2))
            return None
        odom_pose = self._scan_odom_pose
        laser_pose = compose(self.pose.map_pose(odom_pose), self._laser_mount)
        points = scan_to_points(scan.ranges_m, scan.angle_min_rad, scan.angle_increment_rad, scan.range_min_m,
                                scan.range_max_m, laser_pose)
        if self.guidance is not None:
            self.guidance.on_scan(laser_pose, scan.ranges_m, scan.angle_min_rad, scan.angle_increment_rad,
                                  scan.range_min_m, scan.range_max_m)
        tracked = self._track(scan, points, laser_pose, odom_pose)
        if self.tag1.xy is not None:
            tracked = assign_tag_motion(points, tracked, self.tag1.xy, self.tag1.velocity_xy, self.tag1.accel_xy,
                                        self.params.tag_radius_m)
        self._points_xy, self._points_velocity_xy, self._points_accel_xy = (points, tracked.velocity_xy,
                                                                           tracked.accel_xy)
        return None

    def _track(self, scan: ScanReading, points_map: np.ndarray, laser_pose_map, odom_pose) -> TrackedPoints:
        """The tracker on the map-frame points (scanned from ``laser_pose_map``), or (``tracking_frame = odom``) on
        the same points placed with the odometry pose alone, whose velocities are then turned into the map frame.
        Odometry drifts slowly but never jumps, while each UWB fix moves the map frame a little: tracked in it,
        every static cluster moves by the fix's correction (a 5 cm correction between scans reads as 0.3 m/s)."""
        if self.params.tracking_frame == "map":
            return self.tracker.update(scan.t_s, points_map, self._viewpoint(scan, laser_pose_map))
        laser_pose_odom = compose(odom_pose, self._laser_mount)
        points_odom = scan_to_points(scan.ranges_m, scan.angle_min_rad, scan.angle_increment_rad, scan.range_min_m,
                                     scan.range_max_m, laser_pose_odom)
        tracked = self.tracker.update(scan.t_s, points_odom, self._viewpoint(scan, laser_pose_odom))
        c, s = math.cos(self.pose.heading_offset_rad), math.sin(self.pose.heading_offset_rad)
        to_map = np.array([[c, s], [-s, c]])
        return TrackedPoints(tracked.velocity_xy @ to_map, tracked.accel_xy @ to_map, tracked.cluster)

    @staticmethod
    def _viewpoint(scan: ScanReading, laser_pose) -> Viewpoint:
        return Viewpoint((float(laser_pose[0]), float(laser_pose[1])), scan.angle_increment_rad, scan.range_max_m)

    # Checks -----------------------------------------------------------------------------------------------

    def faults(self, t_s: float) -> tuple[Fault, ...]:
        """Missing, stale, future-stamped or rejected inputs, one fault each (empty when all are fresh)."""
        limits = {"scan": self.params.scan_timeout_s, "pose": self.params.pose_timeout_s,
                  "odom": self.params.odom_timeout_s}
        found = []
        for name, limit in limits.items():
            last = self._times[name]
            if last is None:
                found.append(Fault(FaultCode(f"no_{name}"), f"no {name} yet"))
            elif t_s - last > limit:
                found.append(Fault(FaultCode(f"{name}_stale"),
                                   f"{name} stale: {t_s - last:.2f} s old (limit {limit:.2f} s)"))
            elif last - t_s > limit:
                found.append(Fault(FaultCode(f"{name}_from_future"), f"{name} from the future: stamped "
                                   f"{last - t_s:.2f} s after now (clock jumped back?)"))
        if self._scan_rejected:
            found.append(Fault(FaultCode.SCAN_REJECTED, f"scan rejected: {self._scan_rejected}"))
        return tuple(found)

    def _clock_jump(self, t_s: float) -> Fault | None:
        """Clear all history when ``t_s`` is earlier than the previous step; the message says so."""
        last = self._last_step_t_s
        if last is None or t_s >= last:
            self._last_step_t_s = t_s
            return None
        self._reset_history()
        self._last_step_t_s = t_s
        self.clock_jumps += 1
        return Fault(FaultCode.CLOCK_JUMPED_BACK,
                     f"clock jumped back {last - t_s:.2f} s (from {last:.2f} to {t_s:.2f} s): history cleared")

    def monitor_points_base(self) -> np.ndarray:
        """The latest raw scan points in the current base_link, moved by the odometry since the scan."""
        if self._scan_odom_pose is None or self._odom_pose is None:
            return self._raw_points_base
        return points_in_frame(relative_pose(self._scan_odom_pose, self._odom_pose), self._raw_points_base)

    def _goal_blocked(self) -> str | None:
        """``failed: goal inside an obstacle`` while scan points lie within the robot radius of the goal."""
        if len(self._points_xy) == 0:
            return None
        radius_m = self.params.robot_radius_m
        count = int(np.count_nonzero(np.hypot(*(self._points_xy - self.goal.xy).T) < radius_m))
        if count < self.params.zone_min_points:
            return None
        return f"failed: goal inside an obstacle ({count} scan points within {radius_m} m of it)"

    def _rear_clear(self) -> bool:
        z = self._zones
        radius_m = z.stop_radius_m + self.params.backoff_distance_m
        return points_in_sector(self.monitor_points_base(), radius_m, -1.0, z.half_angle_rad) < z.min_points

    def _note_goal(self) -> None:
        """A goal further than the goal tolerance from the previous step's is new: the recovery count restarts."""
        last = self._last_goal_xy
        if last is None or float(np.hypot(*(self.goal.xy - last))) > self.params.goal_tolerance_m:
            self.recovery.new_goal()
        self._last_goal_xy = self.goal.xy.copy()

    # Step -------------------------------------------------------------------------------------------------

    def _monitor(self, v_mps: float, omega_radps: float) -> tuple[float, float, str]:
        if not self.params.collision_monitor_enabled:
            return v_mps, omega_radps, "disabled"
        v_mps, omega_radps, zone = limit_twist(v_mps, omega_radps, self.monitor_points_base(), self._zones,
                                               self._last_twist)
        if self._evasion is not None:
            v_mps, omega_radps, evaded = evasive_twist(
                v_mps, omega_radps, *self._last_twist, *self.obstacle_points_base(), self._evasion,
                self.params.robot.max_decel_mps2, self.params.stopping_reaction_time_s)
            zone = EVADE if evaded else zone
        return v_mps, omega_radps, zone

    def obstacle_points_base(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scan points moving faster than ``evasion_moving_speed_mps`` and their velocities, predicted to
        now, and the other (static) points, all in the current base_link; no moving point before a pose estimate
        (and then no static one either)."""
        speed = np.hypot(*self._points_velocity_xy.T) if len(self._points_velocity_xy) else np.zeros(0)
        moving = speed > self.params.evasion_moving_speed_mps
        if not self.pose.ready or not moving.any() or self._times["scan"] is None:
            return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2))
        estimate = self.pose.estimate()
        pose = (*estimate.xy, estimate.yaw_rad)
        age_s = max(0.0, self._last_step_t_s - self._times["scan"]) if self._last_step_t_s is not None else 0.0
        velocity = self._points_velocity_xy[moving]
        points = points_in_frame(pose, self._points_xy[moving] + velocity * age_s)
        c, s = math.cos(estimate.yaw_rad), math.sin(estimate.yaw_rad)
        return points, velocity @ np.array([[c, -s], [s, c]]), points_in_frame(pose, self._points_xy[~moving])

    def _hold(self, faults: tuple[Fault, ...], robot_xy, status: str,
              failure: GoalFailure | None = None) -> PipelineResult:
        """Zero twist at once (no ramp); the planner restarts when driving resumes."""
        if not self._held:
            self.planner.reset()
            self._held = True
        self.recovery.pause()
        zone = self._monitor(0.0, 0.0)[2]
        return PipelineResult(0.0, 0.0, None, faults, robot_xy, status, zone, self.recovery.recoveries,
                              failure=failure)

    def _failed(self, robot_xy) -> PipelineResult:
        """The hold of a goal the progress checker failed: unreachable, or no progress."""
        p = self.params
        if self.recovery.unreachable:
            return self._hold((), robot_xy, f"failed: goal unreachable (no approach of {p.required_approach_m} m "
                              f"in {p.approach_time_allowance_s} s)", GoalFailure.GOAL_UNREACHABLE)
        return self._hold((), robot_xy, f"failed: no progress of {p.required_movement_radius_m} m in "
                          f"{p.movement_time_allowance_s} s after {self.recovery.recoveries} recoveries",
                          GoalFailure.NO_PROGRESS)

    def step(self, t_s: float) -> PipelineResult:
        """The twist for time ``t_s``: zero while any input is stale, no goal is known or the goal failed;
        otherwise the planner's (or a recovery's) twist limited by the collision monitor."""
        result = self._step(t_s)
        self._last_twist = (result.cmd_v_mps, result.cmd_omega_radps)
        return result

    def _step(self, t_s: float) -> PipelineResult:
        jump = self._clock_jump(t_s)
        faults = ((jump,) if jump else ()) + self.faults(t_s)
        estimate = self.pose.estimate() if self.pose.ready else None
        robot_xy = None if estimate is None else estimate.xy
        if faults:
            return self._hold(faults, robot_xy, "hold")
        if self.goal.xy is None:
            return self._hold((), robot_xy, "waiting_for_goal")
        self._note_goal()
        blocked = self._goal_blocked()
        if blocked:
            return self._hold((), robot_xy, blocked, GoalFailure.GOAL_BLOCKED)
        checking = self.params.progress_checker_enabled
        if checking and self.recovery.failed:
            return self._failed(robot_xy)
        backoff_mps = self.recovery.backoff_command_mps(t_s, robot_xy) if checking else None
        if backoff_mps is not None:
            v_mps, omega_radps, zone = self._monitor(backoff_mps, 0.0)
            if zone == STOP:
                self.recovery.end_backoff()
            return PipelineResult(v_mps, omega_radps, None, (), robot_xy, "stuck", zone, self.recovery.recoveries)
        self._held = False
        output, guidance = self._plan(t_s, estimate)
        if checking:
            if output.mode == "reached":
                self.recovery.pause()
            else:
                # The recovery only backs off: resetting the planner here would drop the virtual target that
                # is leading the robot out of a trap (measured: arena success 82 % -> 55 % with a reset).
                self.recovery.update(t_s, robot_xy, self.goal.xy, self._rear_clear)
            if self.recovery.failed:
                return self._failed(robot_xy)
        v_mps, omega_radps, zone = self._monitor(output.cmd_v_mps, output.cmd_omega_radps)
        status = "stuck" if checking and self.recovery.stuck else "ok"
        return PipelineResult(v_mps, omega_radps, output, (), robot_xy, status, zone, self.recovery.recoveries,
                              guidance)

    def _plan(self, t_s: float, estimate: PoseEstimate) -> tuple[PlannerOutput, GuidanceResult | None]:
        """The planner's step from the pose ``estimate`` toward the goal, or toward the global path's carrot while
        guidance is active (then without the moving-goal terms of Eq 22, which belong to the real goal)."""
        age_s = max(0.0, t_s - self._times["scan"])
        target_xy, target_velocity_xy, target_accel_xy = self.goal.xy, self.goal.velocity_xy, self.goal.accel_xy
        guidance = None if self.guidance is None else self.guidance.step(t_s, estimate.xy, self.goal.xy)
        if guidance is not None and guidance.active:
            target_xy, target_velocity_xy, target_accel_xy = guidance.target_xy, np.zeros(2), np.zeros(2)
        output = self.planner.step(PlannerInput(
            t_s, estimate.xy, estimate.yaw_rad, estimate.velocity_xy, estimate.accel_xy,
            target_xy, target_velocity_xy, target_accel_xy,
            self._points_xy + self._points_velocity_xy * age_s, self._points_velocity_xy, self._points_accel_xy,
            mission_goal_xy=self.goal.xy))
        return output, guidance
