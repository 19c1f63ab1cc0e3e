"""The paper's protocol (Kumar & Sikander 2022, section 4) on the reconstructed terrains.

    python -m compare.paper [--runs 50] [--iterations 100] [--out DIR] [--quick] [--seed 1]
                            [--jobs 1] [--ompl-time SECONDS] [--impso-time 10]
                            [--terrains 1,2,3,4]

What runs (section 4: "50 times with a maximum of 100 iterations"):

* terrain #1 with N = 40, 80, 120, 160 (Table 2); terrain #2 with N = 50 (section 4's text);
  terrains #3 and #4 with N = 15 (section 4's text) *and* with the population their tables
  print (Table 4: 80, Table 5: 50) -- the paper contradicts itself, so both are run;
* IMPSO (:class:`impso_ompl.planner.IMPSO`, every other parameter at its default) for the
  given iterations, then OMPL's PRM, RRT and RRT* on the same map with a time budget equal
  to IMPSO's mean processing time on that map (terrain #1: per N; terrains #3 and #4: the
  larger of the two N), rounded up to 0.01 s and at least :data:`MIN_BUDGET` s, unless
  ``--ompl-time`` fixes it;
* every planner's exact solution goes through the same hypocycloid smoother and the same
  measurements (:func:`compare.experiment.run_world`: OMPL's ``Benchmark``).

Written to ``--out`` (default ``results/paper``):

* ``paper.md`` -- tables shaped like the paper's Tables 2-5: our means (raw and smoothed
  length, time, turning-angle sum and maximum, convergence iteration, success rate, gap to
  the map's exact optimum) next to the numbers the paper prints (:mod:`compare.paper_numbers`),
  every column labelled "ours" (reconstructed map) or "printed" (the paper's own map): they
  are **not** like-for-like. The paper's comparators OMPL lacks appear as printed rows only;
* ``paper.db`` -- OMPL's benchmark database of all runs (via :mod:`compare.benchdb`), with
  ``logs/`` (OMPL's logs) and ``runs.csv`` (one row per run).

Reproducibility: IMPSO's runs are seeded (``--seed`` and the run index, as
:mod:`compare.bench`) and stop after a fixed number of iterations, so their paths are the same
on every machine; OMPL's planners run for a wall-clock budget, so their results (and every
time) depend on the machine and its load. ``--jobs J`` runs the parts (one planner on one map)
in J processes, each seeding OMPL's RNG with ``--seed``; ``--jobs 0`` runs everything in this
process. ``--quick`` is for tests: 2 runs, 10 iterations.

Parts (one planner on one map) run through :mod:`compare.parts`. This module also holds what
:mod:`compare.ablation` shares: :func:`planner_runs` (per-run arrays of a planner read from the
database) and the markdown helpers.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import datetime
import math
import os
import platform
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from compare import paper_numbers as pn
from compare.benchdb import PlannerResults, build_database, read_results
from compare.experiment import BenchSettings, WorldInfo
from compare.parts import Part, run_parts

FloatArray = NDArray[np.float64]

__all__ = [
    "IMPSO_CAP",
    "MIN_BUDGET",
    "OMPL_PLANNERS",
    "PROTOCOL",
    "RUN_FIELDS",
    "Group",
    "impso_defaults_text",
    "impso_name",
    "load_average",
    "machine_line",
    "machine_text",
    "markdown_table",
    "planner_runs",
    "protocol_groups",
    "terrain_infos",
]

ROOT = Path(__file__).resolve().parents[1]
WORLDS = ROOT / "worlds"

#: OMPL planners run on every map (``ompl.geometric`` names) and their row names.
OMPL_PLANNERS: tuple[str, ...] = ("PRM", "RRT", "RRTstar")
_OMPL_ROW = {"PRM": "PRM", "RRT": "RRT", "RRTstar": "RRT*"}
#: Smallest time budget given to an OMPL planner, seconds.
MIN_BUDGET = 0.05
#: Time limit of an IMPSO run, seconds (``--impso-time``; quick mode: :data:`QUICK_IMPSO_CAP`).
#: IMPSO stops after its iterations once it has a feasible path; until then it persists
#: (``persist``) like OMPL's planners, up to this limit.
IMPSO_CAP = 10.0
QUICK_IMPSO_CAP = 1.0
#: The hypocycloid smoother of the paper (section 3.2.3), applied to every planner alike.
SMOOTHER = "hypocycloid"
QUICK = {"runs": 2, "iterations": 10}
DEFAULTS = {"runs": pn.RUNS, "iterations": pn.ITERATIONS, "seed": 1, "jobs": 1}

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

DASH = "—"


# ---------------------------------------------------------------------------------------------
# Reading results.


def planner_runs(planner: PlannerResults, optimum_lower: float) -> dict[str, FloatArray]:
    """Per-run (R,) float64 arrays of :data:`RUN_FIELDS` for one planner of a database.

    ``solved`` is 1.0 for an exact solution; lengths (world units), gaps (percent, against
    ``optimum_lower``), turning angles (radians) and the collision check are NaN for other
    runs; ``convergence_iteration`` and ``planner_seed`` are NaN for OMPL's planners.
    """
    ok = planner.success
    out: dict[str, FloatArray] = {"solved": ok.astype(np.float64)}
    for name in RUN_FIELDS[1:]:
        if name in ("raw_gap_percent", "gap_percent"):
            continue
        values = planner.column(name).astype(np.float64)
        if name not in ("time", "convergence_iteration", "planner_seed"):
            values = np.where(ok, values, np.nan)
        out[name] = values
    for gap, length in (("raw_gap_percent", "raw_length"), ("gap_percent", "smoothed_length")):
        out[gap] = 100.0 * (out[length] - optimum_lower) / optimum_lower
    return {name: out[name] for name in RUN_FIELDS}


def _mean(values: FloatArray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if finite.size else math.nan


def _std(values: FloatArray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.std(ddof=1)) if finite.size > 1 else math.nan


# ---------------------------------------------------------------------------------------------
# Markdown.


def fmt(value: float, digits: int = 2) -> str:
    """``value`` with ``digits`` decimals, the dash for NaN/None."""
    if value is None or not math.isfinite(value):
        return DASH
    return f"{value:.{digits}f}"


def fmt_printed(value: float) -> str:
    """A printed number as the paper prints it (``NaN`` where Table 2 prints NaN)."""
    return "NaN" if math.isnan(value) else f"{value:.6g}"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A GitHub markdown table (cells must not contain ``|``)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"markdown_table: row has {len(row)} cells, header {len(header)}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, or ``unknown``."""
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def machine_text() -> str:
    """One line about the machine: CPU count, platform, Python, OMPL."""
    try:
        from importlib.metadata import version

        ompl_version = version("ompl")
    except Exception:
        ompl_version = "unknown"
    return (
        f"{os.cpu_count()} cores ({platform.machine()}, {platform.system()} "
        f"{platform.release()}), Python {platform.python_version()}, ompl {ompl_version}"
    )


