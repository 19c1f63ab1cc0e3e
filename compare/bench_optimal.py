"""Exact optimum against map size: time, peak memory and bracket of ``shortest_path``.

    python -m compare.bench_optimal [--sizes 100,300,1000,2000,5000,10000] [--kinds ...]
        [--impl new,baseline,extremitypathfinder,pyvisgraph] [--baseline FILE]
        [--timeout 600] [--mem-limit-gb 8] [--python PATH] [--seed 0]

About 3 minutes for the default (``new``) on 2 cores; the table is in ``docs/results.md``.

Each case runs in its own process (``python -m compare.bench_optimal --child IMPL CASE``)
under a memory limit (``RLIMIT_AS``) and a timeout, so that an implementation that runs out
of memory or time loses only its own row. Columns: the rectangles, time (wall, s), CPU time
of the process over the solve (user + system, s: less sensitive to other jobs on the
machine than the wall time), peak resident memory of the process (``ru_maxrss``, MB,
imports included; ``base`` is the resident memory after the imports), lower and upper
bound, relative gap, graph nodes and search states expanded by A* (upper problem). The
imports happen before the timed solve (for the libraries, so does building their input).

Worlds (every one from one seed, start and goal free and connected):

* ``terrain1``..``terrain4`` -- the project's maps (``worlds/*.toml``);
* ``scatter-N`` -- about N rectangles on a jittered lattice of 3 x 3 cells, 80 % of the
  cells occupied by one rectangle, or (30 %) by two touching halves of one; 30 % rotated;
  2 r + 0.3 between cells, so start (lower-left cell) and goal (upper-right) connect;
  covered fraction about 20 % at every N (the map grows with N);
* ``grid-N`` -- a random occupancy grid of unit cells (blobs and walls with doors, about
  30 % occupied) turned into one rectangle per row run of occupied cells, so rectangles
  touch along whole sides; start and goal are free cells of the largest 4-connected free
  region near opposite corners (r = 0.25 < half a cell, so that region is connected for the
  disc). The grid side is chosen so that the runs number about N.

Implementations: ``new`` (``impso_ompl.optimal.shortest_path``); ``baseline`` (a
``shortest_path`` loaded from ``--baseline FILE``, e.g. the previous ``optimal.py`` from git);
``extremitypathfinder`` and ``pyvisgraph`` (point-robot visibility-graph libraries, given the
free space of the inscribed polygons, i.e. the lower-bound problem; run with ``--python`` of
an environment where they are installed, with this repository on ``PYTHONPATH``; their
"lower" is their path length). Timings are noisy on a shared machine: the load average is
printed with the table.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compare.options import Parser
from impso_ompl.world import Rectangle, World, load_world

ROOT = Path(__file__).resolve().parents[1]
SIZES = (100, 300, 1000, 2000, 5000, 10000)
KINDS = ("terrain", "scatter", "grid")
IMPLS = ("new", "baseline", "extremitypathfinder", "pyvisgraph")


# --------------------------------------------------------------------------- worlds


def scatter_world(n: int, seed: int = 0, radius: float = 0.2) -> World:
    """About ``n`` rectangles on a jittered 3 x 3 lattice (see the module docstring)."""
    rng = np.random.default_rng(seed)
    cell, keep_p, split_p, rotated_p = 3.0, 0.8, 0.3, 0.3
    side = max(2, math.ceil(math.sqrt(n / (keep_p * (1.0 + split_p)))))
    ij = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1)
    ij = ij.reshape(-1, 2)
    corner = (ij.sum(axis=1) == 0) | (ij.sum(axis=1) == 2 * (side - 1))
    ij = ij[(rng.random(len(ij)) < keep_p) & ~corner]
    m = len(ij)
    room = cell - (2.0 * radius + 0.3)  # room for a rectangle (rotated: its diagonal)
    rot = np.where(rng.random(m) < rotated_p, rng.uniform(-60.0, 60.0, m), 0.0)
    w, h = rng.uniform(0.3, 1.0, (2, m)) * room
    scale = np.where(rot != 0.0, np.minimum(1.0, room / np.hypot(w, h)), 1.0)
    w, h = w * scale, h * scale
    ext_x = np.where(rot != 0.0, np.hypot(w, h), w)
    ext_y = np.where(rot != 0.0, np.hypot(w, h), h)
    cx = (ij[:, 0] + 0.5) * cell + rng.uniform(-0.5, 0.5, m) * (room - ext_x).clip(min=0.0)
    cy = (ij[:, 1] + 0.5) * cell + rng.uniform(-0.5, 0.5, m) * (room - ext_y).clip(min=0.0)
    split = rng.random(m) < split_p
    frac = rng.uniform(0.3, 0.7, m)
    rects: list[Rectangle] = []
    for k in range(m):
        a = math.radians(rot[k])
        if not split[k]:
            rects.append(Rectangle((cx[k], cy[k]), (w[k], h[k]), rot[k]))
            continue
        w1, w2 = w[k] * frac[k], w[k] * (1.0 - frac[k])  # two halves touching along x
        for off, width in ((-0.5 * w[k] + 0.5 * w1, w1), (0.5 * w[k] - 0.5 * w2, w2)):
            c = (cx[k] + off * math.cos(a), cy[k] + off * math.sin(a))
            rects.append(Rectangle(c, (width, h[k]), rot[k]))
    size = side * cell
    return World(
        name=f"scatter-{len(rects)}",
        description=f"bench_optimal.scatter_world({n}, seed={seed})",
        bounds=(0.0, 0.0, size, size),
        robot_radius=radius,
        start=(0.5 * cell, 0.5 * cell),
        goal=(size - 0.5 * cell, size - 0.5 * cell),
        rectangles=tuple(rects),
    )


def _occupancy(rng: np.random.Generator, side: int) -> np.ndarray:
    """(side, side) booleans [row y, column x]: disc blobs and straight walls with doors."""
    grid = np.zeros((side, side), dtype=bool)
    yy, xx = np.mgrid[0:side, 0:side]
    for _ in range(max(1, side * side // 60)):
        cx, cy = rng.uniform(0, side, 2)
        r = rng.uniform(1.0, 3.5)
        grid |= (xx + 0.5 - cx) ** 2 + (yy + 0.5 - cy) ** 2 <= r * r
    for _ in range(max(1, side * side // 150)):
        x0, y0 = rng.integers(0, side, 2)
        length = int(rng.integers(4, 16))
        line = np.arange(length)
        line = line[rng.random(length) > 0.15]  # doors
        if rng.random() < 0.5:
            grid[y0, np.clip(x0 + line, 0, side - 1)] = True
        else:
            grid[np.clip(y0 + line, 0, side - 1), x0] = True
    return grid


def _label(free: np.ndarray) -> np.ndarray:
    """4-connected component labels of ``free`` (-1 on occupied cells), numpy only."""
    side = free.shape[0]
    label = np.where(free, np.arange(free.size).reshape(free.shape), -1)
    big = free.size + 1
    while True:
        cur = np.where(free, label, big)
        best = cur.copy()
        best[1:] = np.minimum(best[1:], cur[:-1])
        best[:-1] = np.minimum(best[:-1], cur[1:])
        best[:, 1:] = np.minimum(best[:, 1:], cur[:, :-1])
        best[:, :-1] = np.minimum(best[:, :-1], cur[:, 1:])
        best = np.where(free, best, -1)
        if np.array_equal(best, label):
            return label
        label = best
        if side == 0:  # pragma: no cover
            return label


def _runs(grid: np.ndarray) -> list[tuple[int, int, int]]:
    """Row runs ``(y, x0, x1)`` of occupied cells (``x1`` exclusive)."""
    padded = np.pad(grid.astype(np.int8), ((0, 0), (1, 1)))
    step = np.diff(padded, axis=1)
    ys, x0 = np.nonzero(step == 1)
    _, x1 = np.nonzero(step == -1)
    return list(zip(ys.tolist(), x0.tolist(), x1.tolist(), strict=True))


def grid_world(n: int, seed: int = 0, radius: float = 0.25) -> World:
    """Row runs of a random occupancy grid, about ``n`` rectangles (module docstring)."""
    side = max(8, round(math.sqrt(n) * 2.2))
    for attempt in range(3):  # adjust the side so that the runs number about n
        rng = np.random.default_rng(seed)
        grid = _occupancy(rng, side)
        runs = _runs(grid)
        if abs(len(runs) - n) <= 0.1 * n or attempt == 2:
            break
        side = max(8, round(side * math.sqrt(n / max(1, len(runs)))))
    free = ~grid
    label = _label(free)
    sizes = np.bincount(label[free])
    main = label == int(np.argmax(sizes))
    ys, xs = np.nonzero(main)
    s = int(np.argmin(xs + ys))
    g = int(np.argmax(xs + ys))
    rects = tuple(Rectangle((0.5 * (x0 + x1), y + 0.5), (x1 - x0, 1.0)) for y, x0, x1 in runs)
    return World(
        name=f"grid-{len(rects)}",
        description=f"bench_optimal.grid_world({n}, seed={seed}): {side} x {side} cells",
        bounds=(0.0, 0.0, float(side), float(side)),
        robot_radius=radius,
        start=(xs[s] + 0.5, ys[s] + 0.5),
        goal=(xs[g] + 0.5, ys[g] + 0.5),
        rectangles=rects,
    )


def make_case(case: str, seed: int) -> World:
    """The world named ``case``: ``terrainT``, ``scatter-N`` or ``grid-N``."""
    if case.startswith("terrain"):
        return load_world(ROOT / "worlds" / f"{case}.toml")
    kind, _, size = case.partition("-")
    builders: dict[str, Callable[[int, int], World]] = {
        "scatter": scatter_world,
        "grid": grid_world,
    }
    if kind not in builders or not size.isdigit():
        raise ValueError(f"case: expected terrainT, scatter-N or grid-N, got {case!r}")
    return builders[kind](int(size), seed)


# --------------------------------------------------------------------------- children


def _load_baseline(path: str) -> Any:
    """The module at ``path`` (a ``shortest_path`` provider), imported."""
    spec = importlib.util.spec_from_file_location("baseline_optimal", path)
    if spec is None or spec.loader is None:
        raise ValueError(f"--baseline: cannot load {path!r}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def _prepare(impl: str, args: argparse.Namespace) -> Any:
    """Import what ``impl`` needs (outside the timed part); its ``shortest_path`` or module."""
    if impl == "baseline":
        return _load_baseline(args.baseline).shortest_path
    if impl == "new":
        return importlib.import_module("impso_ompl.optimal").shortest_path
    importlib.import_module("impso_ompl.optimal")
    return importlib.import_module(impl)


def _run_optimal(world: World, solve: Any) -> dict[str, Any]:
    opt = solve(world)
    return {
        "lower": opt.lower,
        "upper": opt.upper,
        "nodes": opt.nodes,
        "expanded": getattr(opt, "expanded", None),
    }


def _free_polygon(world: World) -> Any:
    """The free-space component of the inscribed polygons that holds the start (shapely)."""
    import shapely

    from impso_ompl.optimal.free_space import free_space
    from impso_ompl.optimal.polygons import PolygonSet

    span = max(world.bounds[2] - world.bounds[0], world.bounds[3] - world.bounds[1])
    polys = PolygonSet.build(world.obstacles, "inscribed", world.robot_radius, 32, 1e-11 * span)
    region = free_space(polys, np.asarray(world.bounds, dtype=float), 0.0)
    for part in shapely.get_parts(region):
        if shapely.intersects_xy(part, *world.start):
            return shapely.orient_polygons(part)
    raise ValueError("start outside the free space")


def _run_extremitypathfinder(world: World, lib: Any) -> dict[str, Any]:
    """The library on the lower problem's free space; only its own calls are timed."""
    free = _free_polygon(world)
    boundary = np.asarray(free.exterior.coords)[:-1]  # counter-clockwise
    holes = [np.asarray(r.coords)[:-1] for r in free.interiors]  # clockwise
    t0 = time.perf_counter()
    env = lib.PolygonEnvironment()
    env.store(boundary.tolist(), [h.tolist() for h in holes], validate=False)
    env.prepare()
    prepared = time.perf_counter() - t0
    path, length = env.find_shortest_path(tuple(world.start), tuple(world.goal))
    return {
        "lower": length,
        "upper": None,
        "nodes": len(boundary) + sum(map(len, holes)),
        "expanded": None,
        "seconds": time.perf_counter() - t0,
        "prepare_s": prepared,
        "path_points": len(path or []),
    }


