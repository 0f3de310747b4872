"""The closed loop of the node graph without ROS: world -> lidar/UWB/odometry -> NavigationPipeline -> robot.

Reproduces the paper's simulations (Section 5) and arena runs (Section 6) headless, wired as the node graph
of ``docs/architecture.md`` so that numbers transfer to the ROS stack:

* ``sim_world`` steps the unicycle at the scenario's ``dt_s`` (0.1 s) and publishes wheel odometry
  (:class:`sim_world.odometry.WheelOdometry`, seeded drift) and the scenario goal every step;
* ``lidar_sim`` scans at ``rate_hz`` (Delta-1A, 6 Hz) on its own clock: a tick between two sim steps uses
  the latest ground truth extrapolated to the tick with its twist, as the node does;
* ``uwb_sim`` ranges Tag0 (robot) and Tag1 (pedestrian) at ``rate_hz`` (10 Hz) and multilaterates;
* the planner is :class:`iapf_planner.pipeline.NavigationPipeline`, the class ``planner_node`` runs, stepped
  at every sim step (``control_period_s`` = ``dt_s`` = 0.1 s). Its local planner is APF, IAPF, IAPF with the
  global guidance of Section 7 (``iapf_guided``: ``guidance.enabled``, see ``src/iapf_planner/GUIDANCE.md``)
  or the dynamic window approach (:func:`make_pipeline`, :data:`LOCAL_PLANNERS`); all get the same fused
  pose and scan points from the pipeline.

Parameters come from the ROS parameter files (``config/lidar_sim.yaml``, ``config/uwb_sim.yaml``,
``config/iapf_planner.yaml``, ``config/sim_world.yaml``) validated with each package's specs and rules,
the scenario's ``planner_overrides`` applied over the planner file. The observation handed to the
controller holds only sensor messages (odometry, UWB fixes, scans, the goal message): never ground truth.
"""
from __future__ import annotations

import copy
import functools
import math
import time
from pathlib import Path
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

import numpy as np

from iapf_common.parameters import build, load_ros_params_file, validate
from iapf_common.paths import config_file
from iapf_planner.baselines.dwa import DwaLimits, DwaParams, DwaPlanner
from iapf_planner.guidance.occupancy_grid import GridGeometry, SiteMap
from iapf_common.robot import load_robot_values
from iapf_planner.params import PlannerParams, planner_values
from iapf_planner.pipeline import NavigationPipeline, ScanReading
from sim_world.odometry import OdometryNoise, WheelOdometry
from sim_world.params import ODOMETRY_PREFIX, SIM_WORLD_PARAMETERS, SIM_WORLD_RULES
from sim_world.robot import RobotState
from sim_world.runner import EpisodeResult, run_episode
from sim_world.scenario import Scenario, with_robot
from sim_world.site_map import site_map
from sim_world.world import World
from uwb_lidar_sim.lidar_model import LidarConfig, LidarModel
from uwb_lidar_sim.params import LIDAR_PARAMETERS, LIDAR_RULES, UWB_PARAMETERS, UWB_RULES, anchors_xy
from uwb_lidar_sim.multilateration import solve_position
from uwb_lidar_sim.uwb_ranging import RangeMeasurement, UwbConfig, UwbRangingModel, measure_tags
from uwb_lidar_sim.world_inputs import extrapolate_pose, pedestrian_index

_TICK_SLACK_S = 1e-9
LOCAL_PLANNERS = ("apf", "iapf", "iapf_guided", "iapf_guided_map", "dwa")
"""Local planners a headless run can drive: the pipeline's APF / IAPF planner, IAPF with the global guidance
on a grid of the scans alone or seeded with the site map (the planner values of :data:`PLANNER_VALUES`) or
DWA."""
PLANNER_VALUES = {"apf": {"algorithm": "apf"}, "iapf": {"algorithm": "iapf"},
                  "iapf_guided": {"algorithm": "iapf", "guidance.enabled": True},
                  "iapf_guided_map": {"algorithm": "iapf", "guidance.enabled": True, "guidance.use_map": True}}
"""Planner parameter values each pipeline-planner choice sets over the config file and the scenario."""
PLANNER_LABELS = {"apf": "APF", "iapf": "IAPF", "iapf_guided": "IAPF+guidance", "iapf_guided_map": "IAPF+guidance+map",
                  "dwa": "DWA"}
