"""Benchmarks of the vectorised checker: batch costs, cost against map size, IMPSO on big maps.

A script that prints tables (``docs/results.md`` quotes them), not a timed test::

    python -m compare.bench_geometry                   # all three parts (about 3 min idle)
    python -m compare.bench_geometry --part map-size   # checker cost against map size
    python -m compare.bench_geometry --part impso      # IMPSO on 2,000 rectangles vs terrain 1
    python -m compare.bench_geometry --part batches    # batch costs on small worlds

Parts:

* ``batches`` -- CPU microseconds per ``path_violation`` / ``paths_valid`` call on small
  synthetic worlds and the four terrains (best of 7).
* ``map-size`` -- worlds of 30 ... 10,000 rectangles at one density (:func:`density_world`:
  0.4 to 2 m wide, 30 % rotated, in a square whose side grows with sqrt(M)): the time per
  segment of ``path_violation`` for IMPSO-like batches (40 paths x 12 waypoints crossing the
  map) and for short roadmap-like edges, per state of ``states_valid``, each with the dense
  pre-filter of before the index (``spatial_index="dense"``: every rectangle x segment bounding
  box test; identical results) and with the grid; and FCL's ``state_valid`` /
  ``segment_valid`` per query, and its ``clearance`` of a colliding disc before (a loop over
  every box, the old code) and after (the broadphase).
* ``impso`` -- median CPU time of ``ss.solve`` (``impso_ompl.planner.IMPSO``, paper protocol
  ``anytime=False``, on ``impso_ompl.problem.make_setup``) over ``--solves`` seeds,
  interleaved, on terrain #1, on terrain #1 rasterised into 1,920 cells of 1 x 1.5 m (the
  same free space, as an occupancy-grid map), and on 2,000 random rectangles with a carved
  corridor; with the grid and with the dense pre-filter; then, with ``--profile``, where the
  time of one solve goes.

CPU times (``time.process_time``) are less sensitive to other jobs than wall times, but a
loaded machine still slows everything (print ``uptime`` with the numbers).
"""

from __future__ import annotations

import inspect
import math
import statistics
import time
import timeit
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from compare.options import Parser
from impso_ompl import geometry
from impso_ompl.geometry import BatchChecker, Obstacles
from impso_ompl.world import Rectangle, World, WorldError, load_world

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
PARTS = ("batches", "map-size", "impso")
SIZES = (30, 100, 300, 1000, 3000, 10000)
RADIUS = 0.2  # robot radius of the map-size worlds


def cpu_us(fn: Callable[[], object], number: int = 300, repeat: int = 7) -> float:
    """Best-of-``repeat`` CPU time of one call of ``fn``, in microseconds."""
    best = min(timeit.repeat(fn, number=number, repeat=repeat, timer=time.process_time))
    return best / number * 1e6


# -- part "batches" -----------------------------------------------------------------------


def _report(label: str, checker: BatchChecker, paths: np.ndarray) -> None:
    """Print the cost of both batch queries on ``paths`` of shape (N, L, 2)."""
    violation = cpu_us(lambda: checker.path_violation(paths))
    valid = cpu_us(lambda: checker.paths_valid(paths))
    print(f"{label:48s} path_violation {violation:7.0f} us  paths_valid {valid:7.0f} us")


def part_batches(rng: np.random.Generator) -> None:
    print("synthetic 10 x 10 world, r = 0.2, rectangles 0.4-2.0 wide, random rotations")
    for m in (10, 20, 30):
        obs = Obstacles(
            rng.uniform(0, 10, (m, 2)), rng.uniform(0.2, 1.0, (m, 2)), rng.uniform(-np.pi, np.pi, m)
        )
        checker = BatchChecker(obs, 0.2, (0.0, 0.0, 10.0, 10.0))
        for n, length in ((40, 8), (160, 12)):
            line = np.linspace([0.5, 0.5], [9.5, 9.5], length)
            swarm_like = line + rng.normal(0.0, 1.0, (n, length, 2))
            uniform = rng.uniform(0, 10, (n, length, 2))
            _report(f"M={m:2d} N={n:3d} L={length:2d} swarm-like", checker, swarm_like)
            _report(f"M={m:2d} N={n:3d} L={length:2d} uniform", checker, uniform)
    print("terrains: waypoints scattered about the start-goal line")
    for t in range(1, 5):
        world = load_world(WORLDS / f"terrain{t}.toml")
        checker = BatchChecker.from_world(world)
        span = max(world.bounds[2] - world.bounds[0], world.bounds[3] - world.bounds[1])
        for n, length in ((40, 8), (160, 12)):
            paths = np.linspace(world.start, world.goal, length) + rng.normal(
                0.0, 0.1 * span, (n, length, 2)
            )
            paths[:, 0], paths[:, -1] = world.start, world.goal
            _report(f"terrain{t} M={len(world.rectangles)} N={n} L={length}", checker, paths)


