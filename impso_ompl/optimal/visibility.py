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
from impso_ompl.optimal.polygons import PolygonSet

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Angular leniency of the tangency test, radians (a lenient filter only adds candidates).
TANGENT_EPS = 1e-7
#: Extra half-width of a wedge beyond its supporting directions (> TANGENT_EPS), radians.
_WEDGE_MARGIN = 4.0 * TANGENT_EPS
#: First gathering radius, in median polygon bounding radii.
_FIRST_RADIUS = 8.0
#: Quantile of the previous batch's final radii (covered wedges) that starts the next one.
_RADIUS_QUANTILE = 0.25
#: Largest (candidates x gathered polygons) pair count of one wedge tested pairwise; a wedge
#: with more (the start's, in an open map) tests its segments with the box tree instead.
_DENSE_PAIRS = 1 << 18
#: Largest (wedges x polygons) count whose boxes are tested directly instead of by the tree.
_DENSE_QUERY = 1 << 15
#: Angular slack of the "outside the polygon's interval" test, radians (rounding).
_ANGLE_SLACK = 1e-9
#: Exempt pairs per exact-distance call (bounds the (S, S) temporaries).
_EXACT_BLOCK = 256

Neighbours = dict[int, tuple[IntArray, FloatArray]]  # state -> (states, lengths)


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
class _Views:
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

    def take(self, sel: IntArray | BoolArray) -> _Views:
        """The views of the selected pairs."""
        return _Views(*(getattr(self, f)[sel] for f in self.__dataclass_fields__))


def _concat_views(parts: list[_Views]) -> _Views:
    return _Views(
        *(np.concatenate([getattr(p, f) for p in parts]) for f in _Views.__dataclass_fields__)
    )