def machine_line(load_before: str) -> str:
    """The report's machine line: the machine and the load average at the start and now."""
    return (
        f"Machine: {machine_text()}; load average (1, 5, 15 min) {load_before} at the start, "
        f"{load_average()} at the end (the machine is shared: other work may have run).  "
    )


# ---------------------------------------------------------------------------------------------
# The protocol.


@dataclasses.dataclass(frozen=True)
class Group:
    """One experiment of the protocol: a terrain, IMPSO's swarm sizes, and the OMPL planners
    run with a budget equal to IMPSO's mean time here.

    Attributes:
        terrain: 1..4.
        label: experiment name in the database (``terrain1-N40``, ``terrain3``).
        swarm_sizes: IMPSO's N values run on this map.
        n_source: N -> where the paper prints it.
    """

    terrain: int
    label: str
    swarm_sizes: tuple[int, ...]
    n_source: Mapping[int, str]


def protocol_groups() -> list[Group]:
    """Section 4's experiments, with terrains #3 and #4 at both printed populations."""
    groups = [Group(1, f"terrain1-N{n}", (n,), {n: "Table 2"}) for n in pn.POPULATION_TEXT[1]]
    groups.append(Group(2, "terrain2", pn.POPULATION_TEXT[2], {50: "Sect. 4 text"}))
    for terrain, table in ((3, "Table 4"), (4, "Table 5")):
        text_n, table_n = pn.POPULATION_TEXT[terrain][0], pn.POPULATION_TABLE[terrain]
        groups.append(
            Group(
                terrain,
                f"terrain{terrain}",
                (text_n, table_n),
                {text_n: "Sect. 4 text", table_n: table},
            )
        )
    return groups


#: The paper's protocol (a fixed iteration budget, then the refinement, then stop): IMPSO's
#: anytime mode off in every run of the paper tables and of the ablation.
PROTOCOL: Mapping[str, Any] = {"anytime": False}