# -- part "map-size" ----------------------------------------------------------------------


def density_world(m: int, rng: np.random.Generator) -> World:
    """``m`` random rectangles at the density of 30 in a 10 x 10 map (about 35 % covered).

    Full sizes uniform in [0.4, 2.0] m, 30 % rotated (uniform angle), centres uniform in a
    square of side ``10 sqrt(m / 30)``; robot radius :data:`RADIUS`. Start and goal are two
    corners; they need not be valid (the checker costs do not depend on it).
    """
    side = 10.0 * math.sqrt(m / 30.0)
    centres = rng.uniform(0.0, side, (m, 2))
    sizes = rng.uniform(0.4, 2.0, (m, 2))
    rot = np.where(rng.random(m) < 0.3, rng.uniform(-180.0, 180.0, m), 0.0)
    return _world(f"density-{m}", side, RADIUS, centres, sizes, rot)


def _world(
    name: str,
    side: float,
    radius: float,
    centres: np.ndarray,
    sizes: np.ndarray,
    rot: np.ndarray,
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
) -> World:
    """A World of the rectangles (arrays) in ``[0, side]^2``; without ``start`` and ``goal``
    both are one point 2.5 m beside the map (bounds grown to hold it), clear of every
    rectangle of at most 2 m."""
    rects = tuple(
        Rectangle(center=tuple(c), size=tuple(s), rotation_deg=float(a))
        for c, s, a in zip(centres.tolist(), sizes.tolist(), rot.tolist(), strict=True)
    )
    lo = 0.0 if start is not None else -3.0
    outside = (-2.5, -2.5)
    return World(
        name=name,
        description=f"{len(rects)} rectangles in a {side:.4g} x {side:.4g} square",
        bounds=(lo, lo, side, side),
        robot_radius=radius,
        start=tuple(start) if start is not None else outside,
        goal=tuple(goal) if goal is not None else outside,
        rectangles=rects,
    )


