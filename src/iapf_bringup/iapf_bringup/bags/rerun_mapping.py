"""One mapping from the stack's messages to Rerun entities, shared by the live bridge and ``bag_to_rrd``.

Messages are read by attribute only, so rclpy messages (live) and ``mcap_ros2`` decoded messages (offline)
map the same way. Timeline ``sim_time`` (a duration since sim start) = the time the message was logged.

Entities (Spatial2DView ``world``: Rerun draws 2D views with +y downwards, so the map appears mirrored):
``world/obstacles/{walls,circles}`` (static, /sim/world_markers), ``world/moving_obstacles`` (/sim/obstacles),
``world/robot`` and ``world/robot/heading`` (/sim/ground_truth, else /odom), ``world/path``, ``world/scan``
(/scan in the map frame), ``world/goal`` (/goal_pose), ``world/virtual_target`` (/iapf/virtual_goal),
``world/forces/{attractive,repulsive,total}`` (Arrows2D from /iapf/markers ns "forces" ids 0, 1, 2),
``world/potential`` (heat map of the planner's own potential, :func:`iapf_planner.potential.potential_map.potential_map`
with the planner's run parameters, over the latest scan points), ``world/global_path`` (LineStrips2D of the
guidance's /iapf/global_path, nav_msgs/Path) and ``world/grid`` (the guidance's /iapf/grid,
nav_msgs/OccupancyGrid, as an image placed by a Transform3D like the heat map and drawn under it: unknown
cells transparent, free light, occupied dark); time series ``plots/v``, ``plots/omega``
(/cmd_vel), ``plots/wheel_speeds/<joint>`` (velocity of the wheel joints), ``plots/cylinders/<joint>``
(cylinder length: the prismatic joint's position, its extension, plus the cylinder's minimum length from
``config/robot_geometry.yaml``) from /joint_commands, ``plots/mode`` (/iapf/status key "mode",
coded by :data:`MODE_CODES`) and ``plots/guidance`` (key "guidance", coded by :data:`GUIDANCE_CODES`).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Mapping, Optional

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from hybrid_leg_kinematics.configuration import load_robot_geometry
from hybrid_leg_kinematics.joint_names import AUX_CYLINDERS, MAIN_CYLINDERS, WHEELS
from iapf_common.frames import compose, yaw_from_quaternion
from iapf_common.parameters import ParameterSpec, load_ros_params_file, validate
from iapf_common.paths import config_file
from iapf_planner.params import PLANNER_PARAMETERS, PLANNER_RULES, PlannerParams
from iapf_planner.potential.potential_map import potential_map
from iapf_planner.perception.scan import scan_to_points

TIMELINE = "sim_time"
MODE_CODES = {"goal": 0, "virtual_single": 1, "virtual_trap": 2, "reached": 3}
GUIDANCE_CODES = {"off": -1, "direct": 0, "path": 1, "unsolvable": 2, "outside_grid": 3}
GLOBAL_PATH_COLOR = (0, 170, 170)
GRID_DRAW_ORDER = -20.0
HEATMAP_DRAW_ORDER = -10.0
FORCE_ENTITIES = {0: "world/forces/attractive", 1: "world/forces/repulsive", 2: "world/forces/total"}
FORCE_COLORS = {0: (60, 180, 75), 1: (230, 25, 75), 2: (0, 130, 200)}

TOPIC_TYPES = {
    "/sim/world_markers": "visualization_msgs/msg/MarkerArray",
    "/sim/obstacles": "visualization_msgs/msg/MarkerArray",
    "/sim/ground_truth": "nav_msgs/msg/Odometry",
    "/odom": "nav_msgs/msg/Odometry",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
    "/iapf/virtual_goal": "geometry_msgs/msg/PointStamped",
    "/iapf/markers": "visualization_msgs/msg/MarkerArray",
    "/iapf/status": "diagnostic_msgs/msg/DiagnosticArray",
    "/iapf/global_path": "nav_msgs/msg/Path",
    "/iapf/grid": "nav_msgs/msg/OccupancyGrid",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/joint_commands": "sensor_msgs/msg/JointState",
}
"""The topics the mapping understands and their types (what the bridge subscribes to)."""

MAPPING_PARAMETERS = [
    ParameterSpec("path_period_s", 0.5, "Sim-time period at which the travelled path is re-logged.",
                  min_value=0.0, max_value=60.0),
    ParameterSpec("heatmap_period_s", 2.0, "Sim-time period of the potential heat map; 0: never.",
                  min_value=0.0, max_value=600.0),
    ParameterSpec("heatmap_resolution_m", 0.25, "Cell size of the heat map.", min_value=0.01, max_value=5.0),
    ParameterSpec("heatmap_half_extent_m", 6.0, "Half width of the square heat map around the robot.",
                  min_value=0.5, max_value=100.0),
]
"""Mapping-only parameters; the robot radius, laser mount and potential come from the planner's parameters."""