def impso_text(n: int, iterations: int) -> str:
    """The planner text of IMPSO with ``n`` particles and ``iterations`` iterations."""
    return f"IMPSO:N={n},it={iterations},anytime=off"


def impso_name(params: Mapping[str, Any]) -> str:
    """The database name of IMPSO with ``params`` under :data:`PROTOCOL`
    (``geometric_IMPSO[N=80,anytime=off]``)."""
    from impso_ompl.planner import configuration_name
    from impso_ompl.swarm.params import IMPSOParams

    return "geometric_" + configuration_name(IMPSOParams(**{**PROTOCOL, **params}))


def terrain_infos(terrains: Iterable[int]) -> dict[int, tuple[Any, WorldInfo]]:
    """``terrain -> (World, WorldInfo)`` of ``worlds/terrain<k>.toml`` (optimum computed)."""
    from compare.experiment import world_info

    return {k: world_info(WORLDS / f"terrain{k}.toml") for k in terrains}


def impso_defaults_text() -> str:
    """Every default of ``IMPSOParams`` but N and the iterations, as ``name=value`` text."""
    from impso_ompl.swarm.params import IMPSOParams

    defaults = IMPSOParams()
    items = []
    for field in dataclasses.fields(defaults):
        if field.name in ("swarm_size", "iterations", "seed", *PROTOCOL):
            continue
        value = getattr(defaults, field.name)
        if isinstance(value, bool):
            text = "on" if value else "off"
        elif isinstance(value, tuple):
            text = "/".join(f"{v:g}" for v in value)
        elif isinstance(value, float):
            text = f"{value:g}"
        else:
            text = str(value)
        items.append(f"{field.name}={text}")
    return ", ".join(items)


def _budget(mean_time: float) -> float:
    return max(MIN_BUDGET, math.ceil(mean_time * 100.0 - 1e-9) / 100.0)


@dataclasses.dataclass
class Row:
    """One row of a results table: our per-run arrays (or none) and the paper's name."""

    method: str
    kind: str
    n: int | None  # IMPSO's N (None for other planners)
    runs: dict[str, FloatArray] | None
    printed_method: str | None  # the paper's name of the row (None: not in the paper)
    table_n: int | None = None  # terrain #1: the N block of Table 2 the row belongs to


_HEADER = (
    "method",
    "rows",
    "N (ours)",
    "N printed",
    "success (ours)",
    "length raw (ours)",
    "length smoothed ± sd (ours)",
    "length (printed)",
    "gap % to L* (ours)",
    "time s (ours)",
    "time s (printed)",
    "turn sum raw rad (ours)",
    "turn sum smoothed rad (ours)",
    "smoothness rad (printed)",
    "max turn raw rad (ours)",
    "max turn smoothed rad (ours)",
    "conv. it. (ours)",
    "conv. it. (printed)",
)

KIND_BOTH = "ours + printed"
KIND_PRINTED = "printed only (not in OMPL)"
KIND_OURS = "ours only (not in paper's table)"


def _printed_cell(terrain: int, method: str | None, quantity: str, n: int | None) -> str:
    if method is None:
        return DASH
    try:
        return fmt_printed(pn.printed(terrain, method, quantity, n if terrain == 1 else None).value)
    except KeyError:
        return DASH


def _n_printed(terrain: int, row: Row) -> str:
    if row.printed_method is None:
        return DASH
    if terrain == 1:
        return str(row.table_n)
    if row.printed_method == "Proposed IMPSO":
        parts = [f"{pn.POPULATION_TEXT[terrain][0]} (Sect. 4 text)"]
        if terrain in pn.POPULATION_TABLE:
            parts.append(f"{pn.POPULATION_TABLE[terrain]} (Table {terrain + 1})")
        return " / ".join(parts)
    try:
        return f"{pn.printed(terrain, row.printed_method, 'population').value:.0f}"
    except KeyError:
        return DASH


def _mean_sd(values: FloatArray) -> str:
    mean = fmt(_mean(values))
    return mean if mean == DASH else f"{mean} ± {fmt(_std(values))}"


