"""Navigation benchmark: planners driving the robot through partially known terrain.

    python -m compare.navigate --seeds 10 --out results/navigate

Every task is one navigation (:func:`impso_ompl.navigation.navigate`): a world x a sensor
range x a planner x a seed. Worlds: the four terrains, one random world of each kind
(``clutter``, ``corridor``, ``maze-like``; 100 x 100, 15 rectangles, seeds from
``--world-seed``), the shipped warehouse map (``--maps``; ``worlds/warehouse.toml``, an
occupancy grid read as 5,646 cell rectangles) and any world files given with ``--world``.
Sensor ranges are percentages of the map's larger side (``--ranges 5,10,20``). The
``"optimal"`` navigator (the exact shortest path of the known map at every replan) is
deterministic and runs once per world and range; every other planner runs ``--seeds`` times
with plan seeds derived from the seed. Planners by default: ``"optimal"``, ``"IMPSO"``
(warm-started), ``"IMPSO-cold"`` (both stop at a refined path; the time per plan is their
cap), RRT* and BIT* (which use their whole time per plan).

Per task: reached, the status, travelled / the full-knowledge optimum (its lower bound, so
the ratio never flatters), travelled / the ``"optimal"`` navigator's travelled, replans, the
first plan's time and the median and max time of the replans (the plans after the first,
what a warm start speeds up), the largest turn of the executed path, and the executed steps
the independent verifier (:func:`impso_ompl.verify.verify_path`) finds colliding (must be 0).

Tasks run as parts on :class:`compare.executor.Executor` (``--jobs`` worker processes of an
embedded Dask cluster, ``--scheduler`` an existing one, ``--jobs 0`` in this process), one
navigation per part; a part whose worker fails is recorded as not reached with its error.
Planning times are wall times inside the workers: with ``--jobs`` above the idle cores they
include the contention, so compare planners within one run.

Writes to ``--out``: ``navigate.json`` (settings and one record per task), ``navigate.md``
(the summary tables) and ``plots/`` (ratio and replanning-time box plots, and each world's
trajectories at the middle range).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import os
import statistics
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compare import executor
from compare.options import Parser, at_least, out_dir, seconds
from compare.progress import ProgressBar

ROOT = Path(__file__).resolve().parents[1]
TERRAINS = tuple(f"terrain{i}" for i in range(1, 5))
KINDS = ("clutter", "corridor", "maze-like")
#: Shipped map worlds (``worlds/<name>.toml``) the protocol includes.
MAPS = ("warehouse",)
DEFAULT_PLANNERS = ("optimal", "IMPSO", "IMPSO-cold", "RRTstar", "BITstar")
DEFAULT_RANGES = (5.0, 10.0, 20.0)
OPTIMAL = "optimal"

Record = dict[str, Any]


@dataclasses.dataclass(frozen=True)
class Task:
    """One navigation to run.

    Attributes:
        world: ``terrain1`` .. ``terrain4``, a shipped map's name (:data:`MAPS`),
            ``random:<kind>:<seed>`` or a world file path.
        planner: a name :func:`impso_ompl.navigation.make_replanner` accepts.
        seed: the navigation's seed.
        range_percent: sensor range, percent of the map's larger side.
        time_per_plan: seconds per plan.
        occlusion: line-of-sight sensor.
    """

    world: str
    planner: str
    seed: int
    range_percent: float
    time_per_plan: float
    occlusion: bool = False


@functools.lru_cache(maxsize=64)
def load_task_world(key: str) -> Any:
    """The world a task names (cached per process)."""
    from impso_ompl.world import load_world
    from impso_ompl.world_gen import random_world

    if key in TERRAINS or key in MAPS:
        return load_world(ROOT / "worlds" / f"{key}.toml")
    if key.startswith("random:"):
        _, kind, seed = key.split(":")
        return random_world(int(seed), size=100.0, n_obstacles=15, kind=kind)
    return load_world(key)


@functools.lru_cache(maxsize=64)
def full_knowledge_optimum(key: str) -> float:
    """Lower bound of the world's exact optimum (what a robot knowing the map could do)."""
    from impso_ompl.optimal import shortest_path

    return float(shortest_path(load_task_world(key)).lower)


def make_tasks(
    worlds: Sequence[str],
    planners: Sequence[str],
    ranges: Sequence[float],
    seeds: int,
    time_per_plan: float,
    occlusion: bool = False,
) -> list[Task]:
    """World x range x planner x seed; the deterministic ``"optimal"`` gets one seed."""
    tasks = []
    for world in worlds:
        for percent in ranges:
            for planner in planners:
                for seed in range(1 if planner == OPTIMAL else seeds):
                    tasks.append(Task(world, planner, seed, percent, time_per_plan, occlusion))
    return tasks


