"""The anytime benchmark: optimality gap against the time budget, for IMPSO and OMPL's
optimizing planners, on the terrains and on held-out random worlds.

    python -m compare.anytime --out results/anytime            # the full sweep (~35 min, 2 cores)
    python -m compare.anytime --quick --out /tmp/anytime       # ~3 min: one world per kind, 1 run

For every world, planner, run and budget (default 0.1, 0.3, 1, 3, 10 s) one fresh
``SimpleSetup.solve(budget)`` (the planner created anew, ``setup()`` outside the budget),
exactly what a user who gives a planner that budget gets. Recorded per solve: the status,
the solution's length and its gap to the world's exact optimum (``impso_ompl.optimal``,
``100 (L - lower) / lower``; unsolved = inf), the wall time and its overshoot of the budget
(from 1 s on, ``SimpleSetup.solve(budget)``'s stop condition is polled by a thread every
``budget / 100`` s, up to 0.1 s: every planner may overshoot by that much), the share of
the wall time the process got on the CPU (``cpu_share``: below 1 on a shared machine),
and the collision checks (``isValid`` + ``checkMotion`` calls through the project's
checkers, plus IMPSO's segments checked in numpy batches). IMPSO gets the same seed at every
budget of a run (its trajectory does not depend on time, so a longer budget may only end
shorter); OMPL's planners draw theirs from ``ompl.util.RNG``, seeded per task.

Worlds: the four terrains (``worlds/terrain*.toml``) and ``--per-kind`` random worlds of each
kind (``impso_ompl.world_gen.random_world(seed, 100, n, kind)``, n = 30 + (7 seed mod 31)
rectangles, i.e. 30-60) from ``--seed-base`` on (9000: held out, never used for tuning;
1000: the tuning seeds); a seed whose world cannot be generated is skipped (dense corridor
worlds), so each kind gets its count.

The sweep is a list of independent :class:`Task` s (one world x planner x run, all budgets)
and one function, :func:`run_task`, run as parts on :class:`compare.executor.Executor`
(``--jobs`` workers of an embedded Dask cluster, ``--scheduler`` an existing one, ``--jobs 0``
this process), which seeds OMPL per part; a part whose worker dies is reported and left out.
Written to
``--out``: ``runs.csv`` (one row per solve), ``summary.md`` (median and 95th-percentile gap per
world kind, budget and planner: the table of ``docs/results.md``), ``gap_budget.png|pdf``
(gap against budget per world kind) and ``progress.png|pdf`` (median best cost against time
and against collision checks, per planner, for each world kind).

``--ablate`` runs IMPSO variants that switch parts of the anytime phase off (the module
constants of :data:`ABLATIONS`), for the measurement of what each part contributes.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import math
import sys
import time
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from compare import executor
from compare.options import Parser, at_least, out_dir
from compare.study import write_runs_csv
from impso_ompl.limits import MAX_SECONDS

__all__ = ["ABLATIONS", "Task", "WorldSpec", "main", "run_sweep", "run_task", "summary", "tasks"]

ROOT = Path(__file__).resolve().parents[1]
BUDGETS = (0.1, 0.3, 1.0, 3.0, 10.0)
PLANNERS = ("IMPSO", "BITstar", "RRTstar", "PRMstar", "InformedRRTstar")
KINDS = ("terrain", "clutter", "corridor", "maze-like")
#: Seeds of the held-out random worlds (never used for tuning) and of the tuning worlds.
HELD_OUT_SEEDS = 9000
TUNING_SEEDS = 1000
#: IMPSO variants: name -> (module constant -> value) set in the worker before solving.
ABLATIONS: Mapping[str, Mapping[str, Any]] = {
    # the anytime phase without the swarm: no first-phase or per-round iterations
    "no-swarm": {
        "impso_ompl.swarm.optimizer.IMPROVE_ITERATIONS": 0,
        "iterations": 0,
    },
    # no homotopy-class signatures: the roadmap's via paths spread at random
    "no-classes": {"impso_ompl.swarm.classes.MAX_LANDMARKS": 0},
    # no polishing of the incumbent (no bend splitting)
    "no-polish": {"impso_ompl.swarm.optimizer.POLISH_MAX_VERTICES": 0},
    # the roadmap stays at its initial size after the first phase
    "no-growth": {"impso_ompl.swarm.optimizer.ANYTIME_MAX_SAMPLES": 0},
}


@dataclasses.dataclass(frozen=True)
class WorldSpec:
    """A benchmark world: a terrain file or a random world.

    Attributes:
        kind: ``"terrain"`` or a ``world_gen`` kind.
        name: display name (the world's).
        seed: random world's seed (-1 for a terrain); ``obstacles``: its rectangle count.
        file: the terrain's TOML file ("" for a random world).
    """

    kind: str
    name: str
    seed: int = -1
    obstacles: int = 0
    file: str = ""

    def load(self) -> Any:
        from impso_ompl.world import load_world
        from impso_ompl.world_gen import random_world

        if self.file:
            return load_world(self.file)
        return random_world(self.seed, 100.0, self.obstacles, self.kind)


@dataclasses.dataclass(frozen=True)
class Task:
    """One world x planner x run, solved at every budget (a unit of the sweep).

    Attributes:
        world: the world; ``lower``: its optimum's lower bound.
        planner: an ``ompl.geometric`` planner name or ``"IMPSO"``; ``variant``: an IMPSO
            ablation of :data:`ABLATIONS` ("" for IMPSO as shipped).
        run: run index (IMPSO's seed and OMPL's global seed derive from it).
        budgets: seconds.
    """

    world: WorldSpec
    lower: float
    planner: str
    run: int
    budgets: tuple[float, ...] = BUDGETS
    variant: str = ""

    @property
    def label(self) -> str:
        return f"{self.planner}[{self.variant}]" if self.variant else self.planner


def random_specs(kind: str, count: int, seed_base: int) -> list[WorldSpec]:
    """The first ``count`` random worlds of ``kind`` from ``seed_base`` on that generate."""
    from impso_ompl.world_gen import random_world

    out: list[WorldSpec] = []
    seed = seed_base
    while len(out) < count:
        n = 30 + (7 * seed) % 31
        try:
            world = random_world(seed, 100.0, n, kind)
        except ValueError:  # too dense for the map (corridor worlds near 60 walls)
            seed += 1
            continue
        out.append(WorldSpec(kind, world.name, seed, n))
        seed += 1
    return out


def world_specs(kinds: Sequence[str], per_kind: int, seed_base: int) -> list[WorldSpec]:
    """The terrains (kind ``terrain``) and ``per_kind`` random worlds of each other kind."""
    specs: list[WorldSpec] = []
    for kind in kinds:
        if kind == "terrain":
            for f in sorted((ROOT / "worlds").glob("terrain*.toml")):
                specs.append(WorldSpec("terrain", f.stem, file=str(f)))
        else:
            specs.extend(random_specs(kind, per_kind, seed_base))
    return specs


def optimum_lower(spec: WorldSpec) -> float:
    """The lower bound of the world's shortest path length (world units)."""
    from impso_ompl.optimal import shortest_path

    return float(shortest_path(spec.load()).lower)


def tasks(
    specs: Sequence[WorldSpec],
    lowers: Sequence[float],
    planners: Sequence[str],
    runs: int,
    budgets: Sequence[float] = BUDGETS,
    variants: Sequence[str] = (),
) -> list[Task]:
    """Every world x planner (and IMPSO variant) x run, largest worlds first."""
    labels = [(p, "") for p in planners] + [("IMPSO", v) for v in variants]
    out = [
        Task(spec, lower, planner, run, tuple(budgets), variant)
        for spec, lower in zip(specs, lowers, strict=True)
        for planner, variant in labels
        for run in range(runs)
    ]
    return sorted(out, key=lambda t: -max(t.budgets) * (t.world.obstacles + 1))


def _seed(task: Task) -> int:
    """IMPSO's seed of the task (>= 1): the same at every budget of a run."""
    name = zlib.crc32(f"{task.world.name}|{task.planner}".encode())
    state = np.random.SeedSequence([task.run, name])
    return int(state.generate_state(1, dtype=np.uint32)[0] >> 1) or 1


def key(task: Task) -> str:
    """The task's part key (its OMPL seed derives from it)."""
    return f"{task.world.name}/{task.label}/run {task.run}"


@contextmanager
def _variant(name: str) -> Iterator[dict[str, Any]]:
    """Ablation ``name``'s module constants set for the duration (workers are reused: they
    are put back), yielding its IMPSO parameters."""
    import importlib

    params: dict[str, Any] = {}
    saved: list[tuple[Any, str, Any]] = []
    try:
        for k, value in ABLATIONS.get(name, {}).items():
            if "." not in k:
                params[k] = value
                continue
            module, _, attr = k.rpartition(".")
            mod = importlib.import_module(module)
            saved.append((mod, attr, getattr(mod, attr)))
            setattr(mod, attr, value)
        yield params
    finally:
        for mod, attr, value in saved:
            setattr(mod, attr, value)


def _planner(task: Task, si: Any, params: Mapping[str, Any]) -> Any:
    from ompl import geometric as og

    from impso_ompl.planner import IMPSO

    if task.planner == "IMPSO":
        return IMPSO(si, seed=_seed(task), **params)
    return getattr(og, task.planner)(si)


def run_task(task: Task) -> list[dict[str, Any]]:
    """Solve ``task`` at each of its budgets; one row (a dict) per solve (an executor part:
    OMPL's seed is set by the executor before it runs)."""
    with _variant(task.variant) as params:
        return _solves(task, params)


def _solves(task: Task, params: Mapping[str, Any]) -> list[dict[str, Any]]:
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    from impso_ompl.optimal import gap_percent
    from impso_ompl.problem import collision_checks, make_setup

    world = task.world.load()
    rows = []
    for budget in task.budgets:
        ss = make_setup(world)
        planner = _planner(task, ss.getSpaceInformation(), params)
        ss.setPlanner(planner)
        ss.setup()
        collision_checks(ss, reset=True)
        t0, c0 = time.perf_counter(), time.process_time()
        status = ss.solve(budget)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        exact = bool(ss.haveExactSolutionPath())
        length = float(ss.getSolutionPath().length()) if exact else math.inf
        optimum = _Bound(task.lower)
        rows.append(
            {
                "kind": task.world.kind,
                "world": task.world.name,
                "world_seed": task.world.seed,
                "obstacles": len(world.rectangles),
                "planner": task.label,
                "run": task.run,
                "budget": budget,
                "status": str(status),
                "solved": exact,
                "length": length,
                "gap": gap_percent(length, optimum) if exact else math.inf,
                "wall": wall,
                "overshoot": wall - budget,
                "cpu_share": cpu / wall,
                "checks": collision_checks(ss) + int(getattr(planner, "batch_checks", 0)),
                "iterations": int(getattr(getattr(planner, "optimizer", None), "iteration", 0)),
            }
        )
        del planner, ss
    return rows


@dataclasses.dataclass(frozen=True)
class _Bound:
    """The lower and upper bound ``gap_percent`` reads."""

    lower: float

    @property
    def upper(self) -> float:
        return self.lower


def run_sweep(
    todo: Sequence[Task], jobs: int, scheduler: str | None = None, seed: int = 1
) -> tuple[list[dict[str, Any]], list[str]]:
    """Every task's rows (a part each on :class:`compare.executor.Executor`), and a line per
    part that failed (its rows are missing)."""
    parts = [executor.Part(key(t), run_task, (t,), len(t.budgets)) for t in todo]
    start = time.monotonic()
    done = [0]

    def on_done(outcome: executor.Outcome) -> None:
        done[0] += 1
        state = "ok" if outcome.ok else f"FAILED: {outcome.error}"
        elapsed = time.monotonic() - start
        print(f"[{done[0]}/{len(parts)} {elapsed:6.0f}s] {outcome.part.key} {state}",
              file=sys.stderr, flush=True)  # fmt: skip

    with executor.Executor(jobs, scheduler) as ex:
        outcomes = ex.run(parts, seed, on_done)
    rows = [row for o in outcomes if o.ok for row in o.value]
    return rows, [f"{o.part.key}: {o.error}" for o in outcomes if not o.ok]


def quantile(values: Sequence[float], q: float) -> float:
    """Nearest-rank quantile (inf counts as the largest value; an unsolved run is inf)."""
    v = np.sort(np.asarray(values, dtype=np.float64))
    if v.size == 0:
        return math.nan
    return float(v[max(0, math.ceil(q * v.size) - 1)])


def summary(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[str, float, str], dict[str, float]]:
    """(kind, budget, planner) -> median and p95 gap (%), solved share, median checks and
    overshoot (s)."""
    groups: dict[tuple[str, float, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["kind"], float(r["budget"]), r["planner"]), []).append(r)
    out = {}
    for key, group in groups.items():
        gaps = [float(r["gap"]) for r in group]
        out[key] = {
            "median": quantile(gaps, 0.5),
            "p95": quantile(gaps, 0.95),
            "solved": float(np.mean([bool(r["solved"]) for r in group])),
            "checks": float(np.median([float(r["checks"]) for r in group])),
            "overshoot": float(np.max([float(r["overshoot"]) for r in group])),
            "runs": float(len(group)),
        }
    return out


def _cell(value: float) -> str:
    return "inf" if math.isinf(value) else f"{value:.2f}"


def summary_markdown(table: Mapping[tuple[str, float, str], Mapping[str, float]]) -> str:
    """Per world kind: budget x planner, ``median / p95`` gap in %."""
    kinds = sorted({k for k, _, _ in table}, key=lambda k: ((*KINDS, k)).index(k))
    planners = _ordered(p for _, _, p in table)
    lines = []
    for kind in kinds:
        budgets = sorted({b for k, b, _ in table if k == kind})
        runs = int(max(v["runs"] for (k, _, _), v in table.items() if k == kind))
        lines.append(f"\n**{kind}** ({runs} runs per cell; median / p95 gap %, unsolved = inf)\n")
        lines.append("| budget | " + " | ".join(planners) + " |")
        lines.append("|---" * (len(planners) + 1) + "|")
        for b in budgets:
            cells = []
            for p in planners:
                v = table.get((kind, b, p))
                cells.append("-" if v is None else f"{_cell(v['median'])} / {_cell(v['p95'])}")
            lines.append(f"| {b:g} s | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _ordered(planners: Any) -> list[str]:
    return sorted(set(planners), key=lambda p: (not p.startswith("IMPSO"), p))


def clock_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Per budget x planner, over every world: median collision checks, and the median /
    worst overshoot of the budget (ms); then the median CPU share per planner."""
    planners = _ordered(r["planner"] for r in rows)
    budgets = sorted({float(r["budget"]) for r in rows})
    head = "| budget | " + " | ".join(planners) + " |\n" + "|---" * (len(planners) + 1) + "|"
    checks, over = [head], [head]
    for b in budgets:
        c_cells, o_cells = [], []
        for p in planners:
            g = [r for r in rows if r["planner"] == p and float(r["budget"]) == b]
            ms = [1000.0 * float(r["overshoot"]) for r in g]
            c_cells.append(f"{np.median([float(r['checks']) for r in g]):,.0f}" if g else "-")
            o_cells.append(f"{np.median(ms):.1f} / {max(ms):.0f}" if g else "-")
        checks.append(f"| {b:g} s | " + " | ".join(c_cells) + " |")
        over.append(f"| {b:g} s | " + " | ".join(o_cells) + " |")
    shares = (
        [
            f"{p} {np.median([float(r['cpu_share']) for r in rows if r['planner'] == p]):.2f}"
            for p in planners
        ]
        if all("cpu_share" in r for r in rows)
        else []
    )
    text = "\nMedian collision checks per solve (all worlds):\n\n" + "\n".join(checks)
    text += "\n\nOvershoot of the budget, median / worst (ms):\n\n" + "\n".join(over) + "\n"
    if shares:
        text += "\nMedian CPU share of the solves: " + ", ".join(shares) + ".\n"
    return text


def target_cells(rows: Sequence[Mapping[str, Any]], planner: str = "IMPSO") -> list[str]:
    """The (kind, budget) cells where ``planner``'s median or p95 gap is worse than the best
    of the other planners' (ablation variants of IMPSO are not counted as others)."""
    table = summary(rows)
    others = {p for _, _, p in table if not p.startswith("IMPSO")}
    bad = []
    for kind, budget in sorted({(k, b) for k, b, p in table if p == planner}):
        mine = table[(kind, budget, planner)]
        rival = [table[(kind, budget, p)] for p in others if (kind, budget, p) in table]
        if not rival:
            continue
        best_med, best_p95 = min(v["median"] for v in rival), min(v["p95"] for v in rival)
        if mine["median"] > best_med or mine["p95"] > best_p95:
            bad.append(
                f"{kind} {budget:g} s: {_cell(mine['median'])} / {_cell(mine['p95'])} "
                f"against {_cell(best_med)} / {_cell(best_p95)}"
            )
    return bad


def monotone_violations(rows: Sequence[Mapping[str, Any]], planner: str = "IMPSO") -> list[str]:
    """World/run pairs where ``planner``'s gap grew with the budget (same seed)."""
    runs: dict[tuple[str, int], list[tuple[float, float]]] = {}
    for r in rows:
        if r["planner"] == planner:
            runs.setdefault((r["world"], int(r["run"])), []).append((r["budget"], r["gap"]))
    bad = []
    for (world, run), points in sorted(runs.items()):
        gaps = [g for _, g in sorted(points)]
        if any(b > a + 1e-9 for a, b in itertools.pairwise(gaps)):
            bad.append(f"{world} run {run}: " + ", ".join(_cell(g) for g in gaps))
    return bad


def figures(rows: Sequence[Mapping[str, Any]], out: Path) -> list[Path]:
    """``gap_budget`` (median and p95 gap against the budget, one panel per world kind) and
    ``progress`` (median gap against time and against collision checks per planner, one row
    of two panels per world kind), PNG and PDF."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from impso_ompl.plotting import planner_colors, save_figure

    table = summary(rows)
    kinds = [k for k in KINDS if any(r["kind"] == k for r in rows)]
    planners = _ordered(r["planner"] for r in rows)
    colors = planner_colors(planners)
    written = []
    fig = Figure(figsize=(3.4 * len(kinds), 3.2), layout="constrained")
    FigureCanvasAgg(fig)
    for k, kind in enumerate(kinds):
        ax = fig.add_subplot(1, len(kinds), k + 1)
        for p in planners:
            pts = sorted((b, v) for (kk, b, pp), v in table.items() if kk == kind and pp == p)
            if not pts:
                continue
            b = [x for x, _ in pts]
            ax.plot(b, [_plot(v["median"]) for _, v in pts], "-o", color=colors[p], label=p, ms=3)
            ax.plot(b, [_plot(v["p95"]) for _, v in pts], "--", color=colors[p], lw=0.8)
        ax.set(xscale="log", yscale="log", title=kind, xlabel="budget (s)")
        ax.set_ylabel("gap to the optimum (%)" if k == 0 else "")
        ax.grid(True, which="both", lw=0.3)
    fig.axes[0].legend(fontsize=7, title="median (solid), p95 (dashed)", title_fontsize=7)
    for suffix in (".png", ".pdf"):
        written.append(save_figure(fig, out / f"gap_budget{suffix}"))
    fig = Figure(figsize=(7.0, 2.8 * len(kinds)), layout="constrained")
    FigureCanvasAgg(fig)
    for k, kind in enumerate(kinds):
        for col, (x_key, x_label) in enumerate((("wall", "time (s)"), ("checks", "checks"))):
            ax = fig.add_subplot(len(kinds), 2, 2 * k + col + 1)
            for p in planners:
                pts = _medians(rows, kind, p, x_key)
                if pts:
                    ax.plot(*zip(*pts, strict=True), "-o", color=colors[p], label=p, ms=3)
            ax.set(xscale="log", yscale="log", xlabel=x_label, title=f"{kind}: gap vs {x_label}")
            ax.set_ylabel("median gap (%)" if col == 0 else "")
            ax.grid(True, which="both", lw=0.3)
    fig.axes[0].legend(fontsize=7)
    for suffix in (".png", ".pdf"):
        written.append(save_figure(fig, out / f"progress{suffix}"))
    return written


def _plot(value: float) -> float:
    return math.nan if not math.isfinite(value) else max(value, 1e-4)


def _medians(
    rows: Sequence[Mapping[str, Any]], kind: str, planner: str, x_key: str
) -> list[tuple[float, float]]:
    """Per budget: (median of ``x_key``, median gap) of the solved runs."""
    by_budget: dict[float, list[Mapping[str, Any]]] = {}
    for r in rows:
        if r["kind"] == kind and r["planner"] == planner:
            by_budget.setdefault(float(r["budget"]), []).append(r)
    pts = []
    for _, group in sorted(by_budget.items()):
        x = float(np.median([float(r[x_key]) for r in group]))
        g = quantile([float(r["gap"]) for r in group], 0.5)
        if math.isfinite(g):
            pts.append((x, max(g, 1e-4)))
    return pts


# ---------------------------------------------------------------------------------------------
# A setup the project did not build: 6-D, a plain Python validity function.

#: The generic setup: obstacles (balls) in the unit 6-cube, one on the start-goal diagonal.
GENERIC_DIM = 6
GENERIC_BALLS = 12
GENERIC_RADIUS = 0.22
GENERIC_BUDGETS = (0.2, 0.5, 1.0)


def generic_setup(
    seed: int, balls: int = GENERIC_BALLS, on_call: Callable[[], None] | None = None
) -> tuple[Any, list[int]]:
    """A 6-D ``SimpleSetup`` with a plain Python ``isValid`` (balls of radius
    :data:`GENERIC_RADIUS`: one at the cube's centre on the diagonal from 0.05 to 0.95, and
    ``balls`` drawn from ``seed``); returns the setup and its call counter. ``on_call`` runs
    in every ``isValid`` call (the tests give it a fixed cost)."""
    from ompl import base as ob
    from ompl import geometric as og

    rng = np.random.default_rng(seed)
    d = GENERIC_DIM
    centres = [[0.5] * d, *rng.uniform(0.2, 0.8, (balls, d)).tolist()]
    r2 = GENERIC_RADIUS**2
    space = ob.RealVectorStateSpace(d)
    space.setBounds(0.0, 1.0)
    ss = og.SimpleSetup(space)
    calls = [0]

    def valid(state: Any) -> bool:
        calls[0] += 1
        if on_call is not None:
            on_call()
        x = [state[i] for i in range(d)]
        return all(sum((x[i] - c[i]) ** 2 for i in range(d)) >= r2 for c in centres)

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    start, goal = si.allocState(), si.allocState()
    for i in range(d):
        start[i], goal[i] = 0.05, 0.95
    ss.setStartAndGoalStates(start, goal)
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.generic_refs = (space, valid)
    return ss, calls


def run_generic(
    seed: int, planner: str, budgets: Sequence[float] = GENERIC_BUDGETS
) -> list[dict[str, Any]]:
    """Solve the generic 6-D setup of ``seed`` with ``planner`` at each budget.

    The stop condition is OMPL's plain ``timedPlannerTerminationCondition(budget)`` (checked
    at every call), not the one ``SimpleSetup.solve(budget)`` builds: from 1 s on, that one
    is evaluated by a thread every ``min(budget / 100, 0.1)`` s, so it fires up to 10 ms
    (1 s) to 100 ms (10 s) late for every planner; the overshoot here is the planner's own
    latency. ``cpu_share`` is the process's CPU time over the wall time of the solve (below
    1: the machine was shared, and every figure of the row is from that much CPU)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    from impso_ompl.planner import IMPSO

    ou.setLogLevel(ou.LOG_ERROR)
    rows = []
    for budget in budgets:
        ss, calls = generic_setup(seed)
        si = ss.getSpaceInformation()
        p = IMPSO(si, seed=seed + 1) if planner == "IMPSO" else getattr(og, planner)(si)
        ss.setPlanner(p)
        ss.setup()
        calls[0] = 0
        ptc = ob.timedPlannerTerminationCondition(budget)
        t0, c0 = time.perf_counter(), time.process_time()
        status = ss.solve(ptc)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        exact = bool(ss.haveExactSolutionPath())
        opt = getattr(p, "optimizer", None)
        rows.append(
            {
                "seed": seed,
                "planner": planner,
                "budget": budget,
                "status": str(status),
                "length": float(ss.getSolutionPath().length()) if exact else math.inf,
                "overshoot_ms": 1000.0 * (wall - budget),
                "cpu_share": cpu / wall,
                "isValid_calls": calls[0],
                "iterations": int(opt.iteration) if opt is not None else 0,
            }
        )
        del p, ss, ptc
    return rows