def planner_parameters(params_file: Optional[Path] = None) -> PlannerParams:
    """The planner's run values (``config/iapf_planner.yaml`` or ``params_file``): what the trace draws with."""
    values = load_ros_params_file(params_file or config_file("iapf_planner.yaml", "iapf_planner"), "iapf_planner")
    return PlannerParams.from_values(validate(PLANNER_PARAMETERS, values, PLANNER_RULES))

_ARROW, _CUBE, _SPHERE, _CYLINDER, _LINE_STRIP, _LINE_LIST = 0, 1, 2, 3, 4, 5
_DELETE, _DELETE_ALL = 2, 3


def yaw_of(quaternion: Any) -> float:
    """Yaw (rad) of a geometry_msgs quaternion."""
    return yaw_from_quaternion(quaternion.x, quaternion.y, quaternion.z, quaternion.w)


def heat_image(potential: np.ndarray) -> np.ndarray:
    """RGB uint8 image of log(1 + potential) with the viridis colour map, rows = increasing y."""
    from matplotlib import colormaps

    values = np.log1p(np.maximum(potential, 0.0))
    span = float(values.max() - values.min())
    normalized = (values - values.min()) / span if span > 0 else np.zeros_like(values)
    return (colormaps["viridis"](normalized)[..., :3] * 255).astype(np.uint8)


def grid_image(data: np.ndarray, width: int, height: int) -> np.ndarray:
    """RGBA uint8 image (rows = increasing y) of ``nav_msgs/OccupancyGrid`` data (row-major from the origin
    cell, 0..100 percent, -1 unknown): unknown transparent, occupancy as grey from light (free) to black."""
    cells = np.asarray(data, dtype=np.int16).reshape(height, width)
    known = cells >= 0
    grey = (255.0 - 2.55 * np.clip(cells, 0, 100)).astype(np.uint8)
    alpha = np.where(known, 160, 0).astype(np.uint8)
    return np.stack([grey, grey, grey, alpha], axis=-1)


def _xy(point: Any) -> list[float]:
    return [float(point.x), float(point.y)]


def marker_geometry(markers: Any) -> tuple[list[np.ndarray], list[list[float]], list[float]]:
    """(line strips, circle centres, circle radii) of a MarkerArray's walls, boxes, spheres and cylinders."""
    strips, centers, radii = [], [], []
    for marker in markers:
        if marker.action in (_DELETE, _DELETE_ALL):
            continue
        pose = marker.pose
        if marker.type == _LINE_STRIP and len(marker.points) >= 2:
            strips.append(np.array([_xy(p) for p in marker.points]))
        elif marker.type == _LINE_LIST:
            points = [_xy(p) for p in marker.points]
            strips.extend(np.array(points[i:i + 2]) for i in range(0, len(points) - 1, 2))
        elif marker.type == _CUBE:
            yaw = yaw_of(pose.orientation)
            half = np.array([marker.scale.x, marker.scale.y]) / 2.0
            corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * half
            rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
            strips.append(corners @ rotation.T + np.array(_xy(pose.position)))
        elif marker.type in (_SPHERE, _CYLINDER):
            centers.append(_xy(pose.position))
            radii.append(float(marker.scale.x) / 2.0)
    return strips, centers, radii


