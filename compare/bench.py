"""Benchmark IMPSO against OMPL's planners with OMPL's own ``ompl.tools.Benchmark``.

    python -m compare.bench worlds/terrain1.toml --planners IMPSO,PRM,RRT,RRTstar \\
        --smoother hypocycloid --runs 10 --time 1 --seed 1 --out results --jobs 1

One OMPL experiment per world; every planner's exact solution goes through the same smoother
and is measured the same way (:mod:`compare.experiment`). Written to ``--out``:

* ``<world>.log`` -- OMPL's benchmark log, one per world (``saveResultsToFile``), and
  ``<world>.console`` with OMPL's messages during the runs, if there were any;
* ``benchmark.db`` -- OMPL's SQLite database of all logs (``ompl.tools.readBenchmarkLog``),
  readable by Planner Arena and ``ompl_benchmark_statistics``; extra run, progress and
  experiment columns are listed in :mod:`compare.benchdb`;
* ``benchmark.paths.json`` -- the best path of each planner on each world;
* ``plots/`` -- :mod:`compare.plot`'s figures, PNG and PDF (unless ``--no-plot``);
* ``parts/`` -- with ``--jobs`` >= 1, each part's own log (and stderr when it failed).

``--jobs J`` (J >= 1, default 1) runs each world x planner part in its own process
(``python -m compare.parts FILE``), J at a time, and merges the parts' logs per world: a
part that crashes, even with a segfault, loses only its own runs and is reported on stderr and
in the summary. ``--jobs 0`` runs everything in this process (one benchmark per world with all
planners; no crash isolation). With the same ``--seed``, isolated parts give each planner the
same random streams whatever J and whatever other planners are in the sweep; the in-process
mode repeats itself. Planners whose result depends on how far they get within the time limit
(PRM, RRTstar, an IMPSO cut by the limit) still vary with the machine's speed and load.

Exit status: 0 on success, 1 when a part or world failed (the database holds the rest), 2 for
bad arguments (an unknown planner or IMPSO parameter, a bad world file).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compare.benchdb import (
    build_database,
    merge_logs,
    read_results,
    write_sidecar,
)
from compare.experiment import SMOOTHERS, BenchSettings, WorldInfo
from compare.parts import Part, describe_exit, error_excerpt, run_processes
from compare.planners import PlannerSpec, PlannerSpecError, available_planners, parse_planner_list
from compare.progress import ProgressBar

__all__ = ["DEFAULTS", "build_parser", "main", "summary_table"]

#: Defaults of the command line (chosen so that the README command ends within 2 minutes).
DEFAULTS: dict[str, Any] = {
    "planners": "IMPSO,PRM,RRT,RRTstar",
    "smoother": "hypocycloid",
    "runs": 10,
    "time": 1.0,
    "seed": 1,
    "out": "results",
    "jobs": 1,
}

DB_NAME = "benchmark.db"


def _file_safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=+-]+", "_", text).strip("_") or "x"


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m compare.bench``."""
    parser = argparse.ArgumentParser(
        prog="python -m compare.bench",
        description="Benchmark IMPSO and OMPL planners on world files with ompl.tools.Benchmark; "
        "writes OMPL logs, an OMPL SQLite database and figures.",
    )
    parser.add_argument("worlds", nargs="*", metavar="WORLD", help="world TOML files")
    parser.add_argument(
        "--planners",
        action="append",
        metavar="LIST",
        help=f"comma-separated planners (default {DEFAULTS['planners']}); available: "
        f"{', '.join(available_planners())}; IMPSO configurations as IMPSO:N=80,vrs=off "
        "(keys of IMPSO.PARAMS, aliases N, K, it); repeatable",
    )
    parser.add_argument(
        "--smoother",
        choices=SMOOTHERS,
        default=DEFAULTS["smoother"],
        help="smoother applied to every planner's solution (default %(default)s)",
    )
    parser.add_argument(
        "--runs", type=int, default=DEFAULTS["runs"], help="runs per planner (default %(default)s)"
    )
    parser.add_argument(
        "--time",
        type=float,
        default=DEFAULTS["time"],
        metavar="SECONDS",
        help="time limit per run (default %(default)s)",
    )
    parser.add_argument(
        "--seed", type=int, default=DEFAULTS["seed"], help="seed of the sweep (default %(default)s)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(DEFAULTS["out"]),
        metavar="DIR",
        help="output directory (default %(default)s); its benchmark.db is replaced",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=DEFAULTS["jobs"],
        metavar="J",
        help="worker processes, one world x planner part each (default %(default)s); "
        "0 = run in this process without crash isolation",
    )
    parser.add_argument("--no-plot", action="store_true", help="do not draw the figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return parser


# ---------------------------------------------------------------------------------------------
# The sweep.


@dataclasses.dataclass
class _Sweep:
    """What the sweep produced: per world the logs (in planner order) and the best paths."""

    logs: dict[str, list[Path]] = dataclasses.field(default_factory=dict)
    best: dict[str, dict[str, dict[str, Any]]] = dataclasses.field(default_factory=dict)
    failures: list[str] = dataclasses.field(default_factory=list)
    problems: list[str] = dataclasses.field(default_factory=list)


def _in_process(
    worlds: Sequence[tuple[Any, WorldInfo]],
    specs: Sequence[PlannerSpec],
    settings: BenchSettings,
    out: Path,
    bar: ProgressBar,
) -> _Sweep:
    from compare.experiment import run_world

    sweep = _Sweep()
    for world, info in worlds:
        log = out / f"{_file_safe(info.name)}.log"
        try:
            outcome = run_world(
                world,
                info,
                specs,
                settings,
                log,
                console_path=log.with_suffix(".console"),
                on_run=lambda name, run, _w=info.name: bar.advance(note=f"{_w} {name}"),
                on_message=bar.message,
            )
        except Exception as exc:
            text = f"world {info.name}: benchmark failed: {type(exc).__name__}: {exc}"
            bar.message("error: " + text)
            sweep.failures.append(text)
            continue
        sweep.logs[info.name] = [log]
        sweep.best[info.name] = outcome.best
        sweep.problems.extend(outcome.problems)
    return sweep


def _isolated(
    worlds: Sequence[tuple[Any, WorldInfo]],
    specs: Sequence[PlannerSpec],
    settings: BenchSettings,
    out: Path,
    jobs: int,
    bar: ProgressBar,
) -> _Sweep:
    parts_dir = out / "parts"
    parts_dir.mkdir(parents=True, exist_ok=True)
    tasks: list[tuple[str, Part, Path]] = []
    for w, (_world, info) in enumerate(worlds):
        for p, spec in enumerate(specs):
            stem = parts_dir / f"{w:02d}_{_file_safe(info.name)}__{p:02d}_{_file_safe(spec.text)}"
            part = Part(
                world=info,
                planners=(spec.text,),
                settings=settings,
                log=str(stem.with_suffix(".log")),
                outcome=str(stem.with_suffix(".json")),
            )
            for suffix in (".log", ".json", ".err", ".console"):
                stem.with_suffix(suffix).unlink(missing_ok=True)
            stem.with_suffix(".part").write_text(part.to_json(), encoding="utf-8")
            tasks.append((f"{info.name} x {spec.text}", part, stem))

    finished: set[int] = set()
    sweep = _Sweep()

    def on_line(k: int, line: str) -> None:
        label = tasks[k][0]
        if line.startswith("@run "):
            bar.advance(note=label)
        elif line.startswith("@msg "):
            bar.message(line[5:])
        elif line:
            bar.message(f"[{label}] {line}")

    def on_exit(k: int, code: int) -> None:
        label, part, stem = tasks[k]
        if code == 0 and Path(part.log).is_file() and Path(part.outcome).is_file():
            finished.add(k)
            return
        error_file = stem.with_suffix(".err")
        text = (
            f"part {label} failed ({describe_exit(code)}); its runs are missing "
            f"(stderr: {error_file})"
        )
        tail = error_excerpt(error_file)
        bar.message("error: " + text + (f"; excerpt:\n{tail}" if tail else ""))
        sweep.failures.append(text)

    run_processes([stem.with_suffix(".part") for _l, _p, stem in tasks], jobs, on_line, on_exit)

    for k, (_label, part, stem) in enumerate(tasks):
        if k not in finished:
            continue
        doc = json.loads(Path(part.outcome).read_text(encoding="utf-8"))
        sweep.logs.setdefault(part.world.name, []).append(Path(part.log))
        sweep.best.setdefault(part.world.name, {}).update(doc["best"])
        sweep.problems.extend(doc["problems"])
        error_file = stem.with_suffix(".err")
        if error_file.stat().st_size == 0:
            error_file.unlink()
        for suffix in (".part", ".json"):
            stem.with_suffix(suffix).unlink(missing_ok=True)
    merged: dict[str, list[Path]] = {}
    for _world, info in worlds:
        logs = sweep.logs.get(info.name)
        if logs:
            target = out / f"{_file_safe(info.name)}.log"
            target.parent.mkdir(parents=True, exist_ok=True)
            merged[info.name] = [merge_logs(logs, target)]
    sweep.logs = merged
    return sweep


# ---------------------------------------------------------------------------------------------
# Summary.


def _median(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else float("nan")


def _cell(value: float, width: int, fmt: str) -> str:
    return f"{value:{width}{fmt}}" if np.isfinite(value) else f"{'-':>{width}}"


def summary_table(db: str | Path) -> str:
    """Per world and planner: success, median time, raw and smoothed length, gap, max turn."""
    rows = []
    for exp in read_results(db):
        rows.append(f"{exp.name}  (optimum {exp.optimal_lower:.6g} .. {exp.optimal_upper:.6g})")
        rows.append(
            f"  {'planner':<28} {'success':>8} {'time s':>8} {'raw len':>9} "
            f"{'smooth len':>10} {'gap %':>7} {'turn deg':>8}"
        )
        for planner in exp.planners:
            ok = planner.success
            turn = np.degrees(planner.column("turning_angle_max")[ok])
            rows.append(
                f"  {planner.label:<28} {f'{int(ok.sum())}/{planner.run_count}':>8} "
                f"{_cell(_median(planner.column('time')), 8, '.3f')} "
                f"{_cell(_median(planner.column('raw_length')[ok]), 9, '.5g')} "
                f"{_cell(_median(planner.column('smoothed_length')[ok]), 10, '.5g')} "
                f"{_cell(_median(planner.column('optimality_gap_percent')[ok]), 7, '.2f')} "
                f"{_cell(_median(turn), 8, '.1f')}"
            )
    rows.append(
        "medians over runs (lengths, gap, turn: runs with an exact solution); gap of the smoothed "
        "path to the optimum's lower bound; turn = largest turning angle of the smoothed path"
    )
    return "\n".join(rows)


# ---------------------------------------------------------------------------------------------
# Entry point.


def _settings_or_error(parser: argparse.ArgumentParser, args: argparse.Namespace) -> BenchSettings:
    try:
        return BenchSettings(
            runs=args.runs, time_limit=args.time, seed=args.seed, smoother=args.smoother
        )
    except ValueError as exc:
        text = str(exc)
        for field, option in (
            ("time_limit:", "--time:"),
            ("runs:", "--runs:"),
            ("seed:", "--seed:"),
        ):
            text = text.replace(field, option, 1) if text.startswith(field) else text
        parser.error(text)
        raise  # not reached


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.worlds:
        parser.error("give at least one WORLD file")
    if args.jobs < 0:
        parser.error(f"--jobs: must be >= 0, got {args.jobs}")
    settings = _settings_or_error(parser, args)
    if args.jobs == 0:
        from ompl import util as ou

        ou.RNG.setSeed(settings.seed)  # before anything creates an OMPL RNG
        ou.setLogLevel(ou.LOG_WARN)
    try:
        specs = parse_planner_list(args.planners or [DEFAULTS["planners"]])
    except PlannerSpecError as exc:
        parser.error(str(exc))

    from compare.experiment import world_info
    from impso_ompl.optimal import NoPathError
    from impso_ompl.world import WorldError

    worlds = []
    for path in args.worlds:
        try:
            worlds.append(world_info(path))
        except (WorldError, NoPathError) as exc:
            parser.error(str(exc))
    names = [info.name for _w, info in worlds]
    for k, name in enumerate(names):
        if name in names[:k]:
            parser.error(
                f"two world files have the name {name!r}: {args.worlds[names.index(name)]} "
                f"and {args.worlds[k]}"
            )

    out: Path = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    total = len(worlds) * len(specs) * settings.runs
    bar = ProgressBar(total, enabled=not args.no_progress)
    start = time.monotonic()
    if args.jobs == 0:
        sweep = _in_process(worlds, specs, settings, out, bar)
    else:
        sweep = _isolated(worlds, specs, settings, out, args.jobs, bar)
    bar.close()

    logs = [log for _w, info in worlds for log in sweep.logs.get(info.name, [])]
    if not logs:
        print("error: no part of the benchmark produced results", file=sys.stderr)
        return 1
    db = build_database(out / DB_NAME, logs)
    write_sidecar(db, sweep.best)
    print(summary_table(db))
    print(f"database {db} ({time.monotonic() - start:.1f} s)")
    if not args.no_plot:
        from compare.plot import plot_database

        figures = plot_database(db, out / "plots")
        print(f"{len(figures)} figures in {out / 'plots'}")
    if sweep.problems:
        print(f"problems during the runs ({len(sweep.problems)}):", file=sys.stderr)
        for text in sweep.problems[:10]:
            print("  " + text, file=sys.stderr)
    if sweep.failures:
        print(
            f"FAILED: {len(sweep.failures)} part(s); the database lacks their runs:",
            file=sys.stderr,
        )
        for text in sweep.failures:
            print("  " + text, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
