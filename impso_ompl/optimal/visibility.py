"""The visible tangent neighbours of graph nodes, computed when the search needs them.

A shortest path's segment ending at a polygon vertex lies on a supporting line of that
polygon there (the vertex's two polygon neighbours are not strictly on opposite sides of the
line). At a node ``u`` the supporting directions form two opposite *wedges* (between the
directions of ``u``'s incoming and outgoing edges, and their reverses; an arc vertex's wedges
are only ``pi/2 / arc_segments`` wide), the whole circle at the start. So a neighbour ``v``
lies in one of ``u``'s wedges, and the segment ``u -> v`` can only be blocked by a polygon
meeting that wedge. Per wedge:

1. *Gather*: query the polygons' box tree with the wedge cut at radius ``R`` (``R``
   doubling from a few polygon sizes) until the wedge is *covered* -- every ray of it enters
   some polygon (shrunk, as in the blocking test) whose farthest vertex is within ``R``, so
   nothing farther is visible -- or ``R`` reaches the far corner of the bounds.
2. *Candidates*: the vertices of the gathered polygons that are nodes, lie in the wedge and
   within ``R`` (when covered), and pass the tangency test at both ends; and the goal, which
   needs the test at ``u`` only.
3. *Visibility*: each candidate segment against the gathered polygons whose bounding circle
   it meets, by the exact test of :meth:`PolygonSet.blocks`.

Every step runs on a batch of wedges at once (numpy arrays of (wedge, polygon) pairs), so
the search asks for the neighbours of several nodes together. Each expansion touches the
polygons near its wedges, never all (nodes x polygons).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles, segment_distances
from impso_ompl.optimal.free_space import GOAL, START, Nodes
from impso_ompl.optimal.polygons import BLOCK, PolygonSet

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Angular leniency of the tangency test, radians (a lenient filter only adds candidates).
TANGENT_EPS = 1e-7
#: Extra half-width of a wedge beyond its supporting directions (> TANGENT_EPS), radians.
_WEDGE_MARGIN = 4.0 * TANGENT_EPS
#: First gathering radius, in median polygon bounding radii.
_FIRST_RADIUS = 4.0
#: Largest (candidates x gathered polygons) pair count of one wedge tested pairwise; a wedge
#: with more (the start's, in an open map) tests its segments with the box tree instead.
_DENSE_PAIRS = 1 << 16
#: Exempt pairs per exact-distance call (bounds the (S, S) temporaries).
_EXACT_BLOCK = 256

Neighbours = dict[int, tuple[IntArray, FloatArray]]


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


@dataclass(frozen=True, eq=False)
class _Wedges:
    """A batch of W wedges: owner node, apex, unit axis, half-width (radians), reach."""

    node: IntArray  # (W,)
    apex: FloatArray  # (W, 2)
    axis: FloatArray  # (W, 2)
    half: FloatArray  # (W,)
    far: FloatArray  # (W,) distance from the apex to the farthest corner of the bounds
    prev_dir: FloatArray  # (W, 2) unit vectors from the apex node to its polygon neighbours
    next_dir: FloatArray  # (W, 2) (zero for the start)


@dataclass(frozen=True, eq=False)
class _Gathered:
    """(wedge, polygon) pairs of the gathered polygons, and each wedge's radius."""

    wedge: IntArray  # (P,)
    poly: IntArray  # (P,)
    radius: FloatArray  # (W,)
    cut: BoolArray  # (W,) covered at ``radius``: nothing farther is visible