def arrow_of(marker: Any) -> tuple[list[float], list[float]]:
    """(origin, vector) of an ARROW marker given by two points or by pose and length scale.x."""
    if len(marker.points) >= 2:
        start, end = _xy(marker.points[0]), _xy(marker.points[1])
        return start, [end[0] - start[0], end[1] - start[1]]
    yaw = yaw_of(marker.pose.orientation)
    length = float(marker.scale.x)
    return _xy(marker.pose.position), [length * math.cos(yaw), length * math.sin(yaw)]


def blueprint() -> rrb.Blueprint:
    """World view on the left (obstacles, robot, scan, forces, heat map, guidance grid and global path), the
    time series stacked on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(name="World (map frame, +y drawn down)", origin="world"),
            rrb.Vertical(
                rrb.TimeSeriesView(name="v [m/s], omega [rad/s]", origin="plots",
                                   contents=["plots/v", "plots/omega"]),
                rrb.TimeSeriesView(name="Wheel speeds [rad/s]", origin="plots/wheel_speeds"),
                rrb.TimeSeriesView(name="Cylinder lengths [m]", origin="plots/cylinders"),
                rrb.TimeSeriesView(name="Planner mode " + str(MODE_CODES), origin="plots/mode"),
                rrb.TimeSeriesView(name="Guidance " + str(GUIDANCE_CODES), origin="plots/guidance"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def cylinder_min_lengths_m() -> dict[str, float]:
    """Each cylinder joint's minimum length (m): its JointState position is the extension beyond it."""
    geometry = load_robot_geometry()
    lengths = {}
    for leg_name, leg in geometry.legs.items():
        lengths.update({name: leg.main_min_length_m for name in MAIN_CYLINDERS[leg_name]})
        lengths.update({name: leg.aux_min_length_m for name in AUX_CYLINDERS[leg_name]})
    return lengths