def _row_cells(terrain: int, row: Row) -> list[str]:
    r = row.runs
    n_print = row.table_n if terrain == 1 else None
    cells = [
        row.method,
        row.kind,
        str(row.n) if row.n is not None else DASH,
        _n_printed(terrain, row),
    ]
    if r is None:
        ours = [DASH] * 3
    else:
        solved = r["solved"]
        ours = [
            f"{solved.mean():.2f} ({int(solved.sum())}/{solved.size})",
            fmt(_mean(r["raw_length"])),
            _mean_sd(r["smoothed_length"]),
        ]
    cells += ours
    cells.append(_printed_cell(terrain, row.printed_method, "length", n_print))
    cells.append(DASH if r is None else fmt(_mean(r["gap_percent"])))
    cells.append(DASH if r is None else fmt(_mean(r["time"]), 3))
    cells.append(_printed_cell(terrain, row.printed_method, "time", n_print))
    cells.append(DASH if r is None else fmt(_mean(r["raw_turning_angle_sum"]), 3))
    cells.append(DASH if r is None else fmt(_mean(r["turning_angle_sum"]), 3))
    cells.append(_printed_cell(terrain, row.printed_method, "smoothness", n_print))
    cells.append(DASH if r is None else fmt(_mean(r["raw_turning_angle_max"]), 3))
    cells.append(DASH if r is None else fmt(_mean(r["turning_angle_max"]), 3))
    cells.append(DASH if r is None else fmt(_mean(r["convergence_iteration"]), 1))
    cells.append(_printed_cell(terrain, row.printed_method, "convergence", n_print))
    return cells


def _terrain_rows(
    group: Group, data: Mapping[str, dict[str, FloatArray]], iterations: int
) -> list[Row]:
    """Rows of one group, in the order of the paper's table (RRT* and, on terrains #2-#4, the
    OMPL planners are ours only)."""
    block = group.swarm_sizes[0] if group.terrain == 1 else None
    ours_ompl = {name: data.get(f"geometric_{name}") for name in OMPL_PLANNERS}
    impso = [
        Row(
            "Proposed IMPSO",
            KIND_BOTH,
            n,
            data.get(impso_name({"swarm_size": n, "iterations": iterations})),
            "Proposed IMPSO",
            block,
        )
        for n in group.swarm_sizes
    ]
    if group.terrain == 1:
        rows: list[Row] = []
        for method in pn.TABLE2_METHODS:
            if method == "Proposed IMPSO":
                rows.extend(impso)
            elif method in pn.OMPL_COUNTERPART:
                name = pn.OMPL_COUNTERPART[method]
                rows.append(Row(method, KIND_BOTH, None, ours_ompl[name], method, block))
            else:
                rows.append(Row(method, KIND_PRINTED, None, None, method, block))
        rows.append(Row("RRT*", KIND_OURS, None, ours_ompl["RRTstar"], None, block))
        return rows
    comparator = {2: "GA-PSO", 3: "Advance PSO", 4: "FACO"}[group.terrain]
    rows = [Row(comparator, KIND_PRINTED, None, None, comparator), *impso]
    rows += [Row(_OMPL_ROW[name], KIND_OURS, None, ours_ompl[name], None) for name in OMPL_PLANNERS]
    return rows


def _improvement(conventional: float, proposed: float) -> float:
    from impso_ompl.metrics import improvement

    if not (math.isfinite(conventional) and math.isfinite(proposed)) or conventional == 0:
        return math.nan
    return float(improvement(conventional, proposed))


@dataclasses.dataclass
class Protocol:
    """Everything one run of the protocol produced, for the report."""

    groups: list[Group]
    infos: dict[int, tuple[Any, WorldInfo]]
    data: dict[str, dict[str, dict[str, FloatArray]]]  # group -> planner db name -> runs
    budgets: dict[str, float]
    impso_means: dict[str, dict[int, float]]
    runs: int
    iterations: int
    seed: int
    command: str
    load_before: str
    impso_cap: float
    seconds: float
    failures: list[str]


def _optimum_table(p: Protocol) -> str:
    rows = []
    for terrain, (world, info) in p.infos.items():
        straight = float(np.hypot(*np.subtract(world.goal, world.start)))
        best = []
        for g in p.groups:
            if g.terrain != terrain:
                continue
            for n in g.swarm_sizes:
                r = p.data[g.label].get(impso_name({"swarm_size": n, "iterations": p.iterations}))
                if r is not None:
                    best.append((_mean(r["gap_percent"]), n, _mean(r["smoothed_length"])))
        best = [b for b in best if math.isfinite(b[0])]
        gap, n, length = min(best) if best else (math.nan, None, math.nan)
        printed_len = [
            pn.printed(terrain, "Proposed IMPSO", "length", nn).value
            for nn in (pn.POPULATION_TEXT[1] if terrain == 1 else (None,))
        ]
        rows.append(
            [
                f"#{terrain}",
                f"`worlds/terrain{terrain}.toml` (reconstructed)",
                f"{info.optimal_lower:.4f}",
                f"{info.optimal_upper:.4f}",
                f"{straight:.4f}",
                fmt(length),
                DASH if n is None else str(n),
                fmt(gap),
                " / ".join(fmt_printed(v) for v in printed_len),
            ]
        )
    header = (
        "terrain",
        "map",
        "L* lower (exact optimum)",
        "L* upper",
        "straight line (blocked)",
        "best mean smoothed IMPSO length (ours)",
        "at N",
        "gap % to L* (ours)",
        "IMPSO length (printed, paper's map)",
    )
    return markdown_table(header, rows)