GUIDED_PLANNERS = ("iapf_guided", "iapf_guided_map")
OBSERVATION_KEYS = ("t_s", "odometry", "tag0_fixes", "tag1_fixes", "goal", "scans")
"""What a headless observation holds: sensor messages only (see :class:`HeadlessSensors`)."""


@dataclass(frozen=True)
class HeadlessConfig:
    """Validated parameter dicts of the four nodes taking part in a headless run, and the robot description
    given to all of them."""

    planner: dict[str, Any]
    lidar: dict[str, Any]
    uwb: dict[str, Any]
    sim_world: dict[str, Any]
    robot: dict[str, Any] = field(default_factory=dict)


def _file_values(node_name: str, package: str) -> dict[str, Any]:
    path = Path(config_file(f"{node_name}.yaml", package))
    return copy.deepcopy(_parsed_file(path, path.stat().st_mtime_ns, node_name))


@functools.lru_cache(maxsize=32)
def _parsed_file(path: Path, _mtime_ns: int, node_name: str) -> dict[str, Any]:
    """One parse per file version: an episode would spend a tenth of its time in the YAML parser otherwise.
    Callers get a deep copy."""
    return load_ros_params_file(path, node_name)


def load_config(scenario: Scenario, planner_overrides: Optional[Mapping[str, Any]] = None,
                seed: Optional[int] = None, robot: Optional[str] = None) -> HeadlessConfig:
    """The nodes' parameters from the config files, validated; the robot description (``robot``, a name under
    config/robots/ or a file; default the scenario's), the scenario's ``planner_overrides`` and then
    ``planner_overrides`` (e.g. ``{"algorithm": "apf"}``, ``{"profile": "paper"}``) go over the planner file.

    ``seed`` (if given) replaces the ``seed`` parameter of lidar_sim, uwb_sim and sim_world (odometry), so
    repeated runs of one world can draw other noise. Raises ParameterError for bad values.
    """
    robot_values = load_robot_values(robot or scenario.robot_description)
    given = {**_file_values("iapf_planner", "iapf_planner"), **robot_values, **scenario.planner_overrides,
             **dict(planner_overrides or {})}
    seeded = {} if seed is None else {"seed": int(seed)}
    return HeadlessConfig(
        planner=planner_values(given),
        lidar=validate(LIDAR_PARAMETERS, {**_file_values("lidar_sim", "uwb_lidar_sim"), **seeded}, LIDAR_RULES),
        uwb=validate(UWB_PARAMETERS, {**_file_values("uwb_sim", "uwb_lidar_sim"), **seeded}, UWB_RULES),
        sim_world=validate(SIM_WORLD_PARAMETERS, {**_file_values("sim_world", "sim_world"), **seeded},
                           SIM_WORLD_RULES),
        robot=robot_values,
    )


def odometry_noise(sim_world_values: Mapping[str, Any]) -> OdometryNoise:
    """The sim_world node's odometry noise parameters (slip ratios, yaw-rate bias)."""
    return build(OdometryNoise, sim_world_values, ODOMETRY_PREFIX)


class _Ticker:
    """Ticks of a sensor clock at ``rate_hz`` from t = 0, handed out once each."""

    def __init__(self, rate_hz: float):
        self.period_s = 1.0 / rate_hz
        self._next = 0

    def due(self, t_s: float) -> list[float]:
        ticks = []
        while self._next * self.period_s <= t_s + _TICK_SLACK_S:
            ticks.append(self._next * self.period_s)
            self._next += 1
        return ticks


def _pose_at_tick(previous: Optional[tuple[float, RobotState]], t_s: float, state: RobotState,
                  tick_s: float) -> np.ndarray:
    """Robot pose at a sensor tick: the latest ground truth at or before it, extrapolated with its twist."""
    if previous is None or tick_s >= t_s - _TICK_SLACK_S:
        return state.pose
    before_s, before = previous
    return extrapolate_pose(before.pose, np.array([before.v_mps, 0.0]), before.omega_radps, tick_s - before_s)