def _run_pyvisgraph(world: World, vg: Any) -> dict[str, Any]:
    """The library on the lower problem's obstacles (no bounds); only its calls are timed."""
    free = _free_polygon(world)
    polys = [[vg.Point(x, y) for x, y in np.asarray(r.coords)[:-1]] for r in free.interiors]
    t0 = time.perf_counter()
    graph = vg.VisGraph()
    graph.build(polys, workers=1, status=False)
    path = graph.shortest_path(vg.Point(*world.start), vg.Point(*world.goal))
    pts = np.array([[p.x, p.y] for p in path])
    length = float(np.hypot(*np.diff(pts, axis=0).T).sum()) if len(pts) > 1 else math.nan
    return {
        "lower": length,
        "upper": None,
        "nodes": sum(map(len, polys)),
        "expanded": None,
        "seconds": time.perf_counter() - t0,
    }


_RUNNERS: dict[str, Callable[[World, Any], dict[str, Any]]] = {
    "new": _run_optimal,
    "baseline": _run_optimal,
    "extremitypathfinder": _run_extremitypathfinder,
    "pyvisgraph": _run_pyvisgraph,
}


def child(impl: str, case: str, args: argparse.Namespace) -> dict[str, Any]:
    """Solve one case with one implementation in this process; the row as a dict."""
    world = make_case(case, args.seed)
    tool = _prepare(impl, args)
    usage = resource.getrusage(resource.RUSAGE_SELF)
    base = usage.ru_maxrss / 1024.0
    cpu0 = usage.ru_utime + usage.ru_stime
    t0 = time.perf_counter()
    try:
        row = _RUNNERS[impl](world, tool)
    except MemoryError:
        row = {"error": "MemoryError"}
    except Exception as exc:
        row = {"error": f"{type(exc).__name__}: {str(exc)[:80]}"}
    row.setdefault("seconds", time.perf_counter() - t0)
    usage = resource.getrusage(resource.RUSAGE_SELF)
    row["cpu_seconds"] = usage.ru_utime + usage.ru_stime - cpu0
    row["peak_mb"] = usage.ru_maxrss / 1024.0
    row["base_mb"] = base
    row["rects"] = len(world.rectangles)
    return row


