"""Figures of a benchmark database: ``python -m compare.plot DB [--out DIR]``.

Reads only the SQLite database (:func:`compare.benchdb.read_results`), its best-path sidecar
and the world files named in the experiments table; OMPL is not needed. For every experiment
(world) it writes, as PNG and PDF (drawn by :mod:`impso_ompl.plotting`):

* ``<world>_time`` -- boxplots of planning time per planner (s);
* ``<world>_length`` -- boxplots of path length, raw solution beside smoothed path (m), with
  the exact optimum's lower bound;
* ``<world>_gap`` -- boxplots of the optimality gap of the smoothed path (%);
* ``<world>_turning`` -- boxplots of the turning-angle sum and maximum, raw beside smoothed
  (degrees);
* ``<world>_success`` -- bar chart of the fraction of runs with an exact solution;
* ``<world>_convergence`` -- best cost against iteration (IMPSO) and against time (IMPSO and
  every planner that reports ``best cost`` progress, such as RRTstar): median over runs with
  the interquartile band; a run without a feasible solution yet counts as infinitely bad, so
  the median exists once half of the runs have one;
* ``<world>_paths`` -- each planner's best smoothed path (its raw solution faint) on the world.

Boxplots and medians use the runs with an exact solution. Each planner keeps one colour in
every figure. A figure that cannot be drawn (no sidecar, world file not found, a plain OMPL
database without the benchmark's columns, no progress data) is named in a warning on stderr,
with the reason; the others are still written.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import NDArray

from compare.benchdb import ExperimentResults, PlannerResults, read_results, sidecar_path
from compare.options import Parser, at_least, out_dir
from impso_ompl.plotting import (
    Runs,
    benchmark_style,
    boxes_figure,
    convergence_figure,
    paths_figure,
    planner_colors,
    success_figure,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FloatArray = NDArray[np.float64]

#: What a figure function of one experiment returns: the figure, or why it cannot be drawn.
Drawn = Union["Figure", str]


def _progress_runs(planner: PlannerResults, x_column: str) -> list[tuple[FloatArray, FloatArray]]:
    runs = []
    for series in planner.progress:
        if x_column not in series or "best_cost" not in series:
            continue
        x, cost = series[x_column], series["best_cost"].copy()
        if "best_violation" in series:
            cost[series["best_violation"] > 0.0] = np.nan  # infeasible: not a solution yet
        keep = np.isfinite(x)
        runs.append((x[keep], cost[keep]))
    return runs


def _final_point(planner: PlannerResults, runs: Runs) -> tuple[float, float, float]:
    """Medians of (last iteration, planning time, raw length) over the solved runs."""
    ok = planner.success
    if not ok.any():
        return (math.nan, math.nan, math.nan)
    last = np.array([float(np.nanmax(x)) if x.size else np.nan for x, _y in runs])
    return (
        float(np.nanmedian(last)) if np.isfinite(last).any() else math.nan,
        float(np.median(planner.column("time")[ok])),
        float(np.median(planner.column("raw_length")[ok])),
    )


def _smoothing_figures(
    exp: ExperimentResults, colors: Mapping[str, str], title: Any
) -> dict[str, Drawn]:
    """Length, gap and turning-angle figures (databases with the benchmark's columns)."""
    if not any("smoothed_length" in p.runs for p in exp.planners):
        why = "no smoothed-path columns (not a compare.bench database)"
        return dict.fromkeys(("length", "gap", "turning"), why)
    smoother = exp.parameters.get("smoother") or "smoother"

    def exact(column: str, scale: float = 1.0) -> list[FloatArray]:
        return [scale * p.column(column)[p.success] for p in exp.planners]

    labels, deg = [p.label for p in exp.planners], 180.0 / math.pi
    turning = [
        ((exact(f"raw_turning_angle_{k}", deg), exact(f"turning_angle_{k}", deg)), f"{what} (deg)")
        for k, what in (("sum", "sum of turning angles"), ("max", "largest turning angle"))
    ]
    return {
        "length": boxes_figure(
            labels,
            [((exact("raw_length"), exact("smoothed_length")), "path length (m)")],
            colors,
            title(f"path length, raw and after {smoother}"),
            reference=(exp.optimal_lower, "optimum (lower bound)"),
        ),
        "gap": boxes_figure(
            labels,
            [((exact("optimality_gap_percent"),), "optimality gap (%)")],
            colors,
            title(f"gap of the {smoother} path to the optimum"),
        ),
        "turning": boxes_figure(
            labels, turning, colors, title(f"turning angles, raw and after {smoother}")
        ),
    }


def _convergence(exp: ExperimentResults, colors: Mapping[str, str], title: Any) -> Drawn:
    """The convergence figure, if any planner reported progress."""
    by_iteration = {
        p.label: r
        for p in exp.planners
        if p.label.startswith("IMPSO") and (r := _progress_runs(p, "iterations"))
    }
    by_time = {p.label: r for p in exp.planners if (r := _progress_runs(p, "time"))}
    if not (by_iteration or by_time):
        return "no planner reported best-cost progress"
    finals = {
        label: _final_point(p, by_iteration[label])
        for p in exp.planners
        if (label := p.label) in by_iteration
    }
    return convergence_figure(
        by_iteration,
        by_time,
        colors,
        title("convergence"),
        optimum=exp.optimal_lower,
        finals=finals,
    )


def _paths(exp: ExperimentResults, db: Path, colors: Mapping[str, str]) -> Drawn:
    """The best paths on the world, or why they cannot be drawn."""
    from impso_ompl.world import WorldError, load_world

    sidecar = sidecar_path(db)
    if not sidecar.is_file():
        return f"its best paths are in {sidecar.name} beside the database, which is missing"
    best = {p.label: (p.best["raw"], p.best["smoothed"]) for p in exp.planners if p.best}
    if not best:
        return f"{sidecar.name} has no best path for it (no collision-free exact solution)"
    file = exp.parameters.get("world_file")
    if not file:
        return "the database names no world file"
    found = [c for c in (Path(file), db.parent / Path(file).name) if c.is_file()]
    if not found:
        return f"world file {file} not found (nor beside the database)"
    try:
        world = load_world(found[0])
    except WorldError as exc:
        return str(exc)
    smoother = exp.parameters.get("smoother") or "smoother"
    text = f"{exp.name}: best {smoother} path of each planner (raw faint)"
    return paths_figure(world, best, colors, text)


def _experiment_figures(
    exp: ExperimentResults, db: Path, colors: Mapping[str, str]
) -> dict[str, Drawn]:
    """Every figure of one experiment by kind: the figure, or why it was not drawn."""
    labels = [p.label for p in exp.planners]
    runs = int(max((p.run_count for p in exp.planners), default=0))
    limit = float(exp.parameters.get("timelimit") or math.nan)
    sub = f"{runs} runs per planner, {limit:g} s per run"

    def title(what: str) -> str:
        return f"{exp.name}: {what}\n{sub}"

    times = [p.column("time") for p in exp.planners]
    solved = [int(p.success.sum()) for p in exp.planners]
    counts = [p.run_count for p in exp.planners]
    return {
        "time": boxes_figure(
            labels,
            [((times,), "planning time (s)")],
            colors,
            title("planning time"),
            reference=(limit, "time limit"),
        ),
        "success": success_figure(labels, solved, counts, colors, title("success rate")),
        **_smoothing_figures(exp, colors, title),
        "convergence": _convergence(exp, colors, title),
        "paths": _paths(exp, db, colors),
    }


def plot_database(
    db: str | Path,
    out_dir: str | Path | None = None,
    *,
    formats: Sequence[str] = ("png", "pdf"),
    dpi: int = 150,
) -> list[Path]:
    """Write every figure of :mod:`compare.plot` for the database ``db``; return the files.

    Args:
        db: an OMPL benchmark database (with the benchmark's extra columns for the length,
            gap and turning figures; plain OMPL databases give the time and success ones).
        out_dir: directory of the figures (default: ``plots`` beside ``db``).
        formats: file formats (matplotlib names).
        dpi: raster resolution.

    Figures that cannot be drawn are named on stderr, one line per reason.
    """
    db = Path(db)
    experiments = read_results(db)
    out = Path(out_dir) if out_dir is not None else db.parent / "plots"
    out.mkdir(parents=True, exist_ok=True)
    colors = planner_colors([p.label for exp in experiments for p in exp.planners])
    written: list[Path] = []
    skipped: dict[str, list[str]] = {}
    for exp in experiments:
        stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in exp.name)
        with benchmark_style():
            figures = _experiment_figures(exp, db, colors)
        for kind, fig in figures.items():
            if isinstance(fig, str):
                skipped.setdefault(fig, []).append(f"{stem}_{kind}")
                continue
            # the paths' legend is outside an equal-aspect axes: crop to what is drawn
            box = "tight" if kind == "paths" else None
            for fmt in formats:
                written.append(out / f"{stem}_{kind}.{fmt}")
                fig.savefig(written[-1], format=fmt, dpi=dpi, bbox_inches=box)
    for why, names in skipped.items():
        print(f"warning: not drawn: {', '.join(names)}: {why}", file=sys.stderr)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    parser = Parser(
        prog="python -m compare.plot",
        description="Figures (PNG and PDF) of an OMPL benchmark database written by "
        "compare.bench; needs only the database, its .paths.json sidecar and the world files.",
    )
    parser.add_argument("db", type=Path, help="benchmark database (.db)")
    parser.add_argument("--out", type=out_dir, help="output directory (default: plots/ beside DB)")
    parser.add_argument("--dpi", type=at_least(1), default=150, help="PNG resolution (default 150)")
    parser.add_argument("--formats", default="png,pdf", help="comma-separated (default png,pdf)")
    args = parser.parse_args(argv)
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    try:
        out = args.out or out_dir(str(args.db.parent / "plots"))
    except argparse.ArgumentTypeError as exc:
        parser.error(f"the default --out (plots/ beside DB): {exc}")
    try:
        written = plot_database(args.db, out, formats=formats, dpi=args.dpi)
    except (FileNotFoundError, ValueError) as exc:
        parser.error(str(exc))
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
