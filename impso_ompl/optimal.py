"""Exact optimum of a world: the shortest collision-free path of the disc, bracketed.

The yardstick for every path length in the project. For a disc of radius ``r`` among filled
(possibly rotated, possibly overlapping) rectangles, the configuration-space obstacles are the
rectangles grown by ``r``: rounded rectangles, four straight sides and four quarter-circle
corner arcs of radius ``r``. The disc centre must stay in the closed ``bounds`` box; tangency
(distance exactly ``r``) is valid.

Method: two polygon shortest-path problems, each solved exactly with a visibility graph.

* **Lower bound.** Every corner arc is replaced by the inscribed polyline (``arc_segments``
  chords per quarter circle, vertices on the arc). Each polygon lies inside its rounded
  rectangle, so the free space grows and the shortest path can only get shorter:
  ``lower <= optimum``.
* **Upper bound.** Every corner arc is replaced by the circumscribed polyline (edges tangent
  to a circle of radius ``r + delta``; the sides are offset by ``r + delta`` too). Each
  polygon contains its rounded rectangle, so the shortest path of this problem is feasible for
  the true one: ``optimum <= upper``. ``delta = 1e-8 * L`` (``L`` the larger side of the
  bounds) is an outward safety margin so that numerical tangency never fails the exact check;
  it can only increase ``upper`` (by about ``delta`` times the path's total turning, i.e.
  ~1e-8 relative). The returned :attr:`OptimalPath.path` is this path, checked against the
  exact segment-rectangle distances of :mod:`impso_ompl.geometry` before it is returned.
  If no path keeps that margin, or the gap exceeds 0.1 % (the optimum needs a passage
  exactly ``2 r`` wide, valid by tangency), the upper problem is solved again with
  ``delta = 0`` and the shorter path is kept; that path may miss the exact check by
  rounding (up to the tolerance, 1e-11 * L), and :attr:`OptimalPath.certified` is then
  False. Passages within that tolerance of ``2 r`` are decided by rounding.

Each polygon problem is solved exactly. A shortest path in a polygonal domain bends only at
convex polygon vertices that lie in the free space (where grown obstacles cross each other or
the bounds, the free space is concave, so no shortest path bends there), and each of its
segments lies on a supporting line of the polygon at every polygon vertex it ends at. So:

* nodes: the start, the goal and every polygon vertex inside the bounds and not inside
  another polygon;
* candidate edges: the polygon edges, the start and goal to every node, and the common
  supporting lines ("bitangents") of every polygon pair. For two convex polygons the vertex
  touched by a supporting line of direction ``phi`` changes only at edge directions, so the
  at most ``2 K`` direction intervals of a pair each give one vertex pair: ``O(M^2 K)``
  candidates rather than all ``O((M K)^2)`` vertex pairs. Every candidate must pass the
  tangency test (the end vertex's polygon neighbours not strictly on opposite sides of the
  segment's line); ``exhaustive=True`` tests all node pairs instead (validation);
* an edge is kept when the segment enters no polygon's interior: a bounding-box broad phase,
  then Cyrus-Beck clipping against every nearby polygon, vectorised with numpy. The bounds
  box is convex, so a segment between two in-bounds nodes never leaves it;
* Dijkstra (``heapq``) on the kept edges.

In the upper problem a start or goal within ``delta`` of an obstacle (e.g. tangent to it)
lies inside a circumscribed polygon; its edges skip the tangency test and, for the polygons
containing it, the exact segment distance to the rectangle (``>= r``) replaces the polygon
test.

Accuracy. With ``D = (pi/2) / arc_segments`` the angle per chord, the polygons lie between
the rectangle grown by ``r cos(D/2)`` and by ``r / cos(D/2)``, and a path wrapping a total
turning angle ``T`` (radians) around corners has ``upper - lower ~ r * T * D**2 / 8``; for
the default (``arc_segments = 32``, ``D = 2.8 deg``) that is ``3e-4 * r * T``: a relative gap
of a few 1e-6 on the project's terrains. The gap is measured, not assumed: every result
carries both bounds. The bounds tighten monotonically when ``arc_segments`` is multiplied by
an integer (the coarse polygons' vertices or tangent points are among the fine ones', so the
inscribed polygons grow and the circumscribed ones shrink). A passage narrower than
``2 r`` is closed in both problems when the walls meet side to side; one between two corner
arcs may be open for the lower problem only, in which case the gap says so (or, if only the
lower problem is connected, :class:`NoPathError` explains it). Arcs of radius below
``1e-6 * L`` get a single chord (error below ~1e-7 L per corner; it keeps tiny chords out of
the numerics).

Cost: ``O(M^2 K)`` candidate edges for M rectangles and ``K = 4 * arc_segments`` vertices
each, every one tested against the polygons near it. Measured on this 2-core machine: the
project's terrains (12-30 rectangles) take 0.05-0.5 s; 100 maze walls about 2 s; 200
scattered boxes about 10 s.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles, point_distances, segment_distances

__all__ = [
    "DEFAULT_ARC_SEGMENTS",
    "NoPathError",
    "OptimalPath",
    "circumscribed_polygons",
    "gap_percent",
    "inscribed_polygons",
    "shortest_path",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Chords per quarter-circle corner arc used by :func:`shortest_path` unless told otherwise.
DEFAULT_ARC_SEGMENTS = 32
#: Outward offset of the upper-bound polygons, relative to the bounds' larger side.
_REL_OFFSET = 1e-8
#: Arcs of radius below this (relative to L) get one chord (their error is below ~1e-7 L).
_MIN_ARC = 1e-6
#: Relative gap above which the upper problem is solved again without the offset.
_RETRY_GAP = 1e-3
#: Numerical tolerance of the polygon tests (interior depth, bounds), relative likewise.
_REL_TOL = 1e-11
#: Angular leniency of the tangency filter, radians (a lenient filter only adds candidates).
_TANGENT_EPS = 1e-7
#: Elements per block in the all-pairs and segment-polygon passes (bounds memory use).
_BLOCK = 1 << 21

# Local corner signs counter-clockwise from (+hx, +hy), and the start angle of each arc.
_CORNER_SIGNS = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
_CORNER_START = np.array([0.0, 0.5, 1.0, 1.5]) * np.pi


class NoPathError(ValueError):
    """The world has no collision-free path from start to goal (the message says why)."""


@dataclass(frozen=True, eq=False)
class OptimalPath:
    """Bracketed optimum of one world.

    Attributes:
        lower: length of the shortest path among the inscribed polygons (<= true optimum).
        upper: length of :attr:`path` (>= true optimum), world units.
        path: (L, 2) upper-bound path, start to goal, collision-free for the disc (see
            :attr:`certified`).
        lower_path: (L', 2) the lower-bound path (it may graze the true obstacles).
        clearance: least exact distance from :attr:`path` to a rectangle minus the radius
            (``inf`` without rectangles); >= 0 unless the only way is a passage exactly
            ``2 r`` wide, where it may be about -1e-11 * L (rounding).
        arc_segments: chords per quarter-circle arc used.
        nodes: graph nodes of the upper-bound problem (start and goal included).
        edges: collision-free graph edges of the upper-bound problem.
        seconds: wall time of :func:`shortest_path`.
        world_name: name of the world solved.
    """

    lower: float
    upper: float
    path: FloatArray
    lower_path: FloatArray
    clearance: float
    arc_segments: int
    nodes: int
    edges: int
    seconds: float
    world_name: str

    @property
    def length(self) -> float:
        """Length of :attr:`path` (the upper bound)."""
        return self.upper

    @property
    def certified(self) -> bool:
        """Whether :attr:`path` passes the exact check (distance >= radius everywhere)."""
        return self.clearance >= 0.0

    @property
    def rel_gap(self) -> float:
        """``(upper - lower) / upper``, the optimum's relative uncertainty (0 if upper is 0)."""
        return (self.upper - self.lower) / self.upper if self.upper > 0.0 else 0.0


def gap_percent(length: float, optimum: OptimalPath) -> float:
    """Optimality gap of a path of ``length``: ``100 * (length - optimum.lower) / optimum.lower``.

    The lower bound is used because it is certain (``lower <= optimum``): the figure is never
    below the true gap ``100 * (length - optimum) / optimum``, so no planner is flattered and a
    valid path never gets a negative gap; it exceeds the true gap by at most
    ``100 * (length / lower) * rel_gap`` percentage points (a few 1e-4 on the project's
    terrains). Measured against ``upper`` instead, a path within the bracket could show a
    negative gap. A world whose start equals its goal has ``lower == 0``: the gap is then 0
    for a zero-length path and ``inf`` otherwise.

    Raises:
        ValueError: ``length`` is negative or not finite.
    """
    value = float(length)
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"gap_percent: length must be finite and >= 0, got {length!r}")
    if optimum.lower <= 0.0:
        return 0.0 if value == 0.0 else math.inf
    return 100.0 * (value - optimum.lower) / optimum.lower


