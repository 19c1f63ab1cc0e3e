"""Free space of one polygon problem (shapely union) and the graph nodes it keeps.

The obstacles of a problem are the union of its convex polygons (touching and overlapping
grown rectangles merge into one polygon, possibly with holes); the free space is the bounds
box minus that union. A shortest path bends only at convex corners of the union's outline
inside the box: vertices of a polygon that lie in no other polygon. The concave corners where
two polygons' outlines cross, and vertices covered by another polygon, are never nodes; nor
are the vertices of a free component (a pocket enclosed by obstacles, or a region cut off by
obstacles touching the bounds) that holds neither the start nor the goal.

Robustness: the union is taken of the polygons shrunk by ``2 * shrink``, one ``shrink`` more
than the blocking test of :class:`~impso_ompl.optimal.polygons.PolygonSet`, so every path the
search can find lies in the interior of that free space: two polygons that touch along a side
(a passage exactly ``2 r`` wide, valid by tangency) stay apart, and the components can only
join what the search could join, never split it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from impso_ompl.optimal.polygons import PolygonSet

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Grid of the snap-rounded retry of the overlay, relative to the coordinates' magnitude.
SNAP_GRID = 1e-12
#: Node ids of the two end points; polygon vertices follow.
START, GOAL = 0, 1


def free_space(polys: PolygonSet, bounds: FloatArray, slack: float) -> shapely.Geometry:
    """The box ``bounds`` grown by ``slack`` minus the union of the polygons shrunk by
    ``2 * polys.shrink`` (a Polygon or MultiPolygon, holes included)."""
    box = shapely.box(*(bounds[:2] - slack), *(bounds[2:] + slack))
    if len(polys) == 0:
        return box
    shapes = shapely.polygons(polys.offset_vertices(2.0 * polys.shrink))
    try:
        return shapely.difference(box, shapely.unary_union(shapes))
    except shapely.errors.GEOSException:
        # GEOS's floating-point overlay can fail on nearly degenerate polygons far from the
        # origin (a 1e-5 wide box grown by 0.3 at x = 1e6: "side location conflict"); redo
        # it snap-rounded to a grid of SNAP_GRID x the coordinates' magnitude, far below the
        # geometry the world's limits allow (1e-9 x it), after repairing polygons that
        # rounding made self-touching (make_valid). The solver checks its upper path
        # exactly afterwards, so the snapping cannot pass off a colliding path.
        grid = SNAP_GRID * float(max(np.abs(bounds).max() + slack, 1e-300))
        shapes = shapely.set_precision(shapely.make_valid(shapes), grid, mode="pointwise")
        union = shapely.unary_union(shapely.make_valid(shapes), grid_size=grid)
        return shapely.difference(shapely.set_precision(box, grid), union, grid_size=grid)


def components_of(region: shapely.Geometry, points: FloatArray) -> list[int]:
    """Index of the component (part) of ``region`` holding each (2,) point, or -1."""
    parts = shapely.get_parts(region)
    hits = shapely.intersects_xy(parts[:, None], points[None, :, 0], points[None, :, 1])
    return [int(np.argmax(col)) if col.any() else -1 for col in hits.T]


@dataclass(frozen=True, eq=False)
class Nodes:
    """Graph nodes: the start (0), the goal (1), then the kept polygon vertices.

    ``poly``/``vertex`` name each node's polygon vertex (-1 for the end points);
    ``prev_pt``/``next_pt`` are its polygon neighbours (the point itself for the end points);
    ``node_of`` (M, K) maps polygon vertices to node ids (-1 where not kept).
    """

    points: FloatArray  # (N, 2)
    poly: IntArray  # (N,)
    vertex: IntArray  # (N,)
    prev_pt: FloatArray  # (N, 2)
    next_pt: FloatArray  # (N, 2)
    node_of: IntArray  # (M, K)

    def __len__(self) -> int:
        return int(self.points.shape[0])


def make_nodes(
    polys: PolygonSet, start: FloatArray, goal: FloatArray, region: shapely.Geometry
) -> Nodes:
    """Start, goal and the polygon vertices lying in ``region`` (its boundary included)."""
    m_count, k = len(polys), polys.k if len(polys) else 0
    verts = polys.vertices.reshape(-1, 2)
    shapely.prepare(region)
    keep = shapely.intersects_xy(region, verts[:, 0], verts[:, 1]) if verts.size else np.zeros(0)
    keep = np.asarray(keep, dtype=bool)
    node_of = np.full(m_count * k, -1, dtype=np.int64)
    node_of[keep] = 2 + np.arange(int(keep.sum()))
    flat = np.nonzero(keep)[0]
    poly, vertex = flat // max(k, 1), flat % max(k, 1)
    ends = np.stack([start, goal])
    none = np.full(2, -1, dtype=np.int64)
    prev_pt = polys.vertices[poly, (vertex - 1) % max(k, 1)] if flat.size else np.zeros((0, 2))
    next_pt = polys.vertices[poly, (vertex + 1) % max(k, 1)] if flat.size else np.zeros((0, 2))
    return Nodes(
        points=np.concatenate([ends, verts[keep]]),
        poly=np.concatenate([none, poly]),
        vertex=np.concatenate([none, vertex]),
        prev_pt=np.concatenate([ends, prev_pt]),
        next_pt=np.concatenate([ends, next_pt]),
        node_of=node_of.reshape(m_count, k),
    )
