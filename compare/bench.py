"""Benchmark IMPSO against OMPL's planners with OMPL's own ``ompl.tools.Benchmark``.

One OMPL experiment per world, every planner's exact solution smoothed and measured alike
(:mod:`compare.experiment`), run as parts on Dask (:mod:`compare.sweep`). Written to ``--out``:
``<world>.log`` (OMPL's log; ``.console``: OMPL's messages, if any), ``benchmark.db`` (OMPL's
database, columns in :mod:`compare.benchdb`), ``benchmark.paths.json`` (each planner's best
path), ``plots/`` (:mod:`compare.plot`, unless ``--no-plot``).

Exit status: 0 on success, 1 when a part failed (its runs are recorded as crashed), 2 for bad
arguments (an unknown planner or IMPSO parameter, a bad world file, an ``--out`` that cannot
be written), said in one line on stderr before anything runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compare import executor
from compare.benchdb import read_results
from compare.experiment import BenchSettings
from compare.options import Parser, at_least, out_dir, seconds
from compare.planners import PlannerSpecError, available_planners, parse_planner_list
from compare.study import median
from compare.sweep import DEFAULT_BLOCK, Experiment, run_experiments

#: The default planners (the README command ends well within 2 minutes).
PLANNERS = "IMPSO,PRM,RRT,RRTstar"


def _planner_names() -> str:
    """The planners the help lists; a broken ``$IMPSO_COMPARE_PLANNERS`` is reported by
    ``--planners`` parsing (one line, exit 2), not by building the parser."""
    try:
        return ", ".join(available_planners())
    except PlannerSpecError as exc:
        return f"(unavailable: {exc})"


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m compare.bench``."""
    from impso_ompl.smoothing import METHODS

    parser = Parser(
        prog="python -m compare.bench",
        description="Benchmark IMPSO and OMPL planners on world files with ompl.tools.Benchmark; "
        "writes OMPL logs, an OMPL SQLite database and figures.",
    )
    parser.add_argument("worlds", nargs="*", metavar="WORLD", help="world TOML files")
    parser.add_argument(
        "--planners",
        action="append",
        metavar="LIST",
        help=f"comma-separated planners (default {PLANNERS}); available: "
        f"{_planner_names()}; IMPSO configurations as IMPSO:N=80,vrs=off "
        "(keys of IMPSO.PARAMS, aliases N, K, it); repeatable",
    )
    parser.add_argument(
        "--smoother",
        choices=METHODS,
        default="hypocycloid",
        help="smoother applied to every planner's solution (default %(default)s)",
    )
    parser.add_argument("--runs", type=at_least(1), default=10, help="runs per planner")
    parser.add_argument("--time", type=seconds, default=1.0, metavar="SECONDS", help="per run")
    parser.add_argument("--seed", type=at_least(1), default=1, help="seed of the sweep")
    parser.add_argument(
        "--out",
        type=out_dir,
        default="results",
        metavar="DIR",
        help="output directory (default %(default)s); its benchmark.db is replaced",
    )
    executor.add_arguments(parser)
    block = f"runs per part (default {DEFAULT_BLOCK})"
    parser.add_argument("--block", type=at_least(1), default=DEFAULT_BLOCK, help=block)
    parser.add_argument("--no-plot", action="store_true", help="do not draw the figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return parser


# ---------------------------------------------------------------------------------------------
# Summary.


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
                f"{_cell(median(planner.column('time')), 8, '.3f')} "
                f"{_cell(median(planner.column('raw_length')[ok]), 9, '.5g')} "
                f"{_cell(median(planner.column('smoothed_length')[ok]), 10, '.5g')} "
                f"{_cell(median(planner.column('optimality_gap_percent')[ok]), 7, '.2f')} "
                f"{_cell(median(turn), 8, '.1f')}"
            )
    rows.append(
        "medians over runs (lengths, gap, turn: runs with an exact solution); gap of the smoothed "
        "path to the optimum's lower bound; turn = largest turning angle of the smoothed path"
    )
    return "\n".join(rows)


# ---------------------------------------------------------------------------------------------
# Entry point.


def _experiments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list[Experiment]:
    """The command line's experiments (one per world); bad input exits 2 naming it."""
    from compare.experiment import world_info
    from impso_ompl.optimal import NoPathError
    from impso_ompl.world import WorldError

    if not args.worlds:
        parser.error("give at least one WORLD file")
    try:
        texts = tuple(s.text for s in parse_planner_list(args.planners or [PLANNERS]))
        worlds = [world_info(path) for path in args.worlds]
    except (PlannerSpecError, WorldError, NoPathError) as exc:
        parser.error(str(exc))
    settings = BenchSettings(args.runs, args.time, args.seed, args.smoother)
    names = [info.name for _w, info in worlds]
    for k, name in enumerate(names):
        if name in names[:k]:
            first = args.worlds[names.index(name)]
            parser.error(f"two world files have the name {name!r}: {first} and {args.worlds[k]}")
    return [Experiment(world, info, texts, settings) for world, info in worlds]


def _report(out: Path, db: Path, sweep: Any, plot: bool, where: str, seconds: float) -> None:
    print(summary_table(db))
    print(f"database {db} ({seconds:.1f} s; the parts ran in {where})")
    if plot:
        from compare.plot import plot_database

        figures = plot_database(db, out / "plots")
        print(f"{len(figures)} figures in {out / 'plots'}")
    if sweep.problems:
        print(f"problems during the runs ({len(sweep.problems)}):", file=sys.stderr)
        for text in sweep.problems[:10]:
            print("  " + text, file=sys.stderr)
    if sweep.failures:
        count = len(sweep.failures)
        print(f"FAILED: {count} part(s); their runs are recorded as crashed:", file=sys.stderr)
        for text in sweep.failures:
            print("  " + text, file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    experiments = _experiments(parser, args)
    out: Path = args.out.resolve()
    start = time.monotonic()
    with executor.Executor(args.jobs, args.scheduler) as ex:
        sweep = run_experiments(
            ex, experiments, out, block=args.block, progress=not args.no_progress
        )
    db = sweep.database(out / "benchmark.db")
    _report(out, db, sweep, not args.no_plot, ex.where, time.monotonic() - start)
    return 1 if sweep.failures else 0


if __name__ == "__main__":
    sys.exit(main())
