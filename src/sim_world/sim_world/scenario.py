"""YAML scenarios: the worlds of the paper's Section 5 simulations and Section 6 experiments.

A scenario file holds a name, a world (bounds, static obstacles, moving obstacles, goal with optional motion),
the robot start pose and limits, the time step and timeout, and optional ``planner_overrides`` (iapf_planner
parameter names -> values, validated by that package). A file may name a ``base`` scenario file (relative to
its own directory): the base is loaded first and the file's keys are merged over it (mappings merge key by
key, everything else, lists included, is replaced). The full schema is in ``src/sim_world/README.md``.

Every problem raises :class:`ScenarioError` naming the file and the key path, e.g.
``arena.yaml: world.static_obstacles.cars[2].radius_m: must be > 0, got -1``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence

import numpy as np
import yaml

from iapf_common.parameters import ParameterError
from iapf_common.paths import config_dir, config_file
from iapf_common.robot import DEFAULT_ROBOT, load_robot_values, robot_description
from iapf_common.suggest import did_you_mean

from sim_world.geometry import Circle, Polygon, Shape, Wall, box, signed_area
from sim_world.motion import BackAndForthMotion, CircleMotion, LinearMotion, Motion, StaticMotion
from sim_world.robot import RobotLimits, RobotState, UnicycleRobot
from sim_world.world import Bounds, MovingObstacle, World


class ScenarioError(ValueError):
    """A scenario file is missing, malformed, or has an unknown key, a wrong type or a bad value."""


@dataclass(frozen=True)
class RobotConfig:
    """Start pose, body radius and physical limits of the simulated robot."""

    start_pose: tuple[float, float, float]
    radius_m: float = 0.5
    limits: RobotLimits = field(default_factory=RobotLimits)

    @classmethod
    def from_description(cls, start_pose, robot_values: Mapping[str, Any]) -> "RobotConfig":
        """The robot of a robot description (``robot.*`` values, :mod:`iapf_common.robot`) at ``start_pose``."""
        robot = robot_description(robot_values)
        limits = RobotLimits(max_speed_mps=robot.max_speed_mps, max_turn_rate_radps=robot.max_turn_rate_radps,
                             max_accel_mps2=robot.max_accel_mps2,
                             max_angular_accel_radps2=robot.max_angular_accel_radps2,
                             max_decel_mps2=robot.max_decel_mps2)
        return cls(tuple(float(v) for v in start_pose), robot.radius_m, limits)


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario; ``world`` is ready to query, ``make_robot()`` gives a fresh robot at the start."""

    name: str
    description: str
    world: World
    robot: RobotConfig
    dt_s: float
    timeout_s: float
    goal_tolerance_m: float
    planner_overrides: dict[str, Any]
    source: Optional[Path] = None
    robot_description: str = DEFAULT_ROBOT
    """The robot description the world is made for (``config/robots/<name>.yaml``): the tools' default robot."""

    def make_robot(self) -> UnicycleRobot:
        x, y, yaw = self.robot.start_pose
        return UnicycleRobot(self.robot.radius_m, self.robot.limits, RobotState(x, y, yaw))


def with_robot(scenario: Scenario, robot_values: Mapping[str, Any]) -> Scenario:
    """``scenario`` with the robot of a robot description (``robot.*`` values) at its start pose; ScenarioError
    when that body does not fit at the start."""
    robot = RobotConfig.from_description(scenario.robot.start_pose, robot_values)
    clearance = scenario.world.clearance(np.array(robot.start_pose[:2]), 0.0, robot.radius_m)
    if clearance < 0.0:
        raise ScenarioError(f"{scenario.name}: robot.start: a robot of radius {robot.radius_m} m at the start "
                            f"overlaps an obstacle (clearance {clearance:.3f} m)")
    return replace(scenario, robot=robot)

DEFAULT_DT_S = 0.1
DEFAULT_GOAL_TOLERANCE_M = 0.3


