"""Grown rectangles as convex polygons, and the exact segment test against them.

A rectangle grown by a radius ``rho`` (the Minkowski sum with a disc) is a rounded rectangle;
it is bracketed by two convex polygons whose vertices sit on circles about the rectangle's
corners: the inscribed one (vertices on the arcs) and the circumscribed one (edges tangent to
the arcs). :class:`PolygonSet` holds one such polygon per rectangle with what the search needs:
half-planes, bounding boxes and circles, and an ``shapely.STRtree`` over the boxes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Elements per block of the pairwise passes (bounds the temporaries' memory).
BLOCK = 1 << 20
#: Pairs from which :meth:`PolygonSet.tangent_vertices` searches windows instead of scanning.
_WINDOW_MIN_PAIRS = 128
#: Half-width (edges) of that window about each guessed tangent vertex.
_WINDOW = 3

# Local corner signs counter-clockwise from (+hx, +hy), and the start angle of each arc.
_CORNER_SIGNS = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
_CORNER_START = np.array([0.0, 0.5, 1.0, 1.5]) * np.pi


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

    Edge ``k`` runs from vertex ``k`` to ``k + 1``; the interior is
    ``{p : normals[m] @ p < offsets[m]}`` (all K inequalities).
    """
    edge = np.roll(polygons, -1, axis=1) - polygons
    normal = np.stack([edge[..., 1], -edge[..., 0]], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return normal, np.einsum("mkd,mkd->mk", normal, polygons)


@dataclass(frozen=True, eq=False)
class PolygonSet:
    """One convex counter-clockwise polygon per rectangle (the obstacles of one problem).

    A segment is *blocked* by polygon ``m`` when it enters the polygon shrunk by ``shrink``
    (every half-plane moved inwards by that distance): touching, and entering less deeply,
    are allowed. That is the tangency rule of the problem, made robust to rounding.
    """

    vertices: FloatArray  # (M, K, 2)
    nx: FloatArray  # (M, K) outward unit edge normals, x
    ny: FloatArray  # (M, K) and y
    offsets: FloatArray  # (M, K) half-plane offsets (unshrunk)
    shrink: float  # inward offset of the blocking test, world units
    frames: Obstacles  # the rectangles, for their local frames
    reach: FloatArray  # (M, 2) local half-extent of the polygons' bounding boxes
    prev_dir: FloatArray  # (M, K, 2) unit vectors from each vertex to the previous one
    next_dir: FloatArray  # (M, K, 2) and to the next one
    normal_angles: FloatArray  # (K,) increasing local-frame angles of the edge normals
    centers: FloatArray  # (M, 2) bounding circle centres (the rectangles' centres)
    radii: FloatArray  # (M,) bounding circle radii
    box_lo: FloatArray  # (M, 2) the polygons' world bounding boxes (slightly grown)
    box_hi: FloatArray  # (M, 2)
    tree: shapely.STRtree  # over those boxes

    @classmethod
    def build(
        cls, obs: Obstacles, kind: str, radius: float, arc_segments: int, shrink: float
    ) -> PolygonSet:
        """Polygons of ``kind`` ("inscribed" or "circumscribed") around ``obs`` grown by
        ``radius``, blocking segments that enter them deeper than ``shrink``."""
        vertex_radius, angles = _arc_layout(kind, radius, arc_segments)
        vertices = _grown_polygons(obs, vertex_radius, angles)
        normals, offsets = _half_planes(vertices)
        reach = (obs.half_sizes + vertex_radius) * (1.0 + 1e-9) + 1e-300
        radii = np.hypot(reach[:, 0], reach[:, 1]) if len(obs) else np.zeros(0)
        lo, hi = vertices.min(axis=1), vertices.max(axis=1)
        slack = 1e-9 * np.abs(vertices).max(axis=(1, 2))[:, None] if len(obs) else 0.0
        lo, hi = lo - slack, hi + slack
        boxes = shapely.box(*lo.T, *hi.T) if len(obs) else np.zeros(0)
        # the normals' angles do not depend on the rectangle's size; one of the arcs' size
        # keeps every edge resolved (a unit one under arcs of 1e98 has sides that round to
        # nothing, and arcs of 1e-21 on it have edges that do: NaN normals)
        side = 1.0 if 1e-3 <= vertex_radius <= 1.0 else vertex_radius
        unit = Obstacles(np.zeros((1, 2)), np.full((1, 2), side), np.zeros(1))
        template, _ = _half_planes(_grown_polygons(unit, vertex_radius, angles))
        normal_angles = np.unwrap(np.arctan2(template[0, :, 1], template[0, :, 0]))
        to_next = np.roll(vertices, -1, axis=1) - vertices
        to_next /= np.linalg.norm(to_next, axis=-1, keepdims=True)
        return cls(
            vertices=vertices,
            prev_dir=-np.roll(to_next, 1, axis=1),
            next_dir=to_next,
            nx=normals[..., 0].copy(),
            ny=normals[..., 1].copy(),
            offsets=offsets,
            shrink=float(shrink),
            frames=obs,
            reach=reach,
            normal_angles=normal_angles,
            centers=obs.centers,
            radii=radii,
            box_lo=lo,
            box_hi=hi,
            tree=shapely.STRtree(boxes),
        )

    def __len__(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def k(self) -> int:
        """Vertices per polygon."""
        return int(self.vertices.shape[1])

    def offset_vertices(self, distance: float) -> FloatArray:
        """(M, K, 2) vertices of the polygons with every edge moved inwards by ``distance``.

        Vertex ``k`` is where the moved edges ``k - 1`` and ``k`` meet:
        ``v - distance (n_{k-1} + n_k) / (1 + n_{k-1} . n_k)``.
        """
        n = np.stack([self.nx, self.ny], axis=-1)
        n_prev = np.roll(n, 1, axis=1)
        dot = np.einsum("mkd,mkd->mk", n, n_prev)
        return self.vertices - distance * (n + n_prev) / (1.0 + dot)[..., None]

    def inside(self, points: FloatArray) -> tuple[IntArray, IntArray]:
        """Pairs ``(p, m)``: point ``p`` lies inside polygon ``m`` shrunk by ``shrink``.

        Args:
            points: (P, 2).
        """
        p, m = self.tree.query(shapely.points(points), predicate="intersects")
        depth = (
            self.nx[m] * points[p, 0, None] + self.ny[m] * points[p, 1, None] - self.offsets[m]
        ).max(axis=1)
        keep = depth < -self.shrink
        return p[keep].astype(np.int64), m[keep].astype(np.int64)

    def tangent_vertices(self, points: FloatArray, m: IntArray) -> tuple[IntArray, FloatArray]:
        """The two tangent vertices of polygon ``m[i]`` seen from ``points[i]``, and a lower
        bound of the point's distance to the polygon.

        The edges facing the point (half-plane value ``> -shrink``: a point on an edge's
        line faces that edge) form one circular run; its ends are the tangent vertices: the
        first vertex of the run's first edge and the last vertex of its last edge. Many
        pairs: each end is guessed as the polygon's extreme vertex across the line from the
        point (twice refined), and the run's unique end searched among the edges about the
        guess; pairs where that fails, and few pairs, scan every edge.

        Args:
            points: (P, 2).
            m: (P,) polygon indices.

        Returns:
            (P, 2) vertex indices (run start, run end) and (P,) a lower bound of the largest
            half-plane value (negative inside).
        """
        if m.size < _WINDOW_MIN_PAIRS:
            return self._tangent_scan(points, m)
        tv = np.stack([self._run_end(points, m, -1), self._run_end(points, m, 1)], axis=1)
        k = self.k
        window = np.arange(-_WINDOW, _WINDOW)
        near = np.full(m.size, -np.inf)
        for side in (0, 1):
            edges = (tv[:, side, None] + window) % k  # (P, W): edge i's run test below
            hp = self._values(points, m, edges)
            face = hp > -self.shrink
            near = np.maximum(near, hp.max(axis=1))
            # run start: edge j faces, edge j - 1 not; run end: edge j - 1 faces, j not
            change = (face[:, 1:] & ~face[:, :-1]) if side == 0 else (~face[:, 1:] & face[:, :-1])
            found = change.any(axis=1)
            tv[:, side] = np.where(
                found, edges[:, 1:][np.arange(m.size), change.argmax(axis=1)], -1
            )
        bad = np.nonzero((tv < 0).any(axis=1))[0]
        if bad.size:
            tv[bad], near[bad] = self._tangent_scan(points[bad], m[bad])
        return tv, near

    def _run_end(self, points: FloatArray, m: IntArray, turn: int) -> IntArray:
        """Guess of a tangent vertex: the polygon's extreme vertex in the direction normal
        to the line from the point (``turn`` +1: the run end, -1: the run start), refined
        twice from the guessed vertex."""
        f = self.frames
        target = f.centers[m]
        for _ in range(3):
            d = points - target
            normal = np.stack([-turn * d[:, 1], turn * d[:, 0]], axis=1)  # d turned +-90 deg
            local = np.arctan2(normal[:, 1], normal[:, 0]) - f.rotations[m]
            a = self.normal_angles
            j = np.searchsorted(a, np.mod(local - a[0], 2.0 * np.pi) + a[0]) % self.k
            target = self.vertices[m, j]
        return j.astype(np.int64)

    def _values(self, points: FloatArray, m: IntArray, edges: IntArray) -> FloatArray:
        """(P, W) half-plane values of ``points[i]`` for edges ``edges[i]`` of polygon m[i]."""
        mm = m[:, None]
        hp = self.nx[mm, edges] * points[:, 0, None] + self.ny[mm, edges] * points[:, 1, None]
        return hp - self.offsets[mm, edges]

    def _tangent_scan(self, points: FloatArray, m: IntArray) -> tuple[IntArray, FloatArray]:
        """:meth:`tangent_vertices` by evaluating every edge (the exact largest value)."""
        hp = self.nx[m] * points[:, 0, None] + self.ny[m] * points[:, 1, None]
        hp -= self.offsets[m]  # (P, K)
        front = hp > -self.shrink
        before = np.roll(front, 1, axis=1)
        first = np.argmax(front & ~before, axis=1)
        last = np.argmax(~front & before, axis=1)
        return np.stack([first, last], axis=1), hp.max(axis=1)

    def near_segment(self, a: FloatArray, b: FloatArray, m: IntArray) -> BoolArray:
        """(P,) whether segment ``a[i] -> b[i]`` comes within polygon ``m[i]``'s bounding circle."""
        d = b - a
        w = self.centers[m] - a
        dd = np.einsum("pd,pd->p", d, d)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(dd > 0.0, np.einsum("pd,pd->p", w, d) / dd, 0.0).clip(0.0, 1.0)
        gap = w - t[:, None] * d
        return np.einsum("pd,pd->p", gap, gap) <= self.radii[m] ** 2

    def blocks(self, a: FloatArray, b: FloatArray, m: IntArray) -> BoolArray:
        """(P,) whether segment ``a[i] -> b[i]`` enters polygon ``m[i]`` shrunk by ``shrink``.

        Broad phase: the polygon's local bounding box (separating axes: the box axes and the
        segment normal); narrow phase: Cyrus-Beck clipping of the parametrised segment against
        the K shrunk half-planes. Pairs are processed in blocks of about :data:`BLOCK`
        elements.
        """
        out = np.zeros(m.shape, dtype=bool)
        rows = max(1, BLOCK // max(1, self.k))
        for i0 in range(0, m.size, rows):
            sl = slice(i0, i0 + rows)
            out[sl] = self._blocks(a[sl], b[sl], m[sl])
        return out

    def _blocks(self, a: FloatArray, b: FloatArray, m: IntArray) -> BoolArray:
        f = self.frames
        c, sn = f.cos[m], f.sin[m]
        rel_a, rel_b = a - f.centers[m], b - f.centers[m]
        ax = c * rel_a[:, 0] + sn * rel_a[:, 1]
        ay = c * rel_a[:, 1] - sn * rel_a[:, 0]
        bx = c * rel_b[:, 0] + sn * rel_b[:, 1]
        by = c * rel_b[:, 1] - sn * rel_b[:, 0]
        hx, hy = self.reach[m, 0], self.reach[m, 1]
        dx, dy = bx - ax, by - ay
        ok = (np.minimum(ax, bx) <= hx) & (np.maximum(ax, bx) >= -hx)
        ok &= (np.minimum(ay, by) <= hy) & (np.maximum(ay, by) >= -hy)
        ok &= np.abs(dx * ay - dy * ax) <= np.abs(dx) * hy + np.abs(dy) * hx
        out = np.zeros(m.shape, dtype=bool)
        idx = np.nonzero(ok)[0]
        mc = m[idx]
        nx, ny = self.nx[mc], self.ny[mc]  # (P, K)
        start, delta = a[idx], b[idx] - a[idx]
        num = self.offsets[mc] - self.shrink - (nx * start[:, 0, None] + ny * start[:, 1, None])
        den = nx * delta[:, 0, None] + ny * delta[:, 1, None]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # subnormal den:
            ratio = num / den  # +-inf, the right limit (the clip below takes it)
        t_lo = np.where(den < 0.0, ratio, 0.0).max(axis=1).clip(min=0.0)
        t_hi = np.where(den > 0.0, ratio, 1.0).min(axis=1).clip(max=1.0)
        parallel_out = ((den == 0.0) & (num <= 0.0)).any(axis=1)
        out[idx] = (t_lo < t_hi) & ~parallel_out
        return out