def map_size_batches(world: World, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """The query batches of one map-size world: ``crossing`` (40, 12, 2) IMPSO-like paths
    (waypoints scattered about the diagonal), ``edges`` (2000, 2, 2) short motions (up to
    1.5 m per axis), ``states`` (2000, 2)."""
    side = world.bounds[2]  # the map is [0, side]^2 (the bounds reach 3 m below it)
    line = np.linspace([0.05 * side] * 2, [0.95 * side] * 2, 12)
    crossing = line + rng.normal(0.0, 0.1 * side, (40, 12, 2))
    a = rng.uniform(0.0, side, (2000, 2))
    edges = np.stack([a, a + rng.uniform(-1.5, 1.5, (2000, 2))], axis=1)
    return {"crossing": crossing, "edges": edges, "states": rng.uniform(0.0, side, (2000, 2))}


def _checker_costs(world: World, batches: dict[str, np.ndarray], number: int) -> dict[str, float]:
    """us per segment / state of the dense and the grid checker on ``batches``."""
    out: dict[str, float] = {}
    crossing, edges, states = batches["crossing"], batches["edges"], batches["states"]
    n_cross = crossing.shape[0] * (crossing.shape[1] - 1)
    for index in ("dense", "grid"):
        t0 = time.process_time()
        bc = BatchChecker.from_world(world, spatial_index=index)
        out[f"build {index}"] = (time.process_time() - t0) * 1e3
        out[f"crossing {index}"] = cpu_us(lambda b=bc: b.path_violation(crossing), number) / n_cross
        out[f"edges {index}"] = cpu_us(lambda b=bc: b.path_violation(edges), number) / len(edges)
        out[f"states {index}"] = cpu_us(lambda b=bc: b.states_valid(states), number) / len(states)
        if index == "grid":  # output size: colliding pairs per segment
            near = bc.near_pairs(crossing)
            out["hits crossing"] = np.count_nonzero(near.dist < bc.radius) / n_cross
    return out


def _fcl_costs(world: World, batches: dict[str, np.ndarray]) -> dict[str, float]:
    """us per query of FCL's ``state_valid``, ``segment_valid`` (edges, crossing segments)
    and ``clearance`` of colliding discs (old loop over every box vs the broadphase)."""
    import fcl

    from impso_ompl.collision import FCLWorld

    t0 = time.process_time()
    fw = FCLWorld(world)
    out = {"build fcl": (time.process_time() - t0) * 1e3}
    states, edges = batches["states"][:1000], batches["edges"][:1000]
    cross = batches["crossing"]
    a, b = cross[:, :-1].reshape(-1, 2), cross[:, 1:].reshape(-1, 2)
    out["fcl state"] = cpu_us(lambda: [fw.state_valid(p) for p in states], 1, 3) / len(states)
    out["fcl edge"] = cpu_us(lambda: [fw.segment_valid(p, q) for p, q in edges], 1, 3) / len(edges)
    out["fcl crossing"] = cpu_us(
        lambda: [fw.segment_valid(p, q) for p, q in zip(a, b, strict=True)], 1, 3
    ) / len(a)
    inside = world.obstacles.centers[:50]
    request = fcl.DistanceRequest(enable_signed_distance=True)

    def loop_clearance(p: np.ndarray) -> float:  # FCLWorld.clearance before the broadphase
        disc = fw._disc(p[0], p[1], fw.radius)
        return min(
            [0.0] + [fcl.distance(disc, box, request, fcl.DistanceResult()) for box in fw._boxes]
        )

    out["fcl clearance dense"] = cpu_us(lambda: [loop_clearance(p) for p in inside], 1, 2) / 50
    out["fcl clearance"] = cpu_us(lambda: [fw.clearance(p) for p in inside], 1, 3) / 50
    return out | _ompl_costs(world, states, edges)


def _ompl_costs(world: World, states: np.ndarray, edges: np.ndarray) -> dict[str, float]:
    """us per ``si.isValid`` / ``si.checkMotion`` call through OMPL (``make_setup``'s FCL
    checkers), the states set from Python beforehand."""
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    si = ss.getSpaceInformation()
    s1, s2 = si.allocState(), si.allocState()
    pts = [(float(x), float(y)) for x, y in states]
    mot = [(float(a), float(b), float(c), float(d)) for (a, b), (c, d) in edges]

    def valid() -> None:
        for s1[0], s1[1] in pts:
            si.isValid(s1)

    def motion() -> None:
        for s1[0], s1[1], s2[0], s2[1] in mot:
            si.checkMotion(s1, s2)

    return {
        "ompl isValid": cpu_us(valid, 1, 3) / len(pts),
        "ompl checkMotion": cpu_us(motion, 1, 3) / len(mot),
    }


MAP_SIZE_COLUMNS = (
    ("crossing dense", "crossing grid", "path_violation, crossing (us/segment)"),
    ("edges dense", "edges grid", "path_violation, short edges (us/segment)"),
    ("states dense", "states grid", "states_valid (us/state)"),
)


def part_map_size(rng: np.random.Generator, sizes: Sequence[int], quick: bool) -> None:
    print("checker cost against map size (rectangles 0.4-2 m, 30 % rotated, ~35 % covered)")
    rows = []
    for m in sizes:
        world = density_world(m, rng)
        batches = map_size_batches(world, rng)
        number = 3 if quick or m >= 3000 else 10
        costs = _checker_costs(world, batches, number) | _fcl_costs(world, batches)
        rows.append((m, world.bounds[2], costs))
        print(f"  M = {m}: done", flush=True)
    head = "| M | side m | colliding pairs per crossing segment |"
    for _, _, title in MAP_SIZE_COLUMNS:
        head += f" {title}: dense / grid |"
    head += " FCL state / edge / crossing (us) | OMPL isValid / checkMotion (us) |"
    head += " FCL clearance, colliding: loop / broadphase (us) |"
    head += " grid build (ms) |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for m, side, c in rows:
        line = f"| {m} | {side:.0f} | {c['hits crossing']:.1f} |"
        for dense, grid, _ in MAP_SIZE_COLUMNS:
            line += f" {c[dense]:.2f} / {c[grid]:.2f} |"
        line += f" {c['fcl state']:.1f} / {c['fcl edge']:.1f} / {c['fcl crossing']:.1f} |"
        line += f" {c['ompl isValid']:.1f} / {c['ompl checkMotion']:.1f} |"
        line += f" {c['fcl clearance dense']:.0f} / {c['fcl clearance']:.0f} |"
        line += f" {c['build grid']:.1f} |"
        print(line)
    first, last = rows[0], rows[-1]
    auto = "dense" if first[0] <= geometry.AUTO_DENSE_RECTANGLES else "grid"
    per_pair = [
        c["crossing " + ("dense" if m <= geometry.AUTO_DENSE_RECTANGLES else "grid")]
        / c["hits crossing"]
        for m, _, c in (first, last)
    ]
    print(
        f"crossing segments, per colliding pair (auto): {per_pair[0]:.3f} us at M = {first[0]}, "
        f"{per_pair[1]:.3f} us at M = {last[0]} ({per_pair[1] / per_pair[0]:.2f}x)"
    )
    for dense, grid, title in MAP_SIZE_COLUMNS:
        small = first[2][dense if auto == "dense" else grid]
        print(
            f"{title}: grid at M = {last[0]} / auto ({auto}) at M = {first[0]}: "
            f"{last[2][grid] / small:.2f}x; grid / grid: {last[2][grid] / first[2][grid]:.2f}x; "
            f"dense / dense (before): {last[2][dense] / first[2][dense]:.1f}x"
        )


# -- part "impso" -------------------------------------------------------------------------


def rasterised(world: World, cell: tuple[float, float] = (1.0, 1.5)) -> World:
    """``world`` with every (axis-aligned) rectangle cut into a grid of cells of about
    ``cell`` (w, h) m: the same obstacles as an occupancy-grid map would give them."""
    rects = []
    for r in world.rectangles:
        (cx, cy), (w, h) = r.center, r.size
        nx, ny = max(1, round(w / cell[0])), max(1, round(h / cell[1]))
        for i in range(nx):  # a few thousand cells: a plain loop builds the file-like list
            for j in range(ny):
                x = cx - w / 2 + (i + 0.5) * w / nx
                y = cy - h / 2 + (j + 0.5) * h / ny
                rects.append(Rectangle(center=(x, y), size=(w / nx, h / ny)))
    return World(
        name=f"{world.name}-cells",
        description=f"{world.name} cut into {len(rects)} cells of about {cell[0]} x {cell[1]} m",
        bounds=world.bounds,
        robot_radius=world.robot_radius,
        start=world.start,
        goal=world.goal,
        rectangles=tuple(rects),
    )


def corridor_clutter(rng: np.random.Generator, m: int = 2100) -> World:
    """About 2,000 random rectangles (0.5 to 2.5 m, 30 % rotated up to 60 deg) on terrain #1's
    100 x 100 map and start/goal, minus those within 3 radii + 1 m of the polyline
    start -> (20, 60) -> goal: a carved corridor, so start and goal are connected."""
    t1 = load_world(WORLDS / "terrain1.toml")
    centres = rng.uniform(0.0, 100.0, (m, 2))
    sizes = rng.uniform(0.5, 2.5, (m, 2))
    rot = np.where(rng.random(m) < 0.3, rng.uniform(-60.0, 60.0, m), 0.0)
    corridor = np.array([t1.start, (20.0, 60.0), t1.goal], dtype=float)
    obs = Obstacles(centres, sizes / 2, np.radians(rot))
    d = geometry.segment_distances(corridor[:-1], corridor[1:], obs).min(axis=0)  # (M,)
    keep = d > 3.0 * t1.robot_radius + 1.0
    world = _world(
        "clutter-2000",
        100.0,
        t1.robot_radius,
        centres[keep],
        sizes[keep],
        rot[keep],
        t1.start,
        t1.goal,
    )
    assert BatchChecker.from_world(world).paths_valid(corridor[None])[0]
    return world


def solve_cpu(world: World, seed: int) -> tuple[float, float]:
    """CPU seconds of one ``ss.solve`` of IMPSO (the paper protocol, ``anytime=False``: the
    anytime default would use the whole time limit) on ``world``, and the length."""
    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    ss.setPlanner(IMPSO(ss.getSpaceInformation(), seed=seed, anytime=False))
    t0 = time.process_time()
    ss.solve(30.0)
    seconds = time.process_time() - t0
    return seconds, ss.getSolutionPath().length()


@contextmanager
def dense_checker() -> Iterator[None]:
    """Every ``BatchChecker`` made inside uses the dense pre-filter (``"auto"`` never picks
    the grid), as before the index."""
    saved = geometry.AUTO_DENSE_RECTANGLES
    geometry.AUTO_DENSE_RECTANGLES = 1 << 62
    try:
        yield
    finally:
        geometry.AUTO_DENSE_RECTANGLES = saved


def first_exact_cpu(world: World, seed: int) -> float:
    """CPU seconds of IMPSO's anytime mode (the default) to its first exact solution
    (``compare.scaling``'s definition: ``ss.solve`` until the problem holds one)."""
    from compare.scaling import _impso

    return _impso(world, seed, 30.0, anytime=True).cpu


def part_impso(
    rng: np.random.Generator, solves: int, profile: bool, extra: Sequence[World] = ()
) -> None:
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)  # no "Solution found" line per solve
    t1 = load_world(WORLDS / "terrain1.toml")
    worlds = [t1, rasterised(t1), corridor_clutter(rng), *extra]
    for label, ctx in (("grid (auto)", None), ("dense (before)", dense_checker)):
        times: dict[str, list[float]] = {w.name: [] for w in worlds}
        lengths: dict[str, list[float]] = {w.name: [] for w in worlds}
        first: dict[str, list[float]] = {w.name: [] for w in worlds}
        for seed in range(solves):
            for w in worlds:
                if ctx is None:
                    s, length = solve_cpu(w, seed)
                    first[w.name].append(first_exact_cpu(w, seed))
                else:
                    with ctx():
                        s, length = solve_cpu(w, seed)
                times[w.name].append(s)
                lengths[w.name].append(length)
        base = statistics.median(times[t1.name])
        print(f"IMPSO, checker {label}: median CPU s of ss.solve over {solves} seeds")
        for w in worlds:
            med = statistics.median(times[w.name])
            line = (
                f"  {w.name:16s} M = {len(w.rectangles):5d}  {med:.3f} s  ({med / base:.2f}x "
                f"terrain1)  median length {statistics.median(lengths[w.name]):.2f}"
            )
            if first[w.name]:
                fmed, fbase = statistics.median(first[w.name]), statistics.median(first[t1.name])
                line += f"  anytime, first exact: {fmed:.3f} s ({fmed / fbase:.2f}x)"
            print(line, flush=True)
    if profile:
        for w in worlds:
            print_profile(w)


