"""Parameters of the ``lidar_sim`` and ``uwb_sim`` nodes (paper Section 6: Delta-1A lidar, UWB anchors A, B, C).

Declared once: the sensor-model rows are the fields of :class:`~uwb_lidar_sim.lidar_model.LidarConfig` and
:class:`~uwb_lidar_sim.uwb_ranging.UwbConfig` (the configs the models take), the node-level rows (scenario,
anchors, frame, seed) are here. ``config/lidar_sim.yaml`` and ``config/uwb_sim.yaml`` set the run values.
No parameter is live: the nodes build their sensor models once at start-up, so a change is refused.
"""
from __future__ import annotations

from typing import Any, Mapping, Optional

import numpy as np

from iapf_common.parameters import ParameterSpec, at_most, less_than, parameter_specs
from uwb_lidar_sim.lidar_model import LidarConfig
from uwb_lidar_sim.multilateration import anchor_layout_problem
from uwb_lidar_sim.uwb_ranging import UwbConfig

SCENARIO_DESCRIPTION = ("Scenario: empty = the world sim_world runs (its /sim/scenario); else a path or a name "
                        "under config/scenarios/, which must then be the scenario sim_world runs (checked).")

LIDAR_PARAMETERS = [
    ParameterSpec("scenario", "", SCENARIO_DESCRIPTION, live=False),
    *parameter_specs(LidarConfig),
    ParameterSpec("frame_id", "laser", "frame_id of the published LaserScan.", live=False),
    ParameterSpec("seed", 0, "Seed of the range noise generator.", min_value=0, live=False),
]

LIDAR_RULES = [less_than("range_min_m", "range_max_m")]

UWB_PARAMETERS = [
    ParameterSpec("scenario", "", SCENARIO_DESCRIPTION, live=False),
    ParameterSpec("rate_hz", 10.0, "Ranging and fix rate in sim time; at most one round per sim step.",
                  min_value=0.1, max_value=100.0, unit="Hz", live=False),
    ParameterSpec("anchor_names", ["A", "B", "C"], "Anchor names (frame uwb_anchor_<name>).", live=False),
    ParameterSpec("anchor_x_m", [0.0, 15.5, 0.0], "Anchor x in map, one per name (A origin, B on the x axis).",
                  unit="m", live=False),
    ParameterSpec("anchor_y_m", [0.0, 0.0, 25.0], "Anchor y in map, one per name (C on the y axis).", unit="m",
                  live=False),
    *parameter_specs(UwbConfig),
    ParameterSpec("pedestrian_clearance_m", 0.05, "Margin beyond the pedestrian's radius where Tag1's line of "
                  "sight starts (the carrier's own body is no obstruction).", min_value=0.0, max_value=1.0,
                  unit="m", live=False),
    ParameterSpec("pedestrian_name", "", "Moving obstacle carrying Tag1; empty: the first named 'pedestrian...', "
                  "else the first moving obstacle.", live=False),
    ParameterSpec("frame_id", "map", "frame_id of the published poses.", live=False),
    ParameterSpec("seed", 0, "Seed of the ranging generators (tag k uses [seed, k]).", min_value=0, live=False),
]


def anchor_lists_match(values: Mapping[str, Any]) -> Optional[str]:
    lengths = {len(values[name]) for name in ("anchor_names", "anchor_x_m", "anchor_y_m")}
    if len(lengths) != 1:
        return "anchor_names, anchor_x_m and anchor_y_m must have the same length"
    if len(set(values["anchor_names"])) != len(values["anchor_names"]):
        return f"anchor_names must be unique, got {list(values['anchor_names'])}"
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool)
               for v in list(values["anchor_x_m"]) + list(values["anchor_y_m"])):
        return "anchor_x_m and anchor_y_m must hold numbers"
    return None


def anchors_can_fix(values: Mapping[str, Any]) -> Optional[str]:
    if anchor_lists_match(values):
        return None
    problem = anchor_layout_problem(anchors_xy(values))
    return None if problem is None else f"anchors: {problem}"


UWB_RULES = [anchor_lists_match, anchors_can_fix, at_most("nlos_bias_min_m", "nlos_bias_max_m")]


def anchors_xy(values: Mapping[str, Any]) -> np.ndarray:
    """Anchor positions (M, 2) from the validated ``anchor_x_m`` / ``anchor_y_m`` lists."""
    return np.column_stack([np.asarray(values["anchor_x_m"], dtype=float),
                            np.asarray(values["anchor_y_m"], dtype=float)])