class HeadlessSensors:
    """``sensors(world, robot_state, t_s)`` of :func:`sim_world.runner.run_episode`: the sim_world, lidar_sim
    and uwb_sim outputs between the previous call and ``t_s`` (call once per sim step, in time order).

    The observation maps :data:`OBSERVATION_KEYS` to messages: ``odometry`` ``(t_s, odom_xy, yaw_rad,
    v_forward_mps)``; ``tag0_fixes`` / ``tag1_fixes`` lists of ``(t_s, xy, covariance_xy)`` (only successful
    fixes, as the node publishes no pose otherwise); ``goal`` ``(t_s, xy)``; ``scans`` a list of
    :class:`~iapf_planner.pipeline.ScanReading`.
    """

    def __init__(self, scenario: Scenario, config: HeadlessConfig):
        self._dt_s = scenario.dt_s
        self.lidar = LidarModel(build(LidarConfig, config.lidar), seed=config.lidar["seed"])
        self._lidar_ticks = _Ticker(config.lidar["rate_hz"])
        self._anchors_xy = anchors_xy(config.uwb)
        self._uwb_config = build(UwbConfig, config.uwb)
        self._tags = [UwbRangingModel(self._anchors_xy, self._uwb_config, seed=[config.uwb["seed"], tag])
                      for tag in (0, 1)]
        self._uwb_ticks = _Ticker(config.uwb["rate_hz"])
        names = [obstacle.name for obstacle in scenario.world.moving_obstacles]
        self._pedestrian = pedestrian_index(names, config.uwb["pedestrian_name"])
        self._pedestrian_clearance_m = config.uwb["pedestrian_clearance_m"]
        self.odometry = WheelOdometry(scenario.robot.start_pose, odometry_noise(config.sim_world),
                                      seed=config.sim_world["seed"])
        self._previous: Optional[tuple[float, RobotState]] = None

    def __call__(self, world: World, state: RobotState, t_s: float) -> dict[str, Any]:
        if self._previous is not None:
            self.odometry.step(state.v_mps, state.omega_radps, t_s - self._previous[0])
        odom = self.odometry
        observation = {
            "t_s": t_s,
            "odometry": (t_s, odom.pose[:2].copy(), float(odom.pose[2]), float(odom.v_mps)),
            "goal": (t_s, world.goal_position(t_s)),
            "scans": [self._scan(world, self._pose_at(t_s, state, tick), tick)
                      for tick in self._lidar_ticks.due(t_s)],
            "tag0_fixes": [], "tag1_fixes": [],
        }
        for tick in self._uwb_ticks.due(t_s):
            tag0_fixes, tag1_fixes = self._fixes(world, tick, self._pose_at(t_s, state, tick)[:2])
            observation["tag0_fixes"] += tag0_fixes
            observation["tag1_fixes"] += tag1_fixes
        self._previous = (t_s, state)
        return observation

    def _pose_at(self, t_s: float, state: RobotState, tick_s: float) -> np.ndarray:
        return _pose_at_tick(self._previous, t_s, state, tick_s)

    def _scan(self, world: World, robot_pose: np.ndarray, tick_s: float) -> ScanReading:
        meta = self.lidar.metadata
        ranges = self.lidar.scan(world.geometry_at(tick_s), robot_pose)
        return ScanReading(tick_s, ranges, meta.angle_min_rad, meta.angle_increment_rad, meta.range_min_m,
                           meta.range_max_m)

    def _fixes(self, world: World, tick_s: float, robot_xy: np.ndarray) -> tuple[list, list]:
        """The UWB round at ``tick_s``: Tag0 on the robot and, with a pedestrian, Tag1 on it (its disc plus
        ``pedestrian_clearance_m`` cut off its sights), ranged in one line-of-sight query; the fixes of each."""
        tags_xy, clearances_m = [robot_xy], [0.0]
        if self._pedestrian is not None:
            pedestrian = world.moving_obstacles[self._pedestrian]
            tags_xy.append(pedestrian.motion.position(tick_s))
            clearances_m.append(pedestrian.radius_m + self._pedestrian_clearance_m)
        measurements = measure_tags(self._tags[:len(tags_xy)], tags_xy, world.geometry_at(tick_s), clearances_m)
        fixes = [self._fix(tick_s, measurement) for measurement in measurements]
        return fixes[0], fixes[1] if len(fixes) > 1 else []

    def _fix(self, tick_s: float, measurement: RangeMeasurement) -> list:
        fix = solve_position(self._anchors_xy, measurement.ranges_m, self._uwb_config.range_noise_std_m,
                             self._uwb_config.outlier_threshold_sigma)
        return [(tick_s, fix.position_xy, fix.covariance_xy)] if fix.ok else []