class Expander:
    """Computes the visible tangent neighbours of the nodes of one polygon problem.

    Args:
        polys: the problem's polygons.
        nodes: its nodes (start 0, goal 1, then polygon vertices).
        bounds: (4,) ``xmin, ymin, xmax, ymax`` (the nodes lie within, up to ``slack``).
        slack: how far outside the bounds a node may lie.
        loose: for the upper problem, ``(rectangles, radius, start_polys, goal_polys)``: the
            polygons (index arrays) containing the start and the goal. A segment at such an
            end point is judged against those polygons by the exact distance to their
            rectangle (``>= radius``) instead, and the tangency test is skipped at their
            vertices for segments from the start, at the node for segments to the goal.
        exhaustive: test every node as a candidate at every expansion (validation) instead of
            gathering wedges.
    """

    def __init__(
        self,
        polys: PolygonSet,
        nodes: Nodes,
        bounds: FloatArray,
        slack: float,
        loose: tuple[Obstacles, float, IntArray, IntArray] | None,
        exhaustive: bool,
    ) -> None:
        self.polys, self.nodes, self.loose, self.exhaustive = polys, nodes, loose, exhaustive
        lo, hi = bounds[:2] - slack, bounds[2:] + slack
        self.corners = np.array([lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]])  # (4, 2)
        m_count = len(polys)
        self.start_polys = np.zeros(m_count, dtype=bool)
        self.goal_polys = np.zeros(m_count, dtype=bool)
        if loose is not None:
            self.start_polys[loose[2]] = True
            self.goal_polys[loose[3]] = True
        self.exempt = self.start_polys | self.goal_polys
        self.first_radius = _FIRST_RADIUS * float(np.median(polys.radii)) if m_count else 1.0
        self.goal = nodes.points[GOAL]
        self.evaluated = 0  # candidate segments tested

    # ----------------------------------------------------------------------- expansion

    def expand(self, us: IntArray) -> Neighbours:
        """Visible tangent neighbours of the nodes ``us``: node -> ((C,) ids, (C,) lengths)."""
        us = np.asarray(us, dtype=np.int64)
        if self.exhaustive:
            found = [(np.full(c.size, u), c) for u in us.tolist() for c in [self._every(u)]]
        else:
            wedges = self._wedges(us)
            gathered = self._gather(wedges)
            cand_w, cand = self._candidates(wedges, gathered)
            ok = self._visible(wedges, gathered, cand_w, cand)
            found = [(wedges.node[cand_w[ok]], cand[ok])]
            to_goal = us[(self.nodes.poly[us] >= 0) & self.goal_polys[self.nodes.poly[us]]]
            for u in to_goal.tolist():  # to a loose goal: no tangency test at u
                found.append((np.array([u]), np.array([GOAL])[self._clear_from(u, [GOAL])]))
        owner = np.concatenate([f[0] for f in found])
        target = np.concatenate([f[1] for f in found])
        order = np.argsort(owner, kind="stable")
        owner, target = owner[order], target[order]
        lengths = np.hypot(*(self.nodes.points[target] - self.nodes.points[owner]).T)
        bounds = np.searchsorted(owner, us, side="left"), np.searchsorted(owner, us, side="right")
        return {
            u: (target[i:j], lengths[i:j])
            for u, i, j in zip(us.tolist(), *(b.tolist() for b in bounds), strict=True)
        }

    def _wedges(self, us: IntArray) -> _Wedges:
        """The supporting wedges of nodes ``us``: two per polygon vertex, the circle at an end."""
        nodes = self.nodes
        ends, verts = us[nodes.poly[us] < 0], us[nodes.poly[us] >= 0]
        p = nodes.points[verts]
        to_prev, to_next = nodes.prev_pt[verts] - p, nodes.next_pt[verts] - p
        to_prev /= np.hypot(*to_prev.T)[:, None]
        to_next /= np.hypot(*to_next.T)[:, None]
        axis = to_next - to_prev  # e_in + e_out, both unit
        axis /= np.hypot(*axis.T)[:, None]
        turn = np.arctan2(
            -(to_prev[:, 0] * to_next[:, 1] - to_prev[:, 1] * to_next[:, 0]),
            -np.einsum("wd,wd->w", to_prev, to_next),
        )
        half = 0.5 * np.abs(turn) + _WEDGE_MARGIN
        zero = np.zeros((ends.size, 2))
        node = np.concatenate([ends, verts, verts])
        apex = nodes.points[node]
        far = np.hypot(*(self.corners[None] - apex[:, None]).transpose(2, 0, 1)).max(axis=1)
        return _Wedges(
            node=node,
            apex=apex,
            axis=np.concatenate([np.tile([1.0, 0.0], (ends.size, 1)), axis, -axis]),
            half=np.concatenate([np.full(ends.size, math.pi), half, half]),
            far=far,
            prev_dir=np.concatenate([zero, to_prev, to_prev]),
            next_dir=np.concatenate([zero, to_next, to_next]),
        )

    def _gather(self, wedges: _Wedges) -> _Gathered:
        """Polygons meeting each wedge up to the radius where it is covered (or the bounds)."""
        tree = self.polys.tree
        radius = np.minimum(self.first_radius, wedges.far)
        cut = np.zeros(radius.size, dtype=bool)
        active = np.arange(radius.size)
        out_w: list[IntArray] = []
        out_p: list[IntArray] = []
        while active.size:
            shapes = _wedge_shapes(
                wedges.apex[active], wedges.axis[active], wedges.half[active], radius[active]
            )
            qi, poly = (x.astype(np.int64) for x in tree.query(shapes, "intersects"))
            at_far = radius[active] >= wedges.far[active]
            done = at_far.copy()
            test = ~at_far[qi]
            done[~at_far] = self._covers(wedges, active, qi[test], poly[test], radius)[~at_far]
            cut[active[done & ~at_far]] = True
            keep = done[qi]
            out_w.append(active[qi[keep]])
            out_p.append(poly[keep])
            active = active[~done]
            radius[active] = np.minimum(2.0 * radius[active], wedges.far[active])
        return _Gathered(np.concatenate(out_w), np.concatenate(out_p), radius, cut)

    def _covers(
        self, wedges: _Wedges, active: IntArray, qi: IntArray, poly: IntArray, radius: FloatArray
    ) -> BoolArray:
        """(A,) whether every ray of wedge ``active[a]`` enters a polygon of its pairs
        ``(qi, poly)`` (shrunk) whose farthest vertex is within the wedge's radius.

        A polygon blocks the rays strictly inside its angular interval as seen from the apex,
        narrowed by ``3 shrink / distance`` at each end (the shrunk polygon's interval is
        narrower); polygons within ``4 shrink`` of the apex, or exempt, are left out.
        """
        polys = self.polys
        w = active[qi]
        keep = ~self.exempt[poly]
        qi, w, poly = qi[keep], w[keep], poly[keep]
        apex = wedges.apex[w]
        rel = polys.vertices[poly] - apex[:, None, :]  # (P, K, 2)
        dist = np.hypot(rel[..., 0], rel[..., 1])
        gap = polys.nx[poly] * apex[:, 0, None] + polys.ny[poly] * apex[:, 1, None]
        gap = (gap - polys.offsets[poly]).max(axis=1)
        use = (gap > 4.0 * polys.shrink) & (dist.max(axis=1) <= radius[w])
        qi, w, rel, dist = qi[use], w[use], rel[use], dist[use]
        axis = wedges.axis[w][:, None, :]
        psi = np.arctan2(
            axis[..., 0] * rel[..., 1] - axis[..., 1] * rel[..., 0],
            np.einsum("pkd,pkd->pk", rel, np.broadcast_to(axis, rel.shape)),
        )
        wrap = psi.max(axis=1, initial=-np.inf) - psi.min(axis=1, initial=np.inf) > math.pi
        psi[wrap] += np.where(psi[wrap] < 0.0, 2.0 * math.pi, 0.0)
        rows = np.arange(psi.shape[0])
        i_lo, i_hi = psi.argmin(axis=1), psi.argmax(axis=1)
        margin = 3.0 * polys.shrink + 1e-15 * dist.max(axis=1)
        lo = psi[rows, i_lo] + margin / dist[rows, i_lo]
        hi = psi[rows, i_hi] - margin / dist[rows, i_hi]
        full = wedges.half[w] >= math.pi  # the whole circle: intervals may pass +-pi
        seg = np.concatenate([qi, qi[full], qi[full]])
        lo = np.concatenate([lo, lo[full] - 2.0 * math.pi, lo[full] + 2.0 * math.pi])
        hi = np.concatenate([hi, hi[full] - 2.0 * math.pi, hi[full] + 2.0 * math.pi])
        return covered(seg, lo, hi, wedges.half[active])

    def _candidates(self, wedges: _Wedges, got: _Gathered) -> tuple[IntArray, IntArray]:
        """Candidate neighbours ``(wedge, node)``: gathered polygon vertices and the goal."""
        polys, nodes = self.polys, self.nodes
        rows = max(1, BLOCK // (8 * max(1, polys.k)))
        out_w: list[IntArray] = []
        out_c: list[IntArray] = []
        for i0 in range(0, got.wedge.size, rows):
            w, poly = got.wedge[i0 : i0 + rows], got.poly[i0 : i0 + rows]
            rel = polys.vertices[poly] - wedges.apex[w][:, None, :]  # (P, K, 2)
            ids = nodes.node_of[poly]  # (P, K)
            ok = (ids >= 0) & (ids != wedges.node[w][:, None])
            reach = np.where(got.cut[w], got.radius[w], np.inf)[:, None]
            ok &= np.einsum("pkd,pkd->pk", rel, rel) <= reach * reach
            ok &= in_wedge(rel, wedges.axis[w][:, None, :], wedges.half[w][:, None])
            ok &= tangent(rel, wedges.prev_dir[w][:, None, :], wedges.next_dir[w][:, None, :])
            at_v = tangent(rel, polys.prev_dir[poly], polys.next_dir[poly])
            at_v |= ((wedges.node[w] == START) & self.start_polys[poly])[:, None]
            pi, ki = np.nonzero(ok & at_v)
            out_w.append(w[pi])
            out_c.append(ids[pi, ki])
        # The goal: tangency at the apex only; a node on a polygon containing a loose goal
        # tests it separately (see ``expand``).
        g = self.goal[None, :] - wedges.apex
        reach = np.where(got.cut, got.radius, np.inf)
        ok = (np.einsum("wd,wd->w", g, g) <= reach * reach) & (wedges.node != GOAL)
        ok &= in_wedge(g, wedges.axis, wedges.half) & tangent(g, wedges.prev_dir, wedges.next_dir)
        owner = nodes.poly[wedges.node]
        ok &= ~((owner >= 0) & self.goal_polys[np.maximum(owner, 0)])
        out_w.append(np.nonzero(ok)[0])
        out_c.append(np.full(int(ok.sum()), GOAL))
        return np.concatenate(out_w), np.concatenate(out_c)

    def _visible(
        self, wedges: _Wedges, got: _Gathered, cand_w: IntArray, cand: IntArray
    ) -> BoolArray:
        """(C,) whether each candidate segment (wedge apex -> node) is unblocked, tested
        against the polygons gathered for its wedge whose bounding circle it meets."""
        order = np.argsort(got.wedge, kind="stable")
        g_w, g_p = got.wedge[order], got.poly[order]
        n_w = wedges.node.size
        first = np.searchsorted(g_w, np.arange(n_w))
        count = np.bincount(g_w, minlength=n_w)
        per_wedge = np.bincount(cand_w, minlength=n_w)
        dense = (per_wedge * count <= _DENSE_PAIRS)[cand_w]
        ok = np.zeros(cand.size, dtype=bool)
        for w in np.unique(cand_w[~dense]).tolist():  # wide open wedges: the box tree
            sel = np.nonzero(cand_w == w)[0]
            ok[sel] = self._clear_from(int(wedges.node[w]), cand[sel])
        idx = np.nonzero(dense)[0]
        counts = count[cand_w[idx]]
        seg = np.repeat(np.arange(idx.size), counts)
        local = np.arange(seg.size) - np.repeat(np.cumsum(counts) - counts, counts)
        poly = g_p[first[cand_w[idx]][seg] + local]
        a = wedges.apex[cand_w[idx]]
        b = self.nodes.points[cand[idx]]
        near = self.polys.near_segment(a[seg], b[seg], poly)
        seg, poly = seg[near], poly[near]
        from_start = wedges.node[cand_w[idx]][seg] == START
        ok[idx] = ~self._blocked(a, b, seg, poly, from_start, cand[idx])
        return ok

    # ----------------------------------------------------------------------- box tree

    def _every(self, u: int) -> IntArray:
        """Visible neighbours of ``u`` among every node passing the tangency test with it
        (the exhaustive mode)."""
        nodes = self.nodes
        p = nodes.points[u]
        d = nodes.points - p
        to_prev, to_next = _unit(nodes.prev_pt - nodes.points), _unit(nodes.next_pt - nodes.points)
        ok = tangent(d, to_prev[u], to_next[u])
        at_v = tangent(d, to_prev, to_next)
        if u == START:
            at_v |= (nodes.poly >= 0) & self.start_polys[np.maximum(nodes.poly, 0)]
        pu = nodes.poly[u]
        if pu >= 0 and self.goal_polys[pu]:
            ok[GOAL] = True
        ok &= at_v
        ok[[u, START]] = False
        cand = np.nonzero(ok)[0]
        return cand[self._clear_from(u, cand)]

    def _clear_from(self, u: int, cand: IntArray | list[int]) -> BoolArray:
        """(C,) whether the segments from node ``u`` to nodes ``cand`` are unblocked, each
        tested against the polygons whose box it meets (box tree query)."""
        cand = np.asarray(cand, dtype=np.int64)
        if cand.size == 0:
            return np.zeros(0, dtype=bool)
        b = self.nodes.points[cand]
        a = np.broadcast_to(self.nodes.points[u], b.shape)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        seg, poly = (x.astype(np.int64) for x in self.polys.tree.query(lines, "intersects"))
        near = self.polys.near_segment(a[seg], b[seg], poly)
        seg, poly = seg[near], poly[near]
        return ~self._blocked(a, b, seg, poly, np.full(seg.size, u == START), cand)

    # ----------------------------------------------------------------------- blocking

    def _blocked(
        self,
        a: FloatArray,
        b: FloatArray,
        seg: IntArray,
        poly: IntArray,
        from_start: BoolArray,
        cand: IntArray,
    ) -> BoolArray:
        """(C,) whether segment ``a[i] -> b[i]`` (to node ``cand[i]``) is blocked by one of
        the polygons paired with it (pairs ``(seg, poly)``, ``from_start`` per pair when the
        segment leaves the start); pairs at a loose end are judged exactly."""
        blocked = np.zeros(cand.size, dtype=bool)
        exempt = (from_start & self.start_polys[poly]) | (
            (cand[seg] == GOAL) & self.goal_polys[poly]
        )
        plain = np.nonzero(~exempt)[0]
        hit = self.polys.blocks(a[seg[plain]], b[seg[plain]], poly[plain])
        blocked[seg[plain[hit]]] = True
        if exempt.any():
            blocked[self._too_close(a, b, seg[exempt], poly[exempt])] = True
        self.evaluated += cand.size
        return blocked

    def _too_close(self, a: FloatArray, b: FloatArray, seg: IntArray, poly: IntArray) -> IntArray:
        """Segments of the exempt pairs closer than the radius to the pair's rectangle."""
        assert self.loose is not None
        rects, radius = self.loose[0], self.loose[1]
        out: list[IntArray] = [np.zeros(0, dtype=np.int64)]
        for i0 in range(0, seg.size, _EXACT_BLOCK):
            s, m = seg[i0 : i0 + _EXACT_BLOCK], poly[i0 : i0 + _EXACT_BLOCK]
            sub = Obstacles(rects.centers[m], rects.half_sizes[m], rects.rotations[m])
            dist = np.diagonal(segment_distances(a[s], b[s], sub))
            out.append(s[dist < radius])
        return np.concatenate(out)


def _unit(v: FloatArray) -> FloatArray:
    """Rows of ``v`` (..., 2) scaled to unit length (zero rows stay zero)."""
    n = np.hypot(v[..., 0], v[..., 1])[..., None]
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0.0)


def _wedge_shapes(
    apex: FloatArray, axis: FloatArray, half: FloatArray, radius: FloatArray
) -> NDArray[np.object_]:
    """(W,) polygons containing each wedge cut at its radius: a triangle, or a square when
    the wedge is wider than a quarter turn."""
    wide = half >= 0.25 * math.pi
    out = np.empty(apex.shape[0], dtype=object)
    lo, hi = apex[wide] - radius[wide, None], apex[wide] + radius[wide, None]
    out[wide] = shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])
    n = ~wide
    c, s = np.cos(half[n]), np.sin(half[n])
    ax = axis[n]
    left = np.stack([c * ax[:, 0] - s * ax[:, 1], s * ax[:, 0] + c * ax[:, 1]], axis=1)
    right = np.stack([c * ax[:, 0] + s * ax[:, 1], -s * ax[:, 0] + c * ax[:, 1]], axis=1)
    reach = (radius[n] / c)[:, None]
    p = apex[n]
    out[n] = shapely.polygons(np.stack([p, p + reach * right, p + reach * left], axis=1))
    return out