def generic_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Per budget and planner: median and worst length, median and worst overshoot, the
    fewest and the median iterations, median isValid calls, median CPU share."""
    lines = [
        "| budget | planner | length: median / worst | overshoot (ms): median / worst "
        "| iterations: fewest / median | median isValid calls | median CPU share |",
        "|---|---|---|---|---|---|---|",
    ]
    keys = sorted({(float(r["budget"]), r["planner"]) for r in rows})
    for budget, planner in keys:
        g = [r for r in rows if float(r["budget"]) == budget and r["planner"] == planner]
        lengths = [r["length"] for r in g]
        over = [r["overshoot_ms"] for r in g]
        its = [r["iterations"] for r in g]
        lines.append(
            f"| {budget:g} s | {planner} | {quantile(lengths, 0.5):.4f} / "
            f"{quantile(lengths, 1.0):.4f} | {quantile(over, 0.5):.1f} / {max(over):.1f} | "
            f"{min(its)} / {int(np.median(its))} | "
            f"{int(np.median([r['isValid_calls'] for r in g]))} | "
            f"{np.median([r['cpu_share'] for r in g]):.2f} |"
        )
    return "\n".join(lines) + "\n"


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``runs.csv`` with numbers read back."""
    out = []
    with path.open(encoding="utf-8") as f:
        for r in csv.DictReader(f):
            row: dict[str, Any] = dict(r)
            for key in ("budget", "length", "gap", "wall", "overshoot", "checks", "cpu_share"):
                if key in row:  # (cpu_share: not in runs.csv files of before it was recorded)
                    row[key] = float(row[key])
            row["run"] = int(row["run"])
            row["solved"] = row["solved"] == "True"
            out.append(row)
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="python -m compare.anytime", description=__doc__.split("\n\n")[0])
    parser.add_argument("--budgets", default=",".join(f"{b:g}" for b in BUDGETS))
    parser.add_argument("--planners", default=",".join(PLANNERS))
    parser.add_argument("--kinds", default=",".join(KINDS))
    parser.add_argument("--per-kind", type=at_least(0), default=4, help="random worlds per kind")
    parser.add_argument("--seed-base", type=at_least(0), default=HELD_OUT_SEEDS)
    parser.add_argument("--runs", type=at_least(1), default=3, help="runs per world, planner")
    parser.add_argument("--seed", type=at_least(1), default=1, help="the sweep's seed (OMPL)")
    parser.add_argument("--ablate", default="", help=f"IMPSO variants: {', '.join(ABLATIONS)}")
    executor.add_arguments(parser)
    parser.add_argument("--out", type=out_dir, default=Path("results/anytime"))
    parser.add_argument("--quick", action="store_true", help="one world per kind, one run")
    parser.add_argument("--replot", action="store_true", help="only redo tables and figures")
    parser.add_argument(
        "--generic",
        type=int,
        default=0,
        metavar="SEEDS",
        help="instead: the generic 6-D setup with a Python isValid, IMPSO and RRTstar at "
        "0.2, 0.5, 1 s, on SEEDS seeds (from --seed-base)",
    )
    return parser