class TimedGuidance:
    """Wraps the pipeline's :class:`~iapf_planner.guidance.global_guidance.GlobalGuidance` and adds up the wall time of
    its grid updates (``on_scan``) and steps (``step``: replanning and target choice); everything else is
    delegated. Wall time only: a CPU clock read (``time.process_time``) cost 20-280 us on this project's VMs, a
    quarter of a guided step when read around every call."""

    def __init__(self, guidance):
        self._guidance = guidance
        self.elapsed_s = 0.0
        self.replans = 0

    def __getattr__(self, name: str):
        return getattr(self._guidance, name)

    def _timed(self, method, *args, **kwargs):
        began = time.perf_counter()
        result = method(*args, **kwargs)
        self.elapsed_s += time.perf_counter() - began
        return result

    def on_scan(self, *args, **kwargs) -> None:
        self._timed(self._guidance.on_scan, *args, **kwargs)

    def step(self, *args, **kwargs):
        result = self._timed(self._guidance.step, *args, **kwargs)
        self.replans += result.replan_reason is not None
        return result


@dataclass
class PipelineController:
    """``controller(observation)`` of the runner: feeds the messages to a NavigationPipeline in the order the
    planner node receives them (odometry, UWB fixes, goal, scans), then one :meth:`NavigationPipeline.step`.

    Records per step the fused position estimate (NaN before the first fix), the planner mode and faults;
    with guidance also its mode and the wall time the guidance took in the step (grid updates of the
    step's scans + replanning), and the latest global path.
    """

    pipeline: NavigationPipeline
    estimates_xy: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    faults: list = field(default_factory=list)
    guidance_modes: list = field(default_factory=list)
    guidance_times_s: list = field(default_factory=list)
    global_path_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def __post_init__(self):
        if self.pipeline.guidance is not None:
            self.pipeline.guidance = TimedGuidance(self.pipeline.guidance)

    def __call__(self, observation: Mapping[str, Any]) -> tuple[float, float]:
        pipeline = self.pipeline
        guidance = pipeline.guidance
        guidance_before_s = guidance.elapsed_s if guidance is not None else 0.0
        pipeline.on_odometry(*observation["odometry"])
        for t_s, xy, covariance in observation["tag0_fixes"]:
            pipeline.on_tag0_fix(t_s, xy, covariance)
        pipeline.on_goal(*observation["goal"])
        for t_s, xy, _ in observation["tag1_fixes"]:
            pipeline.on_tag1_fix(t_s, xy)
        for scan in observation["scans"]:
            pipeline.on_scan(scan)
        result = pipeline.step(observation["t_s"])
        self.estimates_xy.append(np.full(2, np.nan) if result.robot_xy is None else np.array(result.robot_xy))
        self.modes.append("held" if result.output is None else result.output.mode)
        self.faults.append(result.faults)
        if guidance is not None:
            self.guidance_times_s.append(guidance.elapsed_s - guidance_before_s)
            self.guidance_modes.append(result.guidance.mode if result.guidance is not None else "held")
            if result.guidance is not None and result.guidance.replan_reason is not None:
                self.global_path_xy = result.guidance.path_xy
        return result.cmd_v_mps, result.cmd_omega_radps


@dataclass(frozen=True)
class HeadlessRun:
    """An episode and what the planner believed during it; with guidance its per-step modes, wall time per step
    (s), replan count and last global path (empty otherwise)."""

    result: EpisodeResult
    config: HeadlessConfig
    estimates_xy: np.ndarray
    modes: tuple[str, ...]
    guidance_modes: tuple[str, ...] = ()
    guidance_times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    replans: int = 0
    global_path_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def pose_errors_m(self) -> np.ndarray:
        """Distance between the fused estimate and the true position at each controller step (NaN unknown)."""
        truth = self.result.poses[: len(self.estimates_xy), :2]
        return np.hypot(*(self.estimates_xy - truth).T) if len(truth) else np.zeros(0)


