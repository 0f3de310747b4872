"""UWB two-way ranging, simulated (paper Sections 6.1-6.2: anchors A, B, C; Tag0 robot, Tag1 pedestrian).

Ranging model per anchor: true distance + Gaussian noise; a positive non-line-of-sight bias, uniform in
``[nlos_bias_min_m, nlos_bias_max_m]``, when an obstacle blocks the anchor-tag segment; a dropout (NaN) with
probability ``dropout_probability``; ``+inf`` beyond ``range_max_m`` (REP-117, no reply). The ranges go to
the solver of :mod:`uwb_lidar_sim.multilateration`. Per-anchor arithmetic is scalar loops compiled with numba,
for the reason given there (3-8 anchors).

Pure core: numpy and numba only. The geometry is anything with ``blocked_pairs(a_xy (N, 2), b_xy (N, 2)) -> (N,)`` bool
(``sim_world.geometry.Geometry``): all anchor-tag segments of a ranging round, or of the rounds of several tags
at one instant (:func:`measure_tags`), are tested in one call.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numba
import numpy as np

from iapf_common.parameters import parameter
from uwb_lidar_sim.multilateration import anchor_layout_problem


@dataclass(frozen=True)
class UwbConfig:
    """Ranging and solver parameters, declared here once: these fields are the ``uwb_sim`` parameters of the
    same names (:data:`uwb_lidar_sim.params.UWB_PARAMETERS`), their defaults the declared defaults."""

    range_noise_std_m: float = parameter(0.1, "Gaussian range noise stddev.", min_value=0.0, max_value=2.0,
                                         unit="m", live=False)
    nlos_bias_min_m: float = parameter(0.3, "Smallest positive bias of a range whose line of sight is blocked.",
                                       min_value=0.0, max_value=10.0, unit="m", live=False)
    nlos_bias_max_m: float = parameter(0.8, "Largest positive bias of a range whose line of sight is blocked.",
                                       min_value=0.0, max_value=10.0, unit="m", live=False)
    dropout_probability: float = parameter(0.02, "Probability that one range is lost (NaN).", min_value=0.0,
                                           max_value=1.0, live=False)
    range_max_m: float = parameter(60.0, "Largest range an anchor answers; beyond it the range is +inf.",
                                   min_value=1.0, max_value=1000.0, unit="m", live=False)
    outlier_threshold_sigma: float = parameter(3.0, "Leave-one-out rejection threshold in range stddevs.",
                                               min_value=0.5, max_value=100.0, live=False)
    anchor_clearance_m: float = parameter(0.05, "Line of sight starts this far from an anchor (anchors stand on "
                                          "poles at the arena corners, above its walls).", min_value=0.0,
                                          max_value=1.0, unit="m", live=False)



@dataclass(frozen=True)
class RangeMeasurement:
    """One ranging round of a tag: a range per anchor (NaN dropout, +inf out of range) and line of sight."""

    ranges_m: np.ndarray
    line_of_sight: np.ndarray


class UwbRangingModel:
    """Simulated ranging of one tag to every anchor, with its own seeded generator."""

    def __init__(self, anchors_xy: np.ndarray, config: UwbConfig, seed: int | Sequence[int] = 0):
        problem = anchor_layout_problem(anchors_xy)
        if problem:
            raise ValueError(problem)
        self.anchors_xy = np.ascontiguousarray(anchors_xy, dtype=float)
        self.config = config
        self._rng = np.random.default_rng(seed)

    def measure(self, tag_xy: np.ndarray, geometry: Any, tag_clearance_m: float = 0.0) -> RangeMeasurement:
        """Ranges from every anchor to the tag at ``tag_xy`` (:func:`measure_tags` for this one tag).

        Line of sight is tested on the anchor-tag segment shortened by ``anchor_clearance_m`` at the anchor
        (anchors sit on poles at the arena corners, above its walls) and by ``tag_clearance_m`` at the tag (the
        body carrying the tag, a pedestrian's own disc, is no obstruction). Per-anchor arithmetic runs in
        compiled loops (3-8 anchors, see the module docstring); the draws are three vectors, noise, bias and
        dropout, in that order.
        """
        return measure_tags([self], [tag_xy], geometry, [tag_clearance_m])[0]

    def _sights(self, tag_xy: np.ndarray, tag_clearance_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The true ranges (m) to the tag, the shortened anchor-tag segments ``(M, 4)`` (start x, y, end x, y)
        and whether each is empty (see :meth:`measure`)."""
        tag = np.asarray(tag_xy, dtype=float)
        if tag.shape != (2,) or not np.isfinite(tag).all():
            raise ValueError(f"tag position must be finite (x_m, y_m), got {tag_xy!r}")
        tag_x, tag_y = tag.tolist()
        return _sight_segments(self.anchors_xy, tag_x, tag_y, float(self.config.anchor_clearance_m),
                               float(tag_clearance_m))

    def _ranges(self, true_m: np.ndarray, empty: np.ndarray, blocked: np.ndarray) -> RangeMeasurement:
        """The round's readings from the true ranges (m) and the sights' emptiness and blocking: noise, NLOS
        bias, dropouts."""
        config, count = self.config, len(true_m)
        noise_m = config.range_noise_std_m * self._rng.standard_normal(count)
        bias_m = self._rng.uniform(config.nlos_bias_min_m, config.nlos_bias_max_m, count)
        dropped = self._rng.random(count) < config.dropout_probability
        line_of_sight = empty | ~blocked
        return RangeMeasurement(_readings(true_m, noise_m, bias_m, line_of_sight, dropped, float(config.range_max_m)),
                                line_of_sight)


@numba.njit(cache=True)
def _sight_segments(anchors, tag_x, tag_y, anchor_clearance_m, tag_clearance_m):
    """Per anchor row: the true range (m) to the tag, the anchor-tag segment shortened by ``anchor_clearance_m``
    at the anchor and ``tag_clearance_m`` at the tag as ``(start x, start y, end x, end y)``, and whether it
    is empty."""
    count = len(anchors)
    true_m, segments, empty = np.empty(count), np.empty((count, 4)), np.empty(count, dtype=np.bool_)
    for k in range(count):
        anchor_x, anchor_y = anchors[k, 0], anchors[k, 1]
        dx, dy = tag_x - anchor_x, tag_y - anchor_y
        distance = math.sqrt(dx * dx + dy * dy)
        scale = 1e-12 if 1e-12 > distance else distance
        ux, uy = dx / scale, dy / scale
        start_m = distance if distance < anchor_clearance_m else anchor_clearance_m
        end_m = distance - tag_clearance_m
        end_m = start_m if start_m > end_m else end_m
        true_m[k] = distance
        segments[k, 0], segments[k, 1] = anchor_x + ux * start_m, anchor_y + uy * start_m
        segments[k, 2], segments[k, 3] = anchor_x + ux * end_m, anchor_y + uy * end_m
        empty[k] = end_m <= start_m
    return true_m, segments, empty


@numba.njit(cache=True)
def _readings(true_m, noise_m, bias_m, line_of_sight, dropped, range_max_m):
    """Per anchor: NaN when dropped, ``+inf`` beyond ``range_max_m``, else the true range plus noise plus (without
    line of sight) the bias, floored at 0."""
    ranges = np.empty(len(true_m))
    for k in range(len(true_m)):
        if dropped[k]:
            ranges[k] = math.nan
        elif true_m[k] > range_max_m:
            ranges[k] = math.inf
        else:
            value = true_m[k] + noise_m[k] + (0.0 if line_of_sight[k] else bias_m[k])
            ranges[k] = 0.0 if 0.0 > value else value
    return ranges


def measure_tags(models: Sequence[UwbRangingModel], tags_xy: Sequence[np.ndarray], geometry: Any,
                 tag_clearances_m: Sequence[float]) -> list[RangeMeasurement]:
    """One ranging round of each model's tag (``tags_xy[i]``, ``tag_clearances_m[i]`` m, see
    :meth:`UwbRangingModel.measure`) at one instant, all their anchor-tag sights tested in one line-of-sight
    query of ``geometry``; each model draws from its own generator."""
    rounds = [model._sights(tag_xy, clearance_m)
              for model, tag_xy, clearance_m in zip(models, tags_xy, tag_clearances_m)]
    segments = np.concatenate([sights[1] for sights in rounds]) if len(rounds) != 1 else rounds[0][1]
    blocked = np.asarray(geometry.blocked_pairs(segments[:, :2], segments[:, 2:]), dtype=bool)
    measurements, first = [], 0
    for model, (true_m, _, empty) in zip(models, rounds):
        measurements.append(model._ranges(true_m, empty, blocked[first:first + len(true_m)]))
        first += len(true_m)
    return measurements