# --------------------------------------------------------------------------- parent


def run_case(impl: str, case: str, args: argparse.Namespace) -> dict[str, Any]:
    """One case in a fresh process with the memory limit and timeout of ``args``."""
    python = args.python if impl in ("extremitypathfinder", "pyvisgraph") else sys.executable
    cmd = [python, "-m", "compare.bench_optimal", "--child", impl, case, "--seed", str(args.seed)]
    if args.baseline:
        cmd += ["--baseline", str(args.baseline)]
    limit = int(args.mem_limit_gb * (1 << 30))

    def limit_memory() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            cmd,
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=args.timeout,
            preexec_fn=limit_memory,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return {"error": f"timeout > {args.timeout:g} s", "seconds": time.perf_counter() - t0}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
        return {"error": tail[:80], "seconds": time.perf_counter() - t0}
    return json.loads(lines[-1])


def _fmt(value: Any, spec: str) -> str:
    return (
        "-"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else format(value, spec)
    )


def format_row(impl: str, case: str, row: dict[str, Any]) -> str:
    """One table line."""
    head = f"| {case:14s} | {impl:19s} | {_fmt(row.get('rects'), 'd'):>6s} |"
    if "error" in row:
        return f"{head} {row.get('seconds', 0.0):8.1f} | {row['error']} |"
    lower, upper = row.get("lower"), row.get("upper")
    gap = (upper - lower) / upper if lower is not None and upper else None
    return (
        f"{head} {row['seconds']:8.2f} | {row['cpu_seconds']:7.2f} | {row['peak_mb']:7.0f} | "
        f"{row['base_mb']:5.0f} | "
        f"{_fmt(lower, '.6f'):>12s} | {_fmt(upper, '.6f'):>12s} | {_fmt(gap, '.1e'):>7s} | "
        f"{_fmt(row.get('nodes'), 'd'):>7s} | {_fmt(row.get('expanded'), 'd'):>7s} |"
    )


