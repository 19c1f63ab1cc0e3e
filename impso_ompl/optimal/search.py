"""Shortest path of one polygon problem: free space, nodes, and a lazy A* over visibility.

A* from the start with the Euclidean distance to the goal as heuristic (admissible and
consistent, so a state's first pop is final and the search stops when the goal is popped),
over states (vertex, wrapping side); a state's visible tangent neighbours are computed only
when it is expanded (:class:`~impso_ompl.optimal.visibility.Expander`). Memory grows with
what the search touches: the problem's arrays (vertices, nodes) are O(M K), the search's
O(touched states).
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

#: States taken from the queue's front into one batch of neighbour computations, at most.
_BATCH = 48
#: Vertices that follow an expanded state along its polygon taken into its batch.
_ARC = 33


@dataclass(frozen=True, eq=False)
class Solution:
    """Outcome of one polygon problem.

    Attributes:
        length: shortest path length (``inf`` if the goal is unreachable).
        path: (L, 2) the path, start to goal (empty if unreachable).
        nodes: graph nodes (start and goal included).
        edges: visible edges found by the expansions.
        expanded: search states expanded by A*.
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
    """A* from the start to the goal: ``(length, node chain or None, expanded, edges)``.

    The search runs over states ``2 * node + side`` (see :meth:`Expander.expand`); the
    start is state ``2 * START``, and reaching the goal on any side ends the search. Plain
    A* (one pop, one expansion); only the neighbour computation is batched: a state without
    cached neighbours is expanded with the states that follow it along its polygon and the
    next uncached open states of the queue (see :func:`_batch`), whose turn is near; a few
    of those may never be popped.
    """
    goal = points[GOAL]
    first = 2 * START
    best = {first: 0.0}
    parent = {first: -1}
    closed: set[int] = set()
    cache: dict[int, tuple[IntArray, FloatArray]] = {}
    heap = [(float(np.hypot(*(points[START] - goal))), 0.0, first)]
    edges = 0
    while heap:
        _, gu, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        if u // 2 == GOAL:
            chain = [u]
            while parent[chain[-1]] >= 0:
                chain.append(parent[chain[-1]])
            nodes = np.array(chain[::-1], dtype=np.int64) // 2
            return gu, nodes, len(closed), edges
        if u not in cache:
            cache.update(expander.expand(np.array(_batch(heap, closed, cache, u, expander.nodes))))
        ids, lengths = cache.pop(u)
        edges += ids.size
        heuristic = np.hypot(*(points[ids // 2] - goal).T)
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
    nodes: Nodes,
) -> list[int]:
    """The states to expand with state ``u``: the vertices that follow it on its polygon
    in its wrapping direction (side 0 counter-clockwise: the next vertices, reached on side
    0; side 1: the previous ones, on side 1), and the next open states of ``heap``; none
    expanded or cached before. The heap is left as it was."""
    batch, popped = [u], []
    node, side = divmod(u, 2)
    m = int(nodes.poly[node])
    if m >= 0:
        step = 1 if side == 0 else -1
        k = nodes.node_of.shape[1]
        ring = nodes.node_of[m, (nodes.vertex[node] + step * np.arange(1, _ARC + 1)) % k]
        batch += [
            s
            for v in ring.tolist()
            if v >= 0
            for s in [2 * v + side]
            if s not in closed and s not in cache
        ]
    while heap and len(batch) < _BATCH and len(popped) < 4 * _BATCH:
        item = heapq.heappop(heap)
        popped.append(item)
        v = item[2]
        if v not in closed and v not in cache and v not in batch:
            batch.append(v)
    for item in popped:
        heapq.heappush(heap, item)
    return batch
