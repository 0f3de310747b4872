"""Parameters of the ``lidar_sim`` and ``uwb_sim`` nodes (paper Section 6: Delta-1A lidar, UWB anchors A, B, C).

Defaults live here; ``config/lidar_sim.yaml`` and ``config/uwb_sim.yaml`` set the run values. Every parameter
is read-only: the nodes build their sensor models once at start-up.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Mapping, Optional

import numpy as np

from iapf_common.parameters import ParameterSpec
from uwb_lidar_sim.uwb_model import anchor_layout_problem

SCENARIO_DESCRIPTION = ("Scenario: empty = the world sim_world runs (its /sim/scenario); else a path or a name "
                        "under config/scenarios/, which must then be the scenario sim_world runs (checked).")

LIDAR_PARAMETERS = [
    ParameterSpec("scenario", "", SCENARIO_DESCRIPTION),
    ParameterSpec("rate_hz", 6.0, "Scan rate in sim time (Delta-1A: about 6 Hz); at most one scan per sim step.",
                  min_value=0.1, max_value=50.0),
    ParameterSpec("beam_count", 360, "Beams per 360 degree scan (360: one per degree).", min_value=4,
                  max_value=4096),
    ParameterSpec("range_min_m", 0.15, "Closest measurable range; closer returns are -inf (REP-117).",
                  min_value=0.0, max_value=10.0),
    ParameterSpec("range_max_m", 5.0, "Farthest measurable range; no return within it is +inf (REP-117).",
                  min_value=0.1, max_value=100.0),
    ParameterSpec("range_noise_fraction", 0.01, "Range noise stddev as a fraction of the range.", min_value=0.0,
                  max_value=0.2),
    ParameterSpec("mount_x_m", 0.0, "Laser position along base_link x.", min_value=-5.0, max_value=5.0),
    ParameterSpec("mount_y_m", 0.0, "Laser position along base_link y.", min_value=-5.0, max_value=5.0),
    ParameterSpec("mount_yaw_rad", 0.0, "Laser yaw relative to base_link.", min_value=-math.pi, max_value=math.pi),
    ParameterSpec("frame_id", "laser", "frame_id of the published LaserScan."),
    ParameterSpec("seed", 0, "Seed of the range noise generator.", min_value=0),
]


LIDAR_PARAMETERS = [replace(spec, read_only=True) for spec in LIDAR_PARAMETERS]


def range_min_below_range_max(values: Mapping[str, Any]) -> Optional[str]:
    if values["range_min_m"] < values["range_max_m"]:
        return None
    return f"range_min_m ({values['range_min_m']}) must be smaller than range_max_m ({values['range_max_m']})"


LIDAR_RULES = [range_min_below_range_max]

UWB_PARAMETERS = [
    ParameterSpec("scenario", "", SCENARIO_DESCRIPTION),
    ParameterSpec("rate_hz", 10.0, "Ranging and fix rate in sim time; at most one round per sim step.", min_value=0.1,
                  max_value=100.0),
    ParameterSpec("anchor_names", ["A", "B", "C"], "Anchor names (frame uwb_anchor_<name>)."),
    ParameterSpec("anchor_x_m", [0.0, 15.5, 0.0], "Anchor x in map, one per name (A origin, B on the x axis)."),
    ParameterSpec("anchor_y_m", [0.0, 0.0, 25.0], "Anchor y in map, one per name (C on the y axis)."),
    ParameterSpec("range_noise_std_m", 0.1, "Gaussian range noise stddev.", min_value=0.0, max_value=2.0),
    ParameterSpec("nlos_bias_min_m", 0.3, "Smallest positive bias of a range whose line of sight is blocked.",
                  min_value=0.0, max_value=10.0),
    ParameterSpec("nlos_bias_max_m", 0.8, "Largest positive bias of a range whose line of sight is blocked.",
                  min_value=0.0, max_value=10.0),
    ParameterSpec("dropout_probability", 0.02, "Probability that one range is lost (NaN).", min_value=0.0,
                  max_value=1.0),
    ParameterSpec("range_max_m", 60.0, "Largest range an anchor answers; beyond it the range is +inf.",
                  min_value=1.0, max_value=1000.0),
    ParameterSpec("outlier_threshold_sigma", 3.0, "Leave-one-out rejection threshold in range stddevs.",
                  min_value=0.5, max_value=100.0),
    ParameterSpec("anchor_clearance_m", 0.05, "Line of sight starts this far from an anchor (anchors stand on "
                  "poles at the arena corners, above its walls).", min_value=0.0, max_value=1.0),
    ParameterSpec("pedestrian_clearance_m", 0.05, "Margin beyond the pedestrian's radius where Tag1's line of "
                  "sight starts (the carrier's own body is no obstruction).", min_value=0.0, max_value=1.0),
    ParameterSpec("pedestrian_name", "", "Moving obstacle carrying Tag1; empty: the first named 'pedestrian...', "
                  "else the first moving obstacle."),
    ParameterSpec("frame_id", "map", "frame_id of the published poses."),
    ParameterSpec("seed", 0, "Seed of the ranging generators (tag k uses [seed, k]).", min_value=0),
]


UWB_PARAMETERS = [replace(spec, read_only=True) for spec in UWB_PARAMETERS]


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


def nlos_bias_ordered(values: Mapping[str, Any]) -> Optional[str]:
    if values["nlos_bias_min_m"] <= values["nlos_bias_max_m"]:
        return None
    return f"nlos_bias_min_m ({values['nlos_bias_min_m']}) must not exceed nlos_bias_max_m ({values['nlos_bias_max_m']})"


UWB_RULES = [anchor_lists_match, anchors_can_fix, nlos_bias_ordered]


def anchors_xy(values: Mapping[str, Any]) -> np.ndarray:
    """Anchor positions (M, 2) from the validated ``anchor_x_m`` / ``anchor_y_m`` lists."""
    return np.column_stack([np.asarray(values["anchor_x_m"], dtype=float),
                            np.asarray(values["anchor_y_m"], dtype=float)])
