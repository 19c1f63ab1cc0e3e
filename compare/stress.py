"""Stress run: many IMPSO solves on random worlds, every exact solution re-verified.

    python -m compare.stress --solves 10000 --seed 0 [--jobs J] [--scheduler ADDRESS]

Worlds cycle through :data:`SPECS` (kinds ``clutter``, ``corridor``, ``maze-like`` at several
sizes and densities, from :func:`impso_ompl.world_gen.random_world`) after the four terrain
files; each world gets ``--per-world`` solves with distinct planner seeds and its exact optimum
is computed once (:func:`impso_ompl.optimal.shortest_path`). IMPSO runs with its default
parameters (what users get). Every exact solution is checked twice, by the independent
:func:`impso_ompl.verify.verify_path` and by OMPL's own ``PathGeometric.check()`` (the
project's validity checker and motion validator); the optimality gap is
:func:`impso_ompl.optimal.gap_percent` of the raw (unsmoothed) path.

Prints solves, exact, approximate, failed, colliding (must be 0), median and worst gap, median
time, and a per-kind breakdown; exits 1 if any exact solution collides (or a solve raised).
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path
from typing import Any

from compare import executor
from compare.options import Parser, at_least, impso_params, out_file, seconds
from compare.study import write_runs_csv

ROOT = Path(__file__).resolve().parents[1]
TERRAINS = tuple(ROOT / "worlds" / f"terrain{i}.toml" for i in range(1, 5))

#: (kind, size, n_obstacles) of the random worlds, cycled in this order.
SPECS: tuple[tuple[str, float, int], ...] = (
    ("clutter", 20.0, 5),
    ("clutter", 50.0, 10),
    ("clutter", 100.0, 15),
    ("clutter", 100.0, 30),
    ("clutter", 400.0, 40),
    ("corridor", 50.0, 4),
    ("corridor", 100.0, 6),
    ("corridor", 100.0, 10),
    ("corridor", 400.0, 8),
    ("maze-like", 50.0, 8),
    ("maze-like", 100.0, 15),
    ("maze-like", 100.0, 30),
)


@dataclass(frozen=True)
class WorldTask:
    """One world to generate (or load) and solve ``solves`` times."""

    index: int
    kind: str  # "terrain" or a random_world kind
    size: float
    n_obstacles: int
    world_seed: int
    file: str | None
    solves: int
    first_planner_seed: int
    time_limit: float
    params: tuple[tuple[str, Any], ...] = ()  # IMPSO parameters; () = the defaults


@dataclass(frozen=True)
class SolveRecord:
    """Outcome of one solve (``gap`` in percent, ``seconds`` of planning); the defaults are
    those of a solve without an exact solution."""

    world: str
    kind: str
    size: float
    n_obstacles: int
    planner_seed: int
    status: str
    exact: bool = False
    approximate: bool = False
    length: float = math.nan
    gap: float = math.nan  # NaN without an exact solution or an optimum
    seconds: float = math.nan
    verify_ok: bool = True  # verify.py accepts the path (True when there is no exact path)
    ompl_ok: bool = True  # PathGeometric.check() accepts it (likewise)
    min_clearance: float = math.nan
    error: str = ""


def make_tasks(
    solves: int,
    seed: int,
    per_world: int,
    time_limit: float,
    *,
    terrains: bool = True,
    specs: Sequence[tuple[str, float, int]] = SPECS,
    params: dict[str, Any] | None = None,
) -> list[WorldTask]:
    """Split ``solves`` into worlds of ``per_world`` solves: terrains first, then ``specs``
    (kind, size, n_obstacles) cycled; ``params`` are IMPSO parameters (None: defaults).

    World ``k`` of spec ``s`` gets ``random_world`` seed ``seed * 1_000_003 + k``; planner seeds
    are consecutive from ``seed * 100_000_007`` so that every solve has its own seed.
    """
    tasks: list[WorldTask] = []
    planner_seed = seed * 100_000_007
    files = [p for p in TERRAINS if p.exists()] if terrains else []
    settings = (time_limit, tuple(sorted((params or {}).items())))
    for k, first in enumerate(range(0, solves, per_world)):
        n = min(per_world, solves - first)
        if k < len(files):
            kind, size, n_obs, file = "terrain", 0.0, 0, str(files[k])
        else:
            kind, size, n_obs = specs[(k - len(files)) % len(specs)]
            file = None
        world_seed = seed * 1_000_003 + k
        tasks.append(WorldTask(k, kind, size, n_obs, world_seed, file, n, planner_seed, *settings))
        planner_seed += n
    return tasks


def run_world(task: WorldTask, world: Any = None) -> list[SolveRecord]:
    """The part function: the world of ``task`` (``world``, loaded by the client from
    ``task.file``, or generated here), its optimum computed once, and ``task.solves`` solves
    with fresh IMPSO planners (``ss.clear()`` between solves); each exact solution is measured
    unsmoothed (:func:`impso_ompl.measure.measure_solution`, which runs the independent
    verifier) and checked by OMPL's ``PathGeometric.check()``."""
    from ompl import base as ob
    from ompl import util as ou

    from impso_ompl.measure import measure_solution
    from impso_ompl.optimal import NoPathError, shortest_path
    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup

    ou.setLogLevel(ou.LOG_ERROR)
    if world is None:
        from impso_ompl.world_gen import random_world

        world = random_world(task.world_seed, task.size, task.n_obstacles, task.kind)
    try:
        optimum = shortest_path(world)
    except NoPathError:
        optimum = None
    size = float(world.bounds[2] - world.bounds[0])
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    records: list[SolveRecord] = []
    for j in range(task.solves):
        pseed = task.first_planner_seed + j
        record = partial(SolveRecord, world.name, task.kind, size, len(world.rectangles), pseed)
        ss.clear()
        ss.setPlanner(IMPSO(si, seed=pseed, **dict(task.params)))
        try:
            status = ss.solve(task.time_limit)
        except Exception as exc:  # a solve that raises is a failure worth reporting
            records.append(record("EXCEPTION", error=f"{type(exc).__name__}: {exc}"))
            continue
        code = status.getStatus()
        found: dict[str, Any] = {}
        if ss.haveExactSolutionPath():
            path = ss.getSolutionPath()
            m = measure_solution(path, world=world, si=si, smoother="none", optimum=optimum)
            found = {"exact": True, "length": m.raw_length, "gap": m.raw_gap_percent}
            found |= {"verify_ok": m.verified, "min_clearance": m.verdict.min_clearance}
            found["ompl_ok"] = bool(path.check())
        records.append(
            record(
                status.asString(),
                approximate=code == ob.PlannerStatus.APPROXIMATE_SOLUTION,
                seconds=float(ss.getLastPlanComputationTime()),
                error="planner returned CRASH" if code == ob.PlannerStatus.CRASH else "",
                **found,
            )
        )
    ss.clear()
    del ss, si
    return records


