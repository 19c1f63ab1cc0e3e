"""Shared pieces of the experiment reports: per-run arrays from a database, markdown, CSV.

* :func:`planner_runs`, :func:`read_groups` -- per-run (R,) arrays of :data:`RUN_FIELDS` read
  from an OMPL benchmark database (:mod:`compare.benchdb`);
* :func:`csv_rows`, :func:`write_runs_csv` -- the same runs as one CSV row each;
* :func:`markdown_table`, :func:`fmt`, :func:`iqr_cell`, :func:`success_cell`, :func:`mean`,
  :func:`sd`, :func:`median` -- table cells (:data:`DASH` for a missing value);
* :func:`machine_line`, :func:`load_average`, :func:`param_text`, :func:`impso_defaults_text`
  -- what a report says about where and with what it ran.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import platform
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from compare.benchdb import PlannerResults, read_results

FloatArray = NDArray[np.float64]

DASH = "—"

#: Per-run arrays of :func:`planner_runs` (lengths, gaps and turns NaN for failed runs).
RUN_FIELDS: tuple[str, ...] = (
    "solved",
    "time",
    "raw_length",
    "smoothed_length",
    "raw_gap_percent",
    "gap_percent",
    "raw_turning_angle_sum",
    "turning_angle_sum",
    "raw_turning_angle_max",
    "turning_angle_max",
    "convergence_iteration",
    "smoothed_collision_free",
    "smoothing_time",
    "planner_seed",
)
_EVERY_RUN = ("time", "convergence_iteration", "planner_seed")  # kept for failed runs too


def planner_runs(planner: PlannerResults, optimum_lower: float) -> dict[str, FloatArray]:
    """Per-run (R,) float64 arrays of :data:`RUN_FIELDS` for one planner of a database.

    ``solved`` is 1.0 for an exact solution; lengths (world units), gaps (percent, against
    ``optimum_lower``), turning angles (radians) and the collision check are NaN for other
    runs; ``convergence_iteration`` and ``planner_seed`` are NaN for OMPL's planners.
    """
    ok = planner.success
    out: dict[str, FloatArray] = {"solved": ok.astype(np.float64)}
    for name in RUN_FIELDS[1:]:
        values = planner.column(name).astype(np.float64)
        out[name] = values if name in _EVERY_RUN else np.where(ok, values, np.nan)
    for gap, length in (("raw_gap_percent", "raw_length"), ("gap_percent", "smoothed_length")):
        out[gap] = 100.0 * (out[length] - optimum_lower) / optimum_lower
    return out


def read_groups(db: Path) -> dict[str, dict[str, dict[str, FloatArray]]]:
    """``experiment -> planner database name -> planner_runs`` of a database (gaps against
    each experiment's optimum, as recorded in the database)."""
    return {
        exp.name: {p.name: planner_runs(p, exp.optimal_lower) for p in exp.planners}
        for exp in read_results(db)
    }


def csv_rows(
    data: Mapping[str, Mapping[str, Mapping[str, FloatArray]]],
    extra: Mapping[str, Mapping[str, Any]],
) -> list[dict[str, Any]]:
    """One dict per run: experiment, ``extra[experiment]``, planner, run index, the fields."""
    rows = []
    for exp, planners in data.items():
        for planner, runs in planners.items():
            for i in range(runs["solved"].size):
                row: dict[str, Any] = {"experiment": exp, **extra.get(exp, {}), "planner": planner}
                row["run"] = i
                for name in RUN_FIELDS:
                    value = float(runs[name][i])
                    row[name] = int(value) if value.is_integer() else value
                rows.append(row)
    return rows


def write_runs_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write per-run rows (dicts with the same keys) as CSV; NaN becomes an empty cell."""
    with path.open("w", newline="", encoding="utf-8") as handle:
        if rows:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            for row in rows:
                writer.writerow(
                    {k: "" if isinstance(v, float) and math.isnan(v) else v for k, v in row.items()}
                )
    return path


# ---------------------------------------------------------------------------------------------
# Cells.


def _finite(values: FloatArray) -> FloatArray:
    return values[np.isfinite(values)]


def mean(values: FloatArray) -> float:
    """Mean of the finite values (NaN if none)."""
    finite = _finite(values)
    return float(finite.mean()) if finite.size else math.nan


def sd(values: FloatArray) -> float:
    """Sample standard deviation of the finite values (NaN for fewer than two)."""
    finite = _finite(values)
    return float(finite.std(ddof=1)) if finite.size > 1 else math.nan


def median(values: FloatArray) -> float:
    """Median of the finite values (NaN if none)."""
    finite = _finite(values)
    return float(np.median(finite)) if finite.size else math.nan


def fmt(value: float | None, digits: int = 2) -> str:
    """``value`` with ``digits`` decimals, the dash for NaN/None."""
    if value is None or not math.isfinite(value):
        return DASH
    return f"{value:.{digits}f}"


def success_cell(solved: FloatArray) -> str:
    """``rate (solved/runs)`` of (R,) 0/1 ``solved`` flags."""
    return f"{solved.mean():.2f} ({int(solved.sum())}/{solved.size})"


def iqr_cell(values: FloatArray, digits: int) -> str:
    """``median [25th, 75th percentile]`` of the finite values, the dash if none."""
    finite = _finite(values)
    if not finite.size:
        return DASH
    q1, med, q3 = np.percentile(finite, [25, 50, 75])
    return f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A GitHub markdown table (cells must not contain ``|``)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"markdown_table: row has {len(row)} cells, header {len(header)}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Where and with what.


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, or ``unknown``."""
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def machine_line(load_before: str) -> str:
    """The report's machine line: CPU count, platform, Python, OMPL, and the load average at
    the start and now."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ompl_version = version("ompl")
    except PackageNotFoundError:
        ompl_version = "unknown"
    return (
        f"Machine: {os.cpu_count()} cores ({platform.machine()}, {platform.system()} "
        f"{platform.release()}), Python {platform.python_version()}, ompl {ompl_version}; "
        f"load average (1, 5, 15 min) {load_before} at the start, {load_average()} at the end "
        "(the machine is shared: other work may have run).  "
    )


def param_text(value: Any) -> str:
    """A parameter value as the planner texts write it (``on``/``off``, ``a/b/c``, ``%g``)."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, tuple):
        return "/".join(param_text(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def impso_defaults_text(skip: Sequence[str] = ("swarm_size", "iterations", "seed")) -> str:
    """Every default of ``IMPSOParams`` but ``skip``, as ``name=value`` text."""
    from impso_ompl.swarm.params import IMPSOParams

    defaults = IMPSOParams()
    return ", ".join(
        f"{f.name}={param_text(getattr(defaults, f.name))}"
        for f in dataclasses.fields(defaults)
        if f.name not in skip
    )