@dataclass(frozen=True, eq=False)
class _Gathered:
    """The views of every wedge's gathered polygons, and each wedge's radius."""

    views: _Views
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
        self.min_radius = float(np.median(polys.radii)) if m_count else 1.0
        self.first_radius = _FIRST_RADIUS * self.min_radius
        self.goal = nodes.points[GOAL]
        self.evaluated = 0  # candidate segments tested

    # ----------------------------------------------------------------------- expansion

    def expand(self, states: IntArray) -> Neighbours:
        """Visible tangent neighbours of search states: state -> ((C,) states, (C,) lengths).

        A state is ``2 * node + side``: the node reached wrapping its polygon on its left
        (side 0: the path turns counter-clockwise there) or right (1). A taut path keeps
        its side through a bend (it arrives and leaves on supporting lines with the polygon
        on the side it turns to), so a state's neighbours lie in one wedge: the one about
        ``+axis`` for side 0, ``-axis`` for side 1. The end points have one state (side 0)
        and the whole circle.
        """
        states = np.asarray(states, dtype=np.int64)
        nodes = self.nodes
        us = states // 2
        if self.exhaustive:  # every candidate of both wedges: the pruning is not used
            found: list[tuple[IntArray, IntArray]] = []
            for s, u in zip(states.tolist(), us.tolist(), strict=True):
                cand = self._every(u)
                found.append((np.full(cand.size, s), cand))
        else:
            wedges = self._wedges(states)
            got = self._gather(wedges)
            cand_w, cand = self._candidates(wedges, got)
            ok = self._visible(wedges, got, cand_w, cand)
            found = [(wedges.state[cand_w[ok]], cand[ok])]
            owner = nodes.poly[us]
            for s in states[(owner >= 0) & self.goal_polys[np.maximum(owner, 0)]].tolist():
                # To a loose goal from a polygon containing it: no tangency test there.
                goal = np.array([GOAL])[self._clear_from(s // 2, [GOAL])]
                found.append((np.full(goal.size, s), goal))
        owner = np.concatenate([f[0] for f in found])
        target = np.concatenate([f[1] for f in found])
        order = np.argsort(owner, kind="stable")
        owner, target = owner[order], target[order]
        lengths = np.hypot(*(nodes.points[target] - nodes.points[owner // 2]).T)
        target = 2 * target + self._side(owner // 2, target)
        cuts = np.searchsorted(owner, states, side="left"), np.searchsorted(owner, states, "right")
        return {
            s: (target[i:j], lengths[i:j])
            for s, i, j in zip(states.tolist(), *(c.tolist() for c in cuts), strict=True)
        }

    def _side(self, src: IntArray, dst: IntArray) -> IntArray:
        """(C,) the side on which a segment from node ``src`` reaches node ``dst``: 0 when
        its direction is within a quarter turn of ``dst``'s wedge axis (the goal: 0)."""
        nodes = self.nodes
        p = nodes.points[dst]
        d = p - nodes.points[src]
        axis = _unit(nodes.next_pt[dst] - p) - _unit(nodes.prev_pt[dst] - p)
        return (np.einsum("cd,cd->c", d, axis) < 0.0).astype(np.int64)

    def _wedges(self, states: IntArray) -> _Wedges:
        """The supporting wedge of each state (the whole circle at an end point)."""
        nodes = self.nodes
        node = states // 2
        p = nodes.points[node]
        to_prev, to_next = _unit(nodes.prev_pt[node] - p), _unit(nodes.next_pt[node] - p)
        end = nodes.poly[node] < 0
        axis = _unit(to_next - to_prev)  # e_in + e_out, both unit
        axis[states % 2 == 1] *= -1.0
        axis[end] = [1.0, 0.0]
        turn = np.arctan2(
            to_prev[:, 1] * to_next[:, 0] - to_prev[:, 0] * to_next[:, 1],
            -np.einsum("wd,wd->w", to_prev, to_next),
        )
        half = np.where(end, math.pi, 0.5 * np.abs(turn) + _WEDGE_MARGIN)
        far = np.hypot(*(self.corners[None] - p[:, None]).transpose(2, 0, 1)).max(axis=1)
        return _Wedges(
            state=states,
            node=node,
            apex=p,
            axis=axis,
            half=half,
            far=far,
            prev_dir=to_prev,
            next_dir=to_next,
        )

    def _gather(self, wedges: _Wedges) -> _Gathered:
        """Polygons meeting each wedge up to the radius where it is covered (or the bounds).

        Each round queries only the part of a wedge beyond the previous radius; the first
        radius follows the radii the previous batch needed.
        """
        radius = np.minimum(self.first_radius, wedges.far)
        inner = np.zeros(radius.size)
        cut = np.zeros(radius.size, dtype=bool)
        active = np.arange(radius.size)
        parts: list[_Views] = []
        seen = np.zeros(0, dtype=np.int64)  # sorted keys wedge * M + polygon
        while active.size:
            verts = _wedge_vertices(
                wedges.apex[active],
                wedges.axis[active],
                wedges.half[active],
                radius[active],
                inner[active],
            )
            qi, poly = self._query(verts)
            key = active[qi] * len(self.polys) + poly
            pos = np.searchsorted(seen, key).clip(max=max(seen.size - 1, 0))
            new = ~(seen[pos] == key) if seen.size else np.ones(key.size, dtype=bool)
            seen = np.union1d(seen, key[new])
            parts.append(self._views(wedges, active[qi[new]], poly[new]))
            done = radius[active] >= wedges.far[active]
            test = active[~done]
            if test.size:
                views = _concat_views(parts)
                views = views.take(np.isin(views.wedge, test))
                covers = self._covers(wedges, views, test, radius)
                cut[test[covers]] = True
                done[np.isin(active, test[covers])] = True
            active = active[~done]
            inner[active] = radius[active]
            radius[active] = np.minimum(2.0 * radius[active], wedges.far[active])
        if cut.any():
            self.first_radius = max(
                self.min_radius, float(np.quantile(radius[cut], _RADIUS_QUANTILE))
            )
        return _Gathered(_concat_views(parts), radius, cut)

    def _query(self, verts: FloatArray) -> tuple[IntArray, IntArray]:
        """Pairs ``(i, m)``: quadrilateral ``verts[i]`` meets polygon ``m``'s bounding box.

        A few (quadrilaterals x polygons) pairs are tested directly; more: the box tree
        gives the boxes meeting each quadrilateral's bounding box, then the same test.
        """
        polys = self.polys
        if verts.shape[0] * len(polys) <= _DENSE_QUERY:
            qi, poly = np.nonzero(_boxes_meeting(verts, polys.box_lo, polys.box_hi))
            return qi.astype(np.int64), poly.astype(np.int64)
        lo, hi = verts.min(axis=1), verts.max(axis=1)
        qi, poly = (x.astype(np.int64) for x in polys.tree.query(shapely.box(*lo.T, *hi.T)))
        keep = _boxes_meeting_pairs(verts[qi], polys.box_lo[poly], polys.box_hi[poly])
        return qi[keep], poly[keep]

    def _views(self, wedges: _Wedges, w: IntArray, poly: IntArray) -> _Views:
        """The :class:`_Views` of polygons ``poly`` from the apexes of wedges ``w``.

        The tangent vertices come from :meth:`PolygonSet.tangent_vertices`.
        """
        polys = self.polys
        apex = wedges.apex[w]
        tv, near = polys.tangent_vertices(apex, poly)
        rel = polys.vertices[poly[:, None], tv] - apex[:, None, :]  # (P, 2, 2)
        axis = wedges.axis[w][:, None, :]
        psi = np.arctan2(
            axis[..., 0] * rel[..., 1] - axis[..., 1] * rel[..., 0],
            axis[..., 0] * rel[..., 0] + axis[..., 1] * rel[..., 1],
        )
        dist = np.hypot(rel[..., 0], rel[..., 1])
        swap = psi[:, 0] > psi[:, 1]
        psi[swap], dist[swap], tv[swap] = psi[swap, ::-1], dist[swap, ::-1], tv[swap, ::-1]
        wrap = psi[:, 1] - psi[:, 0] > math.pi  # the interval passes -pi: [hi, lo + 2 pi]
        psi[wrap] = np.stack([psi[wrap, 1], psi[wrap, 0] + 2.0 * math.pi], axis=1)
        dist[wrap], tv[wrap] = dist[wrap, ::-1], tv[wrap, ::-1]
        centre = polys.centers[poly] - apex
        return _Views(
            wedge=w,
            poly=poly,
            tv=tv,
            lo=psi[:, 0],
            hi=psi[:, 1],
            d_lo=dist[:, 0],
            d_hi=dist[:, 1],
            near=near,
            far=np.hypot(centre[:, 0], centre[:, 1]) + polys.radii[poly],
            outside=near > 4.0 * polys.shrink,
        )

    def _shrunk_interval(self, v: _Views) -> tuple[FloatArray, FloatArray]:
        """The rays strictly inside ``(lo, hi)`` of a view enter the shrunk polygon: its
        interval narrowed by ``3 shrink / distance`` at each end (and a rounding margin)."""
        margin = 3.0 * self.polys.shrink + 1e-15 * np.maximum(v.d_lo, v.d_hi)
        return v.lo + margin / np.maximum(v.d_lo, 1e-300), v.hi - margin / np.maximum(
            v.d_hi, 1e-300
        )

    def _covers(
        self, wedges: _Wedges, views: _Views, wedge_ids: IntArray, radius: FloatArray
    ) -> BoolArray:
        """(len(wedge_ids),) whether every ray of each wedge enters one of its ``views``'
        polygons (shrunk) within the wedge's radius, so that nothing farther is visible.

        Polygons within ``4 shrink`` of the apex, or exempt (loose ends), are left out. The
        rays that leave the bounds (grown by the nodes' slack) within the radius count as
        blocked too: no node lies beyond.
        """
        v = views.take(
            views.outside & ~self.exempt[views.poly] & (views.far <= radius[views.wedge])
        )
        lo, hi = self._shrunk_interval(v)
        seg = np.searchsorted(wedge_ids, v.wedge)  # wedge_ids is sorted
        full = wedges.half[v.wedge] >= math.pi  # the whole circle: intervals may pass +-pi
        b_seg, b_lo, b_hi = self._bounds_intervals(wedges, wedge_ids, radius[wedge_ids])
        seg = np.concatenate([seg, seg[full], seg[full], *[b_seg] * 3])
        lo = np.concatenate([lo, lo[full] - 2.0 * math.pi, lo[full] + 2.0 * math.pi])
        hi = np.concatenate([hi, hi[full] - 2.0 * math.pi, hi[full] + 2.0 * math.pi])
        lo = np.concatenate([lo, b_lo, b_lo - 2.0 * math.pi, b_lo + 2.0 * math.pi])
        hi = np.concatenate([hi, b_hi, b_hi - 2.0 * math.pi, b_hi + 2.0 * math.pi])
        return covered(seg, lo, hi, wedges.half[wedge_ids])

    def _bounds_intervals(
        self, wedges: _Wedges, wedge_ids: IntArray, radius: FloatArray
    ) -> tuple[IntArray, FloatArray, FloatArray]:
        """Directions (wedge frame) in which the rays from each apex cross a side of the
        bounds box within ``radius``: per side at distance ``d < radius``, the open interval
        of half-width ``acos(d / radius)`` about the side's outward normal."""
        apex = wedges.apex[wedge_ids]
        lo, hi = self.corners[0], self.corners[2]
        dist = np.stack(
            [hi[0] - apex[:, 0], hi[1] - apex[:, 1], apex[:, 0] - lo[0], apex[:, 1] - lo[1]], 1
        )
        normal = np.array([0.0, 0.5, 1.0, -0.5]) * math.pi
        axis = wedges.axis[wedge_ids]
        centre = normal[None, :] - np.arctan2(axis[:, 1], axis[:, 0])[:, None]
        centre = np.mod(centre + math.pi, 2.0 * math.pi) - math.pi
        half = np.arccos(np.clip(dist / radius[:, None], 0.0, 1.0))
        row, side = np.nonzero(dist < radius[:, None])
        c, h = centre[row, side], half[row, side]
        return row, c - h, c + h

    def _candidates(self, wedges: _Wedges, got: _Gathered) -> tuple[IntArray, IntArray]:
        """Candidate neighbours ``(wedge, node)``, unique: the vertices at and next to each
        gathered polygon's tangent vertices, the apex's polygon neighbours, every vertex of a
        polygon containing a loose start (from the start), and the goal."""
        polys, nodes, v = self.polys, self.nodes, got.views
        k = polys.k
        w = np.repeat(v.wedge, 6)
        poly = np.repeat(v.poly, 6)
        vert = ((v.tv[:, :, None] + np.arange(-1, 2)).reshape(-1, 6) % max(k, 1)).reshape(-1)
        at_v = tangent(
            polys.vertices[poly, vert] - wedges.apex[w],
            polys.prev_dir[poly, vert],
            polys.next_dir[poly, vert],
        )
        w, ids = w[at_v], nodes.node_of[poly[at_v], vert[at_v]]
        own = nodes.poly[wedges.node] >= 0
        ring = nodes.node_of[np.maximum(nodes.poly[wedges.node], 0)]
        k_own = nodes.vertex[wedges.node]
        extra_w = [w, np.nonzero(own)[0], np.nonzero(own)[0], np.arange(wedges.node.size)]
        extra_c = [ids, ring[own, (k_own[own] + 1) % max(k, 1)]]
        extra_c += [ring[own, (k_own[own] - 1) % max(k, 1)], np.full(wedges.node.size, GOAL)]
        loose = np.nonzero((wedges.node[v.wedge] == START) & self.start_polys[v.poly])[0]
        if loose.size:  # from a loose start: every vertex of the polygons containing it
            extra_w.append(np.repeat(v.wedge[loose], k))
            extra_c.append(nodes.node_of[v.poly[loose]].reshape(-1))
        w, c = np.concatenate(extra_w), np.concatenate(extra_c)
        keep = (c >= 0) & (c != wedges.node[w]) & (c != START)
        key = np.unique(w[keep] * len(nodes) + c[keep])
        w, c = key // len(nodes), key % len(nodes)
        d = nodes.points[c] - wedges.apex[w]
        reach = np.where(got.cut[w], got.radius[w], np.inf)
        keep = np.einsum("cd,cd->c", d, d) <= reach * reach
        keep &= in_wedge(d, wedges.axis[w], wedges.half[w])
        keep &= tangent(d, wedges.prev_dir[w], wedges.next_dir[w])
        at_goal = c == GOAL  # from a node of a polygon containing a loose goal: see expand
        owner = nodes.poly[wedges.node[w]]
        keep &= ~(at_goal & (owner >= 0) & self.goal_polys[np.maximum(owner, 0)])
        return w[keep], c[keep]

    def _visible(
        self, wedges: _Wedges, got: _Gathered, cand_w: IntArray, cand: IntArray
    ) -> BoolArray:
        """(C,) whether each candidate segment (wedge apex -> node) is unblocked.

        Against each polygon gathered for its wedge: clear if its direction is outside the
        polygon's angular interval or the polygon is farther than the candidate; blocked if
        strictly inside the shrunk interval and the polygon nearer; otherwise (the polygon
        it ends on or leaves from, or one it passes beside) the exact test.
        """
        v = got.views
        order = np.argsort(v.wedge, kind="stable")
        v = v.take(order)
        n_w = wedges.node.size
        first = np.searchsorted(v.wedge, np.arange(n_w))
        count = np.bincount(v.wedge, minlength=n_w)
        dense = (np.bincount(cand_w, minlength=n_w) * count <= _DENSE_PAIRS)[cand_w]
        ok = np.zeros(cand.size, dtype=bool)
        for w in np.unique(cand_w[~dense]).tolist():  # wide open wedges: the box tree
            sel = np.nonzero(cand_w == w)[0]
            ok[sel] = self._clear_from(int(wedges.node[w]), cand[sel])
        idx = np.nonzero(dense)[0]
        cw, cc = cand_w[idx], cand[idx]
        a, b = wedges.apex[cw], self.nodes.points[cc]
        d = b - a
        dist = np.hypot(d[:, 0], d[:, 1])
        psi = np.arctan2(
            wedges.axis[cw, 0] * d[:, 1] - wedges.axis[cw, 1] * d[:, 0],
            np.einsum("cd,cd->c", wedges.axis[cw], d),
        )
        counts = count[cw]
        seg = np.repeat(np.arange(idx.size), counts)
        pair = first[cw][seg] + np.arange(seg.size) - np.repeat(np.cumsum(counts) - counts, counts)
        p = v.take(pair)
        ang = psi[seg]
        # The tangent vertices may be off by one edge nearly in line with the apex (within
        # ``shrink``): rays that close to the interval's ends enter the shrunk polygon not.
        slack = _ANGLE_SLACK + 2.0 * self.polys.shrink / np.maximum(p.near, 1e-300)
        ang = np.where(ang < p.lo - slack, ang + 2.0 * math.pi, ang)
        in_view = (ang >= p.lo - slack) & (ang <= p.hi + slack) | ~p.outside
        maybe = in_view & (p.near < dist[seg])
        lo, hi = self._shrunk_interval(p)
        from_start = wedges.node[cw][seg] == START
        exempt = (from_start & self.start_polys[p.poly]) | (
            (cc[seg] == GOAL) & self.goal_polys[p.poly]
        )
        sure = maybe & p.outside & ~exempt & (ang > lo) & (ang < hi) & (p.far <= dist[seg])
        # A polygon the segment strictly supports at its end (vertex) is not entered.
        nodes = self.nodes
        ends = wedges.node[cw]
        maybe &= ~((p.poly == nodes.poly[ends][seg]) & _supports(d, a, ends, nodes)[seg])
        maybe &= ~((p.poly == nodes.poly[cc][seg]) & _supports(d, b, cc, nodes)[seg])
        blocked = np.zeros(idx.size, dtype=bool)
        blocked[seg[sure]] = True
        test = np.nonzero(maybe & ~sure & ~blocked[seg])[0]
        blocked |= self._blocked(a, b, seg[test], p.poly[test], from_start[test], cc)
        ok[idx] = ~blocked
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


def _supports(d: FloatArray, p: FloatArray, ids: IntArray, nodes: Nodes) -> BoolArray:
    """(C,) whether the lines through nodes ``ids`` (at ``p``) along ``d`` have both polygon
    neighbours of the node on one side (strictly: no leniency), i.e. support its polygon."""
    pu, nu = nodes.prev_pt[ids] - p, nodes.next_pt[ids] - p
    a = d[:, 0] * pu[:, 1] - d[:, 1] * pu[:, 0]
    b = d[:, 0] * nu[:, 1] - d[:, 1] * nu[:, 0]
    return a * b >= 0.0


def _unit(v: FloatArray) -> FloatArray:
    """Rows of ``v`` (..., 2) scaled to unit length (zero rows stay zero)."""
    n = np.hypot(v[..., 0], v[..., 1])[..., None]
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0.0)


def _wedge_vertices(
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


def _boxes_meeting_pairs(vertices: FloatArray, box_lo: FloatArray, box_hi: FloatArray) -> BoolArray:
    """(P,) whether convex quadrilateral ``vertices[i]`` (P, 4, 2) meets box ``i`` whose
    bounding boxes meet (separating axes: the quadrilateral's edge normals)."""
    edge = np.roll(vertices, -1, axis=1) - vertices
    normal = np.stack([edge[..., 1], -edge[..., 0]], axis=-1)  # (P, 4, 2) outward
    offset = np.einsum("ped,ped->pe", normal, vertices)
    centre, size = 0.5 * (box_lo + box_hi), 0.5 * (box_hi - box_lo)  # (P, 2)
    low = np.einsum("ped,pd->pe", normal, centre) - np.einsum("ped,pd->pe", np.abs(normal), size)
    return np.all(low <= offset, axis=1)


def _boxes_meeting(vertices: FloatArray, box_lo: FloatArray, box_hi: FloatArray) -> BoolArray:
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