class _Reader:
    """Typed access to one YAML mapping, with error messages naming the file and key path."""

    def __init__(self, mapping: Any, where: str, source: str) -> None:
        self.where = where
        self.source = source
        if not isinstance(mapping, Mapping):
            self.fail(f"expected a mapping, got {type(mapping).__name__} {mapping!r}")
        self.mapping = mapping

    def fail(self, message: str, key: Optional[str] = None) -> None:
        path = ".".join(part for part in (self.where, key) if part)
        raise ScenarioError(f"{self.source}: {path or '<top level>'}: {message}")

    def key_path(self, key: str) -> str:
        return ".".join(part for part in (self.where, key) if part)

    def check_keys(self, required: Sequence[str], optional: Sequence[str] = ()) -> None:
        allowed = sorted([*required, *optional])
        for key in self.mapping:
            if key not in required and key not in optional:
                self.fail(f"unknown key{did_you_mean(str(key), allowed)} (allowed: {allowed})", str(key))
        for key in required:
            if key not in self.mapping:
                self.fail("missing required key", key)

    def child(self, key: str) -> "_Reader":
        return _Reader(self.mapping[key], self.key_path(key), self.source)

    def number(self, key: str, default: Optional[float] = None, minimum: Optional[float] = None,
               positive: bool = False) -> float:
        value = self.mapping.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"expected a number, got {type(value).__name__} {value!r}", key)
        value = float(value)
        if not math.isfinite(value):
            self.fail(f"must be finite, got {value!r}", key)
        if positive and value <= 0.0:
            self.fail(f"must be > 0, got {value!r}", key)
        if minimum is not None and value < minimum:
            self.fail(f"must be >= {minimum}, got {value!r}", key)
        return value

    def text(self, key: str, default: Optional[str] = None) -> str:
        value = self.mapping.get(key, default)
        if not isinstance(value, str):
            self.fail(f"expected a string, got {type(value).__name__} {value!r}", key)
        return value

    def flag(self, key: str, default: bool) -> bool:
        value = self.mapping.get(key, default)
        if not isinstance(value, bool):
            self.fail(f"expected true or false, got {value!r}", key)
        return value

    def vector(self, key: str, length: int, value: Any = None) -> np.ndarray:
        value = self.mapping[key] if value is None else value
        if (not isinstance(value, (list, tuple)) or len(value) != length
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            self.fail(f"expected a list of {length} numbers, got {value!r}", key)
        array = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(array)):
            self.fail(f"numbers must be finite, got {value!r}", key)
        return array

    def point_list(self, key: str, minimum_count: int) -> np.ndarray:
        value = self.mapping[key]
        if not isinstance(value, (list, tuple)) or len(value) < minimum_count:
            self.fail(f"expected a list of at least {minimum_count} [x, y] points, got {value!r}", key)
        return np.array([self.vector(f"{key}[{i}]", 2, point) for i, point in enumerate(value)])

    def sequence(self, key: str) -> list:
        value = self.mapping.get(key, [])
        if not isinstance(value, (list, tuple)):
            self.fail(f"expected a list, got {type(value).__name__} {value!r}", key)
        return list(value)


# ------------------------------------------------------------------------------------------- shapes
def _circle(item: _Reader) -> Shape:
    item.check_keys(["type", "center", "radius_m"])
    return Circle(item.vector("center", 2), item.number("radius_m", positive=True))


def _box(item: _Reader) -> Shape:
    item.check_keys(["type", "center", "size_m"], ["yaw_rad"])
    size = item.vector("size_m", 2)
    if np.any(size <= 0.0):
        item.fail(f"both sizes must be > 0, got {size.tolist()}", "size_m")
    return box(item.vector("center", 2), size, item.number("yaw_rad", default=0.0))


def _polygon(item: _Reader) -> Shape:
    item.check_keys(["type", "vertices"])
    vertices = item.point_list("vertices", 3)
    if abs(signed_area(vertices)) < 1e-9:
        item.fail("polygon has zero area", "vertices")
    return Polygon(vertices)


def _wall(item: _Reader) -> Shape:
    item.check_keys(["type", "points"])
    return Wall(item.point_list("points", 2))


_SHAPE_READERS = {"circle": _circle, "box": _box, "polygon": _polygon, "wall": _wall}