def run_task(task: Task) -> Record:
    """Navigate one task; a pure function of the task (picklable in and out)."""
    from impso_ompl.navigation import make_replanner, navigate
    from impso_ompl.verify import verify_path

    world = load_task_world(task.world)
    xmin, ymin, xmax, ymax = world.bounds
    sensor_range = task.range_percent / 100.0 * max(xmax - xmin, ymax - ymin)
    planner = make_replanner(task.planner, seed=task.seed)
    t0 = time.perf_counter()
    nav = navigate(
        world,
        sensor_range=sensor_range,
        planner=planner,
        time_per_plan=task.time_per_plan,
        occlusion=task.occlusion,
        seed=task.seed,
    )
    wall = time.perf_counter() - t0
    verdict = verify_path(nav.trajectory, world)
    optimum = full_knowledge_optimum(task.world)
    replan = nav.plan_times[1:]
    return {
        **dataclasses.asdict(task),
        "sensor_range": sensor_range,
        "step": nav.step,
        "status": nav.status,
        "detail": nav.detail,
        "reached": nav.reached,
        "travelled": nav.travelled,
        "optimum": optimum,
        "ratio_optimum": nav.travelled / optimum if nav.reached else None,
        "replans": nav.replans,
        "retries": nav.retries,
        "steps": nav.steps,
        "first_plan_time": float(nav.plan_times[0]) if nav.plan_times.size else None,
        "replan_times": replan.tolist(),
        # IMPSO's collision checks per plan and whether each was warm-started (None: other)
        "plan_checks": list(getattr(planner, "checks", [])) or None,
        "plan_warm": list(getattr(planner, "warm", [])) or None,
        "max_turn_deg": math.degrees(nav.max_turn),
        "colliding_steps": int(verdict.colliding_segments.size),
        "known": int(nav.known.size),
        "rectangles": len(world.rectangles),
        "wall_seconds": wall,
        "trajectory": nav.trajectory.tolist(),
    }


def task_key(task: Task) -> str:
    """The part key of a task (unique in a sweep)."""
    sensor = ", occlusion" if task.occlusion else ""
    return f"{task.world}/{task.planner}/{task.range_percent:g} %{sensor}/seed {task.seed}"


def failed_record(task: Task, error: str) -> Record:
    """The record of a task whose part failed (its worker died or it raised)."""
    return {
        **dataclasses.asdict(task),
        "status": "part failed",
        "detail": error,
        "reached": False,
        "travelled": None,
        "ratio_optimum": None,
        "replans": None,
        "retries": 0,
        "first_plan_time": None,
        "replan_times": [],
        "max_turn_deg": None,
        "colliding_steps": 0,
        "trajectory": [],
    }


def run_tasks(
    tasks: Sequence[Task],
    *,
    jobs: int = 0,
    scheduler: str | None = None,
    seed: int = 1,
    progress: bool = True,
) -> list[Record]:
    """Every task's record, in task order: one part per task (:func:`run_task`) on
    :class:`compare.executor.Executor` (``jobs`` workers, or ``scheduler``; ``jobs=0``: in
    this process); ``seed`` is the sweep's (OMPL's seed per part, :func:`part_seed`; the
    planners re-seed every plan from the task's seed anyway). A failed part gives
    :func:`failed_record`."""
    parts = [executor.Part(task_key(t), run_task, (t,)) for t in tasks]
    bar = ProgressBar(len(parts), enabled=progress)

    def done(outcome: executor.Outcome) -> None:
        bar.advance(1, note=outcome.part.key)
        if not outcome.ok:
            bar.message(f"error: part {outcome.part.key}: {outcome.error}")

    with executor.Executor(jobs, scheduler) as ex:
        outcomes = ex.run(parts, seed, on_done=done)
    bar.close()
    return [
        o.value if o.ok else failed_record(tasks[o.index], o.error)
        for o in sorted(outcomes, key=lambda o: o.index)
    ]


def attach_navigator_ratio(records: list[Record]) -> None:
    """Add ``ratio_navigator``: travelled / the ``"optimal"`` navigator's on the same world,
    range and sensor model (None when either did not arrive)."""
    best = {
        (r["world"], r["range_percent"], r["occlusion"]): r["travelled"]
        for r in records
        if r["planner"] == OPTIMAL and r["reached"]
    }
    for r in records:
        ref = best.get((r["world"], r["range_percent"], r["occlusion"]))
        r["ratio_navigator"] = r["travelled"] / ref if ref and r["reached"] else None


