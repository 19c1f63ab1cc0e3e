"""Random valid, solvable worlds, and a conservative grid test that a world is solvable.

:func:`random_world` draws every number from one ``numpy.random.Generator`` seeded with
``seed``, so a seed always gives the same world. Three kinds:

- ``"clutter"``: boxes of random size and position, about 30 % of them rotated; start near
  the lower-left corner, goal near the upper-right one.
- ``"corridor"``: parallel vertical walls across the map, each with one gap (a wall of two
  pieces) or with its gap at one end (one piece), like terrain #1; start on the left, goal on
  the right.
- ``"maze-like"``: the walls of a random perfect maze on a g x g cell grid
  (g = ceil(sqrt(n)) + 1, so the maze has (g - 1)^2 >= n walls), of which n are kept at
  random; each removed wall is one more opening (loop). Start in the lower-left cell, goal in
  the upper-right cell.

Each kind produces exactly ``n_obstacles`` rectangles. Every world returned has valid start
and goal and passed :func:`grid_path` (the goal is reachable).

:func:`grid_path` is conservative: a cell is free only if every point of it is a valid disc
centre (distance from the cell centre >= radius + half the cell diagonal), and the returned
polyline runs from cell centre to 8-neighbour cell centre, so it is a valid path. It may miss
passages narrower than about ``2 * robot_radius + 2.5 * cell``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles, point_distances
from impso_ompl.world import Rectangle, World

__all__ = ["KINDS", "free_cells", "grid_path", "random_world"]

KINDS = ("clutter", "corridor", "maze-like")

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_MAX_ATTEMPTS = 50  # whole-world redraws before giving up on a set of arguments
_MAX_CELLS = 4_000_000  # largest occupancy grid grid_path builds
_CHUNK = 16_384  # points per point_distances call (bounds the (P, M) temporaries)
_GEN_CELLS_PER_SIDE = 250  # grid resolution of the solvability check in random_world


# ---------------------------------------------------------------------------------------------
# Conservative occupancy grid and breadth-first search.


def free_cells(world: World, cell: float | None = None) -> tuple[BoolArray, FloatArray, FloatArray]:
    """Cells of the workspace every point of which is a valid disc centre.

    Args:
        world: the world.
        cell: cell side (world units); default ``min(width, height) / 400``. The grid has
            ``ceil(width / cell) x ceil(height / cell)`` cells exactly covering the bounds.

    Returns:
        ``(free, xs, ys)``: ``free`` (nx, ny) bool, ``xs`` (nx,) and ``ys`` (ny,) cell centres.
    """
    xmin, ymin, xmax, ymax = world.bounds
    width, height = xmax - xmin, ymax - ymin
    if cell is None:
        cell = min(width, height) / 400.0
    if isinstance(cell, bool) or not (
        isinstance(cell, numbers.Real) and math.isfinite(cell) and cell > 0
    ):
        raise ValueError(f"cell: must be a finite number > 0, got {cell!r}")
    nx, ny = max(1, math.ceil(width / cell)), max(1, math.ceil(height / cell))
    if nx * ny > _MAX_CELLS:
        raise ValueError(f"cell: {cell!r} gives {nx} x {ny} cells, more than {_MAX_CELLS}")
    cx, cy = width / nx, height / ny
    xs = xmin + (np.arange(nx) + 0.5) * cx
    ys = ymin + (np.arange(ny) + 0.5) * cy
    if not world.rectangles:
        return np.ones((nx, ny), dtype=bool), xs, ys
    centres = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    need = world.robot_radius + 0.5 * math.hypot(cx, cy)
    obs = world.obstacles
    free = np.empty(len(centres), dtype=bool)
    for lo in range(0, len(centres), _CHUNK):  # chunks only bound memory; each is vectorised
        chunk = centres[lo : lo + _CHUNK]
        free[lo : lo + _CHUNK] = point_distances(chunk, obs).min(axis=1) >= need
    return free.reshape(nx, ny), xs, ys


def _dilate8(mask: BoolArray) -> BoolArray:
    """Boolean dilation by the 3 x 3 square (8-neighbourhood), separable."""
    rows = mask.copy()
    rows[1:] |= mask[:-1]
    rows[:-1] |= mask[1:]
    out = rows.copy()
    out[:, 1:] |= rows[:, :-1]
    out[:, :-1] |= rows[:, 1:]
    return out


_NEIGHBOURS = [(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0)]


def grid_path(world: World, cell: float | None = None) -> FloatArray | None:
    """A valid start-to-goal polyline through free grid cells, or ``None`` if none is found.

    Breadth-first wavefront over 8-connected free cells (see :func:`free_cells`). ``None``
    means no path at this resolution; a finer ``cell`` can find narrower passages.

    Returns:
        (L, 2) points: start, the centres of the visited cells, goal.
    """
    free, xs, ys = free_cells(world, cell)
    xmin, ymin, xmax, ymax = world.bounds
    nx, ny = free.shape

    def index(p: tuple[float, float]) -> tuple[int, int]:
        i = min(nx - 1, int((p[0] - xmin) / (xmax - xmin) * nx))
        j = min(ny - 1, int((p[1] - ymin) / (ymax - ymin) * ny))
        return i, j

    s, g = index(world.start), index(world.goal)
    if not (free[s] and free[g]):
        return None
    dist = np.full(free.shape, -1, dtype=np.int64)
    dist[s] = 0
    frontier = np.zeros_like(free)
    frontier[s] = True
    step = 0
    while dist[g] < 0:
        step += 1
        frontier = _dilate8(frontier) & free & (dist < 0)
        if not frontier.any():
            return None
        dist[frontier] = step
    cells = [g]
    i, j = g
    while dist[i, j] > 0:  # walk back down the wavefront labels
        for di, dj in _NEIGHBOURS:
            a, b = i + di, j + dj
            if 0 <= a < nx and 0 <= b < ny and dist[a, b] == dist[i, j] - 1:
                i, j = a, b
                break
        cells.append((i, j))
    idx = np.array(cells[::-1])
    centres = np.stack([xs[idx[:, 0]], ys[idx[:, 1]]], axis=1)
    return np.vstack([np.array(world.start), centres, np.array(world.goal)])


# ---------------------------------------------------------------------------------------------
# Random worlds.

Layout = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]
"""(start (2,), goal (2,), centres (n, 2), sizes (n, 2), rotations_deg (n,))."""


def _clutter(rng: np.random.Generator, size: float, n: int, radius: float) -> Layout:
    start = rng.uniform(0.03, 0.12, 2) * size
    goal = size - rng.uniform(0.03, 0.12, 2) * size
    side = size * min(0.3, math.sqrt(0.2 / max(n, 1)))  # about 20 % of the area covered
    keep = radius + 0.03 * size  # clearance kept around start and goal
    centres, sizes, rots = np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    for _ in range(1000):
        k = n - len(centres)
        if k == 0:
            break
        c = rng.uniform(0.0, size, (k, 2))
        wh = side * rng.uniform(0.4, 1.6, (k, 2))
        rot = np.where(rng.random(k) < 0.3, rng.uniform(-60.0, 60.0, k), 0.0)
        obs = Obstacles(c, 0.5 * wh, np.radians(rot))
        ok = point_distances(np.array([start, goal]), obs).min(axis=0) >= keep
        centres = np.vstack([centres, c[ok]])
        sizes = np.vstack([sizes, wh[ok]])
        rots = np.concatenate([rots, rot[ok]])
    else:  # pragma: no cover - needs boxes larger than the map
        raise ValueError(f"cannot place {n} boxes clear of start and goal in a {size} map")
    return start, goal, centres, sizes, rots


def _corridor(rng: np.random.Generator, size: float, n: int, radius: float) -> Layout:
    start = np.array([0.05, rng.uniform(0.1, 0.9)]) * size
    goal = np.array([0.95, rng.uniform(0.1, 0.9)]) * size
    cols = math.ceil(n / 2)
    if cols == 0:
        return start, goal, np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    spacing = 0.6 * size / max(cols - 1, 1)
    xs = (np.linspace(0.2, 0.8, cols) if cols > 1 else np.array([0.5])) * size
    xs = xs + rng.uniform(-0.15, 0.15, cols) * min(spacing, 0.4 * size)
    thick = min(0.04 * size, 0.3 * spacing)
    gap = np.maximum(rng.uniform(0.1, 0.18, cols) * size, 4.0 * radius + 0.02 * size)
    two = rng.permutation(cols) < n - cols  # exactly n - cols walls get a middle gap
    mid = rng.uniform(0.1 * size + gap / 2, 0.9 * size - gap / 2)  # middle-gap centres
    top = rng.random(cols) < 0.5  # one-piece walls: gap at the top (else at the bottom)
    lo = np.where(two, 0.0, np.where(top, 0.0, gap))  # lower (or only) piece
    hi = np.where(two, mid - gap / 2, np.where(top, size - gap, size))
    lo2, hi2 = (mid + gap / 2)[two], np.full(int(two.sum()), size)  # upper pieces
    x = np.concatenate([xs, xs[two]])
    y0, y1 = np.concatenate([lo, lo2]), np.concatenate([hi, hi2])
    centres = np.stack([x, 0.5 * (y0 + y1)], axis=1)
    sizes = np.stack([np.full(len(x), thick), y1 - y0], axis=1)
    return start, goal, centres, sizes, np.zeros(len(x))


def _maze(rng: np.random.Generator, size: float, n: int, radius: float) -> Layout:
    g = max(2, math.ceil(math.sqrt(n)) + 1)
    cell = size / g
    thick = min(0.04 * size, 0.15 * cell)
    if cell - thick < 6.0 * radius + 6.0 * size / _GEN_CELLS_PER_SIDE:
        raise ValueError(
            f"n_obstacles: {n} walls make maze passages ({cell - thick:.3g}) too narrow for "
            f"robot_radius {radius!r} in a map of size {size!r}"
        )
    # Random depth-first search over the g x g cells: a spanning tree = a perfect maze.
    opened: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    visited = np.zeros((g, g), dtype=bool)
    visited[0, 0] = True
    stack = [(0, 0)]
    while stack:
        i, j = stack[-1]
        nbrs = [
            (i + di, j + dj)
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= i + di < g and 0 <= j + dj < g and not visited[i + di, j + dj]
        ]
        if not nbrs:
            stack.pop()
            continue
        nxt = nbrs[int(rng.integers(len(nbrs)))]
        opened.add((min((i, j), nxt), max((i, j), nxt)))
        visited[nxt] = True
        stack.append(nxt)
    walls = []  # (centre x, centre y, width, height) of each closed interior edge
    for i in range(g):
        for j in range(g):
            if i + 1 < g and ((i, j), (i + 1, j)) not in opened:  # wall at x = (i + 1) cell
                walls.append(((i + 1) * cell, (j + 0.5) * cell, thick, cell + thick))
            if j + 1 < g and ((i, j), (i, j + 1)) not in opened:  # wall at y = (j + 1) cell
                walls.append(((i + 0.5) * cell, (j + 1) * cell, cell + thick, thick))
    keep = np.sort(rng.choice(len(walls), size=n, replace=False))
    arr = np.array(walls, dtype=np.float64).reshape(-1, 4)[keep]
    start = (0.5 + rng.uniform(-0.15, 0.15, 2)) * cell
    goal = size - (0.5 + rng.uniform(-0.15, 0.15, 2)) * cell
    return start, goal, arr[:, :2], arr[:, 2:], np.zeros(n)


_BUILDERS: dict[str, Callable[[np.random.Generator, float, int, float], Layout]] = {
    "clutter": _clutter,
    "corridor": _corridor,
    "maze-like": _maze,
}


def _int_arg(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name}: must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _positive_arg(name: str, value: object) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return float(value)


def random_world(
    seed: int,
    size: float = 100.0,
    n_obstacles: int = 15,
    kind: str = "clutter",
    robot_radius: float | None = None,
) -> World:
    """A random world whose start and goal are valid and whose goal is reachable.

    Args:
        seed: seed of the ``numpy.random.Generator`` every draw comes from (integer >= 0).
        size: side of the square workspace ``[0, size]^2``, world units.
        n_obstacles: number of rectangles (exactly), >= 0.
        kind: ``"clutter"``, ``"corridor"`` or ``"maze-like"`` (see the module docstring).
        robot_radius: disc radius; default ``size / 400`` (0.25 on a 100 x 100 map, as
            terrain #1). At most ``size / 40``.

    Raises:
        ValueError: naming the argument and value for a bad argument, or when no solvable
            world is found in 50 draws (too many obstacles for the map).
    """
    seed = _int_arg("seed", seed, 0)
    size = _positive_arg("size", size)
    n = _int_arg("n_obstacles", n_obstacles, 0)
    if kind not in _BUILDERS:
        raise ValueError(f"kind: must be one of {', '.join(KINDS)}, got {kind!r}")
    radius = size / 400.0 if robot_radius is None else _positive_arg("robot_radius", robot_radius)
    if radius > size / 40.0:
        raise ValueError(f"robot_radius: must be <= size / 40 = {size / 40.0!r}, got {radius!r}")
    decimals = max(0, 4 - math.floor(math.log10(size)))  # ~5 significant digits
    rng = np.random.default_rng(seed)
    call = (
        f"impso_ompl.world_gen.random_world(seed={seed}, size={size!r}, n_obstacles={n}, "
        f"kind={kind!r}, robot_radius={radius!r})"
    )
    for _ in range(_MAX_ATTEMPTS):
        start, goal, centres, sizes, rots = _BUILDERS[kind](rng, size, n, radius)
        start, goal = np.round(start, decimals), np.round(goal, decimals)
        centres, sizes = np.round(centres, decimals), np.round(sizes, decimals)
        rects = tuple(
            Rectangle(center=tuple(c), size=tuple(s), rotation_deg=float(a))
            for c, s, a in zip(
                centres.tolist(), sizes.tolist(), np.round(rots, 1).tolist(), strict=True
            )
        )
        # Rounding moves things by < 1e-4 * size; the clearances above are far larger, but
        # World() re-checks start and goal regardless.
        world = World(
            name=f"random-{kind}-{seed}",
            description=(
                f"Random {kind} world: {n} rectangles in a {size:g} x {size:g} square, seed {seed}."
            ),
            bounds=(0.0, 0.0, size, size),
            robot_radius=radius,
            start=tuple(start.tolist()),
            goal=tuple(goal.tolist()),
            rectangles=rects,
            source=call,
        )
        if grid_path(world, cell=size / _GEN_CELLS_PER_SIDE) is not None:
            return world
    raise ValueError(
        f"n_obstacles: no solvable {kind!r} world with {n} obstacles, size {size!r} and "
        f"robot_radius {radius!r} in {_MAX_ATTEMPTS} draws (seed {seed}); use fewer obstacles"
    )