def run_stress(
    tasks: Sequence[WorldTask],
    jobs: int = 0,
    scheduler: str | None = None,
    progress: bool = False,
    seed: int = 0,
) -> list[SolveRecord]:
    """Run every task as a part on :class:`compare.executor.Executor` (``jobs`` workers of an
    embedded cluster, ``scheduler`` an existing one, ``jobs == 0`` this process; ``seed`` seeds
    OMPL per part). A part that fails or whose worker dies counts as failed solves with the
    error."""
    from compare.progress import ProgressBar
    from impso_ompl.world import load_world

    parts = [  # the terrains travel with their parts: workers need no world files
        executor.Part(f"world {t.index}", run_world, (t, t.file and load_world(t.file)), t.solves)
        for t in tasks
    ]
    bar = ProgressBar(sum(t.solves for t in tasks), enabled=progress, unit="solves")
    with executor.Executor(jobs, scheduler) as ex:
        outcomes = ex.run(parts, seed, lambda o: bar.advance(o.part.weight, note=o.part.key))
    bar.close()
    records: list[SolveRecord] = []
    for task, outcome in zip(tasks, outcomes, strict=True):
        if outcome.ok:
            records.extend(outcome.value)
            continue
        status = "CRASH" if outcome.crashed else "EXCEPTION"
        for j in range(task.solves):
            seed_j = task.first_planner_seed + j
            args = (outcome.part.key, task.kind, task.size, 0, seed_j, status)
            records.append(SolveRecord(*args, error=outcome.error))
    return records


@dataclass(frozen=True)
class Summary:
    """Figures of a group of solves (gaps in percent, times in seconds)."""

    solves: int
    exact: int
    approximate: int
    failed: int
    colliding: int  # exact solutions that verify.py rejects
    ompl_rejected: int  # exact solutions that PathGeometric.check() rejects
    errors: int
    success_rate: float
    median_gap: float
    worst_gap: float
    median_time: float
    worlds: int