class RerunMapper:
    """Logs messages to ``recording``: ``handle(topic, msg, time_ns)`` for every topic in :data:`TOPIC_TYPES`."""

    def __init__(self, recording: rr.RecordingStream, params: Mapping[str, Any], planner: PlannerParams) -> None:
        self.rec = recording
        self.p = dict(params)
        self.planner = planner
        self.ground_truth_pose: Optional[tuple[float, float, float]] = None
        self.odom_pose: Optional[tuple[float, float, float]] = None
        self.goal_xy: Optional[np.ndarray] = None
        self.scan_xy = np.zeros((0, 2))
        self.path_xy: list[list[float]] = []
        self._last_path_ns: Optional[int] = None
        self._last_heatmap_ns: Optional[int] = None
        self._mode: Optional[str] = None
        self._cylinder_min_lengths_m = cylinder_min_lengths_m()
        self._handlers: dict[str, Callable[[Any, int], None]] = {
            "/sim/world_markers": self._world_markers, "/sim/obstacles": self._moving_obstacles,
            "/sim/ground_truth": self._ground_truth, "/odom": self._odom, "/scan": self._scan,
            "/goal_pose": self._goal, "/iapf/virtual_goal": self._virtual_goal, "/iapf/markers": self._forces,
            "/iapf/status": self._status, "/cmd_vel": self._cmd_vel, "/joint_commands": self._joints,
            "/iapf/global_path": self._global_path, "/iapf/grid": self._grid,
        }

    def handle(self, topic: str, msg: Any, time_ns: int) -> bool:
        """Log one message at sim time ``time_ns``; False when the topic is not mapped."""
        handler = self._handlers.get(topic)
        if handler is None:
            return False
        self.rec.set_time(TIMELINE, duration=int(time_ns) * 1e-9)
        handler(msg, int(time_ns))
        return True

    @property
    def robot_pose(self) -> Optional[tuple[float, float, float]]:
        return self.ground_truth_pose if self.ground_truth_pose is not None else self.odom_pose

    def _world_markers(self, msg: Any, _: int) -> None:
        strips, centers, radii = marker_geometry(msg.markers)
        if strips:
            self.rec.log("world/obstacles/walls", rr.LineStrips2D(strips, colors=[(120, 120, 120)]), static=True)
        if centers:
            self.rec.log("world/obstacles/circles", rr.Points2D(centers, radii=radii, colors=[(120, 120, 120)]),
                         static=True)

    def _moving_obstacles(self, msg: Any, _: int) -> None:
        _, centers, radii = marker_geometry(msg.markers)
        self.rec.log("world/moving_obstacles", rr.Points2D(np.reshape(centers, (-1, 2)), radii=radii,
                                                           colors=[(245, 130, 48)]))

    def _pose_of(self, odometry: Any) -> tuple[float, float, float]:
        pose = odometry.pose.pose
        return float(pose.position.x), float(pose.position.y), yaw_of(pose.orientation)

    def _ground_truth(self, msg: Any, time_ns: int) -> None:
        self.ground_truth_pose = self._pose_of(msg)
        self._log_robot(time_ns)

    def _odom(self, msg: Any, time_ns: int) -> None:
        self.odom_pose = self._pose_of(msg)
        if self.ground_truth_pose is None:
            self._log_robot(time_ns)

    def _log_robot(self, time_ns: int) -> None:
        x, y, yaw = self.robot_pose
        radius = self.planner.robot_radius_m
        self.rec.log("world/robot", rr.Points2D([[x, y]], radii=[radius], colors=[(0, 0, 0)]))
        self.rec.log("world/robot/heading", rr.Arrows2D(origins=[[x, y]],
                                                        vectors=[[radius * math.cos(yaw), radius * math.sin(yaw)]]))
        self.path_xy.append([x, y])
        if self._due(self._last_path_ns, self.p["path_period_s"], time_ns):
            self._last_path_ns = time_ns
            self.rec.log("world/path", rr.LineStrips2D([np.array(self.path_xy)], colors=[(70, 70, 200)]))

    def _scan(self, msg: Any, time_ns: int) -> None:
        pose = self.robot_pose
        if pose is None:
            return
        offset = (self.planner.laser_x_m, self.planner.laser_y_m, self.planner.laser_yaw_rad)
        try:
            self.scan_xy = scan_to_points(np.asarray(msg.ranges, dtype=float), msg.angle_min, msg.angle_increment,
                                          msg.range_min, msg.range_max, compose(pose, offset))
        except ValueError:
            return
        self.rec.log("world/scan", rr.Points2D(self.scan_xy, radii=[0.03], colors=[(230, 25, 75)]))
        if self.p["heatmap_period_s"] > 0 and self._due(self._last_heatmap_ns, self.p["heatmap_period_s"], time_ns):
            self._last_heatmap_ns = time_ns
            self._log_heatmap()

    def _log_heatmap(self) -> None:
        x, y, _ = self.robot_pose
        half, res = self.p["heatmap_half_extent_m"], self.p["heatmap_resolution_m"]
        cells = int(round(2 * half / res)) + 1
        xs, ys = x - half + res * np.arange(cells), y - half + res * np.arange(cells)
        grid = np.stack(np.meshgrid(xs, ys), axis=-1)
        if self.goal_xy is None:
            return
        potential = potential_map(grid, self.goal_xy, self.scan_xy, self.planner)
        self.rec.log("world/potential", rr.Transform3D(translation=[xs[0] - res / 2, ys[0] - res / 2, 0.0],
                                                       scale=[res, res, 1.0]))
        self.rec.log("world/potential", rr.Image(heat_image(potential), opacity=0.5, draw_order=HEATMAP_DRAW_ORDER))

    def _global_path(self, msg: Any, _: int) -> None:
        points = np.array([_xy(stamped.pose.position) for stamped in msg.poses], dtype=float).reshape(-1, 2)
        strips = [points] if len(points) >= 2 else []
        self.rec.log("world/global_path", rr.LineStrips2D(strips, colors=[GLOBAL_PATH_COLOR], radii=[0.04]))

    def _grid(self, msg: Any, _: int) -> None:
        info = msg.info
        width, height, resolution = int(info.width), int(info.height), float(info.resolution)
        if width * height == 0 or len(msg.data) != width * height or not resolution > 0.0:
            return
        origin = info.origin
        self.rec.log("world/grid", rr.Transform3D(
            translation=[float(origin.position.x), float(origin.position.y), 0.0],
            rotation=rr.RotationAxisAngle(axis=[0.0, 0.0, 1.0], radians=yaw_of(origin.orientation)),
            scale=[resolution, resolution, 1.0]))
        self.rec.log("world/grid", rr.Image(grid_image(msg.data, width, height), draw_order=GRID_DRAW_ORDER))

    def _goal(self, msg: Any, _: int) -> None:
        self.goal_xy = np.array(_xy(msg.pose.position))
        self.rec.log("world/goal", rr.Points2D([self.goal_xy], radii=[0.15], colors=[(60, 180, 75)]))

    def _virtual_goal(self, msg: Any, _: int) -> None:
        self.rec.log("world/virtual_target", rr.Points2D([_xy(msg.point)], radii=[0.12], colors=[(145, 30, 180)]))

    def _forces(self, msg: Any, _: int) -> None:
        for marker in msg.markers:
            entity = FORCE_ENTITIES.get(marker.id)
            if marker.ns != "forces" or marker.type != _ARROW or entity is None or marker.action != 0:
                continue
            origin, vector = arrow_of(marker)
            self.rec.log(entity, rr.Arrows2D(origins=[origin], vectors=[vector], colors=[FORCE_COLORS[marker.id]]))

    def _status(self, msg: Any, _: int) -> None:
        for status in msg.status:
            values = {pair.key: pair.value for pair in status.values}
            if "mode" in values:
                self.rec.log("plots/mode", rr.Scalars(MODE_CODES.get(values["mode"], -1)))
                if values["mode"] != self._mode:
                    self._mode = values["mode"]
                    self.rec.log("plots/mode_changes", rr.TextLog(f"mode: {values['mode']}"))
            if "guidance" in values:
                self.rec.log("plots/guidance", rr.Scalars(GUIDANCE_CODES.get(values["guidance"], -2)))
            if "mode" in values or "guidance" in values:
                return

    def _cmd_vel(self, msg: Any, _: int) -> None:
        self.rec.log("plots/v", rr.Scalars(float(msg.linear.x)))
        self.rec.log("plots/omega", rr.Scalars(float(msg.angular.z)))

    def _joints(self, msg: Any, _: int) -> None:
        for i, name in enumerate(msg.name):
            if name in WHEELS and i < len(msg.velocity):
                self.rec.log(f"plots/wheel_speeds/{name}", rr.Scalars(float(msg.velocity[i])))
            elif name in self._cylinder_min_lengths_m and i < len(msg.position):
                length_m = self._cylinder_min_lengths_m[name] + float(msg.position[i])
                self.rec.log(f"plots/cylinders/{name}", rr.Scalars(length_m))

    @staticmethod
    def _due(last_ns: Optional[int], period_s: float, time_ns: int) -> bool:
        return last_ns is None or time_ns - last_ns >= period_s * 1e9 or time_ns < last_ns
