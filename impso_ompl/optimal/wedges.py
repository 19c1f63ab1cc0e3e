"""Wedges of supporting directions at graph nodes, and the vectorised geometry on them.

A *wedge* is the set of directions within ``half`` radians of a unit ``axis`` from an
apex; :class:`Wedges` holds a batch of them (one per search state), :class:`Views` how
polygons look from their apexes (angular intervals between tangent vertices, distance
bounds). The functions here are the pure numpy pieces of
:mod:`impso_ompl.optimal.visibility`: the tangency test, wedge membership, interval
coverage, the quadrilaterals containing a cut wedge, and their separating-axis test against
boxes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from impso_ompl.optimal.free_space import Nodes

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Angular leniency of the tangency test, radians (a lenient filter only adds candidates).
TANGENT_EPS = 1e-7


def tangent(d: FloatArray, prev_dir: FloatArray, next_dir: FloatArray) -> BoolArray:
    """Whether the line along ``d`` through a vertex supports the vertex's polygon there.

    ``prev_dir``/``next_dir`` are the unit vectors from the vertex to its polygon
    neighbours; they must not lie strictly on opposite sides of the line, one within
    :data:`TANGENT_EPS` radians of it counting as on it. Zero vectors (an end point, which
    has no polygon) always pass. All arguments broadcast to (..., 2).
    """
    a = d[..., 0] * prev_dir[..., 1] - d[..., 1] * prev_dir[..., 0]
    b = d[..., 0] * next_dir[..., 1] - d[..., 1] * next_dir[..., 0]
    lenient = TANGENT_EPS * np.hypot(d[..., 0], d[..., 1])
    return (a * b >= 0.0) | (np.abs(a) <= lenient) | (np.abs(b) <= lenient)


def in_wedge(d: FloatArray, axis: FloatArray, half: FloatArray) -> BoolArray:
    """Whether directions ``d`` (..., 2) lie within ``half`` radians of ``axis`` (..., 2);
    a half-width of ``pi`` or more is the whole circle."""
    along = np.einsum("...d,...d->...", d, axis)
    across = np.abs(axis[..., 0] * d[..., 1] - axis[..., 1] * d[..., 0])
    slope = np.tan(np.minimum(half, 0.49 * math.pi))
    return (half >= math.pi) | ((along > 0.0) & (across <= slope * along))


def covered(seg: IntArray, lo: FloatArray, hi: FloatArray, half: FloatArray) -> BoolArray:
    """Per segment ``s``, whether its open intervals ``(lo[i], hi[i])`` (``seg[i] == s``)
    together cover ``[-half[s], half[s]]``; angles within ``(-4 pi, 4 pi)``.

    Returns:
        (S,) booleans, ``S = half.size``.
    """
    out = np.zeros(half.size, dtype=bool)
    h = half[seg]
    keep = (hi > -h) & (lo < h) & (lo < hi)
    seg, lo, hi, h = seg[keep], lo[keep], hi[keep], h[keep]
    if seg.size == 0:
        return out
    order = np.lexsort((lo, seg))
    seg, lo, hi, h = seg[order], lo[order], hi[order], h[order]
    shift = 16.0 * math.pi * seg  # separates the segments in one running maximum
    reach = np.maximum.accumulate(hi + shift) - shift
    first = np.concatenate([[True], seg[1:] != seg[:-1]])
    last = np.concatenate([seg[1:] != seg[:-1], [True]])
    out[seg[first]] = lo[first] < -h[first]
    out[seg[last]] &= reach[last] > h[last]
    prev_reach = np.concatenate([[-np.inf], reach[:-1]])
    gap = ~first & (lo >= prev_reach) & (prev_reach <= h)
    out[seg[gap]] = False
    return out


def unit(v: FloatArray) -> FloatArray:
    """Rows of ``v`` (..., 2) scaled to unit length (zero rows stay zero)."""
    n = np.hypot(v[..., 0], v[..., 1])[..., None]
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0.0)


def supports(d: FloatArray, p: FloatArray, ids: IntArray, nodes: Nodes) -> BoolArray:
    """(C,) whether the lines through nodes ``ids`` (at ``p``) along ``d`` have both polygon
    neighbours of the node on one side (strictly: no leniency), i.e. support its polygon."""
    pu, nu = nodes.prev_pt[ids] - p, nodes.next_pt[ids] - p
    a = d[:, 0] * pu[:, 1] - d[:, 1] * pu[:, 0]
    b = d[:, 0] * nu[:, 1] - d[:, 1] * nu[:, 0]
    return np.sign(a) * np.sign(b) >= 0.0  # the signs' product: a * b can overflow


@dataclass(frozen=True, eq=False)
class Wedges:
    """A batch of W wedges: owner state and node, apex, unit axis, half-width (radians),
    reach."""

    state: IntArray  # (W,)
    node: IntArray  # (W,)
    apex: FloatArray  # (W, 2)
    axis: FloatArray  # (W, 2)
    half: FloatArray  # (W,)
    far: FloatArray  # (W,) distance from the apex to the farthest corner of the bounds
    prev_dir: FloatArray  # (W, 2) unit vectors from the apex node to its polygon neighbours
    next_dir: FloatArray  # (W, 2) (zero for the start)


@dataclass(frozen=True, eq=False)
class Views:
    """How the polygons of P (wedge, polygon) pairs look from their wedge's apex.

    Angles are radians from the wedge's axis; ``lo <= hi < lo + pi`` bound the polygon's
    angular interval (the directions of its two tangent vertices ``tv``), possibly beyond
    ``pi``. ``near`` is a lower bound of the distance from the apex to the polygon (its
    largest half-plane value: negative inside), ``far`` an upper bound of its farthest
    point's distance; the interval means something only where ``outside``
    (``near > 4 shrink``).
    """

    wedge: IntArray  # (P,)
    poly: IntArray  # (P,)
    tv: IntArray  # (P, 2) tangent vertex indices, for lo and hi
    lo: FloatArray  # (P,)
    hi: FloatArray  # (P,)
    d_lo: FloatArray  # (P,) distance to the tangent vertex at lo
    d_hi: FloatArray  # (P,) and at hi
    near: FloatArray  # (P,)
    far: FloatArray  # (P,)
    outside: BoolArray  # (P,)

    def take(self, sel: IntArray | BoolArray) -> Views:
        """The views of the selected pairs."""
        return Views(*(getattr(self, f)[sel] for f in self.__dataclass_fields__))


def concat_views(parts: list[Views]) -> Views:
    return Views(
        *(np.concatenate([getattr(p, f) for p in parts]) for f in Views.__dataclass_fields__)
    )


@dataclass(frozen=True, eq=False)
class Gathered:
    """The views of every wedge's gathered polygons, and each wedge's radius."""

    views: Views
    radius: FloatArray  # (W,)
    cut: BoolArray  # (W,) covered at ``radius``: nothing farther is visible


def wedge_vertices(
    apex: FloatArray, axis: FloatArray, half: FloatArray, radius: FloatArray, inner: FloatArray
) -> FloatArray:
    """(W, 4, 2) counter-clockwise convex quadrilaterals containing the part of each wedge
    within ``radius`` and beyond the triangle of ``inner``: a trapezoid, a triangle (its apex
    repeated) when ``inner`` is 0, or the square of side ``2 radius`` about the apex when
    the wedge is wider than a quarter turn."""
    c, s = np.cos(half), np.sin(half)
    left = np.stack([c * axis[:, 0] - s * axis[:, 1], s * axis[:, 0] + c * axis[:, 1]], axis=1)
    right = np.stack([c * axis[:, 0] + s * axis[:, 1], -s * axis[:, 0] + c * axis[:, 1]], axis=1)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        far, near = (radius / c)[:, None], (inner / c)[:, None]
    p = apex
    out = np.stack([p + near * right, p + far * right, p + far * left, p + near * left], axis=1)
    wide = half >= 0.25 * math.pi
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    out[wide] = apex[wide, None, :] + radius[wide, None, None] * square
    return out


def boxes_meeting_pairs(vertices: FloatArray, box_lo: FloatArray, box_hi: FloatArray) -> BoolArray:
    """(P,) whether convex quadrilateral ``vertices[i]`` (P, 4, 2) meets box ``i`` whose
    bounding boxes meet (separating axes: the quadrilateral's edge normals)."""
    edge = np.roll(vertices, -1, axis=1) - vertices
    normal = np.stack([edge[..., 1], -edge[..., 0]], axis=-1)  # (P, 4, 2) outward
    offset = np.einsum("ped,ped->pe", normal, vertices)
    centre, size = 0.5 * (box_lo + box_hi), 0.5 * (box_hi - box_lo)  # (P, 2)
    low = np.einsum("ped,pd->pe", normal, centre) - np.einsum("ped,pd->pe", np.abs(normal), size)
    return np.all(low <= offset, axis=1)


def boxes_meeting(vertices: FloatArray, box_lo: FloatArray, box_hi: FloatArray) -> BoolArray:
    """(W, M) whether convex quadrilateral ``w`` meets box ``m`` (separating axes: the
    boxes' axes and the quadrilaterals' edge normals; degenerate edges separate nothing)."""
    lo, hi = vertices.min(axis=1), vertices.max(axis=1)  # (W, 2)
    meet = (lo[:, None, 0] <= box_hi[None, :, 0]) & (hi[:, None, 0] >= box_lo[None, :, 0])
    meet &= (lo[:, None, 1] <= box_hi[None, :, 1]) & (hi[:, None, 1] >= box_lo[None, :, 1])
    edge = np.roll(vertices, -1, axis=1) - vertices  # (W, 4, 2)
    normal = np.stack([edge[..., 1], -edge[..., 0]], axis=-1)  # outward (counter-clockwise)
    offset = np.einsum("wed,wed->we", normal, vertices)  # (W, 4)
    centre, size = 0.5 * (box_lo + box_hi), 0.5 * (box_hi - box_lo)  # (M, 2)
    for e in range(4):
        n = normal[:, e, :]  # (W, 2)
        low = n @ centre.T - np.abs(n) @ size.T  # (W, M) the box's least projection
        meet &= low <= offset[:, e, None]
    return meet
