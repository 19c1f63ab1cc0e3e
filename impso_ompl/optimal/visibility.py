"""The visible tangent neighbours of search states, computed when the search needs them.

A shortest path's segment ending at a polygon vertex lies on a supporting line of that
polygon there (the vertex's two polygon neighbours are not strictly on opposite sides of the
line). At a vertex the supporting directions form two opposite narrow *wedges* (between the
directions of its incoming and outgoing edges, and their reverses; ``pi/2 / arc_segments``
wide at an arc vertex), and a taut path keeps the side on which it wraps the vertex, so a
search state (vertex, side) has its neighbours in one wedge; the start has the whole circle.
A segment from the apex into the wedge can only be blocked by a polygon meeting the wedge.
Per wedge (a batch of wedges at once, as numpy arrays of (wedge, polygon) pairs):

1. *Gather*: the polygons whose box meets the wedge cut at radius ``R`` (``R`` doubling from
   the radii the previous batch needed), until the wedge is *covered*: every ray of it
   enters some polygon (shrunk, as in the blocking test) whose farthest point is within
   ``R``, or leaves the bounds, so nothing farther is visible; or until ``R`` reaches the far
   corner of the bounds. Each gathered polygon gets its *view*: its two tangent vertices as
   seen from the apex, the angular interval between them and distance bounds.
2. *Candidates*: the gathered polygons' tangent vertices (and their polygon neighbours, for
   collinear ties), the apex's own polygon neighbours and the goal, kept when they are
   nodes, lie in the wedge (within ``R`` when covered) and pass the tangency test at both
   ends (the goal: at the apex only).
3. *Visibility*: each candidate segment against the polygons gathered for its wedge that are
   nearer than the candidate: clear when its direction is outside a polygon's interval,
   surely blocked when strictly inside the polygon's shrunk interval with the polygon wholly
   nearer, otherwise (the polygon it leaves from or ends on, unless strictly supported there,
   or one it passes beside) the exact test of :meth:`PolygonSet.blocks`.

Nothing of size (nodes x polygons) is built: a batch touches the polygons near its wedges.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles, segment_distances
from impso_ompl.optimal.free_space import GOAL, START, Nodes
from impso_ompl.optimal.polygons import BLOCK, PolygonSet
from impso_ompl.optimal.wedges import (
    TANGENT_EPS,
    Gathered,
    Views,
    Wedges,
    boxes_meeting,
    boxes_meeting_pairs,
    concat_views,
    covered,
    in_wedge,
    supports,
    tangent,
    unit,
    wedge_vertices,
)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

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
        # From a loose start into a vertex of a polygon containing it the segment is not
        # tangent there: the path may go on around that polygon either way (both sides).
        into = (owner // 2 == START) & (nodes.poly[target] >= 0)
        into &= self.start_polys[np.maximum(nodes.poly[target], 0)]
        side = self._side(owner // 2, target)
        owner = np.concatenate([owner, owner[into]])
        target = np.concatenate([2 * target + side, 2 * target[into] + 1 - side[into]])
        order = np.argsort(owner, kind="stable")
        owner, target = owner[order], target[order]
        lengths = np.hypot(*(nodes.points[target // 2] - nodes.points[owner // 2]).T)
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
        axis = unit(nodes.next_pt[dst] - p) - unit(nodes.prev_pt[dst] - p)
        return (np.einsum("cd,cd->c", d, axis) < 0.0).astype(np.int64)

    def _wedges(self, states: IntArray) -> Wedges:
        """The supporting wedge of each state (the whole circle at an end point)."""
        nodes = self.nodes
        node = states // 2
        p = nodes.points[node]
        to_prev, to_next = unit(nodes.prev_pt[node] - p), unit(nodes.next_pt[node] - p)
        end = nodes.poly[node] < 0
        axis = unit(to_next - to_prev)  # e_in + e_out, both unit
        axis[states % 2 == 1] *= -1.0
        axis[end] = [1.0, 0.0]
        turn = np.arctan2(
            to_prev[:, 1] * to_next[:, 0] - to_prev[:, 0] * to_next[:, 1],
            -np.einsum("wd,wd->w", to_prev, to_next),
        )
        half = np.where(end, math.pi, 0.5 * np.abs(turn) + _WEDGE_MARGIN)
        far = np.hypot(*(self.corners[None] - p[:, None]).transpose(2, 0, 1)).max(axis=1)
        return Wedges(
            state=states,
            node=node,
            apex=p,
            axis=axis,
            half=half,
            far=far,
            prev_dir=to_prev,
            next_dir=to_next,
        )

    def _gather(self, wedges: Wedges) -> Gathered:
        """Polygons meeting each wedge up to the radius where it is covered (or the bounds).

        Each round queries only the part of a wedge beyond the previous radius; the first
        radius follows the radii the previous batch needed.
        """
        radius = np.minimum(self.first_radius, wedges.far)
        inner = np.zeros(radius.size)
        cut = np.zeros(radius.size, dtype=bool)
        active = np.arange(radius.size)
        parts: list[Views] = []
        seen = np.zeros(0, dtype=np.int64)  # sorted keys wedge * M + polygon
        while active.size:
            verts = wedge_vertices(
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
                views = concat_views(parts)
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
        return Gathered(concat_views(parts), radius, cut)

    def _query(self, verts: FloatArray) -> tuple[IntArray, IntArray]:
        """Pairs ``(i, m)``: quadrilateral ``verts[i]`` meets polygon ``m``'s bounding box.

        A few (quadrilaterals x polygons) pairs are tested directly; more: the box tree
        gives the boxes meeting each quadrilateral's bounding box, then the same test.
        """
        polys = self.polys
        if verts.shape[0] * len(polys) <= _DENSE_QUERY:
            qi, poly = np.nonzero(boxes_meeting(verts, polys.box_lo, polys.box_hi))
            return qi.astype(np.int64), poly.astype(np.int64)
        lo, hi = verts.min(axis=1), verts.max(axis=1)
        qi, poly = (x.astype(np.int64) for x in polys.tree.query(shapely.box(*lo.T, *hi.T)))
        keep = boxes_meeting_pairs(verts[qi], polys.box_lo[poly], polys.box_hi[poly])
        return qi[keep], poly[keep]

    def _views(self, wedges: Wedges, w: IntArray, poly: IntArray) -> Views:
        """The :class:`Views` of polygons ``poly`` from the apexes of wedges ``w``.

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
        return Views(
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

    def _shrunk_interval(self, v: Views) -> tuple[FloatArray, FloatArray]:
        """The rays strictly inside ``(lo, hi)`` of a view enter the shrunk polygon: its
        interval narrowed by ``3 shrink / distance`` at each end (and a rounding margin)."""
        margin = 3.0 * self.polys.shrink + 1e-15 * np.maximum(v.d_lo, v.d_hi)
        return v.lo + margin / np.maximum(v.d_lo, 1e-300), v.hi - margin / np.maximum(
            v.d_hi, 1e-300
        )

    def _covers(
        self, wedges: Wedges, views: Views, wedge_ids: IntArray, radius: FloatArray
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
        self, wedges: Wedges, wedge_ids: IntArray, radius: FloatArray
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

    def _candidates(self, wedges: Wedges, got: Gathered) -> tuple[IntArray, IntArray]:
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
        self, wedges: Wedges, got: Gathered, cand_w: IntArray, cand: IntArray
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
        # Chunks of candidates with at most about BLOCK (candidate, polygon) pairs each.
        chunk = np.cumsum(count[cand_w[idx]]) // BLOCK
        for part in np.split(idx, np.nonzero(np.diff(chunk))[0] + 1) if idx.size else []:
            ok[part] = self._visible_pairs(wedges, v, first, count, cand_w[part], cand[part])
        return ok

    def _visible_pairs(
        self,
        wedges: Wedges,
        v: Views,
        first: IntArray,
        count: IntArray,
        cw: IntArray,
        cc: IntArray,
    ) -> BoolArray:
        """:meth:`_visible` for candidates ``(cw, cc)`` against every view of their wedge
        (``v`` sorted by wedge; wedge ``w``'s views at ``first[w]``, ``count[w]`` of them)."""
        a, b = wedges.apex[cw], self.nodes.points[cc]
        d = b - a
        dist = np.hypot(d[:, 0], d[:, 1])
        psi = np.arctan2(
            wedges.axis[cw, 0] * d[:, 1] - wedges.axis[cw, 1] * d[:, 0],
            np.einsum("cd,cd->c", wedges.axis[cw], d),
        )
        counts = count[cw]
        seg = np.repeat(np.arange(cc.size), counts)
        pair = first[cw][seg] + np.arange(seg.size) - np.repeat(np.cumsum(counts) - counts, counts)
        p = v.take(pair)
        ang = psi[seg]
        # The tangent vertices may be off by one edge nearly in line with the apex (within
        # ``shrink``): rays that close to the interval's ends enter the shrunk polygon not.
        with np.errstate(over="ignore"):  # a polygon touching the apex: all in view (inf)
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
        maybe &= ~((p.poly == nodes.poly[ends][seg]) & supports(d, a, ends, nodes)[seg])
        maybe &= ~((p.poly == nodes.poly[cc][seg]) & supports(d, b, cc, nodes)[seg])
        blocked = np.zeros(cc.size, dtype=bool)
        blocked[seg[sure]] = True
        test = np.nonzero(maybe & ~sure & ~blocked[seg])[0]
        blocked |= self._blocked(a, b, seg[test], p.poly[test], from_start[test], cc)
        return ~blocked

    # ----------------------------------------------------------------------- box tree

    def _every(self, u: int) -> IntArray:
        """Visible neighbours of ``u`` among every node passing the tangency test with it
        (the exhaustive mode)."""
        nodes = self.nodes
        p = nodes.points[u]
        d = nodes.points - p
        to_prev, to_next = unit(nodes.prev_pt - nodes.points), unit(nodes.next_pt - nodes.points)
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