def _improvement_table(p: Protocol) -> str:
    rows = []
    for g in p.groups:
        data = p.data[g.label]
        for n in g.swarm_sizes:
            ours = data.get(impso_name({"swarm_size": n, "iterations": p.iterations}))
            ours_len = _mean(ours["smoothed_length"]) if ours else math.nan
            n_print = n if g.terrain == 1 else None
            printed_impso = pn.printed(g.terrain, "Proposed IMPSO", "length", n_print).value
            versus: list[tuple[str, str | None, str | None]] = [
                (
                    _OMPL_ROW[name],
                    name,
                    next((m for m, o in pn.OMPL_COUNTERPART.items() if o == name), None)
                    if g.terrain == 1
                    else None,
                )
                for name in OMPL_PLANNERS
            ]
            if g.terrain > 1:
                comparator = {2: "GA-PSO", 3: "Advance PSO", 4: "FACO"}[g.terrain]
                versus.insert(0, (comparator, None, comparator))
            for label, ompl_name, paper_method in versus:
                if paper_method is not None:
                    conv = pn.printed(g.terrain, paper_method, "length", n_print).value
                    printed_cell = fmt(_improvement(conv, printed_impso))
                else:
                    printed_cell = DASH
                if ompl_name is not None and data.get(f"geometric_{ompl_name}") is not None:
                    other = _mean(data[f"geometric_{ompl_name}"]["smoothed_length"])
                    ours_cell = fmt(_improvement(other, ours_len))
                else:
                    ours_cell = DASH
                rows.append([f"#{g.terrain}", str(n), label, printed_cell, ours_cell])
    header = (
        "terrain",
        "IMPSO N",
        "versus",
        "improvement % in length (printed numbers, paper's map)",
        "improvement % in smoothed length (ours, reconstructed map)",
    )
    return markdown_table(header, rows)


def _budget_line(p: Protocol, g: Group) -> str:
    means = ", ".join(
        f"N = {n}: {p.impso_means[g.label].get(n, math.nan):.3f} s" for n in g.swarm_sizes
    )
    return (
        f"OMPL planners' time budget on `{g.label}`: **{p.budgets[g.label]:.2f} s** "
        f"(IMPSO's mean processing time here: {means})."
    )


_TITLES = {
    1: "Terrain #1 (100 x 100): shaped like Table 2",
    2: "Terrain #2 (50 x 50): shaped like Table 3 (GA-PSO, Huang & Tsai 2011)",
    3: "Terrain #3 (400 x 400): shaped like Table 4 (Advance PSO, Deepak et al. 2014)",
    4: "Terrain #4 (20 x 20): shaped like Table 5 (FACO, Yen & Cheng 2018)",
}
_NOTES = {
    1: "Table 2 prints means of path length, processing time and smoothness per N; "
    "convergence iterations are not printed for terrain #1. N is IMPSO's swarm size; for "
    "the OMPL planners a block only sets the time budget (IMPSO's mean time at that N). "
    "Every block's OMPL runs start from the same OMPL seed, and RRT stops at its first "
    "solution, so RRT's rows repeat from block to block.",
    2: "Table 3 prints path length and convergence iterations (stop criterion 'Target "
    "reached'); no times, no smoothness, no population.",
    3: "Table 4 prints population, path length and runs (20 for both rows, against section "
    "4's 50); the convergence (17 iterations) is from Sect. 4.3's text.",
    4: "Table 5 prints population, path length and convergence iterations.",
}


