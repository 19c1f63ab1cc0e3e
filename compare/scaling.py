"""Scaling with the number of rectangles: IMPSO, the checker, the exact optimum, BIT*, RRT*.

    python -m compare.scaling --out results/scaling --plot docs/figures/scaling.png
    python -m compare.scaling --sizes 30,100 --maps "" --solves 1 --out /tmp/scaling  # seconds

About 10 minutes on 2 cores with the defaults; the table is in ``docs/results.md`` ("Scaling
with the number of rectangles").

Worlds: ``lattice-N``, about N rectangles on a jittered lattice of 3 m cells
(:func:`compare.bench_optimal.scatter_world`: 80 % of the cells hold a rectangle, 30 % of
those split into two touching halves, 30 % rotated; the map grows with N, so the covered
fraction stays about 20 % and every rectangle has the same size distribution; lanes of at
least ``2 r + 0.3`` m between the cells connect start (lower-left cell) and goal (upper-right),
so every world is solvable), for N in ``--sizes``; and the world files of ``--maps``: by
default terrain #1 (the reference of issue #9's targets) and the shipped ROS maps
``worlds/warehouse.toml`` and ``worlds/office.toml``.

Per world (one part of :class:`compare.executor.Executor`, which seeds OMPL's RNG from
``--seed`` and the world's name; ``--jobs 1`` by default so that the timed solves do not
compete for the cores), ``--solves`` seeds, interleaved in this order per seed:

* **IMPSO, paper protocol** (``anytime=False``: 100 iterations, the refinement, stop):
  wall and CPU time of ``ss.solve`` (``setup()`` done before), status and length;
* **IMPSO, anytime** (the default): the time to its first exact solution, i.e. the wall
  and CPU time of ``ss.solve(ptc)`` with a termination condition that fires as soon as the
  problem definition holds an exact solution (IMPSO publishes every better path it has
  verified with OMPL's checkers at once, the first one included), and that solution's
  length;
* **IMPSO anytime, BIT\\* and RRT\\*** (``--planners``; OMPL's, on the same
  ``make_setup``) with a time limit equal to IMPSO's paper-protocol wall time of the same
  seed: their raw length when they end with an exact solution.

Then, once per world: the checker's cost (``geometry.BatchChecker.from_world``, CPU time,
best of ``--repeat``) per segment of a swarm-like batch (40 random walks of 12 vertices whose
steps are up to 3 m long: the length of the segments does not grow with the map) through
``path_violation``, and per segment of 2,000 random edges up to 3 m long through
``segments_valid``, with the colliding (segment, rectangle) pairs per segment of the batch;
and the exact optimum (``impso_ompl.optimal.shortest_path``) in a child process under an
address-space limit (``--optimum-memory-gb``) and a timeout (``--optimum-time``): its wall
and CPU time, the child's peak resident memory (``VmHWM``, imports included) and the
bounds. Gaps are ``100 (L - lower) / lower`` (``impso_ompl.optimal.gap_percent``).

Written to ``--out``: ``scaling.csv`` (one row per world), ``scaling.md`` (the table) and the
log-log figure of time against rectangle count (``--plot``, default ``OUT/scaling.png``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import os
import statistics
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from compare import executor
from compare.options import Parser, at_least, out_dir, out_file, seconds

__all__ = [
    "COLUMNS",
    "Settings",
    "checker_costs",
    "lattice_world",
    "main",
    "markdown",
    "measure_world",
    "optimum_row",
]

ROOT = Path(__file__).resolve().parents[1]
SIZES = (30, 100, 300, 1000, 2000, 3000, 10000)
MAPS = ("worlds/terrain1.toml", "worlds/warehouse.toml", "worlds/office.toml")
PLANNERS = ("BITstar", "RRTstar")
#: Longest step of the checker's random walks and edges (m): one lattice cell, at any size.
STEP = 3.0
#: Swarm-like batch of the checker: paths x vertices (an IMPSO iteration's 40 x 12).
WALKS = (40, 12)
EDGES = 2000

#: Columns of ``scaling.csv``, in order.
COLUMNS = (
    "world", "kind", "rects", "width_m", "height_m", "covered", "solves",
    "checker_swarm_us", "checker_edges_us", "pairs_per_segment",
    "impso_s", "impso_cpu_s", "impso_exact", "impso_length",
    "first_s", "first_cpu_s", "first_exact", "first_length",
    "anytime_exact", "anytime_length",
    "bitstar_limit_s", "bitstar_exact", "bitstar_length",
    "rrtstar_limit_s", "rrtstar_exact", "rrtstar_length",
    "optimum_status", "optimum_s", "optimum_cpu_s", "optimum_peak_mb", "lower", "upper",
    "impso_gap_pct", "first_gap_pct", "anytime_gap_pct", "bitstar_gap_pct", "rrtstar_gap_pct",
)  # fmt: skip


@dataclass(frozen=True)
class Settings:
    """What one world's measurement does (see the module docstring).

    Attributes:
        solves: seeds per planner (IMPSO's seed ``seed + i``).
        seed: first IMPSO seed; also seeds the checker's batches.
        time_limit: IMPSO's limit per solve (s): the paper protocol normally ends long before.
        planners: OMPL planners run at IMPSO's time (names of ``compare.planners``).
        optimum_seconds: the optimum's timeout (s); optimum_memory_gb: its memory limit.
        repeat: best-of repeats of the checker's timings.
    """

    solves: int = 5
    seed: int = 1
    time_limit: float = 60.0
    planners: tuple[str, ...] = PLANNERS
    optimum_seconds: float = 300.0
    optimum_memory_gb: float = 4.0
    repeat: int = 5


# --------------------------------------------------------------------------- worlds


def lattice_world(n: int, seed: int = 0) -> Any:
    """``lattice-N``: about ``n`` rectangles on the jittered 3 m lattice of
    :func:`compare.bench_optimal.scatter_world` (solvable, about 20 % covered at any n)."""
    from compare.bench_optimal import scatter_world

    w = scatter_world(n, seed)
    text = f"{len(w.rectangles)} rectangles: {w.description}"
    return dataclasses.replace(w, name=f"lattice-{n}", description=text)


def covered_fraction(world: Any) -> float:
    """Share of the bounds' area that the rectangles cover (their union, shapely)."""
    import shapely

    if not world.rectangles:
        return 0.0
    union = shapely.union_all(shapely.polygons(world.obstacles.corners()))
    x0, y0, x1, y1 = world.bounds
    return float(union.area) / ((x1 - x0) * (y1 - y0))


# --------------------------------------------------------------------------- the checker


def checker_batches(world: Any, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``(walks (40, 12, 2), edges (2000, 2, 2))``: random walks and edges in the bounds,
    steps of uniform direction and length up to :data:`STEP` m (clipped to the bounds)."""
    lo, hi = np.array(world.bounds[:2]), np.array(world.bounds[2:])

    def steps(shape: tuple[int, ...]) -> np.ndarray:
        angle = rng.uniform(-np.pi, np.pi, shape)
        length = rng.uniform(0.0, STEP, shape)
        return np.stack([np.cos(angle), np.sin(angle)], axis=-1) * length[..., None]

    n, length = WALKS
    start = rng.uniform(lo, hi, (n, 1, 2))
    walks = np.concatenate([start, start + np.cumsum(steps((n, length - 1)), axis=1)], axis=1)
    walks = np.clip(walks, lo, hi)
    a = rng.uniform(lo, hi, (EDGES, 2))
    edges = np.stack([a, np.clip(a + steps((EDGES,)), lo, hi)], axis=1)
    return walks, edges


def _best_cpu(fn: Callable[[], object], repeat: int) -> float:
    """Best-of-``repeat`` CPU seconds of ``fn()`` (each repeat calls it enough times to
    last about 20 ms; a first call, untimed in the result, warms up and sizes them)."""
    t0 = time.process_time()
    fn()
    once = max(time.process_time() - t0, 1e-6)
    calls = max(1, int(0.02 / once))
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(calls):
            fn()
        best = min(best, (time.process_time() - t0) / calls)
    return best


def checker_costs(world: Any, seed: int, repeat: int) -> dict[str, float]:
    """CPU microseconds per segment of ``BatchChecker`` (``"auto"`` index) on the swarm-like
    batch (``path_violation``) and on the edges (``segments_valid``), and the colliding pairs
    per segment of the batch."""
    from impso_ompl.geometry import BatchChecker

    checker = BatchChecker.from_world(world)
    walks, edges = checker_batches(world, np.random.default_rng([seed, len(world.rectangles)]))
    segments = walks.shape[0] * (walks.shape[1] - 1)
    near = checker.near_pairs(walks)
    return {
        "checker_swarm_us": 1e6
        * _best_cpu(lambda: checker.path_violation(walks), repeat)
        / segments,
        "checker_edges_us": 1e6
        * _best_cpu(lambda: checker.segments_valid(edges[:, 0], edges[:, 1]), repeat)
        / len(edges),
        "pairs_per_segment": int(np.count_nonzero(near.dist < checker.radius)) / segments,
    }


# --------------------------------------------------------------------------- the optimum


def optimum_row(world: Any, timeout: float, memory_gb: float) -> dict[str, Any]:
    """The exact optimum of ``world`` through :func:`impso_ompl.optimum_budget.bounded_optimum`
    (a child process limited to ``memory_gb`` of address space and ``timeout`` s): status
    (``ok``, ``timeout``, ``memory``, ``no path``, ``failed``), the solve's wall and CPU
    seconds and the child's peak MB, bounds."""
    from impso_ompl.optimum_budget import bounded_optimum

    out = bounded_optimum(world, seconds=timeout, memory_bytes=int(memory_gb * (1 << 30)))
    status = out.status
    if status == "failed" and out.usage:  # the solve raised: name the exception
        status = f"failed: {out.reason.split(':', 1)[0]}"
    row: dict[str, Any] = {"optimum_status": status}
    if out.usage:
        row["optimum_s"] = out.usage["solve_seconds"]
        row["optimum_cpu_s"] = out.usage["cpu_seconds"]
        row["optimum_peak_mb"] = out.usage["peak_mb"]
    else:  # no answer from the child (timeout, killed): the wall time spent
        row["optimum_s"] = out.seconds
    if out.optimum is not None:
        row |= {"lower": out.optimum.lower, "upper": out.optimum.upper}
    return row


# --------------------------------------------------------------------------- the planners


@dataclass
class _Solve:
    wall: float
    cpu: float
    exact: bool
    length: float


def _timed_solve(ss: Any, limit: Any) -> _Solve:
    """``ss.solve(limit)`` (seconds or a termination condition) after ``ss.setup()``."""
    ss.setup()
    c0, t0 = time.process_time(), time.perf_counter()
    ss.solve(limit)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    exact = bool(ss.haveExactSolutionPath())
    length = float(ss.getSolutionPath().length()) if exact else math.nan
    return _Solve(wall, cpu, exact, length)


def _impso(world: Any, seed: int, limit: float, anytime: bool, first: bool = True) -> _Solve:
    """One IMPSO solve: the paper protocol to its end (``anytime=False``), or anytime until
    its first exact solution (``first``) or for the whole ``limit`` s (``first=False``)."""
    from ompl import base as ob

    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    ss.setPlanner(IMPSO(ss.getSpaceInformation(), seed=seed, anytime=anytime))
    if not (anytime and first):
        return _timed_solve(ss, limit)
    pdef = ss.getProblemDefinition()
    deadline = time.perf_counter() + limit
    ptc = ob.PlannerTerminationCondition(
        lambda: pdef.hasExactSolution() or time.perf_counter() > deadline
    )
    return _timed_solve(ss, ptc)


def _ompl(world: Any, name: str, limit: float) -> _Solve:
    """One solve of OMPL planner ``name`` (seeded through ``ompl.util.RNG``) for ``limit`` s."""
    from compare.planners import parse_planner
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    planner = parse_planner(name).create(ss.getSpaceInformation())
    ss.setPlanner(planner)
    return _timed_solve(ss, limit)


def _median(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else math.nan


def _summary(prefix: str, runs: Sequence[_Solve], times: bool = True) -> dict[str, Any]:
    row: dict[str, Any] = {
        f"{prefix}_exact": sum(r.exact for r in runs),
        f"{prefix}_length": _median([r.length for r in runs]),
    }
    if times:
        row[f"{prefix}_s"] = _median([r.wall for r in runs])
        row[f"{prefix}_cpu_s"] = _median([r.cpu for r in runs])
    return row


def planner_rows(world: Any, settings: Settings) -> dict[str, Any]:
    """IMPSO (paper protocol, anytime's first solution), then IMPSO anytime and the OMPL
    planners at IMPSO's paper-protocol time, ``settings.solves`` seeds interleaved; medians
    (lengths over exact solutions)."""
    paper: list[_Solve] = []
    first: list[_Solve] = []
    budget: list[_Solve] = []
    others: dict[str, list[_Solve]] = {name: [] for name in settings.planners}
    limits: list[float] = []  # every planner's limit: IMPSO's paper-protocol time
    for i in range(settings.solves):
        seed = settings.seed + i
        paper.append(_impso(world, seed, settings.time_limit, anytime=False))
        first.append(_impso(world, seed, settings.time_limit, anytime=True))
        limit = max(paper[-1].wall, 1e-3)
        limits.append(limit)
        budget.append(_impso(world, seed, limit, anytime=True, first=False))
        for name in settings.planners:
            others[name].append(_ompl(world, name, limit))
    row = _summary("impso", paper) | _summary("first", first)
    row |= _summary("anytime", budget, times=False)
    for name, runs in others.items():
        key = name.lower()
        row |= _summary(key, runs, times=False)
        row[f"{key}_limit_s"] = statistics.median(limits)
    return row


# --------------------------------------------------------------------------- one world


def measure_world(world: Any, kind: str, settings: Settings) -> dict[str, Any]:
    """Every column of :data:`COLUMNS` for ``world`` (a part of the sweep)."""
    x0, y0, x1, y1 = world.bounds
    row: dict[str, Any] = {
        "world": world.name,
        "kind": kind,
        "rects": len(world.rectangles),
        "width_m": x1 - x0,
        "height_m": y1 - y0,
        "covered": covered_fraction(world),
        "solves": settings.solves,
    }
    row |= planner_rows(world, settings)
    row |= checker_costs(world, settings.seed, settings.repeat)
    row |= optimum_row(world, settings.optimum_seconds, settings.optimum_memory_gb)
    lower = row.get("lower")
    for key in ("impso", "first", "anytime", *(n.lower() for n in settings.planners)):
        length = row.get(f"{key}_length", math.nan)
        gap = 100.0 * (length - lower) / lower if lower and math.isfinite(length) else math.nan
        row[f"{key}_gap_pct"] = gap
    return row


# --------------------------------------------------------------------------- output


def _num(value: Any, spec: str) -> str:
    if value is None or value == "" or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(float(value), spec)


def _length(row: Mapping[str, Any], key: str) -> str:
    """``length (gap %)``, and the exact count when not every solve was exact."""
    text = _num(row.get(f"{key}_length"), ".2f")
    gap = row.get(f"{key}_gap_pct")
    if text != "-" and gap is not None and _num(gap, ".1f") != "-":
        text += f" ({_num(gap, '.1f')} %)"
    exact, solves = row.get(f"{key}_exact"), row.get("solves")
    if exact is not None and solves is not None and int(exact) < int(solves):
        text += f", {int(exact)}/{int(solves)} exact"
    return text


def _optimum(row: Mapping[str, Any]) -> tuple[str, str]:
    """``(time and memory, bounds)`` cells of the optimum."""
    status = str(row.get("optimum_status", ""))
    if status != "ok":
        return f"{status} ({_num(row.get('optimum_s'), '.0f')} s)", "-"
    cost = f"{_num(row['optimum_s'], '.2f')} s, {_num(row.get('optimum_peak_mb'), '.0f')} MB"
    return cost, f"{_num(row['lower'], '.3f')} / {_num(row['upper'], '.3f')}"


def markdown(rows: Sequence[Mapping[str, Any]], planners: Sequence[str] = PLANNERS) -> str:
    """The table of ``docs/results.md`` (one line per world)."""
    names = {"BITstar": "BIT*", "RRTstar": "RRT*"}
    head = (
        "| world | M | covered | checker us/segment: swarm batch / edges | colliding pairs "
        "per segment | IMPSO paper protocol: s (CPU s) | anytime, first exact: s (CPU s) | "
        "optimum: time, peak | optimum lower / upper | IMPSO length (gap) | "
        "first exact length (gap) | IMPSO anytime at IMPSO's time |"
        + "".join(f" {names.get(p, p)} at IMPSO's time |" for p in planners)
    )
    lines = [head, "|---|" + "---:|" * (head.count("|") - 2)]
    for r in rows:
        cost, bounds = _optimum(r)
        line = (
            f"| {r['world']} | {int(r['rects']):,} | {100 * float(r['covered']):.0f} % | "
            f"{_num(r.get('checker_swarm_us'), '.2f')} / {_num(r.get('checker_edges_us'), '.2f')}"
            f" | {_num(r.get('pairs_per_segment'), '.2f')} | "
            f"{_num(r.get('impso_s'), '.3f')} ({_num(r.get('impso_cpu_s'), '.3f')}) | "
            f"{_num(r.get('first_s'), '.3f')} ({_num(r.get('first_cpu_s'), '.3f')}) | "
            f"{cost} | {bounds} | {_length(r, 'impso')} | {_length(r, 'first')} | "
            f"{_length(r, 'anytime')} |"
        )
        line += "".join(f" {_length(r, p.lower())} |" for p in planners)
        lines.append(line)
    return "\n".join(lines) + "\n"


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """``rows`` as CSV with the :data:`COLUMNS` (floats with ``repr``: no rounding)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})


def read_csv(path: Path) -> list[dict[str, Any]]:
    """The rows of a ``scaling.csv`` (numbers as floats, the rest as text)."""

    def value(text: str) -> Any:
        try:
            return float(text)
        except ValueError:
            return text

    with path.open(encoding="utf-8") as stream:
        return [{k: value(v) for k, v in row.items()} for row in csv.DictReader(stream)]


def figure(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """The log-log figure (``impso_ompl.plotting.plot_scaling``) of ``rows``."""
    from impso_ompl.plotting import plot_scaling

    def column(key: str) -> list[float]:
        return [float(r.get(key, math.nan)) if r.get(key) != "" else math.nan for r in rows]

    times = {
        "IMPSO, paper protocol": column("impso_cpu_s"),
        "IMPSO anytime, first exact solution": column("first_cpu_s"),
        "exact optimum": [
            float(r["optimum_cpu_s"]) if r.get("optimum_status") == "ok" else math.nan for r in rows
        ],
    }
    checker = {
        "swarm batch (path_violation)": column("checker_swarm_us"),
        "edges (segments_valid)": column("checker_edges_us"),
    }
    return plot_scaling(
        [float(r["rects"]) for r in rows],
        times,
        checker,
        path,
        is_map=[r["kind"] == "file" for r in rows],
        labels=[str(r["world"]) for r in rows],
    )


# --------------------------------------------------------------------------- the sweep


def run_sweep(
    worlds: Sequence[tuple[Any, str]], settings: Settings, jobs: int, scheduler: str | None
) -> tuple[list[dict[str, Any]], list[str]]:
    """One part per ``(world, kind)`` on :class:`compare.executor.Executor`; the rows of the
    parts that completed (in the order given) and one line per part that failed."""
    parts = [
        executor.Part(world.name, measure_world, (world, kind, settings), settings.solves)
        for world, kind in worlds
    ]
    start = time.monotonic()

    def on_done(outcome: executor.Outcome) -> None:
        state = "ok" if outcome.ok else f"FAILED: {outcome.error}"
        print(f"[{time.monotonic() - start:6.0f} s] {outcome.part.key}: {state}", file=sys.stderr)

    with executor.Executor(jobs, scheduler) as ex:
        outcomes = ex.run(parts, settings.seed, on_done)
    rows = [o.value for o in outcomes if o.ok]
    return rows, [f"{o.part.key}: {o.error}" for o in outcomes if not o.ok]


def _int_list(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}"
        ) from None
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"expected integers >= 1, got {text!r}")
    return values


def build_parser() -> Parser:
    parser = Parser(prog="python -m compare.scaling", description=__doc__.splitlines()[0])
    add = parser.add_argument
    add("--sizes", type=_int_list, default=SIZES, help="rectangle counts of the lattice worlds")
    add("--maps", default=",".join(MAPS), help="world files, comma-separated ('' for none)")
    add("--solves", type=at_least(1), default=5, help="seeds per planner and world")
    add("--seed", type=at_least(0), default=1, help="first IMPSO seed; OMPL's seeds from it")
    add("--time", type=seconds, default=60.0, help="IMPSO's time limit per solve (s)")
    add(
        "--planners",
        default=",".join(PLANNERS),
        help=f"OMPL planners at IMPSO's time (of {','.join(PLANNERS)}; '' for none)",
    )
    add("--optimum-time", type=seconds, default=300.0, help="the optimum's timeout (s)")
    add("--optimum-memory-gb", type=float, default=4.0, help="the optimum's memory limit")
    add("--repeat", type=at_least(1), default=5, help="best-of repeats of the checker timings")
    add("--out", type=out_dir, default=Path("results/scaling"), help="output directory")
    add("--plot", type=out_file, default=None, help="the figure (default OUT/scaling.png)")
    add("--replot", action="store_true", help="redraw the table and figure from OUT's CSV")
    executor.add_arguments(parser)
    parser.set_defaults(jobs=1)  # timed solves: one at a time unless asked
    return parser


def _worlds(parser: Parser, sizes: Sequence[int], maps: str, seed: int) -> list[tuple[Any, str]]:
    """The lattice worlds and the world files (a bad file: one-line error, exit 2)."""
    from impso_ompl.world import WorldError, load_world

    worlds = [(lattice_world(n, seed), "lattice") for n in sizes]
    for text in (m.strip() for m in maps.split(",")):
        if text:
            try:
                worlds.append((load_world(text), "file"))
            except (OSError, WorldError) as exc:
                parser.error(f"--maps: {' '.join(str(exc).split())}")
    return worlds


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    out: Path = args.out
    if not args.replot:
        by_lower = {p.lower(): p for p in PLANNERS}
        planners = tuple(p.strip() for p in args.planners.split(",") if p.strip())
        if any(p.lower() not in by_lower for p in planners):
            parser.error(
                f"--planners: expected some of {','.join(PLANNERS)}, got {args.planners!r}"
            )
        planners = tuple(by_lower[p.lower()] for p in planners)
        if not (math.isfinite(args.optimum_memory_gb) and args.optimum_memory_gb > 0):
            parser.error(f"--optimum-memory-gb: must be > 0, got {args.optimum_memory_gb}")
        settings = Settings(
            args.solves, args.seed, args.time, planners, args.optimum_time,
            args.optimum_memory_gb, args.repeat,
        )  # fmt: skip
        worlds = _worlds(parser, args.sizes, args.maps, args.seed)
        load = os.getloadavg()
        print(f"load average before: {load[0]:.2f} {load[1]:.2f} (1, 5 min)", file=sys.stderr)
        rows, failed = run_sweep(worlds, settings, args.jobs, args.scheduler)
        load = os.getloadavg()
        print(f"load average after: {load[0]:.2f} {load[1]:.2f} (1, 5 min)", file=sys.stderr)
        for line in failed:
            print(f"error: part {line}", file=sys.stderr)
        if not rows:
            print("error: no part produced a row", file=sys.stderr)
            return 1
        write_csv(rows, out / "scaling.csv")
    rows = read_csv(out / "scaling.csv")
    planners = tuple(p for p in PLANNERS if _has(rows, p))
    text = markdown(rows, planners)
    (out / "scaling.md").write_text(text, encoding="utf-8")
    print(text)
    print(figure(rows, args.plot or out / "scaling.png"))
    return 0


def _has(rows: Sequence[Mapping[str, Any]], planner: str) -> bool:
    """Whether the rows hold results of ``planner`` (its column is filled)."""
    return any(r.get(f"{planner.lower()}_limit_s") not in (None, "") for r in rows)


if __name__ == "__main__":
    raise SystemExit(main())