class _Phases:
    """Exclusive CPU time per phase: wrapped functions time themselves, minus the wrapped
    functions they call (so the phases add up to the whole solve)."""

    def __init__(self) -> None:
        self.exclusive: dict[str, float] = {}
        self._stack: list[list[float]] = []
        self._saved: list[tuple[Any, str, Any]] = []

    def wrap(self, owner: Any, attr: str, phase: str) -> None:
        fn = getattr(owner, attr)
        self._saved.append((owner, attr, fn))
        if inspect.isgeneratorfunction(fn):  # a core stage: time each resumption

            def timed_stage(*args: Any, **kwargs: Any) -> Any:
                return (yield from self._resumed(fn(*args, **kwargs), phase))

            setattr(owner, attr, timed_stage)
            return

        def timed(*args: Any, **kwargs: Any) -> Any:
            self._enter()
            try:
                return fn(*args, **kwargs)
            finally:
                self._leave(phase)

        setattr(owner, attr, timed)

    def _enter(self) -> None:
        self._stack.append([time.process_time(), 0.0])

    def _leave(self, phase: str) -> None:
        t0, child = self._stack.pop()
        spent = time.process_time() - t0
        self.exclusive[phase] = self.exclusive.get(phase, 0.0) + spent - child
        if self._stack:
            self._stack[-1][1] += spent

    def _resumed(self, gen: Any, phase: str) -> Any:
        """Drive the generator ``gen``, timing each resumption as ``phase``."""
        value: Any = None
        error: BaseException | None = None
        while True:
            self._enter()
            try:
                step = gen.throw(error) if error is not None else gen.send(value)
            except StopIteration as end:
                return end.value
            finally:
                self._leave(phase)
            try:
                value, error = (yield step), None
            except BaseException as exc:  # a Stop thrown in by work.drive: pass it on
                value, error = None, exc

    def restore(self) -> None:
        for owner, attr, fn in reversed(self._saved):
            setattr(owner, attr, fn)


