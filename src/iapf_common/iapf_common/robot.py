"""The robot description: the footprint and the motion limits, held once for every node (REP-103 units).

A robot description is a ROS parameter file ``config/robots/<name>.yaml`` whose ``/**`` (every node) section
sets the ``robot.*`` parameters of :class:`RobotDescription`. The launcher and the headless tools pass it to
every node, so the planner (its field geometry, speed regulation and collision monitor), the guidance grid and
the simulated robot read one footprint and one set of limits. Nodes that do not use the description ignore
its names (:data:`SHARED_PREFIXES`). The planner derives its geometric parameters from it
(``src/iapf_planner/README.md``, "Parameters from the robot").

``wheel_foot`` is the paper's robot (Table 1: radius 0.5 m); ``compact`` the small fast robot of the
dense-clutter benchmark family (radius 0.3 m, 2 m/s).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from iapf_common.parameters import ParameterError, build, load_ros_params_file, parameter, parameter_specs, validate
from iapf_common.paths import config_dir

ROBOT_PREFIX = "robot."
SHARED_PREFIXES = (ROBOT_PREFIX,)
"""Parameter namespaces given to every node (the ``/**`` section of a robot file); a node that does not
declare them ignores them instead of refusing an unknown parameter."""
DEFAULT_ROBOT = "wheel_foot"


@dataclass(frozen=True)
class RobotDescription:
    """Footprint and limits of the robot (magnitudes; reverse driving up to the same speed)."""

    radius_m: float = parameter(0.5, "Footprint radius: the robot is a disc of this radius about base_link "
                                "(Table 1: 0.5 m).", min_value=0.05, max_value=5.0, unit="m", live=False)
    max_speed_mps: float = parameter(1.0, "Top linear speed.", min_value=0.01, max_value=20.0, unit="m/s",
                                     live=False)
    max_accel_mps2: float = parameter(1.0, "Linear acceleration limit when speeding up.", min_value=0.01,
                                      max_value=50.0, unit="m/s^2", live=False)
    max_decel_mps2: float = parameter(1.0, "Braking limit: the deceleration the robot can always achieve "
                                      "(stopping distances are computed with it).", min_value=0.01,
                                      max_value=50.0, unit="m/s^2", live=False)
    max_turn_rate_radps: float = parameter(2.0, "Turn-rate limit.", min_value=0.01, max_value=50.0,
                                           unit="rad/s", live=False)
    max_angular_accel_radps2: float = parameter(4.0, "Angular acceleration limit.", min_value=0.01,
                                                max_value=500.0, unit="rad/s^2", live=False)


ROBOT_PARAMETERS = parameter_specs(RobotDescription, ROBOT_PREFIX)


def robot_file(name_or_path: str) -> Path:
    """``config/robots/<name>.yaml`` for a name, else the path itself; ParameterError naming the known robots."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise ParameterError(f"robot description file {path} does not exist")
        return path
    candidate = config_dir("iapf_common") / "robots" / f"{name_or_path}.yaml"
    if not candidate.is_file():
        known = sorted(item.stem for item in (config_dir("iapf_common") / "robots").glob("*.yaml"))
        raise ParameterError(f"unknown robot {name_or_path!r}: known robots are {known} (config/robots/), "
                             "or give a .yaml path")
    return candidate


def load_robot_values(name_or_path: str = DEFAULT_ROBOT) -> dict[str, Any]:
    """The validated ``robot.*`` values of a robot description (name or file)."""
    path = robot_file(name_or_path)
    values = load_ros_params_file(path, None)
    foreign = [name for name in values if not name.startswith(ROBOT_PREFIX)]
    if foreign:
        raise ParameterError(f"robot description {path}: only robot.* parameters belong here, got {foreign}")
    return validate(ROBOT_PARAMETERS, values)


def robot_description(values) -> RobotDescription:
    """The :class:`RobotDescription` in validated values (a robot file's, or a node's that declares it)."""
    return build(RobotDescription, values, ROBOT_PREFIX)
