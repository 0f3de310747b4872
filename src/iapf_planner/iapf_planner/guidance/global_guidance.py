"""Global guidance for the IAPF: the hybrid of a local field and a global search proposed in Section 7.

Tang et al. (Sensors 2024, Section 7) note that IAPF, being local, can fail among intricate obstacles and
propose combining it with a global algorithm such as A*. :class:`GlobalGuidance` keeps an occupancy grid of
the scans (:mod:`iapf_planner.guidance.occupancy_grid`), a global path on it (:mod:`iapf_planner.guidance.global_path`,
replanned on a low period or when the path is blocked) and gives the IAPF its attraction target: the real
goal when the segment robot -> goal is in clear sight on the inflated grid, otherwise a carrot on the path
``lookahead_m`` ahead of the robot's nearest path point (the farthest point up to there that is in clear
sight). The IAPF (Sections 3-4) still does all local avoidance, including its own virtual target; guidance
only moves the point it is attracted to. No path through known free and unknown cells means "unsolvable":
the real goal stays the target and the status says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from iapf_planner.guidance.global_path import (FOUND, OUTSIDE_GRID, UNSOLVABLE, GlobalPath, GridGraph, ReplanPolicy,
                                      distance_to_polyline_m, plan_path, replan_reason, segments_clear)
from iapf_planner.guidance.occupancy_grid import GridGeometry, GridLayers, OccupancyGrid, SiteMap, beam_endpoints
from iapf_planner.params import GuidanceParams

DIRECT = "direct"
"""Target = the real goal, in clear sight."""
PATH = "path"
"""Target = a carrot on the global path."""

@dataclass(frozen=True)
class GuidanceResult:
    """This step's attraction target and why: ``mode`` DIRECT, PATH, UNSOLVABLE or OUTSIDE_GRID (both of the
    latter keep the real goal as the target). ``active`` = the target is a carrot, not the goal."""

    target_xy: np.ndarray
    mode: str
    path_xy: np.ndarray
    replan_reason: Optional[str]
    path_reason: str = ""

    @property
    def active(self) -> bool:
        return self.mode == PATH

    @property
    def unsolvable(self) -> bool:
        return self.mode == UNSOLVABLE


def carrot(layers: GridLayers, robot_xy: np.ndarray, path_xy: np.ndarray, lookahead_m: float) -> np.ndarray:
    """The point ``lookahead_m`` along the path past the robot's nearest path point, pulled back to the farthest
    point up to there that the robot sees clearly; the nearest path point if it sees none."""
    _, arc_m = distance_to_polyline_m(path_xy, robot_xy)
    sample_count = max(2, int(math.ceil(lookahead_m / layers.geometry.resolution_m)))
    samples_m = arc_m + np.linspace(lookahead_m, 0.0, sample_count)
    candidates = point_at_arc(path_xy, samples_m)
    clear = segments_clear(layers, robot_xy, candidates)
    return candidates[int(np.argmax(clear))] if np.any(clear) else candidates[-1]


def point_at_arc(path_xy: np.ndarray, arcs_m: np.ndarray) -> np.ndarray:
    """Points (K, 2) at arc lengths ``arcs_m`` (K,) along the polyline, clipped to its ends."""
    cumulative = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path_xy, axis=0).T))])
    arcs = np.clip(np.asarray(arcs_m, dtype=float), 0.0, cumulative[-1])
    return np.column_stack([np.interp(arcs, cumulative, path_xy[:, 0]), np.interp(arcs, cumulative, path_xy[:, 1])])


def select_target(layers: GridLayers, robot_xy: np.ndarray, goal_xy: np.ndarray, path: Optional[GlobalPath],
                  lookahead_m: float) -> tuple[np.ndarray, str]:
    """The IAPF attraction target and the mode (pure): goal in clear sight -> goal; else the path's carrot."""
    if path is not None and path.status in (UNSOLVABLE, OUTSIDE_GRID):
        return goal_xy, path.status
    if segments_clear(layers, robot_xy, goal_xy[None, :])[0] or path is None or len(path.points_xy) < 2:
        return goal_xy, DIRECT
    return carrot(layers, robot_xy, path.points_xy, lookahead_m), PATH