def print_profile(world: World) -> None:
    """Where one IMPSO solve on ``world`` spends its CPU time (exclusive, by phase)."""
    from impso_ompl.planner import IMPSO
    from impso_ompl.swarm import optimizer, roadmap, violation

    phases = _Phases()
    counts = [0, 0]  # candidate pairs, colliding pairs of near_pairs
    near_pairs = BatchChecker.near_pairs

    def counted(self: BatchChecker, paths: Any) -> Any:
        near = near_pairs(self, paths)
        counts[0] += near.rect.size
        counts[1] += int(np.count_nonzero(near.dist < self.radius))
        return near

    BatchChecker.near_pairs = counted  # type: ignore[method-assign]
    for name in ("near_pairs", "path_violation", "paths_valid", "states_valid", "triangles_valid"):
        phases.wrap(BatchChecker, name, "checker (BatchChecker)")
    phases.wrap(violation.PenetrationViolation, "__call__", "graded violation (swarm)")
    phases.wrap(roadmap.Roadmap, "__init__", "roadmap (graph, nearest neighbours)")
    for name in ("expand", "paths", "grow"):
        if hasattr(roadmap.Roadmap, name):
            phases.wrap(roadmap.Roadmap, name, "roadmap (graph, nearest neighbours)")
    phases.wrap(optimizer.SwarmOptimizer, "_refine", "final refinement")
    phases.wrap(IMPSO, "_report", "OMPL re-verification (FCL)")
    phases.wrap(IMPSO, "solve", "swarm iterations and the rest")
    try:
        solve_cpu(world, 0)
    finally:
        phases.restore()
        BatchChecker.near_pairs = near_pairs  # type: ignore[method-assign]
    total = sum(phases.exclusive.values())
    print(
        f"  profile of one solve on {world.name} ({total:.3f} s CPU, exclusive times; "
        f"near_pairs: {counts[0]} candidate pairs, {counts[1]} colliding):"
    )
    for phase, seconds in sorted(phases.exclusive.items(), key=lambda kv: -kv[1]):
        print(f"    {phase:38s} {seconds:6.3f} s  {100 * seconds / total:5.1f} %")