def _list(text: str, name: str, allowed: Sequence[str] | None = None) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in items if allowed is not None and t not in allowed]
    if bad or not items:
        raise ValueError(
            f"--{name}: unknown {bad or text!r}; choose from {', '.join(allowed or ())}"
        )
    return items


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    if args.generic:
        rows = [
            row
            for seed in range(args.seed_base, args.seed_base + args.generic)
            for planner in ("IMPSO", "RRTstar")
            for row in run_generic(seed, planner)
        ]
        write_runs_csv(out / "generic.csv", rows)
        text = generic_markdown(rows)
        (out / "generic.md").write_text(text, encoding="utf-8")
        print(text)
        return 0
    if not args.replot:
        try:
            budgets = [float(b) for b in _list(args.budgets, "budgets")]
            kinds = _list(args.kinds, "kinds", KINDS)
            planners = _list(args.planners, "planners")
            variants = _list(args.ablate, "ablate", tuple(ABLATIONS)) if args.ablate else []
        except ValueError as exc:
            parser.error(str(exc))
        if any(not (math.isfinite(b) and 0 < b <= MAX_SECONDS) for b in budgets):
            parser.error(
                f"--budgets: must be > 0 and at most {MAX_SECONDS:g} seconds (OMPL's clock "
                f"overflows beyond about 7.4e9 s), got {args.budgets!r}"
            )
        per_kind, runs = (1, 1) if args.quick else (args.per_kind, args.runs)
        specs = world_specs(kinds, per_kind, args.seed_base)
        lowers = [optimum_lower(s) for s in specs]
        todo = tasks(specs, lowers, planners, runs, budgets, variants)
        total = sum(sum(t.budgets) for t in todo)
        print(f"{len(todo)} tasks, {total:.0f} s of budgets", file=sys.stderr)
        rows, failed = run_sweep(todo, args.jobs, args.scheduler, args.seed)
        for line in failed:
            print(f"error: part {line}", file=sys.stderr)
        if not rows:
            print("error: no part produced rows", file=sys.stderr)
            return 1
        write_runs_csv(out / "runs.csv", rows)
    rows = read_rows(out / "runs.csv")
    text = summary_markdown(summary(rows))
    bad = monotone_violations(rows)
    text += f"\nIMPSO gap grew with the budget (same seed) in {len(bad)} runs" + (
        ":\n" + "\n".join(f"- {b}" for b in bad) + "\n" if bad else ".\n"
    )
    worse = target_cells(rows)
    text += f"\nCells where IMPSO's median or p95 gap is worse than the best other's: {len(worse)}"
    text += ("\n" + "\n".join(f"- {w}" for w in worse) + "\n") if worse else ".\n"
    text += clock_markdown(rows)
    (out / "summary.md").write_text(text, encoding="utf-8")
    print(text)
    for path in figures(rows, out):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