def report(p: Protocol) -> str:
    """The markdown report of one run of the protocol."""
    out = [
        "# The paper's protocol on the reconstructed terrains (`compare.paper`)",
        "",
        f"Command: `{p.command}`  ",
        machine_line(p.load_before),
        f"Date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; wall time "
        f"{p.seconds:.0f} s.  ",
        f"Protocol: {p.runs} runs per planner and map, IMPSO {p.iterations} iterations "
        f"(time limit {p.impso_cap:g} s) "
        f"(section 4: {pn.RUNS} runs, {pn.ITERATIONS} iterations), seed {p.seed}, every "
        f"planner's exact solution smoothed by the `{SMOOTHER}` smoother.  ",
        f"IMPSO's other parameters (the defaults of `IMPSOParams`): {impso_defaults_text()}.",
        "",
        "**Read this first.** *ours* = measured here on the **reconstructed** maps "
        "(`worlds/terrain*.toml`, `worlds/README.md`); *printed* = the paper's numbers on its own "
        "maps (MATLAB, `compare/paper_numbers.py`, with table references). The maps differ, so "
        "ours and printed are **not like-for-like**; the honest yardstick is each map's exact "
        "optimum L* and our gap to it. The paper's comparators that OMPL lacks (A*, Dijkstra, "
        "dynamic programming, the paper's PSO, ABC, ABC-EP, GA-PSO, Advance PSO, FACO) appear "
        "as printed rows only. RRT* is ours only (not in the paper).",
        "",
        "## Exact optimum of each map",
        "",
        _optimum_table(p),
        "",
    ]
    for terrain in sorted({g.terrain for g in p.groups}):
        groups = [g for g in p.groups if g.terrain == terrain]
        out += [f"## {_TITLES[terrain]}", "", _NOTES[terrain], ""]
        out += [_budget_line(p, g) + "  " for g in groups]
        _world, info = p.infos[terrain]
        out += [
            f"Exact optimum of the reconstructed map: {info.optimal_lower:.4f} <= L* <= "
            f"{info.optimal_upper:.4f}.",
            "",
        ]
        if terrain == 1:  # one table over all N, the paper's row order within each N
            out.append(_terrain1_table(p, groups))
        else:
            rows = [
                _row_cells(terrain, row)
                for g in groups
                for row in _terrain_rows(g, p.data[g.label], p.iterations)
            ]
            out.append(markdown_table(_HEADER, rows))
        out.append("")
    out += [
        "## Improvement (%), eq. (3), of IMPSO's path length",
        "",
        "Printed: from the paper's printed lengths of IMPSO and the comparator (its own map). "
        "Ours: from the mean smoothed lengths measured here (reconstructed map, OMPL planners "
        "at IMPSO's time budget). Positive = IMPSO shorter.",
        "",
        _improvement_table(p),
        "",
        "## The paper's inconsistencies (and what is done here)",
        "",
        *[f"- {text}" for text in pn.INCONSISTENCIES],
        "",
        "## Columns",
        "",
        "- *success*: fraction of runs with an exact solution (OMPL's `solved`).",
        "- *length raw*: mean eq. (1) length of the planner's solution over successful runs; "
        "*smoothed*: after the hypocycloid smoother (section 3.2.3; the same for every "
        "planner), ± sample standard deviation.",
        "- *gap % to L\\**: mean of 100 (smoothed length - L* lower) / L* lower.",
        "- *time*: mean of OMPL's `time` (wall time of `solve`, seconds, smoothing excluded). "
        "IMPSO stops after its iterations; OMPL's planners use their budget (RRT stops at its "
        "first solution).",
        "- *turn sum*: eq. (2) read correctly, the sum of turning angles in radians (mean over "
        "successful runs); rounding a corner keeps the total heading change, so the smoothed "
        "sum stays close to the raw one. *max turn*: the largest single turning angle "
        "(radians), which rounding reduces.",
        "- *conv. it.*: IMPSO's `convergence_iteration()` (the first iteration after which the "
        "best cost stays within 0.1 % of its final value), mean over all runs.",
        "- *printed*: the paper's number (`compare/paper_numbers.py`); — = not printed.",
        "",
        "## Files",
        "",
        "- `paper.db`: OMPL benchmark database of every run (`compare.benchdb`); `logs/`: "
        "OMPL's logs; `runs.csv`: one row per run.",
    ]
    if p.failures:
        out += ["", "## Failed parts", "", *[f"- {text}" for text in p.failures]]
    return "\n".join(out) + "\n"


def _terrain1_table(p: Protocol, groups: Sequence[Group]) -> str:
    rows = []
    for g in groups:
        for row in _terrain_rows(g, p.data[g.label], p.iterations):
            cells = _row_cells(1, row)
            rows.append([f"{g.swarm_sizes[0]}", *cells])
    return markdown_table(("N (Table 2 block)", *_HEADER), rows)


