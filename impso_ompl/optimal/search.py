"""Shortest path of one polygon problem: free space, nodes, and a lazy A* over visibility.

A* from the start with the Euclidean distance to the goal as heuristic (admissible and
consistent, so a node's first pop is final and the search stops when the goal is popped);
a node's visible tangent neighbours are computed only when it is expanded
(:class:`~impso_ompl.optimal.visibility.Expander`). Memory grows with what the search
touches: the problem's arrays (vertices, nodes) are O(M K), the search's O(touched nodes).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles
from impso_ompl.optimal.free_space import (
    GOAL,
    START,
    Nodes,
    components_of,
    free_space,
    make_nodes,
)
from impso_ompl.optimal.polygons import PolygonSet
from impso_ompl.optimal.visibility import Expander

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Most nodes whose neighbours are computed together (see ``_astar``).
_BATCH = 48
_ARC = 33


@dataclass(frozen=True, eq=False)
class Solution:
    """Outcome of one polygon problem.

    Attributes:
        length: shortest path length (``inf`` if the goal is unreachable).
        path: (L, 2) the path, start to goal (empty if unreachable).
        nodes: graph nodes (start and goal included).
        edges: visible edges found by the expansions.
        expanded: nodes expanded by A*.
        separated: the start and goal lie in different components of the free space (the
            search was skipped).
    """

    length: float
    path: FloatArray
    nodes: int
    edges: int
    expanded: int
    separated: bool

    @property
    def found(self) -> bool:
        """Whether a path was found."""
        return math.isfinite(self.length)


def solve_polygons(
    polys: PolygonSet,
    start: FloatArray,
    goal: FloatArray,
    bounds: FloatArray,
    slack: float,
    exact: tuple[Obstacles, float] | None,
    exhaustive: bool = False,
) -> Solution:
    """Shortest path from ``start`` to ``goal`` among ``polys`` inside ``bounds``.

    Args:
        polys: the problem's convex polygons.
        start, goal: (2,) points.
        bounds: (4,) ``xmin, ymin, xmax, ymax``; vertices farther than ``slack`` outside
            are not nodes.
        exact: for the upper problem, ``(rectangles, radius)``: an end point inside a
            polygon (within the polygon's margin of its rectangle, e.g. tangent to it) is
            *loose*: its segments are judged against that polygon by the exact distance to
            the rectangle instead (the circumscribed polygon reaches beyond the obstacle).
        exhaustive: test every node pair with the tangency filter (validation).
    """
    ends = np.stack([start, goal])
    if len(polys) == 0:  # the bounds box is convex: the straight segment
        return Solution(float(np.hypot(*(goal - start))), ends, 2, 1, 1, False)
    loose = None
    if exact is not None and len(polys):
        which, poly = polys.inside(ends)
        if which.size:
            loose = (exact[0], exact[1], poly[which == 0], poly[which == 1])
    region = free_space(polys, bounds, slack)
    if loose is None:
        # Enclosed pockets and regions cut off by obstacles touching the bounds: the
        # start and goal must share a component, whose vertices are then the only nodes.
        parts = components_of(region, ends)
        if parts[0] < 0 or parts[0] != parts[1]:
            return Solution(math.inf, np.zeros((0, 2)), 2, 0, 0, True)
        region = shapely.get_parts(region)[parts[0]]
    nodes = make_nodes(polys, start, goal, region)
    expander = Expander(polys, nodes, bounds, slack, loose, exhaustive)
    length, chain, expanded, edges = _astar(expander, nodes.points)
    path = nodes.points[chain] if chain is not None else np.zeros((0, 2))
    return Solution(length, path, len(nodes), edges, expanded, False)


def _astar(expander: Expander, points: FloatArray) -> tuple[float, IntArray | None, int, int]:
    """A* from node 0 to node 1: ``(length, node chain or None, expanded, edges)``.

    Plain A* (one pop, one expansion); only the neighbour computation is batched: a node
    without cached neighbours is expanded together with the next uncached open nodes in
    the queue (:data:`_BATCH` at most), whose turn is near. The nodes expanded are those
    of plain A*; a few batched ones may never be popped.
    """
    goal = points[GOAL]
    best = {START: 0.0}
    parent = {START: -1}
    closed: set[int] = set()
    cache: dict[int, tuple[IntArray, FloatArray]] = {}
    heap = [(float(np.hypot(*(points[START] - goal))), 0.0, START)]
    edges = 0
    while heap:
        _, gu, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        if u == GOAL:
            chain = [GOAL]
            while chain[-1] != START:
                chain.append(parent[chain[-1]])
            return gu, np.array(chain[::-1], dtype=np.int64), len(closed), edges
        if u not in cache:
            came_from = points[parent[u]] if parent[u] >= 0 else points[u]
            batch = _batch(
                heap, closed, cache, u, came_from, expander.nodes, expander.polys.centers
            )
            cache.update(expander.expand(np.array(batch)))
        ids, lengths = cache.pop(u)
        edges += ids.size
        heuristic = np.hypot(*(points[ids] - goal).T)
        for v, w, h in zip(ids.tolist(), lengths.tolist(), heuristic.tolist(), strict=True):
            if v in closed:
                continue
            gv = gu + w
            if gv < best.get(v, math.inf):
                best[v] = gv
                parent[v] = u
                heapq.heappush(heap, (gv + h, gv, v))
    return math.inf, None, len(closed), edges


def _batch(
    heap: list[tuple[float, float, int]],
    closed: set[int],
    cache: dict[int, tuple[IntArray, FloatArray]],
    u: int,
    came_from: FloatArray,
    nodes: Nodes,
    centers: FloatArray,
) -> list[int]:
    """The nodes to expand with ``u``: the vertices that follow ``u`` on its polygon in the
    direction a path arriving from ``came_from`` wraps it (a taut path bends around the
    polygon on the side it turns to), and the next open nodes of ``heap``; none expanded
    or cached before. The heap is left as it was."""
    batch, popped = [u], []
    m = int(nodes.poly[u])
    if m >= 0:
        p, c = nodes.points[u], centers[m]
        d = p - came_from
        step = 1 if d[0] * (c[1] - p[1]) - d[1] * (c[0] - p[0]) >= 0.0 else -1
        k = nodes.node_of.shape[1]
        ring = nodes.node_of[m, (nodes.vertex[u] + step * np.arange(1, _ARC + 1)) % k]
        batch += [v for v in ring.tolist() if v >= 0 and v not in closed and v not in cache]
    while heap and len(batch) < _BATCH and len(popped) < 4 * _BATCH:
        item = heapq.heappop(heap)
        popped.append(item)
        v = item[2]
        if v not in closed and v not in cache and v not in batch:
            batch.append(v)
    for item in popped:
        heapq.heappush(heap, item)
    return batch