def _finite_xy(name: str, value) -> np.ndarray:
    xy = np.asarray(value, dtype=float).reshape(-1)
    if xy.shape != (2,) or not np.all(np.isfinite(xy)):
        raise ValueError(f"GlobalGuidance: {name} must be 2 finite numbers, got {value!r}")
    return xy


def _replan_policy(p: GuidanceParams) -> ReplanPolicy:
    """The replanning policy of the guidance parameters."""
    return ReplanPolicy(p.replan_period_s, p.min_replan_interval_s, p.goal_shift_m,
                        p.path_deviation_m)


class GlobalGuidance:
    """Grid + global path + replanning policy; :meth:`on_scan` per scan, :meth:`step` per control period."""

    def __init__(self, params: GuidanceParams, robot_radius_m: float, safety_m: float):
        self.params = p = params
        geometry = GridGeometry.from_extent(p.grid_origin_x_m, p.grid_origin_y_m, p.grid_width_m, p.grid_height_m,
                                            p.grid_resolution_m)
        self.grid = OccupancyGrid(geometry, p.grid_log_odds_hit, p.grid_log_odds_miss, p.grid_log_odds_min,
                                  p.grid_log_odds_max, p.grid_occupied_log_odds, robot_radius_m, safety_m,
                                  p.clearance_penalty)
        self.policy = _replan_policy(p)
        self._graph = GridGraph(geometry)
        self.path: Optional[GlobalPath] = None
        self.planned_t_s: Optional[float] = None

    def reconfigure(self, params: GuidanceParams) -> None:
        """Apply a live parameter change (replan policy, path search, carrot); the grid and the path are kept.
        The grid's parameters are not live (:mod:`iapf_planner.params`)."""
        self.params = params
        self.policy = _replan_policy(params)

    def set_map(self, site_map: SiteMap) -> None:
        """Seed the grid with a site map (:meth:`OccupancyGrid.seed`) and replan at the next step."""
        self.grid.seed(site_map)
        self.path = None
        self.planned_t_s = None

    def reset(self) -> None:
        """Forget the path (a new run); the grid is kept, it describes the world."""
        self.path = None
        self.planned_t_s = None

    def on_scan(self, laser_pose_xyyaw, ranges_m, angle_min_rad: float, angle_increment_rad: float,
                range_min_m: float, range_max_m: float) -> None:
        """Integrate a scan taken from ``laser_pose_xyyaw`` (map frame); ValueError for a malformed scan."""
        ends, hit = beam_endpoints(ranges_m, angle_min_rad, angle_increment_rad, range_min_m, range_max_m,
                                   laser_pose_xyyaw)
        self.grid.update(np.asarray(laser_pose_xyyaw, dtype=float)[:2], ends, hit)

    def step(self, t_s: float, robot_xy, goal_xy) -> GuidanceResult:
        """Replan if the policy says so, then pick the target for this control period."""
        robot_xy, goal_xy = _finite_xy("robot_xy", robot_xy), _finite_xy("goal_xy", goal_xy)
        layers = self.grid.layers()
        reason = replan_reason(self.policy, t_s, self.planned_t_s, self.path, layers, robot_xy, goal_xy)
        if reason is not None:
            self.path = plan_path(layers, robot_xy, goal_xy, self.params.unknown_penalty,
                                  self.params.snap_distance_m, self._graph)
            self.planned_t_s = t_s
        target_xy, mode = select_target(layers, robot_xy, goal_xy, self.path, self.params.lookahead_m)
        path_xy = self.path.points_xy if self.path.status == FOUND else np.zeros((0, 2))
        return GuidanceResult(np.array(target_xy, dtype=float), mode, path_xy.copy(), reason, self.path.reason)
