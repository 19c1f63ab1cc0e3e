"""Figures of a benchmark database: ``python -m compare.plot DB [--out DIR]``.

Reads only the SQLite database (:func:`compare.benchdb.read_results`), its best-path sidecar
and the world files named in the experiments table; OMPL is not needed. For every experiment
(world) it writes, as PNG and PDF:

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
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from numpy.typing import NDArray

from compare.benchdb import ExperimentResults, PlannerResults, read_results, sidecar_path
from compare.options import Parser, at_least, out_dir

FloatArray = NDArray[np.float64]
Runs = Sequence[tuple[FloatArray, FloatArray]]  # per run: (x (T,), best cost (T,))

#: Colours of OMPL's planners and of IMPSO; IMPSO configurations get :data:`_IMPSO_SHADES`.
_FIXED_COLORS = {
    "IMPSO": "#d62728",
    "PRM": "#1f77b4",
    "RRT": "#2ca02c",
    "RRTstar": "#ff7f0e",
    "PRMstar": "#9467bd",
    "RRTConnect": "#8c564b",
    "InformedRRTstar": "#e377c2",
    "BITstar": "#17becf",
    "SORRTstar": "#bcbd22",
    "AORRTC": "#7f7f7f",
}
_IMPSO_SHADES = ("#a50f15", "#fb6a4a", "#67000d", "#f768a1", "#cb181d", "#fcae91")
_OTHER_COLORS = ("#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd")

_FONT = {"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9}
_NO_DATA = {"ha": "center", "va": "center", "rotation": 90, "fontsize": 8, "color": "#666666"}
_DASHED = {"color": "black", "linestyle": "--", "linewidth": 0.9}


def planner_colors(labels: Sequence[str]) -> dict[str, str]:
    """One colour per planner label, stable for a given list of labels."""
    colors: dict[str, str] = {}
    impso = other = 0
    for label in labels:
        if label in colors:
            continue
        if label in _FIXED_COLORS:
            colors[label] = _FIXED_COLORS[label]
        elif label.startswith("IMPSO"):
            colors[label] = _IMPSO_SHADES[impso % len(_IMPSO_SHADES)]
            impso += 1
        else:
            colors[label] = _OTHER_COLORS[other % len(_OTHER_COLORS)]
            other += 1
    return colors


def _figure(width: float, height: float, ncols: int = 1) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]


def _style_labels(ax: Axes, labels: Sequence[str]) -> None:
    long = max((len(t) for t in labels), default=0) > 9 or len(labels) > 6
    ax.set_xticks(range(1, len(labels) + 1))
    ax.set_xticklabels(labels, rotation=30 if long else 0, ha="right" if long else "center")
    ax.grid(axis="y", alpha=0.3)


def _finite(values: FloatArray) -> FloatArray:
    values = np.asarray(values, dtype=np.float64)
    return values[np.isfinite(values)]


def _draw_boxes(
    ax: Axes,
    data: Sequence[FloatArray],
    positions: Sequence[float],
    colors: Sequence[str],
    width: float,
    light: bool = False,
) -> None:
    for values, x, color in zip(data, positions, colors, strict=True):
        finite = _finite(values)
        if finite.size == 0:
            ax.text(x, 0.5, "no data", transform=ax.get_xaxis_transform(), **_NO_DATA)
            continue
        style = {"facecolor": color, "edgecolor": color, "alpha": 0.35 if light else 0.8}
        ax.boxplot(
            [finite],
            positions=[x],
            widths=width,
            patch_artist=True,
            manage_ticks=False,
            boxprops={**style, "hatch": "///"} if light else style,
            flierprops={"marker": ".", "markersize": 4, "markeredgecolor": color},
            medianprops={"color": "black", "linewidth": 1.2},
        )


def boxes_figure(
    labels: Sequence[str],
    panels: Sequence[tuple[Sequence[Sequence[FloatArray]], str]],
    colors: Mapping[str, str],
    title: str,
    *,
    reference: tuple[float, str] | None = None,
) -> Figure:
    """One panel per ``(series, y label)``: a box per planner, or two per planner when
    ``series`` holds two lists (hatched: the first, raw; solid: the second, smoothed).

    Args:
        labels: planner labels (P,); ``series``: one or two lists of P arrays (NaN ignored).
        colors: label -> colour.
        title: figure title.
        reference: optional (y value, legend text) dashed line on every panel.

    Single boxes get a log axis when their positive values span more than 30x.
    """
    n, paired = len(labels), len(panels[0][0]) == 2
    width = max(4.5, 1.2 + 1.1 * n) if paired else max(4.0, 1.0 + 0.9 * n)
    fig, axes = _figure(width * len(panels), 3.6 if paired else 3.4, ncols=len(panels))
    x = np.arange(1, n + 1, dtype=np.float64)
    cols = [colors[t] for t in labels]
    for ax, (series, ylabel) in zip(axes, panels, strict=True):
        handles: list[Any] = []
        if paired:
            _draw_boxes(ax, series[0], x - 0.2, cols, 0.36, light=True)
            _draw_boxes(ax, series[1], x + 0.2, cols, 0.36)
            handles += [
                Patch(facecolor="#999999", alpha=0.35, hatch="///", label="raw"),
                Patch(facecolor="#999999", alpha=0.8, label="smoothed"),
            ]
        else:
            _draw_boxes(ax, series[0], x, cols, 0.6)
            values = np.concatenate([_finite(d) for d in series[0]]) if n else np.zeros(0)
            positive = values[values > 0]
            if positive.size and positive.max() / positive.min() > 30.0:
                ax.set_yscale("log")
        if reference is not None and math.isfinite(reference[0]):
            handles.append(ax.axhline(reference[0], label=reference[1], **_DASHED))
        if handles:
            ax.legend(handles=handles, loc="best", frameon=False)
        _style_labels(ax, labels)
        ax.set_xlim(0.4, n + 0.6)
        ax.set_ylabel(ylabel)
    fig.suptitle(title)
    return fig


def success_figure(
    labels: Sequence[str],
    solved: Sequence[int],
    runs: Sequence[int],
    colors: Mapping[str, str],
    title: str,
) -> Figure:
    """Bars of the fraction of runs with an exact solution (%), annotated ``solved/runs``."""
    fig, (ax,) = _figure(max(4.0, 1.0 + 0.9 * len(labels)), 3.2)
    rate = [100.0 * s / r if r else 0.0 for s, r in zip(solved, runs, strict=True)]
    x = np.arange(1, len(labels) + 1)
    ax.bar(x, rate, width=0.6, color=[colors[t] for t in labels], alpha=0.85)
    for xi, r, s, n in zip(x, rate, solved, runs, strict=True):
        ax.text(xi, r + 2.0, f"{s}/{n}", ha="center", va="bottom", fontsize=8)
    ax.set_ylim(0, 112)
    _style_labels(ax, labels)
    ax.set_ylabel("runs with an exact solution (%)")
    ax.set_title(title)
    return fig


def _quantiles(matrix: FloatArray) -> FloatArray:
    """(3, T) 25/50/75 % quantiles over the rows of (R, T); NaN counts as +inf (not solved)."""
    filled = np.where(np.isnan(matrix), np.inf, matrix)
    q = np.quantile(filled, [0.25, 0.5, 0.75], axis=0, method="inverted_cdf")
    return np.where(np.isfinite(q), q, np.nan)


def step_matrix(series: Runs, grid: FloatArray) -> FloatArray:
    """(R, G) value of each run's step function (x (T,), y (T,)) at ``grid`` (G,).

    The value at g is y at the last x <= g (NaN before the first sample); after the run's last
    sample the last value holds (a run that stopped keeps its final best cost).
    """
    out = np.full((len(series), grid.size), np.nan)
    for r, (x, y) in enumerate(series):
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
        k = np.searchsorted(x, grid, side="right") - 1
        valid = k >= 0
        out[r, valid] = y[k[valid]]
    return out


def convergence_figure(
    by_iteration: Mapping[str, Runs],
    by_time: Mapping[str, Runs],
    colors: Mapping[str, str],
    title: str,
    *,
    optimum: float = math.nan,
    finals: Mapping[str, tuple[float, float, float]] | None = None,
) -> Figure:
    """Best cost vs iteration (left) and vs time (right): median line, interquartile band.

    Each curve ends where the planner's longest run ends (a run that stopped earlier keeps its
    last value).

    Args:
        by_iteration: label -> runs of (iterations (T,), best cost (T,)); NaN = infeasible.
        by_time: label -> runs of (time (T,) s, best cost (T,)).
        colors: label -> colour.
        title: figure title.
        optimum: lower bound of the optimum (dashed line), world units.
        finals: label -> (iterations, time s, length m) medians of the solutions the planner
            reported, drawn as a diamond on both panels (IMPSO reports its swarm's best after
            a final refinement, which the per-iteration history does not include).
    """
    fig, axes = _figure(10.0, 3.8, ncols=2)
    panels = ((0, axes[0], by_iteration, "iteration"), (1, axes[1], by_time, "time (s)"))
    for k, ax, data, xlabel in panels:
        for label, runs in data.items():
            tops = [float(np.nanmax(x)) for x, _y in runs if x.size]
            if not tops:
                continue
            top = max(tops)
            grid = np.arange(0.0, top + 1.0) if k == 0 else np.linspace(0.0, top, 400)
            q = _quantiles(step_matrix(runs, grid))
            color = colors[label]
            ax.plot(grid, q[1], color=color, linewidth=1.6, label=f"{label} (n={len(runs)})")
            ax.fill_between(grid, q[0], q[2], color=color, alpha=0.2, linewidth=0)
        for label, final in (finals or {}).items():
            if all(math.isfinite(v) for v in final):
                ax.plot(
                    [final[k]], [final[2]], marker="D", ms=6, color=colors[label], ls="none",
                    markeredgecolor="black", label=f"{label}: reported solution (median)",
                )  # fmt: skip
        if math.isfinite(optimum):
            ax.axhline(optimum, label="optimum (lower bound)", **_DASHED)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("best path length (m)")
        ax.grid(alpha=0.3)
        if ax.has_data():
            ax.legend(loc="best", frameon=False)
        else:
            ax.text(0.5, 0.5, "no progress data", transform=ax.transAxes, ha="center")
    axes[0].set_title("IMPSO: best cost per iteration")
    axes[1].set_title("best cost over time")
    fig.suptitle(title)
    return fig


def paths_figure(
    world: Any,
    paths: Mapping[str, tuple[FloatArray, FloatArray]],
    colors: Mapping[str, str],
    title: str,
) -> Figure:
    """The world with each planner's best smoothed path (solid) and its raw solution (faint).

    Args:
        world: an :class:`impso_ompl.world.World`.
        paths: label -> (raw (L, 2), smoothed (L', 2)).
        colors: label -> colour.
        title: axes title.
    """
    from impso_ompl.plotting import draw_world

    xmin, ymin, xmax, ymax = (float(v) for v in world.bounds)
    aspect = float(np.clip((ymax - ymin) / (xmax - xmin), 0.3, 3.0))
    fig, (ax,) = _figure(7.0, 5.6 * aspect)
    draw_world(ax, world)
    for label, (raw, smoothed) in paths.items():
        color = colors[label]
        # IMPSO's paths on top: shortest paths of different planners often coincide
        top = 2 if label.startswith("IMPSO") else 0
        ax.plot(raw[:, 0], raw[:, 1], color=color, linewidth=0.8, alpha=0.35, zorder=4 + top)
        ax.plot(
            smoothed[:, 0], smoothed[:, 1], color=color, linewidth=1.6, zorder=5 + top, label=label
        )
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    ax.set_title(title)
    return fig


# ---------------------------------------------------------------------------------------------
# The database's figures.

#: What a figure function of one experiment returns: the figure, or why it cannot be drawn.
Drawn = Figure | str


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
        with matplotlib.rc_context(_FONT):  # text takes the sizes when it is created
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
