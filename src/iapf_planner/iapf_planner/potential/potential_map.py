"""The planner's own potential ``U = U_att + U_rep`` over a grid of points, for heat maps (Eqs 1, 3, 9, 11).

Evaluates the same potential functions as the planner (:mod:`iapf_planner.potential.fields`) with its parameters: the
classic APF (Eqs 1 + 3) or the IAPF (Eqs 9 + 11 with the configured goal-distance factor), over the raw
obstacle points grouped the way the planner groups them (:func:`iapf_planner.potential.obstacles.group_obstacles`).
"""
from __future__ import annotations

import numpy as np

from iapf_planner.potential import fields
from iapf_planner.potential.obstacles import group_obstacles
from iapf_planner.params import PlannerParams


def potential_map(grid_xy: np.ndarray, goal_xy, obstacle_points_xy: np.ndarray, params: PlannerParams) -> np.ndarray:
    """``U`` at every point of ``grid_xy`` (..., 2); the shape of the result is ``grid_xy.shape[:-1]``."""
    grid = np.asarray(grid_xy, dtype=float)
    points = np.asarray(obstacle_points_xy, dtype=float).reshape(-1, 2)
    points = points[np.all(np.isfinite(points), axis=1)]
    zeros = np.zeros_like(points)
    obstacles = group_obstacles(np.zeros(2), points, zeros, zeros, np.inf, params.obstacle_resolution_m).xy
    goal = np.asarray(goal_xy, dtype=float)
    p = params
    saturation_m = p.d0_m if p.distance_factor == "saturated" else None

    def at(x: np.ndarray) -> float:
        if p.algorithm == "apf":
            return (fields.apf_attractive_potential(x, goal, p.k_ax)
                    + fields.apf_repulsive_potential(x, obstacles, p.k_rx, p.rho0_m))
        return (fields.iapf_attractive_potential(x, goal, p.k_ax, p.d0_m)
                + fields.iapf_repulsive_potential(x, obstacles, goal, p.k_rx, p.rho0_m, p.n, saturation_m))

    flat = grid.reshape(-1, 2)
    return np.array([at(x) for x in flat]).reshape(grid.shape[:-1])