def summarize(records: Iterable[SolveRecord]) -> Summary:
    """Count outcomes and take the median / worst gap and median time of ``records``."""
    recs = list(records)
    exact = [r for r in recs if r.exact]
    gaps = [r.gap for r in exact if not math.isnan(r.gap)]
    times = [r.seconds for r in recs if not math.isnan(r.seconds)]
    return Summary(
        solves=len(recs),
        exact=len(exact),
        approximate=sum(r.approximate and not r.exact for r in recs),
        failed=sum(not r.exact and not r.approximate for r in recs),
        colliding=sum(not r.verify_ok for r in exact),
        ompl_rejected=sum(not r.ompl_ok for r in exact),
        errors=sum(bool(r.error) for r in recs),
        success_rate=len(exact) / len(recs) if recs else math.nan,
        median_gap=statistics.median(gaps) if gaps else math.nan,
        worst_gap=max(gaps) if gaps else math.nan,
        median_time=statistics.median(times) if times else math.nan,
        worlds=len({r.world for r in recs}),
    )


def report(records: Sequence[SolveRecord], wall: float | None = None) -> str:
    """The printed figures: totals, then one line per world kind and per (kind, size, M)."""
    total = summarize(records)
    lines = [
        f"solves      {total.solves} on {total.worlds} worlds"
        + ("" if wall is None else f" in {wall:.0f} s wall"),
        f"exact       {total.exact} ({100 * total.success_rate:.2f} %)",
        f"approximate {total.approximate}",
        f"failed      {total.failed}" + (f" ({total.errors} raised)" if total.errors else ""),
        f"colliding   {total.colliding} (verify.py), {total.ompl_rejected} (OMPL check())",
        f"gap         median {total.median_gap:.3f} %, worst {total.worst_gap:.3f} % "
        "(vs the exact optimum's lower bound)",
        f"time        median {total.median_time:.3f} s per solve",
        "",
        f"{'group':<28}{'worlds':>7}{'solves':>8}{'exact %':>9}{'approx':>8}{'failed':>8}"
        f"{'collide':>8}{'gap med %':>11}{'gap max %':>11}{'t med s':>9}",
    ]
    groups: dict[str, list[SolveRecord]] = defaultdict(list)
    for r in records:  # per kind, then per terrain or per (kind, size, M)
        groups[r.kind].append(r)
        sub = r.world if r.kind == "terrain" else f"{r.kind} {r.size:g} M={r.n_obstacles}"
        groups[f"  {sub}"].append(r)
    order = sorted(
        groups,
        key=lambda g: (g.strip().split()[0] if g.startswith("  ") else g, g.startswith("  "), g),
    )
    for name in order:
        s = summarize(groups[name])
        lines.append(
            f"{name:<28}{s.worlds:>7}{s.solves:>8}{100 * s.success_rate:>9.2f}{s.approximate:>8}"
            f"{s.failed:>8}{s.colliding + s.ompl_rejected:>8}{s.median_gap:>11.3f}"
            f"{s.worst_gap:>11.3f}{s.median_time:>9.3f}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line; returns 1 if any exact solution collides or a solve raised."""
    parser = Parser(prog="python -m compare.stress", description=__doc__.split("\n")[0])
    parser.add_argument("--solves", type=at_least(1), default=10_000)
    parser.add_argument("--seed", type=at_least(0), default=0)
    parser.add_argument("--per-world", type=at_least(1), default=10, help="solves per world")
    parser.add_argument("--time", type=seconds, default=10.0, help="time limit per solve, s")
    parser.add_argument("--no-terrains", action="store_true", help="random worlds only")
    parser.add_argument("--csv", type=out_file, default=None, help="write one row per solve")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    executor.add_arguments(parser)
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="IMPSO parameter (default: IMPSO's defaults, what users get)",
    )
    args = parser.parse_args(argv)
    params = impso_params(parser, args.param)
    tasks = make_tasks(
        args.solves,
        args.seed,
        args.per_world,
        args.time,
        terrains=not args.no_terrains,
        params=params,
    )
    where = executor.Executor(args.jobs, args.scheduler).where
    print(
        f"IMPSO parameters: {params or 'defaults'}; {len(tasks)} worlds, "
        f"{args.per_world} solves each, time limit {args.time:g} s; parts run in {where}"
    )
    t0 = time.perf_counter()
    records = run_stress(tasks, args.jobs, args.scheduler, not args.no_progress, args.seed)
    print(report(records, time.perf_counter() - t0))
    if args.csv is not None:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        write_runs_csv(args.csv, [asdict(r) for r in records])
    for r in records:
        if r.error:
            print(f"error: {r.world} seed {r.planner_seed}: {r.error}", file=sys.stderr)
    total = summarize(records)
    return 1 if (total.colliding or total.ompl_rejected or total.errors) else 0


if __name__ == "__main__":
    raise SystemExit(main())
