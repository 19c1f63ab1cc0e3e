""":func:`shortest_path`: the lower and upper polygon problems of a world, solved and checked."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles, point_distances, segment_distances
from impso_ompl.optimal.polygons import PolygonSet
from impso_ompl.optimal.result import NoPathError, OptimalPath
from impso_ompl.optimal.search import Solution, solve_polygons

FloatArray = NDArray[np.float64]

#: Chords per quarter-circle corner arc used by :func:`shortest_path` unless told otherwise.
DEFAULT_ARC_SEGMENTS = 32
#: Outward offset of the upper-bound polygons, relative to the bounds' larger side.
_REL_OFFSET = 1e-8
#: Arcs of radius below this (relative to L) get one chord (their error is below ~1e-7 L).
_MIN_ARC = 1e-6
#: Relative gap above which the upper problem is solved again without the offset.
_RETRY_GAP = 1e-3
#: The margin-free upper path must be shorter than the margin's by this (relative) to
#: replace it: a passage the margin closed, not the margin's own ~1e-8 cost.
_MARGIN_GAIN = 1e-6
#: Numerical tolerance of the polygon tests (interior depth, bounds), relative likewise.
_REL_TOL = 1e-11
#: Segments per exact clearance call (bounds the (S, M) distance block).
_CLEARANCE_BLOCK = 1 << 18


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


def _check_arc_segments(arc_segments: Any) -> int:
    if (
        isinstance(arc_segments, bool)
        or not isinstance(arc_segments, (int, np.integer))
        or arc_segments < 1
    ):
        raise ValueError(
            f"shortest_path: arc_segments must be an integer >= 1, got {arc_segments!r}"
        )
    return int(arc_segments)


def shortest_path(
    world: Any, *, arc_segments: int = DEFAULT_ARC_SEGMENTS, exhaustive: bool = False
) -> OptimalPath:
    """Bracket the length of the shortest collision-free path of ``world``'s disc.

    Args:
        world: a :class:`impso_ompl.world.World` (anything with ``name``, ``bounds``,
            ``robot_radius``, ``start``, ``goal`` and ``obstacles``).
        arc_segments: chords per quarter-circle corner arc (>= 1); the gap shrinks as its
            inverse square (see :mod:`impso_ompl.optimal`).
        exhaustive: at every expansion test every node as a candidate neighbour instead of
            the wedge-gathered ones (O(N) per expansion; same result, for validation).

    Returns:
        An :class:`OptimalPath` with ``lower <= optimum <= upper`` and the upper path.

    Raises:
        NoPathError: the start or goal is invalid, or no path connects them (the message
            names the world).
        ValueError: ``arc_segments`` < 1, or a malformed world.
    """
    t0 = time.perf_counter()
    arc_segments = _check_arc_segments(arc_segments)
    name, obs, radius, start, goal, bounds = _world_arrays(world)
    _check_endpoint(name, "start", start, obs, radius, bounds)
    _check_endpoint(name, "goal", goal, obs, radius, bounds)
    gap = goal - start
    if float(np.sqrt(gap @ gap)) == 0.0:  # start on the goal (to rounding): stay, length 0
        path = np.stack((start, goal))
        return OptimalPath(
            lower=0.0,
            upper=0.0,
            path=path,
            lower_path=path.copy(),
            clearance=_clearance(path, obs, radius),
            arc_segments=arc_segments,
            nodes=2,
            edges=1,
            seconds=time.perf_counter() - t0,
            world_name=name,
        )
    scale = float(max(bounds[2] - bounds[0], bounds[3] - bounds[1]))
    tol, offset = _REL_TOL * scale, _REL_OFFSET * scale

    def chords(rho: float) -> int:  # arcs far below the map's scale: one chord is plenty
        return arc_segments if rho >= _MIN_ARC * scale else 1

    lower_set = PolygonSet.build(obs, "inscribed", radius, chords(radius), tol)
    lower = solve_polygons(lower_set, start, goal, bounds, tol, None, exhaustive)
    if not lower.found:
        raise NoPathError(
            f"world {name!r}: the goal {tuple(goal.tolist())} cannot be reached from the start "
            f"{tuple(start.tolist())} by a disc of radius {radius:g}"
        )
    best = _solve_upper(
        obs, radius, start, goal, bounds, (offset, tol), lower.length, chords, exhaustive
    )
    if best is None:
        raise NoPathError(
            f"world {name!r}: every path found for a disc of radius {radius:g} passes a "
            f"passage too tight to certify (lower bound {lower.length:.9g}); none keeps clear "
            f"of the circumscribed polygons with arc_segments={arc_segments}: increase "
            f"arc_segments"
        )
    margin, upper = best
    clearance = _clearance(upper.path, obs, radius)
    # With the margin the path clears by construction; without it (a passage exactly 2 r
    # wide) rounding may leave it short by about ``tol``. Anything worse is a bug.
    path = upper.path
    if not (
        np.all((path >= bounds[:2]) & (path <= bounds[2:]))
        and clearance >= (0.0 if margin > 0.0 else -10.0 * tol)
    ):
        raise RuntimeError(
            f"world {name!r}: internal error, the upper-bound path fails the exact collision "
            f"check (clearance {clearance:.3g}, margin {margin:.3g})"
        )
    return OptimalPath(
        lower=float(lower.length),
        upper=float(upper.length),
        path=path,
        lower_path=lower.path,
        clearance=clearance,
        arc_segments=arc_segments,
        nodes=upper.nodes,
        edges=upper.edges,
        seconds=time.perf_counter() - t0,
        world_name=name,
        expanded=upper.expanded,
    )


def _solve_upper(
    obs: Obstacles,
    radius: float,
    start: FloatArray,
    goal: FloatArray,
    bounds: FloatArray,
    offset_tol: tuple[float, float],
    lower: float,
    chords: Any,
    exhaustive: bool,
) -> tuple[float, Solution] | None:
    """The upper problem with the safety margin, and again without it when no path keeps
    the margin or the gap to ``lower`` exceeds :data:`_RETRY_GAP`: ``(margin, solution)``
    of the shorter, or None. The margin-free path replaces the margin's only when it is
    shorter by more than :data:`_MARGIN_GAIN` (relative): the margin itself costs about
    ``offset`` times the path's turning (~1e-8 relative), so a path that is shorter only by
    that is the same route, uncertified; the certified one is kept."""
    offset, tol = offset_tol
    best: tuple[float, Solution] | None = None
    for margin in (offset, 0.0):
        if best is not None and best[1].length - lower <= _RETRY_GAP * best[1].length:
            break  # tight enough: no passage of width ~2 r is needed
        rho = radius + margin
        upper_set = PolygonSet.build(obs, "circumscribed", rho, chords(rho), tol)
        found = solve_polygons(upper_set, start, goal, bounds, 0.0, (obs, radius), exhaustive)
        if found.found and (best is None or found.length < best[1].length * (1.0 - _MARGIN_GAIN)):
            best = (margin, found)
    return best


def _clearance(path: FloatArray, obs: Obstacles, radius: float) -> float:
    """Least exact distance from the (L, 2) path's segments to a rectangle, minus ``radius``.

    Computed in blocks of segments, so the (segments x rectangles) distances never exceed
    :data:`_CLEARANCE_BLOCK` elements at once.
    """
    if len(obs) == 0:
        return math.inf
    a, b = (path[:-1], path[1:]) if path.shape[0] > 1 else (path, path)
    rows = max(1, _CLEARANCE_BLOCK // len(obs))
    least = math.inf
    for i0 in range(0, a.shape[0], rows):
        dist = segment_distances(a[i0 : i0 + rows], b[i0 : i0 + rows], obs)
        least = min(least, float(dist.min()))
    return least - radius