# --------------------------------------------------------------------------- polygons


def _grown_polygons(obs: Obstacles, vertex_radius: float, angles: FloatArray) -> FloatArray:
    """Vertices of every rectangle's grown polygon, counter-clockwise.

    Each corner contributes the points ``corner + vertex_radius * (cos a, sin a)`` for the
    arc angles ``a = start_of_corner + angles`` (local frame, then rotated and translated).

    Args:
        obs: M rectangles.
        vertex_radius: distance of the vertices from their corner, world units.
        angles: (J,) offsets in [0, pi/2] within each corner's quarter, radians.

    Returns:
        (M, 4 J, 2) world vertices.
    """
    phi = _CORNER_START[:, None] + angles[None, :]  # (4, J)
    arc = vertex_radius * np.stack([np.cos(phi), np.sin(phi)], axis=-1)  # (4, J, 2)
    local = _CORNER_SIGNS[None, :, None, :] * obs.half_sizes[:, None, None, :] + arc[None]
    local = local.reshape(len(obs), 4 * angles.size, 2)  # (M, 4J, 2)
    c, s = obs.cos[:, None], obs.sin[:, None]
    x = c * local[..., 0] - s * local[..., 1]
    y = s * local[..., 0] + c * local[..., 1]
    return np.stack([x, y], axis=-1) + obs.centers[:, None, :]