def main(argv: Sequence[str] | None = None) -> int:
    parser = Parser(prog="python -m compare.bench_geometry", description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=PARTS, action="append", help="default: all")
    parser.add_argument(
        "--sizes",
        type=lambda s: tuple(int(v) for v in s.split(",")),
        default=SIZES,
        help="rectangle counts of the map-size part (comma-separated)",
    )
    parser.add_argument("--solves", type=int, default=7, help="IMPSO solves per world")
    parser.add_argument(
        "--world",
        action="append",
        default=[],
        metavar="FILE",
        help="impso part: another world file to compare with terrain #1 (repeatable)",
    )
    parser.add_argument("--profile", action="store_true", help="IMPSO: time per phase")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (development)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    parts = args.part or list(PARTS)

    def rng(part: str) -> np.random.Generator:  # one stream per part: parts run alone alike
        return np.random.default_rng([args.seed, PARTS.index(part)])

    if "batches" in parts:
        part_batches(rng("batches"))
    if "map-size" in parts:
        part_map_size(rng("map-size"), args.sizes, args.quick)
    if "impso" in parts:
        try:
            extra = [load_world(path) for path in args.world]
        except (OSError, WorldError) as exc:
            parser.error(f"--world: {' '.join(str(exc).split())}")
        part_impso(rng("impso"), args.solves, args.profile, extra)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
