"""iapf_planner in-process with guidance.enabled: scans of a wall between robot and goal build /iapf/grid,
/iapf/global_path goes round the wall and /iapf/status reports guidance = path (GUIDANCE.md); with
guidance.use_map a /map message alone (no wall in the scans) does the same, and a malformed /map is reported
and changes nothing."""
import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from iapf_common.lifecycle import start
from iapf_planner.planner_node import PlannerNode
from sim_world.geometry import Geometry, Wall
from sim_world.sim_world_node import stamp

pytestmark = pytest.mark.ros

GOAL_XY = (6.0, 0.0)
WALL_X_M, WALL_HALF_LENGTH_M = 2.5, 2.0
WALL = Geometry.from_shapes([Wall([[WALL_X_M, -WALL_HALF_LENGTH_M], [WALL_X_M, WALL_HALF_LENGTH_M]])])
BEAM_ANGLES_RAD = np.radians(np.arange(360.0))
RANGE_MAX_M = 5.0
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class WallInFront:
    """A still robot at the origin facing +x (odometry, UWB fix), the goal behind a wall across x = 2.5 and the
    lidar's view of that wall; records the planner's grid, global path, status and attraction target."""

    def __init__(self, ros_context, executor, use_map: bool = False):
        overrides = [Parameter("use_sim_time", value=True), Parameter("guidance.enabled", value=True),
                     Parameter("guidance.use_map", value=use_map)]
        self.planner = start(PlannerNode(context=ros_context, parameter_overrides=overrides))
        self.probe = Node("guidance_probe", context=ros_context)
        self.executor = executor
        for node in (self.planner, self.probe):
            executor.add_node(node)
        publishers = {"/clock": Clock, "/odom": Odometry, "/uwb/tag0/pose": PoseWithCovarianceStamped,
                      "/goal_pose": PoseStamped}
        self.publishers = {topic: self.probe.create_publisher(kind, topic, 10) for topic, kind in publishers.items()}
        self.scan_publisher = self.probe.create_publisher(LaserScan, "/scan", qos_profile_sensor_data)
        self.grids, self.paths, self.statuses, self.targets = [], [], [], []
        self.probe.create_subscription(OccupancyGrid, "/iapf/grid", self.grids.append, LATCHED)
        self.probe.create_subscription(Path, "/iapf/global_path", self.paths.append, LATCHED)
        self.probe.create_subscription(DiagnosticArray, "/iapf/status", self.statuses.append, 10)
        self.probe.create_subscription(PointStamped, "/iapf/virtual_goal", self.targets.append, 10)
        self.map_publisher = self.probe.create_publisher(OccupancyGrid, "/map", LATCHED)
        # With the map, a short-range lidar that does not reach the wall (a longer one would see through the
        # wall's place and rightly clear it from the grid).
        self.range_max_m = WALL_X_M - 0.5 if use_map else RANGE_MAX_M
        self.ranges = WALL.raycast(np.zeros(2), BEAM_ANGLES_RAD, self.range_max_m)
        self.t_s = 0.0

    def tick(self, dt_s: float = 0.1) -> None:
        self.t_s += dt_s
        now = stamp(self.t_s)
        self.publishers["/clock"].publish(Clock(clock=now))
        odometry = Odometry()
        odometry.header.stamp, odometry.header.frame_id = now, "odom"
        odometry.pose.pose.orientation.w = 1.0
        self.publishers["/odom"].publish(odometry)
        fix = PoseWithCovarianceStamped()
        fix.header.stamp, fix.header.frame_id = now, "map"
        fix.pose.covariance[0] = fix.pose.covariance[7] = 0.01
        self.publishers["/uwb/tag0/pose"].publish(fix)
        goal = PoseStamped()
        goal.header.stamp, goal.header.frame_id = now, "map"
        goal.pose.position.x, goal.pose.position.y = GOAL_XY
        self.publishers["/goal_pose"].publish(goal)
        scan = LaserScan(angle_min=0.0, angle_max=float(BEAM_ANGLES_RAD[-1]), angle_increment=math.radians(1.0),
                         range_min=0.15, range_max=self.range_max_m, ranges=[float(r) for r in self.ranges])
        scan.header.stamp, scan.header.frame_id = now, "laser"
        self.scan_publisher.publish(scan)
        deadline = time.monotonic() + 0.05
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def status(self, key: str) -> str:
        return {kv.key: kv.value for kv in self.statuses[-1].status[0].values}[key]


@pytest.fixture
def world(ros_context, executor):
    world = WallInFront(ros_context, executor)
    for _ in range(25):  # 2.5 s of sim time: first plan, a periodic replan, two grid publications
        world.tick()
    return world