def _arc_layout(kind: str, radius: float, arc_segments: int) -> tuple[float, FloatArray]:
    """Vertex distance from the corner and (J,) vertex angles within each quarter."""
    step = 0.5 * np.pi / arc_segments
    if kind == "inscribed":
        if radius == 0.0:
            return 0.0, np.zeros(1)
        return radius, np.linspace(0.0, 0.5 * np.pi, arc_segments + 1)
    return radius / math.cos(0.5 * step), (np.arange(arc_segments) + 0.5) * step


def inscribed_polygons(obs: Obstacles, radius: float, arc_segments: int) -> FloatArray:
    """(M, K, 2) polygons inside the rectangles grown by ``radius`` (vertices on the arcs).

    ``K = 4 (arc_segments + 1)``, or 4 (the corners) when ``radius == 0``; counter-clockwise.
    """
    return _grown_polygons(obs, *_arc_layout("inscribed", radius, arc_segments))


def circumscribed_polygons(obs: Obstacles, radius: float, arc_segments: int) -> FloatArray:
    """(M, 4 arc_segments, 2) polygons containing the rectangles grown by ``radius`` (> 0).

    Edges are tangent to each corner circle at angles ``k * D`` (``D = (pi/2)/arc_segments``);
    the first and last are the offset sides, so the vertices sit at ``radius / cos(D/2)`` from
    the corner at angles ``(k + 1/2) D``; counter-clockwise.
    """
    return _grown_polygons(obs, *_arc_layout("circumscribed", radius, arc_segments))