# --------------------------------------------------------------------------- summary


def _median(values: Iterable[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return statistics.median(kept) if kept else None


def summarise(records: Sequence[Record], key: Callable[[Record], Any]) -> list[Record]:
    """One row per group (``key``) and planner: medians over worlds and seeds."""
    groups: dict[tuple[Any, str], list[Record]] = defaultdict(list)
    for r in records:
        groups[(key(r), r["planner"])].append(r)
    rows = []
    for (group, planner), rs in groups.items():
        replans = [t for r in rs for t in r["replan_times"]]
        rows.append(
            {
                "group": group,
                "planner": planner,
                "runs": len(rs),
                "reached": sum(r["reached"] for r in rs),
                "ratio_optimum": _median(r["ratio_optimum"] for r in rs),
                "ratio_navigator": _median(r["ratio_navigator"] for r in rs),
                "replans": _median(r["replans"] for r in rs),
                "retries": sum(r.get("retries", 0) for r in rs),
                "first_plan_ms": _ms(_median(r["first_plan_time"] for r in rs)),
                "replan_median_ms": _ms(statistics.median(replans) if replans else None),
                "replan_max_ms": _ms(max(replans) if replans else None),
                "max_turn_deg": _median(r["max_turn_deg"] for r in rs),
                "colliding_steps": sum(r["colliding_steps"] for r in rs),
            }
        )
    return rows


def _ms(seconds: float | None) -> float | None:
    return None if seconds is None else 1000.0 * seconds


def _cell(value: Any, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def table(rows: Sequence[Record], group_label: str) -> str:
    """A markdown table of :func:`summarise` rows."""
    head = (
        f"| {group_label} | planner | reached | travelled / optimum | travelled / optimal nav "
        "| replans | retried calls | first plan ms | replan ms median | replan ms max "
        "| max turn deg | colliding steps |"
    )
    lines = [head, "|" + "---|" * 12]
    for r in sorted(rows, key=lambda r: (str(r["group"]), r["planner"])):
        lines.append(
            f"| {r['group']} | {r['planner']} | {r['reached']}/{r['runs']} "
            f"| {_cell(r['ratio_optimum'], '.4f')} | {_cell(r['ratio_navigator'], '.4f')} "
            f"| {_cell(r['replans'], 'g')} | {r['retries']} | {_cell(r['first_plan_ms'], '.0f')} "
            f"| {_cell(r['replan_median_ms'], '.0f')} | {_cell(r['replan_max_ms'], '.0f')} "
            f"| {_cell(r['max_turn_deg'], '.1f')} | {r['colliding_steps']} |"
        )
    return "\n".join(lines)


def targets(records: Sequence[Record]) -> list[str]:
    """The issue's targets, each with its measured value (IMPSO's lines for whichever of
    ``IMPSO`` and ``IMPSO-cold`` ran; the warm-start timing lines when both did)."""
    lines = []
    reached = sum(r["reached"] for r in records)
    colliding = sum(r["colliding_steps"] for r in records)
    lines.append(f"reached {reached}/{len(records)} (all worlds are solvable); colliding steps "
                 f"{colliding} (target 0)")  # fmt: skip
    planners = sorted({r["planner"] for r in records})
    med = {p: _median(r["ratio_navigator"] for r in records if r["planner"] == p)
           for p in planners}  # fmt: skip
    for impso in ("IMPSO", "IMPSO-cold"):
        if med.get(impso) is None:
            continue
        lines.append(
            f"{impso}: median travelled / optimal navigator {med[impso]:.4f} (target <= 1.03)"
        )
        for other in ("RRTstar", "BITstar"):
            if med.get(other) is not None:
                verdict = "met" if med[impso] <= med[other] else "not met"
                lines.append(f"  vs {other} {med[other]:.4f}: no longer ({verdict})")
    terrain = {
        p: [t for r in records if r["planner"] == p and r["world"] in TERRAINS
            for t in r["replan_times"]]
        for p in ("IMPSO", "IMPSO-cold")
    }  # fmt: skip
    if terrain["IMPSO"] and terrain["IMPSO-cold"]:
        warm = 1000.0 * statistics.median(terrain["IMPSO"])
        cold = 1000.0 * statistics.median(terrain["IMPSO-cold"])
        lines.append(
            f"IMPSO (warm) median replan on the terrains {warm:.0f} ms (target < 50), "
            f"{100.0 * warm / cold:.0f} % of the cold start's {cold:.0f} ms (target < 30 %)"
        )
    checks = {
        p: [c for r in records if r["planner"] == p and r["world"] in TERRAINS
            for c in (r.get("plan_checks") or [])[1:]]
        for p in ("IMPSO", "IMPSO-cold")
    }  # fmt: skip
    if checks["IMPSO"] and checks["IMPSO-cold"]:
        warm_c, cold_c = statistics.median(checks["IMPSO"]), statistics.median(checks["IMPSO-cold"])
        flags = [
            f for r in records if r["planner"] == "IMPSO" for f in (r.get("plan_warm") or [])[1:]
        ]
        lines.append(
            f"IMPSO (warm) median collision checks per replan on the terrains {warm_c:.0f}, "
            f"{100.0 * warm_c / cold_c:.0f} % of the cold start's {cold_c:.0f}; "
            f"{sum(flags)} of its {len(flags)} replans warm-started"
        )
    return lines


# --------------------------------------------------------------------------- figures


def turning_points(trajectory: Any) -> np.ndarray:
    """(T', 2) the trajectory without the vertices where it goes straight on (the steps
    along one plan segment), so that a drawing marks only where the robot turned."""
    xy = np.asarray(trajectory, dtype=np.float64).reshape(-1, 2)
    if xy.shape[0] < 3:
        return xy
    d = np.diff(xy, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = np.einsum("ij,ij->i", d[:-1], d[1:])
    scale = np.hypot(*d[:-1].T) * np.hypot(*d[1:].T)
    turn = (np.abs(cross) > 1e-9 * scale) | (dot < 0.0)
    keep = np.concatenate([[True], turn, [True]])
    return xy[keep]


def write_figures(records: Sequence[Record], out: Path, planners: Sequence[str]) -> list[Path]:
    """Box plots (travelled / optimal navigator by range, replanning times) and the
    trajectories of every planner (seed 0) on each world at the middle range."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from impso_ompl.plotting import plot_world_paths

    out.mkdir(parents=True, exist_ok=True)
    ranges = sorted({r["range_percent"] for r in records})
    written = []
    for name, field, label, log in (
        ("navigate_ratio.png", "ratio_navigator", "travelled / optimal navigator", False),
        ("navigate_replan_ms.png", "replan_times", "replanning time per replan (ms)", True),
    ):
        fig = Figure(figsize=(2.2 + 1.6 * len(ranges) * len(planners) / 3, 3.6))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        data, ticks, pos = [], [], []
        for i, percent in enumerate(ranges):
            for j, planner in enumerate(planners):
                rs = [
                    r for r in records if r["planner"] == planner and r["range_percent"] == percent
                ]
                if field == "replan_times":
                    values = [1000.0 * t for r in rs for t in r[field]]
                else:
                    values = [r[field] for r in rs if r[field] is not None]
                data.append(values or [math.nan])
                pos.append(i * (len(planners) + 1) + j)
                ticks.append(planner)
            middle_x = i * (len(planners) + 1) + (len(planners) - 1) / 2
            ax.text(middle_x, 1.02, f"range {percent:g} %", transform=ax.get_xaxis_transform(),
                    ha="center", fontsize=8)  # fmt: skip
        ax.boxplot(data, positions=pos, widths=0.7)
        ax.set_xticks(pos, ticks, fontsize=7, rotation=45, ha="right")
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        written.append(out / name)
    middle = ranges[len(ranges) // 2]
    planners_seen = [p for p in planners if any(r["planner"] == p for r in records)]
    for world in sorted({r["world"] for r in records}):
        runs = {
            r["planner"]: r
            for r in records
            if r["world"] == world and r["range_percent"] == middle and r["seed"] == 0
        }
        paths = {p: turning_points(runs[p]["trajectory"]) for p in planners_seen if p in runs}
        name = f"navigate_{world.replace(':', '_').replace('/', '_')}.png"
        title = f"{world}: executed trajectories, sensor range {middle:g} % of the map"
        written.append(plot_world_paths(load_task_world(world), paths, out / name, title, dpi=150))
    return written


# --------------------------------------------------------------------------- command line


def _floats(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}"
        ) from None
    if not values or any(not (math.isfinite(v) and v > 0) for v in values):
        raise argparse.ArgumentTypeError(f"expected numbers > 0, got {text!r}")
    return values


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="python -m compare.navigate", description=__doc__.split("\n")[0])
    parser.add_argument(
        "--planners",
        default=",".join(DEFAULT_PLANNERS),
        help="comma-separated planners (default: %(default)s)",
    )
    parser.add_argument(
        "--ranges",
        type=_floats,
        default=DEFAULT_RANGES,
        help="sensor ranges, percent of the map's side (default: 5,10,20)",
    )
    parser.add_argument(
        "--seeds", type=at_least(1), default=10, help="seeds per planner (default 10)"
    )
    parser.add_argument(
        "--time-per-plan",
        type=seconds,
        default=0.5,
        help="seconds per plan, the same for every planner (default 0.5)",
    )
    parser.add_argument("--no-terrains", action="store_true", help="leave the terrains out")
    parser.add_argument(
        "--random-kinds",
        default=",".join(KINDS),
        help="random world kinds, one world each ('' for none)",
    )
    parser.add_argument("--world-seed", type=int, default=0, help="seed of the random worlds")
    parser.add_argument(
        "--maps",
        default=",".join(MAPS),
        help="shipped map worlds (worlds/NAME.toml), comma-separated ('' for none; "
        "default: %(default)s)",
    )
    parser.add_argument("--world", action="append", default=[], help="extra world file")
    parser.add_argument("--occlusion", action="store_true", help="line-of-sight sensor")
    executor.add_arguments(parser)
    parser.add_argument("--out", type=out_dir, default="results/navigate")
    parser.add_argument("--no-plot", action="store_true", help="skip the figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress line")
    parser.add_argument(
        "--from-json",
        type=Path,
        default=None,
        help="summarise and plot the records of an earlier navigate.json",
    )
    return parser  # fmt: skip


def _run(args: argparse.Namespace, planners: list[str]) -> dict[str, Any]:
    """Run the sweep the arguments describe; the navigate.json document."""
    kinds = [k for k in args.random_kinds.split(",") if k]
    worlds = [] if args.no_terrains else list(TERRAINS)
    worlds += [f"random:{kind}:{args.world_seed + i}" for i, kind in enumerate(kinds)]
    worlds += [m for m in args.maps.split(",") if m]
    worlds += list(args.world)
    tasks = make_tasks(
        worlds, planners, args.ranges, args.seeds, args.time_per_plan, args.occlusion
    )
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    records = run_tasks(
        tasks, jobs=args.jobs, scheduler=args.scheduler, progress=not args.no_progress
    )
    wall = time.perf_counter() - t0
    attach_navigator_ratio(records)
    settings = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    settings["where"] = executor.Executor(args.jobs, args.scheduler).where
    settings["planners"] = planners
    return {
        "settings": settings,
        "wall_seconds": wall,
        "load_average": {"before": load_before, "after": os.getloadavg()},
        "records": records,
    }


def report(doc: dict[str, Any]) -> str:
    """The summary text (tables and targets) of a navigate.json document."""
    records, settings = doc["records"], doc["settings"]
    load = doc.get("load_average", {})
    head = (
        f"{len(records)} navigations in {doc['wall_seconds']:.0f} s, "
        f"{settings['time_per_plan']:g} s per plan; load average (1, 5, 15 min) before "
        f"{_loads(load.get('before'))}, after {_loads(load.get('after'))}"
    )
    by_range = summarise(records, key=lambda r: f"{r['range_percent']:g} %")
    by_world = summarise(records, key=lambda r: r["world"])
    return "\n\n".join([
        head,
        "By sensor range (medians over worlds and seeds):\n\n" + table(by_range, "range"),
        "By world (medians over ranges and seeds):\n\n" + table(by_world, "world"),
        "Targets:\n\n" + "\n".join(f"- {line}" for line in targets(records)),
    ])  # fmt: skip


def _loads(values: Sequence[float] | None) -> str:
    return "n/a" if not values else ", ".join(f"{v:.2f}" for v in values)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.from_json is not None:
        doc = json.loads(args.from_json.read_text())
        planners = list(doc["settings"]["planners"])
    else:
        from impso_ompl.navigation import make_replanner

        names = [p.strip() for p in args.planners.split(",") if p.strip()]
        try:
            planners = [make_replanner(p).name for p in names]  # canonical, or a clear error
        except ValueError as exc:
            print(f"compare.navigate: error: --planners: {exc}", file=sys.stderr)
            return 2
        doc = _run(args, planners)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "navigate.json").write_text(json.dumps(doc) + "\n")
    text = report(doc)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "navigate.md").write_text(text + "\n")
    print(text)
    if not args.no_plot:
        for path in write_figures(doc["records"], args.out / "plots", planners):
            print(f"wrote {path}")
    return 0 if all(r["colliding_steps"] == 0 for r in doc["records"]) else 1


if __name__ == "__main__":
    sys.exit(main())
