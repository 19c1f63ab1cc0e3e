"""Exact optimum of a world: the shortest collision-free path of the disc, bracketed.

The yardstick for every path length in the project. For a disc of radius ``r`` among filled
(possibly rotated, possibly overlapping) rectangles, the configuration-space obstacles are the
rectangles grown by ``r``: rounded rectangles, four straight sides and four quarter-circle
corner arcs of radius ``r``. The disc centre must stay in the closed ``bounds`` box; tangency
(distance exactly ``r``) is valid.

Method: two polygon shortest-path problems, each solved exactly by a lazy A* over their
visibility (tangent) graph.

* **Lower bound.** Every corner arc is replaced by the inscribed polyline (``arc_segments``
  chords per quarter circle, vertices on the arc). Each polygon lies inside its rounded
  rectangle, so the free space of their union (holes and all) contains the true free space
  and the shortest path can only get shorter: ``lower <= optimum``.
* **Upper bound.** Every corner arc is replaced by the circumscribed polyline (edges tangent
  to a circle of radius ``r + delta``; the sides are offset by ``r + delta`` too). The union
  of these polygons contains the true obstacles, so the shortest path of this problem is
  feasible for the true one: ``optimum <= upper``. ``delta = 1e-8 * L`` (``L`` the larger side
  of the bounds) is an outward safety margin so that numerical tangency never fails the exact
  check; it can only increase ``upper`` (by about ``delta`` times the path's total turning,
  i.e. ~1e-8 relative). The returned :attr:`OptimalPath.path` is this path, checked against
  the exact segment-rectangle distances of :mod:`impso_ompl.geometry` before it is returned.
  If no path keeps that margin, or the gap exceeds 0.1 % (the optimum needs a passage
  exactly ``2 r`` wide, valid by tangency), the upper problem is solved again with
  ``delta = 0`` and the shorter path is kept; that path may miss the exact check by
  rounding (up to the tolerance, 1e-11 * L), and :attr:`OptimalPath.certified` is then
  False. Passages within that tolerance of ``2 r`` are decided by rounding.

One polygon problem (:mod:`~impso_ompl.optimal.search`), for M rectangles of K vertices:

* **Blocking.** A segment is blocked by a polygon when it enters the polygon shrunk by the
  tolerance ``tol = 1e-11 * L`` (:meth:`PolygonSet.blocks`: Cyrus-Beck clipping): touching
  and grazing are allowed, and two polygons that touch along a side (a passage exactly
  ``2 r`` wide) leave it open. The interior of the union is the union of the interiors, so
  this is "the open segment does not enter the union", made robust.
* **Free space and nodes** (:mod:`~impso_ompl.optimal.free_space`). ``shapely.unary_union`` of
  the polygons (shrunk by ``2 tol``) merges touching and overlapping grown rectangles into
  polygons with holes; the free space is the bounds box minus that union. A shortest path
  bends only at convex corners of the union's outline, which are polygon vertices lying in
  no other polygon: the graph nodes are the start, the goal and the polygon vertices in the
  free space. Concave corners (where outlines cross), vertices covered by other polygons and
  vertices outside the bounds are never nodes. *Holes and the bounds*: the free space splits
  into components (pockets enclosed by obstacles, regions cut off by obstacles touching the
  bounds); when the start and the goal lie in different components the problem has no path
  and no search runs; otherwise only the vertices of their component are nodes. A segment
  between two points of the (convex) bounds box stays in it.
* **Edges.** A shortest path's segment ending at a polygon vertex lies on a supporting line of
  that polygon there (the tangency test: the vertex's polygon neighbours are not strictly on
  opposite sides; within 1e-7 rad counts as on the line). So at a node the possible
  directions form two narrow opposite *wedges* (``pi/2 / arc_segments`` wide at an arc
  vertex), and a taut path keeps the side on which it wraps a vertex (it arrives and leaves
  with the polygon on the side it turns to): the search runs over states (vertex, side), and
  a state's neighbours lie in one wedge. The start has the whole circle.
* **Lazy visibility** (:mod:`~impso_ompl.optimal.visibility`). A state's neighbours are
  computed when A* expands it: the polygons meeting its wedge are gathered (box tree, the
  wedge cut at a radius that doubles until the wedge is covered: every ray of it enters a
  nearer polygon or leaves the bounds, so nothing farther is visible); candidates are the
  gathered polygons' tangent vertices seen from the node (and the goal); each candidate
  segment is tested against the gathered polygons only, most pairs decided by angular
  intervals, the rest by the exact blocking test. Nothing of size (nodes x rectangles) is
  ever built: memory is O(M K) for the polygons and nodes plus what the search touches.
* **Search.** A* from the start with the Euclidean distance to the goal as heuristic
  (admissible and consistent), stopping when the goal is popped; a state's neighbours are
  computed in batches with the states that follow it along its polygon and the next open
  states of the queue (speculative, never changing which states are expanded).

In the upper problem a start or goal within ``delta`` of an obstacle (e.g. tangent to it)
lies inside a circumscribed polygon (a *loose* end); for its segments the exact segment
distance to that rectangle (``>= r``) replaces the polygon test, the tangency test is skipped
at the vertices of that polygon, and the polygon does not count in the coverage test.

``exhaustive=True`` tests every node as a candidate at every expansion (both wedges, the side
rule unused, visibility by the box tree): a slow reference for the same polygon problems.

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

Cost (``python -m compare.bench_optimal``, table in ``docs/results.md``, 2-core machine):
the project's terrains (12-30 rectangles) take 0.05-0.25 s; maps of 2,000 rectangles 5-6 s
and 140-160 MB; 10,000 rectangles 13-70 s and under 700 MB.
"""

from __future__ import annotations

from impso_ompl.optimal.polygons import circumscribed_polygons, inscribed_polygons
from impso_ompl.optimal.result import NoPathError, OptimalPath, gap_percent
from impso_ompl.optimal.solver import DEFAULT_ARC_SEGMENTS, shortest_path

__all__ = [
    "DEFAULT_ARC_SEGMENTS",
    "NoPathError",
    "OptimalPath",
    "circumscribed_polygons",
    "gap_percent",
    "inscribed_polygons",
    "shortest_path",
]