HEADER = (
    "| case           | implementation      | rects  |   time s |   cpu s | peak MB | base  |"
    "        lower |        upper |     gap |   nodes | expanded |\n"
    "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
)


def cases(kinds: Sequence[str], sizes: Sequence[int]) -> list[str]:
    """Case names of the given kinds and sizes (terrains ignore the sizes)."""
    out: list[str] = []
    for kind in kinds:
        if kind == "terrain":
            out += [f"terrain{t}" for t in range(1, 5)]
        else:
            out += [f"{kind}-{n}" for n in sizes]
    return out


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = Parser(prog="python -m compare.bench_optimal", description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default=",".join(map(str, SIZES)))
    parser.add_argument("--kinds", default=",".join(KINDS))
    parser.add_argument("--impl", default="new")
    parser.add_argument("--baseline", default="", help="an optimal.py to load as 'baseline'")
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--mem-limit-gb", type=float, default=8.0)
    parser.add_argument("--python", default=sys.executable, help="interpreter of the libraries")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--child", nargs=2, metavar=("IMPL", "CASE"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    for impl in [args.child[0]] if args.child else args.impl.split(","):
        if impl not in IMPLS:
            parser.error(f"--impl: expected some of {', '.join(IMPLS)}, got {impl!r}")
        if impl == "baseline" and not Path(args.baseline).is_file():
            parser.error(f"--baseline: 'baseline' needs an optimal.py file, got {args.baseline!r}")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = _parse(argv)
    if args.child:
        print(json.dumps(child(*args.child, args)), flush=True)
        return 0
    sizes = [int(s) for s in args.sizes.split(",") if s]
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1, 5 min)")
    print(HEADER, flush=True)
    for case in cases(args.kinds.split(","), sizes):
        for impl in args.impl.split(","):
            print(format_row(impl, case, run_case(impl, case, args)), flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1, 5 min)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
