"""Static 2D geometry of the simulated world: shapes compiled to arrays for distance, ray cast and line of sight.

The world of the paper's Section 6 (cars, commodity boxes, vertical plates and columns) is modelled by three
shape kinds: solid circles (columns, pedestrians), solid polygons (cars, boxes, plates; :func:`box` builds
rectangles) and zero-thickness walls (open polylines). :class:`Geometry` compiles them once into

* ``segments`` ``(M, 2, 2)``: every wall piece and every polygon edge, ``[i, 0]`` start, ``[i, 1]`` end;
* ``circles`` ``(K, 3)``: ``x, y, radius``;
* the polygon edges again with their polygon index, for the inside test,

and answers the queries of the lidar model (Section 6.4, Delta-1A: the first surface hit along each beam),
of the UWB model (line of sight between anchor and tag, for NLOS) and of the collision check (distance to the
nearest surface). Every query is a loop over points/beams x segments/circles in a kernel compiled with numba
(``@numba.njit(cache=True)``): at 200x real time a closed-loop step has about 500 us, and the same queries as
numpy array expressions spend most of theirs on the per-call overhead of a few dozen small operations. The
kernels evaluate the same IEEE operations in the same order as the array expressions did (no fastmath), and
``error_model="numpy"`` lets a division by zero give inf/NaN (no hit) instead of raising. A scan of evenly
spaced beams tests each circle only against the beams within its angular extent (dense cylinder fields,
issue 11), with bit-identical ranges (see :func:`_raycast_kernel`).

Sign convention of :meth:`Geometry.distance`: the unsigned distance to the nearest surface outside every
solid, ``<= 0`` inside a solid circle or polygon (``-depth`` for circles, minus the distance to the nearest
edge for polygons). Walls have no inside, so the distance to a wall is never negative.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Union

import numba
import numpy as np


def as_points(points, name: str = "points") -> np.ndarray:
    """``points`` as a finite float ``(N, 2)`` array (a single ``(2,)`` point becomes ``(1, 2)``)."""
    array = np.asarray(points, dtype=float)
    if array.ndim == 1:
        array = array.reshape(1, -1)
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name}: expected shape (N, 2) or (2,), got {np.shape(points)}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name}: coordinates must be finite")
    return array


def as_point(point, name: str = "point") -> np.ndarray:
    """``point`` as a finite float ``(2,)`` array."""
    array = np.asarray(point, dtype=float)
    if array.shape != (2,) or not np.isfinite(array).all():
        raise ValueError(f"{name}: expected a finite (x, y) point, got {point!r}")
    return array


@dataclass(frozen=True, eq=False)
class Circle:
    """A solid disc (column, pedestrian)."""

    center_xy: np.ndarray
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_xy", as_point(self.center_xy, "circle center"))
        if not (np.isfinite(self.radius_m) and self.radius_m > 0.0):
            raise ValueError(f"circle radius_m must be finite and > 0, got {self.radius_m!r}")


@dataclass(frozen=True, eq=False)
class Polygon:
    """A solid simple polygon (car, box, plate), vertices in either orientation, closed implicitly."""

    vertices_xy: np.ndarray

    def __post_init__(self) -> None:
        vertices = as_points(self.vertices_xy, "polygon vertices")
        if len(vertices) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {len(vertices)}")
        if abs(signed_area(vertices)) < 1e-12:
            raise ValueError("polygon has zero area")
        object.__setattr__(self, "vertices_xy", vertices)

    def edges(self) -> np.ndarray:
        """The closed boundary as ``(N, 2, 2)`` segments."""
        return np.stack([self.vertices_xy, np.roll(self.vertices_xy, -1, axis=0)], axis=1)


@dataclass(frozen=True, eq=False)
class Wall:
    """A zero-thickness open polyline (thin plate, fence)."""

    points_xy: np.ndarray

    def __post_init__(self) -> None:
        points = as_points(self.points_xy, "wall points")
        if len(points) < 2:
            raise ValueError(f"a wall needs at least 2 points, got {len(points)}")
        object.__setattr__(self, "points_xy", points)

    def segments(self) -> np.ndarray:
        """The polyline as ``(N-1, 2, 2)`` segments."""
        return np.stack([self.points_xy[:-1], self.points_xy[1:]], axis=1)


Shape = Union[Circle, Polygon, Wall]


def signed_area(vertices_xy: np.ndarray) -> float:
    """Shoelace area, positive for counter-clockwise vertices."""
    x, y = vertices_xy[:, 0], vertices_xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def box(center_xy, size_m, yaw_rad: float = 0.0) -> Polygon:
    """A solid rectangle centred at ``center_xy``: ``size_m = (x extent, y extent)`` before turning by ``yaw_rad``."""
    size_x, size_y = (float(v) for v in size_m)
    if not (size_x > 0.0 and size_y > 0.0):
        raise ValueError(f"box size_m must be > 0, got {size_m!r}")
    corners = 0.5 * np.array([[size_x, size_y], [-size_x, size_y], [-size_x, -size_y], [size_x, -size_y]])
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    rotation = np.array([[c, -s], [s, c]])
    return Polygon(corners @ rotation.T + as_point(center_xy, "box center"))


_KERNEL = numba.njit(cache=True, error_model="numpy")


@_KERNEL
def _segment_distance(px, py, start_x, start_y, delta_x, delta_y, length_sq):
    """Distance from ``(px, py)`` to one segment (a zero-length segment: to its start)."""
    relative_x, relative_y = px - start_x, py - start_y
    fraction = (relative_x * delta_x + relative_y * delta_y) / length_sq if length_sq > 0.0 else 0.0
    fraction = min(max(fraction, 0.0), 1.0)
    gap_x, gap_y = relative_x - fraction * delta_x, relative_y - fraction * delta_y
    return math.sqrt(gap_x * gap_x + gap_y * gap_y)


@_KERNEL
def _inside(px, py, polygon_ax, polygon_ay, polygon_by, polygon_dx, polygon_divisor, polygon_ids, crossings):
    """True when ``(px, py)`` is inside a polygon: an odd count of its edges straddling ``py`` with their
    crossing right of ``px`` (``crossings`` is per-polygon scratch space)."""
    crossings[:] = 0
    for i in range(len(polygon_ax)):
        if (polygon_ay[i] > py) != (polygon_by[i] > py):
            if px < polygon_ax[i] + (py - polygon_ay[i]) * polygon_dx[i] / polygon_divisor[i]:
                crossings[polygon_ids[i]] += 1
    for polygon in range(len(crossings)):
        if crossings[polygon] % 2 == 1:
            return True
    return False


@_KERNEL
def _distance_kernel(points, start_x, start_y, delta_x, delta_y, length_sq, polygon_ax, polygon_ay, polygon_by,
                     polygon_dx, polygon_divisor, polygon_ids, polygon_count, circles):
    """:meth:`Geometry.distance` of checked ``(P, 2)`` points: the nearest segment, negated inside a polygon,
    then the nearest circle."""
    result = np.empty(len(points))
    crossings = np.zeros(polygon_count, dtype=np.int64)
    for p in range(len(points)):
        px, py = points[p, 0], points[p, 1]
        nearest = math.inf
        for i in range(len(start_x)):
            nearest = min(nearest, _segment_distance(px, py, start_x[i], start_y[i], delta_x[i], delta_y[i],
                                                     length_sq[i]))
        if _inside(px, py, polygon_ax, polygon_ay, polygon_by, polygon_dx, polygon_divisor, polygon_ids, crossings):
            nearest = -nearest
        for k in range(len(circles)):
            offset_x, offset_y = px - circles[k, 0], py - circles[k, 1]
            nearest = min(nearest, math.sqrt(offset_x * offset_x + offset_y * offset_y) - circles[k, 2])
        result[p] = nearest
    return result


@_KERNEL
def _inside_polygon_kernel(points, polygon_ax, polygon_ay, polygon_by, polygon_dx, polygon_divisor, polygon_ids,
                           polygon_count):
    """:meth:`Geometry.inside_polygon` of checked ``(P, 2)`` points (even-odd rule, see :func:`_inside`)."""
    result = np.zeros(len(points), dtype=np.bool_)
    crossings = np.zeros(polygon_count, dtype=np.int64)
    for p in range(len(points)):
        result[p] = _inside(points[p, 0], points[p, 1], polygon_ax, polygon_ay, polygon_by, polygon_dx,
                            polygon_divisor, polygon_ids, crossings)
    return result


_SIGHT_MARGIN_RAD = 1e-6
"""Widening of a circle's angular extent seen from a ray origin, far above the rounding of the angles (~1e-16
rad) and the tolerance of :func:`_even_step` (1e-9 rad), so that a beam left out misses the circle in exact
arithmetic by a margin that rounding cannot undo."""


@_KERNEL
def _even_step(angles):
    """The step (rad) of evenly spaced beam angles (each within 1e-9 rad of ``angles[0] + index * step``), 0
    when they are not evenly spaced, fewer than two, closer than 1e-6 rad or spread over more than two turns
    (then the broad phase is of no use)."""
    count = len(angles)
    step = (angles[count - 1] - angles[0]) / (count - 1) if count > 1 else 0.0
    if not 1e-6 <= abs(step) <= 4.0 * math.pi / (count - 1):
        return 0.0
    for b in range(count):
        if not abs(angles[b] - (angles[0] + b * step)) <= 1e-9:
            return 0.0
    return step


@_KERNEL
def _circle_hit(b, ux, uy, wx, wy, offset_sq, ranges):
    """Beam ``b`` against one circle (centre ``(wx, wy)`` from the origin, ``offset_sq`` = radius^2 - centre
    distance^2): its entry (exit from inside) if ahead and nearer than ``ranges[b]``."""
    projection = ux[b] * wx + uy[b] * wy
    discriminant = offset_sq + projection * projection
    if discriminant >= 0.0:
        root = math.sqrt(discriminant)
        entry = projection - root
        along_beam = entry if entry >= 0.0 else projection + root
        if along_beam >= 0.0 and along_beam < ranges[b]:
            ranges[b] = along_beam


@_KERNEL
def _beams_in_sight(angles, step, centre_rad, half_rad, ux, uy, wx, wy, offset_sq, ranges):
    """:func:`_circle_hit` for the evenly spaced beams (``step`` from :func:`_even_step`) whose angle, give or
    take whole turns and one beam, lies within ``half_rad`` of ``centre_rad``."""
    count = len(angles)
    lowest, highest = min(angles[0], angles[count - 1]), max(angles[0], angles[count - 1])
    first_turn = math.floor((lowest - centre_rad - half_rad) / (2.0 * math.pi))
    last_turn = math.ceil((highest - centre_rad + half_rad) / (2.0 * math.pi))
    for turn in range(first_turn, last_turn + 1):
        low = (centre_rad - half_rad + 2.0 * math.pi * turn - angles[0]) / step
        high = (centre_rad + half_rad + 2.0 * math.pi * turn - angles[0]) / step
        first = max(int(math.ceil(min(low, high))) - 1, 0)
        last = min(int(math.floor(max(low, high))) + 1, count - 1)
        for b in range(first, last + 1):
            _circle_hit(b, ux, uy, wx, wy, offset_sq, ranges)


@_KERNEL
def _raycast_kernel(origin_x, origin_y, angles, ux, uy, max_range_m, start_x, start_y, delta_x, delta_y, length_sq,
                    circles):
    """:meth:`Geometry.raycast` of checked inputs: per beam the nearest segment or circle entry (exit when the
    beam starts inside the circle) ahead of the origin, ``+inf`` beyond ``max_range_m``; segments and circles
    farther than ``max_range_m`` are culled first.

    Broad phase for circles when the beams are evenly spaced (a lidar scan): a circle farther than twice its
    radius is tested only against the beams within its angular extent ``asin(radius / distance)`` (+
    :data:`_SIGHT_MARGIN_RAD`, + one beam) of its centre's direction (:func:`_beams_in_sight`); every other beam
    misses it (beyond that angle the discriminant is negative, beyond 90 degrees the exit lies behind the
    origin). The beams tested get the same arithmetic as without the broad phase, and a range is the least hit
    over the tests, so the ranges are bit-identical; a scan costs O(circles + hits), not O(circles x beams)."""
    ranges = np.full(len(ux), math.inf)
    for i in range(len(start_x)):
        if _segment_distance(origin_x, origin_y, start_x[i], start_y[i], delta_x[i], delta_y[i],
                             length_sq[i]) > max_range_m:
            continue
        wx, wy, ex, ey = start_x[i] - origin_x, start_y[i] - origin_y, delta_x[i], delta_y[i]
        w_cross_e = wx * ey - wy * ex
        for b in range(len(ux)):
            denominator = ux[b] * ey - uy[b] * ex
            along_beam = w_cross_e / denominator
            along_segment = (wx * uy[b] - wy * ux[b]) / denominator
            if along_beam >= 0.0 and along_segment >= 0.0 and along_segment <= 1.0 and along_beam < ranges[b]:
                ranges[b] = along_beam
    step = _even_step(angles)
    for k in range(len(circles)):
        wx, wy, radius = circles[k, 0] - origin_x, circles[k, 1] - origin_y, circles[k, 2]
        center_distance = math.hypot(wx, wy)
        if not center_distance - radius <= max_range_m:
            continue
        offset_sq = radius * radius - center_distance * center_distance
        if step == 0.0 or center_distance <= 2.0 * radius:
            for b in range(len(ux)):
                _circle_hit(b, ux, uy, wx, wy, offset_sq, ranges)
        else:
            _beams_in_sight(angles, step, math.atan2(wy, wx), math.asin(radius / center_distance) + _SIGHT_MARGIN_RAD,
                            ux, uy, wx, wy, offset_sq, ranges)
    for b in range(len(ux)):
        if ranges[b] > max_range_m:
            ranges[b] = math.inf
    return ranges


@_KERNEL
def _blocked_pairs_kernel(a, b, start_x, start_y, delta_x, delta_y, circles):
    """:meth:`Geometry.blocked_pairs` of checked ``(N, 2)`` ends: a sight is blocked when it crosses or touches
    a segment (both fractions in [0, 1]) or passes within a circle's radius."""
    result = np.zeros(len(a), dtype=np.bool_)
    for p in range(len(a)):
        ax, ay = a[p, 0], a[p, 1]
        dx, dy = b[p, 0] - ax, b[p, 1] - ay
        for i in range(len(start_x)):
            wx, wy, ex, ey = start_x[i] - ax, start_y[i] - ay, delta_x[i], delta_y[i]
            denominator = dx * ey - dy * ex
            along_sight = (wx * ey - wy * ex) / denominator
            along_segment = (wx * dy - wy * dx) / denominator
            if along_sight >= 0.0 and along_sight <= 1.0 and along_segment >= 0.0 and along_segment <= 1.0:
                result[p] = True
                break
        if result[p]:
            continue
        length_sq = dx * dx + dy * dy
        for k in range(len(circles)):
            relative_x, relative_y, radius = circles[k, 0] - ax, circles[k, 1] - ay, circles[k, 2]
            fraction = (relative_x * dx + relative_y * dy) / length_sq if length_sq > 0.0 else 0.0
            fraction = min(max(fraction, 0.0), 1.0)
            gap_x, gap_y = relative_x - fraction * dx, relative_y - fraction * dy
            if gap_x * gap_x + gap_y * gap_y <= radius * radius:
                result[p] = True
                break
    return result