def write_runs_csv(path: Path, rows: Iterable[Mapping[str, Any]]) -> Path:
    """Write per-run rows (dicts with the same keys) as CSV."""
    rows = list(rows)
    with path.open("w", newline="", encoding="utf-8") as handle:
        if rows:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            for row in rows:
                writer.writerow(
                    {
                        k: ("" if isinstance(v, float) and math.isnan(v) else v)
                        for k, v in row.items()
                    }
                )
    return path


def read_groups(
    db: Path, infos: Mapping[str, WorldInfo]
) -> dict[str, dict[str, dict[str, FloatArray]]]:
    """``experiment -> planner db name -> planner_runs`` from an OMPL database."""
    data: dict[str, dict[str, dict[str, FloatArray]]] = {}
    for exp in read_results(db):
        info = infos.get(exp.name)
        lower = info.optimal_lower if info is not None else exp.optimal_lower
        data[exp.name] = {pl.name: planner_runs(pl, lower) for pl in exp.planners}
    return data


def csv_rows(
    data: Mapping[str, Mapping[str, Mapping[str, FloatArray]]],
    extra: Mapping[str, Mapping[str, Any]],
) -> list[dict[str, Any]]:
    """One dict per run: experiment, planner, run index, ``extra[experiment]``, the fields."""
    rows = []
    for exp, planners in data.items():
        for planner, runs in planners.items():
            for i in range(runs["solved"].size):
                row: dict[str, Any] = {"experiment": exp, **extra.get(exp, {}), "planner": planner}
                row["run"] = i
                for name in RUN_FIELDS:
                    value = float(runs[name][i])
                    row[name] = value if not float(value).is_integer() else int(value)
                rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# Entry point.


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m compare.paper",
        description="Run the paper's protocol (section 4) on the reconstructed terrains with "
        "IMPSO, PRM, RRT and RRT*; write tables shaped like Tables 2-5 next to the paper's "
        "printed numbers.",
    )
    parser.add_argument("--runs", type=int, help=f"runs per planner (default {pn.RUNS}; quick 2)")
    parser.add_argument(
        "--iterations", type=int, help=f"IMPSO iterations (default {pn.ITERATIONS}; quick 10)"
    )
    parser.add_argument("--out", type=Path, default=Path("results/paper"), metavar="DIR")
    parser.add_argument("--quick", action="store_true", help="2 runs, 10 iterations (tests)")
    parser.add_argument("--seed", type=int, default=DEFAULTS["seed"], help="seed (default 1)")
    parser.add_argument(
        "--jobs",
        type=int,
        default=DEFAULTS["jobs"],
        metavar="J",
        help="worker processes (default 1); 0 = everything in this process",
    )
    parser.add_argument(
        "--ompl-time",
        type=float,
        metavar="SECONDS",
        help="fixed time budget of the OMPL planners (default: IMPSO's mean time per map)",
    )
    parser.add_argument("--terrains", default="1,2,3,4", help="terrains to run (default 1,2,3,4)")
    add_impso_time(parser)
    return parser


def add_impso_time(parser: argparse.ArgumentParser) -> None:
    """The ``--impso-time`` option (time limit of an IMPSO run)."""
    parser.add_argument(
        "--impso-time",
        type=float,
        metavar="SECONDS",
        help=f"time limit of an IMPSO run (default {IMPSO_CAP:g}; quick {QUICK_IMPSO_CAP:g}); "
        "IMPSO stops after its iterations once a path is feasible",
    )


def parse_terrains(parser: argparse.ArgumentParser, text: str) -> list[int]:
    try:
        terrains = sorted({int(t) for t in text.split(",") if t.strip()})
    except ValueError:
        parser.error(f"--terrains: expected numbers 1..4 separated by commas, got {text!r}")
    if not terrains or any(t not in (1, 2, 3, 4) for t in terrains):
        parser.error(f"--terrains: expected numbers 1..4 separated by commas, got {text!r}")
    return terrains