def make_pipeline(planner_values: Mapping[str, Any], local_planner: str = "pipeline",
                  dwa_overrides: Optional[Mapping[str, Any]] = None) -> NavigationPipeline:
    """The planner node's pipeline from validated planner values, with its local planner chosen.

    ``"pipeline"``: the pipeline's own :class:`~iapf_planner.potential.planner.Planner` (APF or IAPF by the
    ``algorithm`` value); ``"dwa"``: a :class:`~iapf_planner.baselines.dwa.DwaPlanner` (``dwa_overrides`` over the DWA
    defaults, limits from the planner values), so pose fusion, scan points, watchdogs and the goal handling
    stay the pipeline's for both.
    """
    params = PlannerParams.from_values(planner_values)
    if local_planner == "pipeline":
        return NavigationPipeline(params)
    if local_planner == "dwa":
        dwa_params = DwaParams.from_values(dict(dwa_overrides or {}))
        return NavigationPipeline(params, lambda p: DwaPlanner(dwa_params, DwaLimits.from_planner_params(p)))
    raise ValueError(f"local_planner must be 'pipeline' or 'dwa', got {local_planner!r}")


def grid_overrides(scenario: Scenario) -> dict[str, float]:
    """Guidance grid over the world's bounds (the site's map, as an operator sets ``guidance.grid_*`` for the hall; its
    edge is a wall to the global path, so guided runs are not led out of bounds, and no world runs off the
    default 30 m x 35 m grid). The evaluation and the suite give these to the guided planners."""
    bounds = scenario.world.bounds
    return {"guidance.grid_origin_x_m": bounds.x_min_m, "guidance.grid_origin_y_m": bounds.y_min_m,
            "guidance.grid_width_m": bounds.x_max_m - bounds.x_min_m,
            "guidance.grid_height_m": bounds.y_max_m - bounds.y_min_m}


def world_site_map(world: World, resolution_m: float) -> SiteMap:
    """The site map sim_world publishes on ``/map``, as the planner's :class:`SiteMap`."""
    world_map = site_map(world, resolution_m)
    height, width = world_map.occupancy.shape
    return SiteMap(GridGeometry(world_map.origin_xy, world_map.resolution_m, width, height), world_map.occupancy)


def run_headless(scenario: Scenario, algorithm: Optional[str] = None,
                 planner_overrides: Optional[Mapping[str, Any]] = None, seed: Optional[int] = None,
                 timeout_s: Optional[float] = None, stop_on_collision: bool = True,
                 dwa_overrides: Optional[Mapping[str, Any]] = None, robot: Optional[str] = None) -> HeadlessRun:
    """One closed-loop episode of ``scenario`` with ``algorithm`` (one of :data:`LOCAL_PLANNERS`; default:
    the config's choice; ``iapf_guided`` = IAPF with ``guidance.enabled``, ``iapf_guided_map`` also with
    ``guidance.use_map``: the grid starts from :func:`world_site_map`, as the node's from ``/map``). ``dwa_overrides`` set DWA
    parameters (``algorithm="dwa"`` only). ``robot`` names the robot description (default the scenario's); the
    simulated robot and the planner both take it.

    The planner's control period must equal the scenario's ``dt_s`` (the planner steps once per sim step);
    a mismatch raises ValueError, as does an unknown algorithm.
    """
    if algorithm is not None and algorithm not in LOCAL_PLANNERS:
        raise ValueError(f"algorithm must be one of {LOCAL_PLANNERS}, got {algorithm!r}")
    overrides = {**dict(planner_overrides or {}), **PLANNER_VALUES.get(algorithm, {})}
    config = load_config(scenario, overrides, seed, robot)
    scenario = with_robot(scenario, config.robot)
    if not math.isclose(config.planner["control_period_s"], scenario.dt_s, rel_tol=1e-9):
        raise ValueError(f"planner control_period_s ({config.planner['control_period_s']}) must equal the "
                         f"scenario dt_s ({scenario.dt_s}): the planner steps once per sim step")
    local_planner = "dwa" if algorithm == "dwa" else "pipeline"
    controller = PipelineController(make_pipeline(config.planner, local_planner, dwa_overrides))
    if config.planner["guidance.enabled"] and config.planner["guidance.use_map"]:
        controller.pipeline.on_map(world_site_map(scenario.world, config.sim_world["map_resolution_m"]))
    result = run_episode(scenario, controller, HeadlessSensors(scenario, config), timeout_s=timeout_s,
                         stop_on_collision=stop_on_collision)
    estimates = np.array(controller.estimates_xy, dtype=float).reshape(-1, 2)
    guidance = controller.pipeline.guidance
    return HeadlessRun(result, config, estimates, tuple(controller.modes), tuple(controller.guidance_modes),
                       np.array(controller.guidance_times_s, dtype=float), guidance.replans if guidance else 0,
                       controller.global_path_xy)