def _shape(item: _Reader) -> Shape:
    kind = item.text("type") if "type" in item.mapping else item.fail("missing required key", "type")
    if kind not in _SHAPE_READERS:
        item.fail(f"unknown shape type {kind!r} (allowed: {sorted(_SHAPE_READERS)})", "type")
    return _SHAPE_READERS[kind](item)


def _static_obstacles(world: _Reader) -> list[Shape]:
    """``static_obstacles`` is a list of shapes or a mapping of group name -> list of shapes."""
    value = world.mapping.get("static_obstacles", [])
    groups = value.items() if isinstance(value, Mapping) else [("", value)]
    shapes = []
    for group, items in groups:
        key = f"static_obstacles.{group}" if group else "static_obstacles"
        if not isinstance(items, (list, tuple)):
            world.fail(f"expected a list of shapes, got {type(items).__name__} {items!r}", key)
        shapes += [_shape(_Reader(item, world.key_path(f"{key}[{i}]"), world.source))
                   for i, item in enumerate(items)]
    return shapes


# ------------------------------------------------------------------------------------------- motion
def _motion(owner: _Reader, position: np.ndarray) -> Motion:
    if "motion" not in owner.mapping:
        return StaticMotion(position)
    motion = owner.child("motion")
    kind = motion.text("type") if "type" in motion.mapping else motion.fail("missing required key", "type")
    if kind == "static":
        motion.check_keys(["type"])
        return StaticMotion(position)
    if kind == "linear":
        motion.check_keys(["type", "velocity_mps"])
        return LinearMotion(position, motion.vector("velocity_mps", 2))
    if kind == "back_and_forth":
        motion.check_keys(["type", "to", "speed_mps"])
        end = motion.vector("to", 2)
        if np.allclose(end, position):
            motion.fail("must differ from the starting position", "to")
        return BackAndForthMotion(position, end, motion.number("speed_mps", positive=True))
    if kind == "circle":
        motion.check_keys(["type", "center", "speed_mps"])
        center = motion.vector("center", 2)
        if np.allclose(center, position):
            motion.fail("must differ from the starting position", "center")
        return CircleMotion(position, center, motion.number("speed_mps", positive=True))
    motion.fail(f"unknown motion type {kind!r} (allowed: ['back_and_forth', 'circle', 'linear', 'static'])",
                "type")


def _moving_obstacles(world: _Reader) -> list[MovingObstacle]:
    obstacles = []
    for i, entry in enumerate(world.sequence("moving_obstacles")):
        item = _Reader(entry, world.key_path(f"moving_obstacles[{i}]"), world.source)
        item.check_keys(["position", "radius_m"], ["name", "motion"])
        obstacles.append(MovingObstacle(item.text("name", default=f"moving_{i}"),
                                        item.number("radius_m", positive=True),
                                        _motion(item, item.vector("position", 2))))
    return obstacles


# -------------------------------------------------------------------------------------------- world
def _bounds(world: _Reader) -> Bounds:
    bounds = world.child("bounds")
    bounds.check_keys(["x_m", "y_m"], ["walls"])
    x_range, y_range = bounds.vector("x_m", 2), bounds.vector("y_m", 2)
    for key, (low, high) in (("x_m", x_range), ("y_m", y_range)):
        if high <= low:
            bounds.fail(f"expected [min, max] with min < max, got {[low, high]}", key)
    return Bounds(x_range[0], x_range[1], y_range[0], y_range[1], bounds.flag("walls", False))


def _world(root: _Reader) -> World:
    world = root.child("world")
    world.check_keys(["bounds", "goal"], ["static_obstacles", "moving_obstacles"])
    goal = world.child("goal")
    goal.check_keys(["position"], ["motion"])
    return World(_static_obstacles(world), _moving_obstacles(world), _motion(goal, goal.vector("position", 2)),
                 _bounds(world))


def _robot(root: _Reader) -> tuple[RobotConfig, str]:
    robot = root.child("robot")
    robot.check_keys(["start"], ["description"])
    name = robot.text("description", default=DEFAULT_ROBOT)
    try:
        values = load_robot_values(name)
    except ParameterError as error:
        robot.fail(str(error), "description")
    return RobotConfig.from_description(robot.vector("start", 3), values), name