def settings_or_error(
    parser: argparse.ArgumentParser, runs: int, time_limit: float, seed: int
) -> BenchSettings:
    try:
        return BenchSettings(runs=runs, time_limit=time_limit, seed=seed, smoother=SMOOTHER)
    except ValueError as exc:
        parser.error(str(exc))
        raise  # not reached


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    base = QUICK if args.quick else DEFAULTS
    runs = args.runs if args.runs is not None else base["runs"]
    iterations = args.iterations if args.iterations is not None else base["iterations"]
    if iterations < 1:
        parser.error(f"--iterations: must be >= 1, got {iterations}")
    if args.jobs < 0:
        parser.error(f"--jobs: must be >= 0, got {args.jobs}")
    if args.ompl_time is not None and not (math.isfinite(args.ompl_time) and args.ompl_time > 0):
        parser.error(f"--ompl-time: must be a positive number of seconds, got {args.ompl_time}")
    terrains = parse_terrains(parser, args.terrains)
    cap = (
        args.impso_time
        if args.impso_time is not None
        else (QUICK_IMPSO_CAP if args.quick else IMPSO_CAP)
    )
    if not (math.isfinite(cap) and cap > 0):
        parser.error(f"--impso-time: must be a positive number of seconds, got {cap}")
    impso_settings = settings_or_error(parser, runs, cap, args.seed)
    if args.jobs == 0:
        from ompl import util as ou

        ou.RNG.setSeed(args.seed)  # before anything creates an OMPL RNG
        ou.setLogLevel(ou.LOG_WARN)

    started = time.monotonic()
    load_before = load_average()
    out: Path = args.out
    logs_dir = out / "logs"
    logs_dir.mkdir(parents=True, exist_ok=True)
    infos = terrain_infos(terrains)
    groups = [g for g in protocol_groups() if g.terrain in terrains]
    group_info = {g.label: dataclasses.replace(infos[g.terrain][1], name=g.label) for g in groups}

    impso_parts = [
        Part(
            group_info[g.label],
            (impso_text(n, iterations),),
            impso_settings,
            str(logs_dir / f"{g.label}__IMPSO-N{n}.log"),
        )
        for g in groups
        for n in g.swarm_sizes
    ]
    failures = run_parts(impso_parts, args.jobs, out / "parts")
    db = out / "paper.db"
    logs = [Path(p.log) for p in impso_parts if Path(p.log).is_file()]
    if not logs:
        print("error: no IMPSO part produced results", file=sys.stderr)
        return 1
    first = read_groups(build_database(db, logs), group_info)
    impso_means: dict[str, dict[int, float]] = {}
    budgets: dict[str, float] = {}
    for g in groups:
        means = {}
        for n in g.swarm_sizes:
            runs_n = first.get(g.label, {}).get(
                impso_name({"swarm_size": n, "iterations": iterations})
            )
            means[n] = _mean(runs_n["time"]) if runs_n else math.nan
        impso_means[g.label] = means
        finite = [m for m in means.values() if math.isfinite(m)]
        budgets[g.label] = (
            float(args.ompl_time) if args.ompl_time else _budget(max(finite, default=1.0))
        )

    ompl_parts = [
        Part(
            group_info[g.label],
            (name,),
            settings_or_error(parser, runs, budgets[g.label], args.seed),
            str(logs_dir / f"{g.label}__{name}.log"),
        )
        for g in groups
        for name in OMPL_PLANNERS
    ]
    failures += run_parts(ompl_parts, args.jobs, out / "parts")
    logs += [Path(p.log) for p in ompl_parts if Path(p.log).is_file()]
    data = read_groups(build_database(db, logs), group_info)
    expected = {
        g.label: [impso_name({"swarm_size": n, "iterations": iterations}) for n in g.swarm_sizes]
        + [f"geometric_{name}" for name in OMPL_PLANNERS]
        for g in groups
    }
    for label, names in expected.items():
        found = data.get(label, {})
        for name in names:
            count = found[name]["solved"].size if name in found else 0
            if count != runs:  # e.g. the code changed IMPSO's defaults (its name) mid-run
                failures.append(f"{label}: {name}: expected {runs} runs, the database has {count}")
                found.pop(name, None)
    extra = {g.label: {"terrain": g.terrain, "time_limit": budgets[g.label]} for g in groups}
    write_runs_csv(out / "runs.csv", csv_rows(data, extra))
    command = "python -m compare.paper " + " ".join(sys.argv[1:] if argv is None else list(argv))
    protocol = Protocol(
        groups=groups,
        infos=infos,
        data={g.label: data.get(g.label, {}) for g in groups},
        budgets=budgets,
        impso_means=impso_means,
        runs=runs,
        iterations=iterations,
        seed=args.seed,
        command=command.strip(),
        load_before=load_before,
        impso_cap=cap,
        seconds=time.monotonic() - started,
        failures=failures,
    )
    text = report(protocol)
    (out / "paper.md").write_text(text, encoding="utf-8")
    print(text)
    print(f"wrote {out / 'paper.md'}, {db}, {out / 'runs.csv'}", file=sys.stderr)
    if failures:
        print(f"FAILED: {len(failures)} part(s):", file=sys.stderr)
        for line in failures:
            print("  " + line, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