def grid_cells(message: OccupancyGrid) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres (N, 2) in map and their values (N,) of an OccupancyGrid."""
    info = message.info
    values = np.asarray(message.data, dtype=int).reshape(info.height, info.width)
    iy, ix = np.mgrid[0:info.height, 0:info.width]
    centres = np.column_stack([info.origin.position.x + (ix.ravel() + 0.5) * info.resolution,
                               info.origin.position.y + (iy.ravel() + 0.5) * info.resolution])
    return centres, values.ravel()


def test_grid_marks_the_wall_occupied_and_the_space_before_it_free(world):
    assert world.grids, "no /iapf/grid received"
    grid = world.grids[-1]
    assert grid.header.frame_id == "map" and grid.info.resolution == pytest.approx(0.1)
    centres, values = grid_cells(grid)
    occupied = centres[values > 50]
    assert len(occupied) >= 30  # the 4 m wall spans 40 cells of 0.1 m
    assert np.all(np.abs(occupied[:, 0] - WALL_X_M) <= 0.15)
    assert np.all(np.abs(occupied[:, 1]) <= WALL_HALF_LENGTH_M + 0.15)
    between = (centres[:, 0] > 0.5) & (centres[:, 0] < WALL_X_M - 0.3) & (np.abs(centres[:, 1]) < 1.0)
    assert np.all((values[between] >= 0) & (values[between] < 50))  # seen free
    behind = (centres[:, 0] > WALL_X_M + 0.5) & (centres[:, 0] < 4.0) & (np.abs(centres[:, 1]) < 1.0)
    assert np.all(values[behind] == -1)  # hidden by the wall: unknown


def test_global_path_goes_round_the_wall_to_the_goal(world):
    assert world.paths, "no /iapf/global_path received"
    path = world.paths[-1]
    points = np.array([[p.pose.position.x, p.pose.position.y] for p in path.poses])
    assert path.header.frame_id == "map" and len(points) >= 3
    assert np.hypot(*points[0]) < 0.2 and np.hypot(*(points[-1] - GOAL_XY)) < 0.2
    a, b = points[:-1], points[1:]
    crossing_x = (a[:, 0] - WALL_X_M) * (b[:, 0] - WALL_X_M) <= 0.0
    fraction = (WALL_X_M - a[:, 0]) / np.where(b[:, 0] != a[:, 0], b[:, 0] - a[:, 0], np.inf)
    y_at_wall = a[:, 1] + fraction * (b[:, 1] - a[:, 1])
    assert np.all(np.abs(y_at_wall[crossing_x]) > WALL_HALF_LENGTH_M + 0.5)  # passes beyond an end, robot radius off
    length_m = float(np.sum(np.hypot(*np.diff(points, axis=0).T)))
    # Shortest: past a wall end at the robot radius (0.5 m); the clearance cost keeps the path about radius + S
    # (1.5 m) off the end instead (measured 9.5 m: greedy shortcuts keep grid corners).
    tight_m = 2.0 * math.hypot(WALL_X_M, WALL_HALF_LENGTH_M + 0.5)
    clear_m = 2.0 * math.hypot(WALL_X_M, WALL_HALF_LENGTH_M + 1.5)
    assert tight_m <= length_m <= 1.15 * clear_m


def test_status_says_path_and_the_attraction_target_is_a_carrot_not_the_goal(world):
    assert world.status("guidance") == "path"
    carrot = np.array([world.targets[-1].point.x, world.targets[-1].point.y])
    assert np.hypot(*(carrot - GOAL_XY)) > 2.0
    assert abs(carrot[1]) > 0.5  # pulled aside, toward an end of the wall


def wall_map_message(frame_id: str = "map", resolution_m: float = 0.1) -> OccupancyGrid:
    """The site map of :data:`WALL` over [-2, 10] x [-6, 6] m (100 where a cell touches the wall, else 0)."""
    message = OccupancyGrid()
    message.header.frame_id = frame_id
    message.info.resolution, message.info.width, message.info.height = resolution_m, 120, 120
    message.info.origin.position.x, message.info.origin.position.y = -2.0, -6.0
    message.info.origin.orientation.w = 1.0
    iy, ix = np.mgrid[0:120, 0:120]
    centres = np.column_stack([-2.0 + (ix.ravel() + 0.5) * resolution_m, -6.0 + (iy.ravel() + 0.5) * resolution_m])
    message.data = np.where(WALL.distance(centres) <= 0.071, 100, 0).astype(int).tolist()
    return message


def test_the_site_map_alone_makes_the_path_go_round_a_wall_the_scans_do_not_show(ros_context, executor):
    world = WallInFront(ros_context, executor, use_map=True)
    world.map_publisher.publish(wall_map_message())
    for _ in range(25):
        world.tick()
    assert world.status("guidance") == "path"
    points = np.array([[p.pose.position.x, p.pose.position.y] for p in world.paths[-1].poses])
    assert np.hypot(*(points[-1] - GOAL_XY)) < 0.2
    assert np.max(np.abs(points[:, 1])) > WALL_HALF_LENGTH_M + 0.5


def test_a_site_map_in_another_frame_is_rejected_and_the_goal_stays_the_target(ros_context, executor):
    world = WallInFront(ros_context, executor, use_map=True)
    world.map_publisher.publish(wall_map_message(frame_id="odom"))
    for _ in range(25):
        world.tick()
    assert world.status("guidance") == "direct"
    assert world.planner._site_map is None
    target = np.array([world.targets[-1].point.x, world.targets[-1].point.y])
    assert np.hypot(*(target - GOAL_XY)) < 1e-6