def _half_planes(polygons: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Outward unit edge normals (M, K, 2) and offsets (M, K) of counter-clockwise polygons.

    The interior is ``{p : normals[m] @ p < offsets[m]}`` (all K inequalities).
    """
    edge = np.roll(polygons, -1, axis=1) - polygons
    normal = np.stack([edge[..., 1], -edge[..., 0]], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return normal, np.einsum("mkd,mkd->mk", normal, polygons)


@dataclass(frozen=True, eq=False)
class _PolygonSet:
    """Grown rectangles as convex polygons: half-planes, bounding boxes, edge directions.

    Edge ``j`` of polygon ``m`` points at angle ``turn[m] + pattern[j]``: the arc chords and
    sides of a grown rectangle point in directions fixed by its rotation alone (not its size),
    so one increasing ``pattern`` (K,), measured on a clean unit template, serves all.
    """

    vertices: FloatArray  # (M, K, 2)
    nx: FloatArray  # (M, K) outward unit edge normals, x
    ny: FloatArray  # (M, K) and y
    offsets: FloatArray  # (M, K)
    frames: Obstacles  # the rectangles, for their local frames (see ``_local``)
    reach: FloatArray  # (M, 2) local half-extent of the polygons' bounding boxes
    box_lo: FloatArray  # (M, 2) world bounding box of each polygon, low corner
    box_hi: FloatArray  # (M, 2) and high corner
    pattern: FloatArray  # (K,)
    turn: FloatArray  # (M,)

    @classmethod
    def build(cls, obs: Obstacles, kind: str, radius: float, arc_segments: int) -> _PolygonSet:
        """Polygons of ``kind`` ("inscribed" or "circumscribed") around ``obs`` grown by radius."""
        vertex_radius, angles = _arc_layout(kind, radius, arc_segments)
        vertices = _grown_polygons(obs, vertex_radius, angles)
        unit = Obstacles(np.zeros((1, 2)), np.ones((1, 2)), np.zeros(1))
        template = _grown_polygons(unit, 1.0 if vertex_radius > 0.0 else 0.0, angles)[0]
        edge = np.roll(template, -1, axis=0) - template
        angle = np.arctan2(edge[:, 1], edge[:, 0])
        pattern = np.mod(angle - angle[0], 2.0 * np.pi)
        pattern[0] = 0.0
        normals, offsets = _half_planes(vertices)
        reach = (obs.half_sizes + vertex_radius) * (1.0 + 1e-9) + 1e-300
        slack = 1e-9 * np.abs(vertices).max(axis=(1, 2))[:, None] if len(obs) else 0.0
        return cls(
            vertices,
            normals[..., 0].copy(),
            normals[..., 1].copy(),
            offsets,
            obs,
            reach,
            vertices.min(axis=1) - slack,
            vertices.max(axis=1) + slack,
            np.maximum.accumulate(pattern),
            obs.rotations + angle[0],
        )

    def __len__(self) -> int:
        return int(self.vertices.shape[0])

    def _local(self, points: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(P, M) local coordinates ``R(-theta_m) (p - c_m)`` of (P, 2) world points."""
        f = self.frames
        dx = points[:, 0, None] - f.centers[:, 0]
        dy = points[:, 1, None] - f.centers[:, 1]
        return f.cos * dx + f.sin * dy, f.cos * dy - f.sin * dx

    def depths(self, points: FloatArray, exclude: IntArray | None = None) -> FloatArray:
        """Signed depth ``max_k(n_k . p - c_k)`` of points in the polygons.

        Negative inside (minus the distance to the boundary along the worst edge), positive
        outside; ``inf`` where the point is outside the polygon's bounding box (not computed).

        Args:
            points: (P, 2).
            exclude: optional (P,) polygon index to ignore per point (its own polygon).

        Returns:
            (P, M) depths, or with ``exclude`` the (P,) least depth over the other polygons.
        """
        out = np.full((points.shape[0], len(self)), np.inf)
        if out.size:
            x, y = self._local(points)  # (P, M)
            near = (np.abs(x) <= self.reach[:, 0]) & (np.abs(y) <= self.reach[:, 1])
            pi, mi = np.nonzero(near)
            chunk = max(1, _BLOCK // self.offsets.shape[1])
            for i in range(0, pi.size, chunk):
                p, m = pi[i : i + chunk], mi[i : i + chunk]
                px, py = points[p, 0, None], points[p, 1, None]
                d = self.nx[m] * px + self.ny[m] * py - self.offsets[m]
                out[p, m] = d.max(axis=1)
        if exclude is None:
            return out
        out[np.arange(points.shape[0]), exclude] = np.inf
        return out.min(axis=1) if out.shape[1] else np.full(points.shape[0], np.inf)

    def penetrating(self, a: FloatArray, b: FloatArray, tol: float) -> tuple[IntArray, IntArray]:
        """Pairs ``(s, m)`` where segment ``a[s] -> b[s]`` enters polygon m shrunk by ``tol``.

        Broad phase, per block of segments: world bounding boxes, then the polygon's local
        bounding box (separating axes: the box axes and the segment normal); narrow phase:
        Cyrus-Beck clipping of the parametrised segment against the K shrunk half-planes.

        Returns:
            ``(s_idx, m_idx)``, two (H,) index arrays of the hits.
        """
        s_count, m_count = a.shape[0], len(self)
        hits_s: list[IntArray] = [np.zeros(0, dtype=np.int64)]
        hits_m: list[IntArray] = [np.zeros(0, dtype=np.int64)]
        if m_count == 0:
            return hits_s[0], hits_m[0]
        f = self.frames
        k = self.offsets.shape[1]
        rows = max(1, _BLOCK // (4 * m_count))
        for s0 in range(0, s_count, rows):
            a_blk, b_blk = a[s0 : s0 + rows], b[s0 : s0 + rows]
            lo, hi = np.minimum(a_blk, b_blk), np.maximum(a_blk, b_blk)
            near = (lo[:, None, 0] <= self.box_hi[:, 0]) & (hi[:, None, 0] >= self.box_lo[:, 0])
            near &= (lo[:, None, 1] <= self.box_hi[:, 1]) & (hi[:, None, 1] >= self.box_lo[:, 1])
            si, mi = np.nonzero(near)
            si += s0
            c, sn = f.cos[mi], f.sin[mi]
            rel_a = a[si] - f.centers[mi]
            rel_b = b[si] - f.centers[mi]
            ax = c * rel_a[:, 0] + sn * rel_a[:, 1]
            ay = c * rel_a[:, 1] - sn * rel_a[:, 0]
            bx = c * rel_b[:, 0] + sn * rel_b[:, 1]
            by = c * rel_b[:, 1] - sn * rel_b[:, 0]
            hx, hy = self.reach[mi, 0], self.reach[mi, 1]
            dx, dy = bx - ax, by - ay
            ok = (np.minimum(ax, bx) <= hx) & (np.maximum(ax, bx) >= -hx)
            ok &= (np.minimum(ay, by) <= hy) & (np.maximum(ay, by) >= -hy)
            ok &= np.abs(dx * ay - dy * ax) <= np.abs(dx) * hy + np.abs(dy) * hx
            si, mi = si[ok], mi[ok]
            chunk = max(1, _BLOCK // k)
            for i in range(0, si.size, chunk):
                sc, mc = si[i : i + chunk], mi[i : i + chunk]
                nx, ny = self.nx[mc], self.ny[mc]  # (P, K)
                start, delta = a[sc], b[sc] - a[sc]
                num = self.offsets[mc] - tol - (nx * start[:, 0, None] + ny * start[:, 1, None])
                den = nx * delta[:, 0, None] + ny * delta[:, 1, None]
                with np.errstate(divide="ignore", invalid="ignore"):
                    ratio = num / den
                t_lo = np.where(den < 0.0, ratio, 0.0).max(axis=1).clip(min=0.0)
                t_hi = np.where(den > 0.0, ratio, 1.0).min(axis=1).clip(max=1.0)
                blocked = ((den == 0.0) & (num <= 0.0)).any(axis=1)
                enters = (t_lo < t_hi) & ~blocked
                hits_s.append(sc[enters])
                hits_m.append(mc[enters])
        return np.concatenate(hits_s), np.concatenate(hits_m)


# --------------------------------------------------------------------------- graph


@dataclass(frozen=True, eq=False)
class _Graph:
    """Nodes (start = 0, goal = 1, then polygon vertices) and collision-free edges."""

    points: FloatArray  # (N, 2)
    edges: IntArray  # (E, 2)
    lengths: FloatArray  # (E,)


@dataclass(frozen=True, eq=False)
class _Nodes:
    """Graph nodes: start (0), goal (1), then the usable polygon vertices.

    ``prev_pt``/``next_pt`` are each vertex's polygon neighbours (the point itself for the
    start and goal); ``prev_id``/``next_id`` their node indices (-1 if pruned or none);
    ``free`` marks nodes exempt from the tangency filter at their own end (the start and
    the goal, which are no polygon's vertex); a pair with a
    ``loose`` node (an end point inside an upper-bound polygon, from which no line is
    tangent to that polygon) skips the filter at both ends; ``node_of`` (M, K) maps polygon
    vertices to node indices (-1 if pruned).
    """

    points: FloatArray  # (N, 2)
    prev_pt: FloatArray  # (N, 2)
    next_pt: FloatArray  # (N, 2)
    prev_id: IntArray  # (N,)
    next_id: IntArray  # (N,)
    free: BoolArray  # (N,)
    loose: BoolArray  # (N,)
    node_of: IntArray  # (M, K)

    def tangent(self, i: IntArray, j: IntArray) -> BoolArray:
        """(C,) whether segment ``i -> j`` is a supporting line at both polygon ends.

        At a polygon vertex ``u`` the two polygon neighbours of ``u`` must not lie strictly
        on opposite sides of the line; a neighbour within ``_TANGENT_EPS`` radians of the
        line counts as on it (a lenient test only adds candidates); ``free`` nodes pass.
        """
        d = self.points[j] - self.points[i]
        dn = np.sqrt(np.einsum("cd,cd->c", d, d))
        ok = np.ones(i.shape, dtype=bool)
        for end in (i, j):
            pu = self.prev_pt[end] - self.points[end]
            nu = self.next_pt[end] - self.points[end]
            a = d[:, 0] * pu[:, 1] - d[:, 1] * pu[:, 0]
            b = d[:, 0] * nu[:, 1] - d[:, 1] * nu[:, 0]
            flat_a = np.abs(a) <= _TANGENT_EPS * dn * np.sqrt(np.einsum("cd,cd->c", pu, pu))
            flat_b = np.abs(b) <= _TANGENT_EPS * dn * np.sqrt(np.einsum("cd,cd->c", nu, nu))
            ok &= (a * b >= 0.0) | flat_a | flat_b | self.free[end]
        return ok | self.loose[i] | self.loose[j]


def _make_nodes(
    polys: _PolygonSet,
    start: FloatArray,
    goal: FloatArray,
    bounds: FloatArray,
    bounds_slack: float,
    tol: float,
    loose_ends: BoolArray,
) -> _Nodes:
    """Start, goal and the polygon vertices inside the bounds and not inside another polygon.

    A vertex on another polygon's boundary is kept and needs no special treatment: where a
    path bends at it, the obstacle blocking the shortcut is the corner of a polygon that
    has it as a vertex (an edge's interior, a half-plane locally, cannot block a bend of
    less than 180 degrees without containing one of the path's segments), so that
    polygon's copy of the node passes the tangency filter.
    """
    m_count = len(polys)
    k = polys.vertices.shape[1] if m_count else 0
    verts = polys.vertices.reshape(-1, 2)
    owner = np.repeat(np.arange(m_count), k)
    lo, hi = bounds[:2] - bounds_slack, bounds[2:] + bounds_slack
    keep = np.all((verts >= lo) & (verts <= hi), axis=1)
    depth = polys.depths(verts, exclude=owner)  # (V,)
    keep &= depth >= -tol
    node_of = np.full(m_count * k, -1, dtype=np.int64)
    node_of[keep] = 2 + np.arange(int(keep.sum()))
    node_of = node_of.reshape(m_count, k)
    prev_id = np.roll(node_of, 1, axis=1).reshape(-1)[keep]
    next_id = np.roll(node_of, -1, axis=1).reshape(-1)[keep]
    prev_pt = np.roll(polys.vertices, 1, axis=1).reshape(-1, 2)[keep]
    next_pt = np.roll(polys.vertices, -1, axis=1).reshape(-1, 2)[keep]
    ends = np.stack([start, goal])
    none = np.full(2, -1, dtype=np.int64)
    return _Nodes(
        points=np.concatenate([ends, verts[keep]]),
        prev_pt=np.concatenate([ends, prev_pt]),
        next_pt=np.concatenate([ends, next_pt]),
        prev_id=np.concatenate([none, prev_id]),
        next_id=np.concatenate([none, next_id]),
        free=np.concatenate([np.ones(2, dtype=bool), np.zeros(int(keep.sum()), dtype=bool)]),
        loose=np.concatenate([loose_ends, np.zeros(int(keep.sum()), dtype=bool)]),
        node_of=node_of,
    )


def _bitangent_vertices(polys: _PolygonSet) -> Iterator[IntArray]:
    """Blocks of (C, 4) rows ``(p, u, q, v)``: vertex ``u`` of polygon ``p`` and ``v`` of
    ``q > p`` whose line may be a common supporting line (a superset of every bitangent).

    A supporting line of direction ``phi`` touches polygon ``m`` (on its left) at the one
    vertex whose incoming and outgoing edge directions enclose ``phi``. For each polygon pair
    and each relative orientation (both polygons on the same side, or on opposite sides), the
    directions where either polygon's touching vertex changes (its edge directions) split the
    circle into at most 2 K arcs; on each arc the touching pair ``(u, v)`` is fixed, and a
    bitangent of that direction can only join that pair. So the candidates are one pair per
    arc, the pair just after each breakpoint: O(M^2 K) instead of all (M K)^2 vertex pairs.
    """
    m_count, k = polys.vertices.shape[:2]
    pattern, offsets = polys.pattern, polys.turn
    two_pi = 2.0 * np.pi
    p_all, q_all = np.triu_indices(m_count, 1)
    rows = max(1, _BLOCK // (8 * k))
    after = np.arange(1, k + 1)  # vertex just after each breakpoint (edge direction)
    for i0 in range(0, p_all.size, rows):
        p, q = p_all[i0 : i0 + rows], q_all[i0 : i0 + rows]
        pp = np.broadcast_to(p[:, None], (p.size, 2 * k))
        qq = np.broadcast_to(q[:, None], (p.size, 2 * k))
        for flip in (0.0, np.pi):
            delta = np.mod(offsets[q] - offsets[p] - flip, two_pi)[:, None]  # (B, 1)
            # Just after p's breakpoint j: u = j + 1, v = q's vertex there (and vice versa).
            v_at_p = np.searchsorted(pattern, np.mod(pattern - delta, two_pi), side="right")
            u_at_q = np.searchsorted(pattern, np.mod(pattern + delta, two_pi), side="right")
            u = np.concatenate([np.broadcast_to(after, u_at_q.shape), u_at_q], axis=1) % k
            v = np.concatenate([v_at_p, np.broadcast_to(after, v_at_p.shape)], axis=1) % k
            yield np.stack([pp, u, qq, v], axis=-1).reshape(-1, 4)


def _tangent_unique(nodes: _Nodes, i: IntArray, j: IntArray) -> IntArray:
    """(C, 2) unique pairs ``(min, max)`` of ``i, j`` that pass the tangency filter.

    Pairs with a -1 entry (a pruned vertex) or joining a node to itself are dropped.
    """
    keep = (i >= 0) & (j >= 0) & (i != j)
    i, j = i[keep], j[keep]
    ok = nodes.tangent(i, j)
    lo, hi = np.minimum(i[ok], j[ok]), np.maximum(i[ok], j[ok])
    n = nodes.points.shape[0]
    key = np.unique(lo * n + hi)
    return np.stack([key // n, key % n], axis=1)


def _candidate_pairs(nodes: _Nodes, polys: _PolygonSet, exhaustive: bool) -> IntArray:
    """(C, 2) node pairs ``i < j`` passing the tangency filter (the possible path segments).

    ``exhaustive`` tests every node pair (O(N^2), for validation); otherwise the candidates
    are the polygon edges, the :func:`_bitangent_vertices`, every pair with a ``free`` node,
    and the polygon neighbours of every surviving pair's ends (which covers collinear ties).
    """
    n = nodes.points.shape[0]
    if exhaustive:
        rows = max(1, _BLOCK // max(1, n))
        found: list[IntArray] = []
        for i0 in range(0, n, rows):
            ii = np.repeat(np.arange(i0, min(n, i0 + rows)), n)
            jj = np.tile(np.arange(n), min(n, i0 + rows) - i0)
            sel = jj > ii
            ii, jj = ii[sel], jj[sel]
            ok = nodes.tangent(ii, jj)
            found.append(np.stack([ii[ok], jj[ok]], axis=1))
        return np.concatenate(found) if found else np.zeros((0, 2), dtype=np.int64)

    node_of = nodes.node_of
    following = np.roll(node_of, -1, axis=1).reshape(-1)  # polygon edges (j, j + 1)
    free = np.nonzero(nodes.free)[0]
    found = [
        _tangent_unique(nodes, node_of.reshape(-1), following),
        _tangent_unique(nodes, np.repeat(free, n), np.tile(np.arange(n), free.size)),
    ]
    for block in _bitangent_vertices(polys):
        found.append(
            _tangent_unique(
                nodes, node_of[block[:, 0], block[:, 1]], node_of[block[:, 2], block[:, 3]]
            )
        )
    pairs = np.concatenate(found)
    i, j = pairs[:, 0], pairs[:, 1]
    more_i = np.concatenate([i, nodes.prev_id[i], nodes.next_id[i], i, i])
    more_j = np.concatenate([j, j, j, nodes.prev_id[j], nodes.next_id[j]])
    return _tangent_unique(nodes, more_i, more_j)


def _build_graph(
    polys: _PolygonSet,
    start: FloatArray,
    goal: FloatArray,
    bounds: FloatArray,
    bounds_slack: float,
    tol: float,
    exact: tuple[Obstacles, float] | None,
    exhaustive: bool = False,
) -> _Graph:
    """Visibility graph of ``start``, ``goal`` and the usable polygon vertices.

    Args:
        polys: M convex counter-clockwise polygons (the obstacles of this problem).
        start, goal: (2,) points.
        bounds: (4,) ``xmin, ymin, xmax, ymax``; vertices farther than ``bounds_slack``
            outside are dropped.
        tol: interior tolerance: a node or segment is blocked by a polygon only when it
            reaches deeper than ``tol`` inside it.
        exact: for the upper problem, ``(rectangles, radius)``: an edge at the start or goal
            is not tested against a polygon that contains that end point (the circumscribed
            polygons reach slightly beyond the true obstacles); the exact segment distance
            to those rectangles decides instead.
        exhaustive: test every node pair instead of the bitangent candidates.
    """
    ends = np.stack([start, goal])
    contains = polys.depths(ends) < -tol  # (2, M): end point inside a polygon
    loose = contains.any(axis=1) if exact is not None else np.zeros(2, dtype=bool)
    nodes = _make_nodes(polys, start, goal, bounds, bounds_slack, tol, loose)
    points = nodes.points
    pairs = _candidate_pairs(nodes, polys, exhaustive)
    a, b = points[pairs[:, 0]], points[pairs[:, 1]]
    hit_s, hit_m = polys.penetrating(a, b, tol)
    exempt = np.zeros(hit_s.shape, dtype=bool)
    if exact is not None:
        # An edge at an end point inside a circumscribed polygon is judged by the exact
        # distance to that rectangle instead (the polygon reaches beyond the obstacle).
        from_start = pairs[hit_s, 0] == 0
        from_goal = (pairs[hit_s, 0] == 1) | (pairs[hit_s, 1] == 1)
        exempt = (from_start & contains[0, hit_m]) | (from_goal & contains[1, hit_m])
    valid = np.ones(pairs.shape[0], dtype=bool)
    valid[hit_s[~exempt]] = False
    if exact is not None and np.any(exempt):
        rects, radius = exact
        es, em = hit_s[exempt], hit_m[exempt]
        dist = segment_distances(a[es], b[es], rects)[np.arange(es.size), em]
        valid[es[dist < radius]] = False
    pairs = pairs[valid]
    lengths = np.linalg.norm(points[pairs[:, 1]] - points[pairs[:, 0]], axis=1)
    return _Graph(points, pairs, lengths)


def _dijkstra(graph: _Graph) -> tuple[float, IntArray] | None:
    """Shortest path from node 0 to node 1; ``(length, node indices)`` or ``None``."""
    n = graph.points.shape[0]
    src = np.concatenate([graph.edges[:, 0], graph.edges[:, 1]])
    dst = np.concatenate([graph.edges[:, 1], graph.edges[:, 0]])
    weight = np.concatenate([graph.lengths, graph.lengths])
    order = np.argsort(src, kind="stable")
    dst_l, w_l = dst[order].tolist(), weight[order].tolist()
    indptr = np.concatenate([[0], np.cumsum(np.bincount(src, minlength=n))]).tolist()
    dist = [math.inf] * n
    parent = [-1] * n
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        du, u = heapq.heappop(heap)
        if du > dist[u]:
            continue
        if u == 1:
            break
        for e in range(indptr[u], indptr[u + 1]):
            v, dv = dst_l[e], du + w_l[e]
            if dv < dist[v]:
                dist[v] = dv
                parent[v] = u
                heapq.heappush(heap, (dv, v))
    if not math.isfinite(dist[1]):
        return None
    chain = [1]
    while chain[-1] != 0:
        chain.append(parent[chain[-1]])
    return dist[1], np.array(chain[::-1], dtype=np.int64)


# --------------------------------------------------------------------------- public


def _world_arrays(world: Any) -> tuple[str, Obstacles, float, FloatArray, FloatArray, FloatArray]:
    name = str(getattr(world, "name", "<world>"))
    obs = world.obstacles
    radius = float(world.robot_radius)
    start = np.asarray(world.start, dtype=np.float64).reshape(2)
    goal = np.asarray(world.goal, dtype=np.float64).reshape(2)
    bounds = np.asarray(world.bounds, dtype=np.float64).reshape(4)
    if not (math.isfinite(radius) and radius >= 0.0):
        raise ValueError(f"world {name!r}: robot_radius must be finite and >= 0, got {radius}")
    if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
        raise ValueError(
            f"world {name!r}: bounds must satisfy xmin < xmax, ymin < ymax, got "
            f"{tuple(bounds.tolist())}"
        )
    return name, obs, radius, start, goal, bounds


def _check_endpoint(
    name: str, what: str, p: FloatArray, obs: Obstacles, radius: float, bounds: FloatArray
) -> None:
    if not (np.all(p >= bounds[:2]) and np.all(p <= bounds[2:])):
        raise NoPathError(
            f"world {name!r}: {what} {tuple(p.tolist())} is outside the bounds "
            f"{tuple(bounds.tolist())}"
        )
    if len(obs):
        dist = point_distances(p[None], obs)[0]
        worst = int(np.argmin(dist))
        if dist[worst] < radius:
            raise NoPathError(
                f"world {name!r}: {what} {tuple(p.tolist())} collides with rectangles[{worst}] "
                f"(distance {dist[worst]:.6g} < robot_radius {radius:g})"
            )


def shortest_path(
    world: Any, *, arc_segments: int = DEFAULT_ARC_SEGMENTS, exhaustive: bool = False
) -> OptimalPath:
    """Bracket the length of the shortest collision-free path of ``world``'s disc.

    Args:
        world: a :class:`impso_ompl.world.World` (anything with ``name``, ``bounds``,
            ``robot_radius``, ``start``, ``goal`` and ``obstacles``).
        arc_segments: chords per quarter-circle corner arc (>= 1); the gap shrinks as its
            inverse square (module docstring).
        exhaustive: test every node pair as a possible edge instead of the bitangent
            candidates only (O(N^2) node pairs; same result, for validation).

    Returns:
        An :class:`OptimalPath` with ``lower <= optimum <= upper`` and the upper path.

    Raises:
        NoPathError: the start or goal is invalid, or no path connects them (the message
            names the world).
        ValueError: ``arc_segments`` < 1, or a malformed world.
    """
    t0 = time.perf_counter()
    if (
        isinstance(arc_segments, bool)
        or not isinstance(arc_segments, (int, np.integer))
        or arc_segments < 1
    ):
        raise ValueError(
            f"shortest_path: arc_segments must be an integer >= 1, got {arc_segments!r}"
        )
    arc_segments = int(arc_segments)
    name, obs, radius, start, goal, bounds = _world_arrays(world)
    _check_endpoint(name, "start", start, obs, radius, bounds)
    _check_endpoint(name, "goal", goal, obs, radius, bounds)
    scale = float(max(bounds[2] - bounds[0], bounds[3] - bounds[1]))
    tol, offset = _REL_TOL * scale, _REL_OFFSET * scale

    def chords(rho: float) -> int:  # arcs far below the map's scale: one chord is plenty
        return arc_segments if rho >= _MIN_ARC * scale else 1

    lower_set = _PolygonSet.build(obs, "inscribed", radius, chords(radius))
    lower_graph = _build_graph(
        lower_set, start, goal, bounds, tol, tol, exact=None, exhaustive=exhaustive
    )
    lower = _dijkstra(lower_graph)
    if lower is None:
        raise NoPathError(
            f"world {name!r}: the goal {tuple(goal.tolist())} cannot be reached from the start "
            f"{tuple(start.tolist())} by a disc of radius {radius:g}"
        )
    best: tuple[float, _Graph, tuple[float, IntArray]] | None = None
    for margin in (offset, 0.0):
        if best is not None and best[2][0] - lower[0] <= _RETRY_GAP * best[2][0]:
            break  # tight enough: no passage of width ~2 r is needed
        rho = radius + margin
        upper_set = _PolygonSet.build(obs, "circumscribed", rho, chords(rho))
        graph = _build_graph(
            upper_set, start, goal, bounds, 0.0, tol, exact=(obs, radius), exhaustive=exhaustive
        )
        found = _dijkstra(graph)
        if found is not None and (best is None or found[0] < best[2][0]):
            best = (margin, graph, found)
    upper = None if best is None else best[2]
    if upper is None:
        raise NoPathError(
            f"world {name!r}: every path found for a disc of radius {radius:g} passes a "
            f"passage too tight to certify (lower bound {lower[0]:.9g}); none keeps clear of "
            f"the circumscribed polygons with arc_segments={arc_segments}: increase "
            f"arc_segments"
        )
    margin, upper_graph, _ = best
    path = upper_graph.points[upper[1]]
    clearance = _clearance(path, obs, radius)
    # With the margin the path clears by construction; without it (a passage exactly 2 r
    # wide) rounding may leave it short by about ``tol``. Anything worse is a bug.
    if not (
        np.all((path >= bounds[:2]) & (path <= bounds[2:]))
        and clearance >= (0.0 if margin > 0.0 else -10.0 * tol)
    ):
        raise RuntimeError(
            f"world {name!r}: internal error, the upper-bound path fails the exact collision "
            f"check (clearance {clearance:.3g}, margin {margin:.3g})"
        )
    return OptimalPath(
        lower=float(lower[0]),
        upper=float(upper[0]),
        path=path,
        lower_path=lower_graph.points[lower[1]],
        clearance=clearance,
        arc_segments=arc_segments,
        nodes=int(upper_graph.points.shape[0]),
        edges=int(upper_graph.edges.shape[0]),
        seconds=time.perf_counter() - t0,
        world_name=name,
    )


def _clearance(path: FloatArray, obs: Obstacles, radius: float) -> float:
    """Least exact distance from the (L, 2) path's segments to a rectangle, minus ``radius``."""
    if len(obs) == 0:
        return math.inf
    a, b = (path[:-1], path[1:]) if path.shape[0] > 1 else (path, path)
    return float(segment_distances(a, b, obs).min()) - radius