def _planner_overrides(root: _Reader) -> dict[str, Any]:
    overrides = root.mapping.get("planner_overrides", {})
    if not isinstance(overrides, Mapping) or not all(isinstance(key, str) for key in overrides):
        root.fail(f"expected a mapping of parameter names to values, got {overrides!r}", "planner_overrides")
    return dict(overrides)


def _check_placement(root: _Reader, world: World, robot: RobotConfig) -> None:
    start = np.array(robot.start_pose[:2])
    if not world.bounds.contains(start)[0]:
        root.fail(f"start {start.tolist()} is outside the world bounds", "robot.start")
    goal = world.goal_position(0.0)
    if not world.bounds.contains(goal)[0]:
        root.fail(f"goal {goal.tolist()} is outside the world bounds", "world.goal.position")
    clearance = world.clearance(start, 0.0, robot.radius_m)
    if clearance < 0.0:
        root.fail(f"the robot body at the start overlaps an obstacle (clearance {clearance:.3f} m)", "robot.start")


TOP_LEVEL_REQUIRED = ("name", "world", "robot", "timeout_s")
TOP_LEVEL_OPTIONAL = ("base", "description", "dt_s", "goal_tolerance_m", "planner_overrides")


def scenario_from_mapping(document: Mapping[str, Any], source: str = "<scenario>",
                          path: Optional[Path] = None) -> Scenario:
    """Build a :class:`Scenario` from an already merged mapping (``base`` resolved)."""
    root = _Reader(document, "", source)
    root.check_keys(TOP_LEVEL_REQUIRED, TOP_LEVEL_OPTIONAL)
    world, (robot, robot_name) = _world(root), _robot(root)
    _check_placement(root, world, robot)
    return Scenario(
        name=root.text("name"),
        description=root.text("description", default=""),
        world=world,
        robot=robot,
        dt_s=root.number("dt_s", default=DEFAULT_DT_S, positive=True),
        timeout_s=root.number("timeout_s", positive=True),
        goal_tolerance_m=root.number("goal_tolerance_m", default=DEFAULT_GOAL_TOLERANCE_M, positive=True),
        planner_overrides=_planner_overrides(root),
        source=path,
        robot_description=robot_name,
    )


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``override`` merged over ``base``: mappings merge recursively, any other value replaces."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def load_document(path: Path, chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The raw mapping of a scenario file with its ``base`` chain merged in (the ``base`` key removed)."""
    path = Path(path).resolve()
    if path in chain:
        raise ScenarioError(f"{path.name}: base: circular base chain {[p.name for p in (*chain, path)]}")
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ScenarioError(f"cannot read scenario file {path}: {error}") from error
    if not isinstance(document, Mapping):
        raise ScenarioError(f"{path.name}: <top level>: expected a mapping, got {type(document).__name__}")
    document = dict(document)
    if "base" not in document:
        return document
    base_name = document.pop("base")
    if not isinstance(base_name, str):
        raise ScenarioError(f"{path.name}: base: expected a file name, got {base_name!r}")
    return merge(load_document(path.parent / base_name, (*chain, path)), document)


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file (and its ``base`` chain); raises :class:`ScenarioError`."""
    path = Path(path)
    return scenario_from_mapping(load_document(path), source=path.name, path=path)


def resolve_scenario_path(name_or_path: str) -> Path:
    """A scenario file path: an existing path as given, else ``config/scenarios/<name>.yaml``.

    Raises FileNotFoundError naming both places looked in.
    """
    given = Path(name_or_path).expanduser()
    if given.is_file():
        return given
    file_name = name_or_path if name_or_path.endswith((".yaml", ".yml")) else f"{name_or_path}.yaml"
    try:
        return config_file(f"scenarios/{file_name}", "sim_world")
    except FileNotFoundError as error:
        raise FileNotFoundError(f"scenario {name_or_path!r}: not a file, and {error}"
                                f"{did_you_mean(Path(file_name).stem, scenario_names())}") from error


def scenario_names() -> list[str]:
    """The names of the scenario files under ``config/scenarios/``."""
    return sorted(path.stem for path in (config_dir("sim_world") / "scenarios").glob("*.yaml"))