class Geometry:
    """Compiled segments and circles with vectorised distance, ray cast and line-of-sight queries.

    Build with :meth:`from_shapes`; :meth:`with_circles` adds moving discs without recompiling the static part.
    """

    def __init__(self, segments: np.ndarray, circles: np.ndarray, polygon_edges: np.ndarray,
                 polygon_ids: np.ndarray, polygon_count: int) -> None:
        self.segments = np.ascontiguousarray(np.asarray(segments, dtype=float).reshape(-1, 2, 2))
        self.circles = np.ascontiguousarray(np.asarray(circles, dtype=float).reshape(-1, 3))
        self.polygon_edges = np.asarray(polygon_edges, dtype=float).reshape(-1, 2, 2)
        self.polygon_ids = np.ascontiguousarray(np.asarray(polygon_ids, dtype=np.int64).reshape(-1))
        self.polygon_count = int(polygon_count)
        deltas = self.segments[:, 1, :] - self.segments[:, 0, :]
        self._segment_arrays = (self.segments[:, 0, 0].copy(), self.segments[:, 0, 1].copy(),
                                deltas[:, 0].copy(), deltas[:, 1].copy(), np.einsum("ij,ij->i", deltas, deltas))
        polygon_dy = self.polygon_edges[:, 1, 1] - self.polygon_edges[:, 0, 1]
        # a horizontal edge never straddles a point's y, so its divisor only has to be harmless
        self._polygon_arrays = (self.polygon_edges[:, 0, 0].copy(), self.polygon_edges[:, 0, 1].copy(),
                                self.polygon_edges[:, 1, 1].copy(),
                                self.polygon_edges[:, 1, 0] - self.polygon_edges[:, 0, 0],
                                np.where(polygon_dy == 0.0, 1.0, polygon_dy), self.polygon_ids, self.polygon_count)

    @classmethod
    def from_shapes(cls, shapes: Iterable[Shape]) -> "Geometry":
        """Compile circles, polygons and walls into arrays."""
        segments, circles, polygon_edges, polygon_ids = [], [], [], []
        polygon_count = 0
        for shape in shapes:
            if isinstance(shape, Circle):
                circles.append([shape.center_xy[0], shape.center_xy[1], shape.radius_m])
            elif isinstance(shape, Polygon):
                edges = shape.edges()
                segments.append(edges)
                polygon_edges.append(edges)
                polygon_ids.append(np.full(len(edges), polygon_count))
                polygon_count += 1
            elif isinstance(shape, Wall):
                segments.append(shape.segments())
            else:
                raise TypeError(f"unknown shape {shape!r}")
        return cls(
            np.concatenate(segments) if segments else np.zeros((0, 2, 2)),
            np.array(circles, dtype=float).reshape(-1, 3),
            np.concatenate(polygon_edges) if polygon_edges else np.zeros((0, 2, 2)),
            np.concatenate(polygon_ids) if polygon_ids else np.zeros(0, dtype=int),
            polygon_count,
        )

    def with_circles(self, circles: np.ndarray) -> "Geometry":
        """This geometry plus the discs ``circles`` ``(k, 3)`` (moving obstacles at one instant)."""
        extra = np.asarray(circles, dtype=float).reshape(-1, 3)
        result = object.__new__(Geometry)
        result.__dict__.update(self.__dict__)
        result.circles = np.concatenate([self.circles, extra]) if len(extra) else self.circles
        return result

    @property
    def is_empty(self) -> bool:
        """True when there is no surface at all."""
        return len(self.segments) == 0 and len(self.circles) == 0

    # ----------------------------------------------------------------- distance
    def distance(self, points) -> np.ndarray:
        """Distance ``(P,)`` from each point ``(P, 2)`` to the nearest surface (m); ``<= 0`` inside a solid.

        ``+inf`` for an empty geometry.
        """
        return _distance_kernel(as_points(points), *self._segment_arrays, *self._polygon_arrays, self.circles)

    def inside_polygon(self, points) -> np.ndarray:
        """``(P,)`` True where a point lies inside any solid polygon (even-odd crossing rule)."""
        return _inside_polygon_kernel(as_points(points), *self._polygon_arrays)

    # ----------------------------------------------------------------- ray cast
    def raycast(self, origin, angles_rad, max_range_m: float) -> np.ndarray:
        """Range ``(B,)`` to the first surface along each beam from ``origin``; ``+inf`` for no hit within range.

        Beams are half-lines at ``angles_rad`` (map frame, CCW from +x). A beam starting inside a solid
        reports the distance to where it leaves it. Surfaces farther than ``max_range_m`` are culled first.
        """
        origin = as_point(origin, "origin")
        angles = np.asarray(angles_rad, dtype=float).reshape(-1)
        if not np.isfinite(angles).all():
            raise ValueError("angles_rad must be finite")
        if not (np.isfinite(max_range_m) and max_range_m > 0.0):
            raise ValueError(f"max_range_m must be finite and > 0, got {max_range_m!r}")
        origin_x, origin_y = origin.tolist()
        return _raycast_kernel(origin_x, origin_y, angles, np.cos(angles), np.sin(angles), float(max_range_m),
                               *self._segment_arrays, self.circles)

    # ------------------------------------------------------------ line of sight
    def blocked(self, a, b) -> bool:
        """True when the straight segment from ``a`` to ``b`` crosses or touches any surface."""
        return bool(self.blocked_pairs(as_point(a, "a"), as_point(b, "b"))[0])

    def blocked_pairs(self, a, b) -> np.ndarray:
        """``(N,)`` line-of-sight test for the segments ``a[i] -> b[i]`` (``(N, 2)`` each, or one ``(2,)``)."""
        a, b = as_points(a, "a"), as_points(b, "b")
        if a.shape != b.shape:
            a, b = np.broadcast_arrays(a, b)
        return _blocked_pairs_kernel(np.ascontiguousarray(a), np.ascontiguousarray(b), *self._segment_arrays[:4],
                                     self.circles)
