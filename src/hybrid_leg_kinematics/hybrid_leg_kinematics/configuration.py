"""Validated configuration of the kinematics: the cross-parameter rules and the robot geometry file.

The rules check parameter values against the model (the home pose in the workspace, the body height in the
auxiliary stroke, the worst-case gait in the workspace), so they sit above the geometry, workspace and gait
modules; the schema (:mod:`hybrid_leg_kinematics.params`) stays a leaf. :func:`load_robot_geometry` reads
``config/robot_geometry.yaml`` for headless users (the node declares the same rows as ROS parameters).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Optional

from iapf_common.parameters import load_ros_params_file, validate
from iapf_common.paths import config_file

from hybrid_leg_kinematics.gait import GaitParams, gait_violations
from hybrid_leg_kinematics.geometry import (AUX_LIMIT_TOLERANCE_M, RobotGeometry, auxiliary_lengths_m,
                                            body_height_range_m)
from hybrid_leg_kinematics.params import GEOMETRY_PARAMETERS
from hybrid_leg_kinematics.workspace import pose_violations


def _main_stroke_holds_home(values: Mapping[str, Any]) -> Optional[str]:
    geometry = RobotGeometry.from_values(values)
    problems = [f"{leg.name} leg: {p}" for leg in geometry.legs.values() for p in pose_violations(leg, leg.home_pose)]
    return ("home pose out of the workspace: " + "; ".join(problems)) if problems else None


def _auxiliary_stroke_holds_body_height(values: Mapping[str, Any]) -> Optional[str]:
    geometry = RobotGeometry.from_values(values)
    height_m = values["body_height_m"]
    low_m, high_m = body_height_range_m(geometry)
    if low_m - AUX_LIMIT_TOLERANCE_M <= height_m <= high_m + AUX_LIMIT_TOLERANCE_M:
        return None
    problems = []
    for leg in geometry.legs.values():
        lengths = auxiliary_lengths_m(leg, leg.home_pose, -height_m)
        if (lengths.min() < leg.aux_min_length_m - AUX_LIMIT_TOLERANCE_M
                or lengths.max() > leg.aux_max_length_m + AUX_LIMIT_TOLERANCE_M):
            problems.append(f"{leg.name} leg auxiliary lengths {lengths.round(6).tolist()} m outside "
                            f"[{leg.aux_min_length_m}, {leg.aux_max_length_m}] m")
    reach = f"the auxiliary stroke holds {low_m:.6g}..{high_m:.6g} m" if low_m <= high_m else \
        "no body height fits both legs' auxiliary strokes"
    return f"body_height_m {height_m}: " + "; ".join(problems) + f" ({reach})"


def _gait_stays_in_workspace(values: Mapping[str, Any]) -> Optional[str]:
    problems = gait_violations(RobotGeometry.from_values(values), GaitParams.from_values(values))
    return "; ".join(problems) if problems else None


GEOMETRY_RULES = (_main_stroke_holds_home,)
RULES = GEOMETRY_RULES + (_auxiliary_stroke_holds_body_height, _gait_stays_in_workspace)


def load_robot_geometry(path: Optional[str | Path] = None) -> RobotGeometry:
    """Read and validate ``config/robot_geometry.yaml`` (or ``path``); ParameterError when invalid."""
    source = config_file("robot_geometry.yaml", "hybrid_leg_kinematics") if path is None else Path(path)
    values = load_ros_params_file(source, "hybrid_leg_kinematics")
    geometry_values = {k: v for k, v in values.items() if k.startswith("geometry.")}
    return RobotGeometry.from_values(validate(GEOMETRY_PARAMETERS, geometry_values, GEOMETRY_RULES))
