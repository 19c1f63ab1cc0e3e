"""The paper's protocol (Kumar & Sikander 2022, section 4) on the reconstructed terrains.

What runs (section 4: "50 times with a maximum of 100 iterations"):

* terrain #1 with N = 40, 80, 120, 160 (Table 2); terrain #2 with N = 50 (section 4's text);
  terrains #3 and #4 with N = 15 (section 4's text) *and* with the population their tables
  print (Table 4: 80, Table 5: 50) -- the paper contradicts itself, so both are run;
* IMPSO (every other parameter at its default) for the given iterations, then OMPL's PRM, RRT
  and RRT* on the same map with a time budget equal to IMPSO's mean processing time on that
  map (terrain #1: per N; terrains #3 and #4: the larger of the two N), rounded up to 0.01 s
  and at least :data:`MIN_BUDGET` s, unless ``--ompl-time`` fixes it;
* every planner's exact solution goes through the same hypocycloid smoother and the same
  measurements (:mod:`compare.experiment`, OMPL's ``Benchmark``).

Written to ``--out`` (:mod:`compare.study`): ``paper.md`` (tables shaped like Tables 2-5, our
means, labelled "ours", next to the printed numbers of `compare/paper_numbers.toml`: not
like-for-like, the maps differ), ``paper.db``, ``logs/``, ``runs.csv``. IMPSO's paths are the
same on every machine and whatever ``--jobs``; OMPL's planners run for a wall-clock budget, so
their results depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from compare import paper_numbers as pn
from compare import study
from compare.options import seconds
from compare.study import DASH, fmt, impso_defaults_text, markdown_table, mean, sd, success_cell
from compare.sweep import Experiment

FloatArray = NDArray[np.float64]
Runs = Mapping[str, dict[str, FloatArray]]  # planner database name -> per-run arrays

#: OMPL planners run on every map (``ompl.geometric`` names) and their row names.
OMPL_PLANNERS: tuple[str, ...] = ("PRM", "RRT", "RRTstar")
_OMPL_ROW = {"PRM": "PRM", "RRT": "RRT", "RRTstar": "RRT*"}
#: Smallest time budget given to an OMPL planner, seconds.
MIN_BUDGET = 0.05
#: The paper's comparator on terrains #2-#4 (Tables 3-5).
_COMPARATOR = {2: "GA-PSO", 3: "Advance PSO", 4: "FACO"}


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
    """

    terrain: int
    label: str
    swarm_sizes: tuple[int, ...]


def protocol_groups() -> list[Group]:
    """Section 4's experiments, with terrains #3 and #4 at both printed populations."""
    groups = [Group(1, f"terrain1-N{n}", (n,)) for n in pn.POPULATION_TEXT[1]]
    groups.append(Group(2, "terrain2", pn.POPULATION_TEXT[2]))
    for terrain in (3, 4):
        sizes = (pn.POPULATION_TEXT[terrain][0], pn.POPULATION_TABLE[terrain])
        groups.append(Group(terrain, f"terrain{terrain}", sizes))
    return groups


def _impso(n: int, iterations: int) -> str:
    return study.impso_name({"swarm_size": n, "iterations": iterations})


def _budget(mean_time: float) -> float:
    return max(MIN_BUDGET, math.ceil(mean_time * 100.0 - 1e-9) / 100.0)


@dataclasses.dataclass
class Protocol:
    """Everything one run of the protocol produced, for the report."""

    study: study.Study
    groups: list[Group]
    data: dict[str, dict[str, dict[str, FloatArray]]]  # group -> planner db name -> runs
    budgets: dict[str, float]
    impso_means: dict[str, dict[int, float]]


# ---------------------------------------------------------------------------------------------
# Table rows.


@dataclasses.dataclass
class Row:
    """One row of a results table: our per-run arrays (or none) and the paper's name."""

    method: str
    kind: str
    n: int | None  # IMPSO's N (None for other planners)
    runs: dict[str, FloatArray] | None
    printed_method: str | None  # the paper's name of the row (None: not in the paper)
    table_n: int | None = None  # terrain #1: the N block of Table 2 the row belongs to


#: The columns after method, rows, the N columns and success: (header, our field and its
#: decimals, or the paper's quantity and None). Ours are means over the runs.
_CELLS = (
    ("length raw (ours)", "raw_length", 2),
    ("length smoothed ± sd (ours)", "smoothed_length", 2),
    ("length (printed)", "length", None),
    ("gap % to L* (ours)", "gap_percent", 2),
    ("time s (ours)", "time", 3),
    ("time s (printed)", "time", None),
    ("turn sum raw rad (ours)", "raw_turning_angle_sum", 3),
    ("turn sum smoothed rad (ours)", "turning_angle_sum", 3),
    ("smoothness rad (printed)", "smoothness", None),
    ("max turn raw rad (ours)", "raw_turning_angle_max", 3),
    ("max turn smoothed rad (ours)", "turning_angle_max", 3),
    ("conv. it. (ours)", "convergence_iteration", 1),
    ("conv. it. (printed)", "convergence", None),
)
_HEADER = ("method", "rows", "N (ours)", "N printed", "success (ours)", *(c[0] for c in _CELLS))

KIND_BOTH = "ours + printed"
KIND_PRINTED = "printed only (not in OMPL)"
KIND_OURS = "ours only (not in paper's table)"


def _printed(terrain: int, method: str | None, quantity: str, n: int | None = None) -> str:
    """The paper's number as it prints it (``NaN`` where Table 2 prints NaN), or the dash."""
    if method is None:
        return DASH
    try:
        value = pn.printed(terrain, method, quantity, n if terrain == 1 else None).value
    except KeyError:
        return DASH
    return "NaN" if math.isnan(value) else f"{value:.6g}"


def _n_printed(terrain: int, row: Row) -> str:
    if row.printed_method is None:
        return DASH
    if terrain == 1:
        return str(row.table_n)
    if row.printed_method != "Proposed IMPSO":
        return _printed(terrain, row.printed_method, "population")
    parts = [f"{pn.POPULATION_TEXT[terrain][0]} (Sect. 4 text)"]
    if terrain in pn.POPULATION_TABLE:
        parts.append(f"{pn.POPULATION_TABLE[terrain]} (Table {terrain + 1})")
    return " / ".join(parts)


def _row_cells(terrain: int, row: Row) -> list[str]:
    r = row.runs
    cells = [row.method, row.kind, DASH if row.n is None else str(row.n), _n_printed(terrain, row)]
    cells.append(DASH if r is None else success_cell(r["solved"]))
    for _header, field, digits in _CELLS:
        if digits is None:
            cells.append(_printed(terrain, row.printed_method, field, row.table_n))
            continue
        cell = DASH if r is None else fmt(mean(r[field]), digits)
        if field == "smoothed_length" and cell != DASH:
            cell += f" ± {fmt(sd(r[field]))}"
        cells.append(cell)
    return cells


def _terrain_rows(group: Group, data: Runs, iterations: int) -> list[Row]:
    """Rows of one group, in the order of the paper's table (RRT* and, on terrains #2-#4, the
    OMPL planners are ours only)."""
    block = group.swarm_sizes[0] if group.terrain == 1 else None
    ours_ompl = {name: data.get(f"geometric_{name}") for name in OMPL_PLANNERS}
    impso = [
        Row(
            "Proposed IMPSO", KIND_BOTH, n, data.get(_impso(n, iterations)), "Proposed IMPSO", block
        )
        for n in group.swarm_sizes
    ]
    if group.terrain > 1:
        comparator = _COMPARATOR[group.terrain]
        rows = [Row(comparator, KIND_PRINTED, None, None, comparator), *impso]
        return rows + [
            Row(_OMPL_ROW[name], KIND_OURS, None, ours_ompl[name], None) for name in OMPL_PLANNERS
        ]
    rows: list[Row] = []
    for method in pn.TABLE2_METHODS:
        if method == "Proposed IMPSO":
            rows.extend(impso)
        elif method in pn.OMPL_COUNTERPART:
            ours = ours_ompl[pn.OMPL_COUNTERPART[method]]
            rows.append(Row(method, KIND_BOTH, None, ours, method, block))
        else:
            rows.append(Row(method, KIND_PRINTED, None, None, method, block))
    return [*rows, Row("RRT*", KIND_OURS, None, ours_ompl["RRTstar"], None, block)]


def _terrain_table(p: Protocol, terrain: int) -> str:
    groups = [g for g in p.groups if g.terrain == terrain]
    rows = []
    for g in groups:
        for row in _terrain_rows(g, p.data[g.label], p.study.args.iterations):
            cells = _row_cells(terrain, row)
            rows.append([str(g.swarm_sizes[0]), *cells] if terrain == 1 else cells)
    # terrain #1: one table over all N, the paper's row order within each N
    return markdown_table(("N (Table 2 block)", *_HEADER) if terrain == 1 else _HEADER, rows)


# ---------------------------------------------------------------------------------------------
# Other tables.


def _improvement(conventional: float, proposed: float) -> float:
    from impso_ompl.metrics import improvement  # NaN in, NaN out

    return math.nan if conventional == 0 else float(improvement(conventional, proposed))


def _optimum_table(p: Protocol) -> str:
    rows = []
    for terrain, (world, info) in p.study.infos.items():
        best = [
            (mean(r["gap_percent"]), n, mean(r["smoothed_length"]))
            for g in p.groups
            if g.terrain == terrain
            for n in g.swarm_sizes
            if (r := p.data[g.label].get(_impso(n, p.study.args.iterations))) is not None
        ]
        best = [b for b in best if math.isfinite(b[0])]
        gap, n, length = min(best) if best else (math.nan, None, math.nan)
        printed = " / ".join(
            _printed(terrain, "Proposed IMPSO", "length", nn)
            for nn in (pn.POPULATION_TEXT[1] if terrain == 1 else (None,))
        )
        straight = float(np.hypot(*np.subtract(world.goal, world.start)))
        rows.append(
            {
                "terrain": f"#{terrain}",
                "map": f"`worlds/terrain{terrain}.toml` (reconstructed)",
                "L* lower (exact optimum)": f"{info.optimal_lower:.4f}",
                "L* upper": f"{info.optimal_upper:.4f}",
                "straight line (blocked)": f"{straight:.4f}",
                "best mean smoothed IMPSO length (ours)": fmt(length),
                "at N": DASH if n is None else str(n),
                "gap % to L* (ours)": fmt(gap),
                "IMPSO length (printed, paper's map)": printed,
            }
        )
    return markdown_table(tuple(rows[0]), [list(row.values()) for row in rows])


def _improvement_rows(p: Protocol, g: Group, n: int) -> list[list[str]]:
    data, table_n = p.data[g.label], n if g.terrain == 1 else None
    ours = data.get(_impso(n, p.study.args.iterations))
    ours_len = mean(ours["smoothed_length"]) if ours else math.nan
    printed_impso = pn.printed(g.terrain, "Proposed IMPSO", "length", table_n).value
    counterpart = {o: m for m, o in pn.OMPL_COUNTERPART.items()} if g.terrain == 1 else {}
    versus = [(_OMPL_ROW[name], name, counterpart.get(name)) for name in OMPL_PLANNERS]
    if g.terrain > 1:
        versus.insert(0, (_COMPARATOR[g.terrain], None, _COMPARATOR[g.terrain]))
    rows = []
    for label, ompl_name, paper_method in versus:
        printed_cell = ours_cell = DASH
        if paper_method is not None:
            conv = pn.printed(g.terrain, paper_method, "length", table_n).value
            printed_cell = fmt(_improvement(conv, printed_impso))
        other = data.get(f"geometric_{ompl_name}") if ompl_name else None
        if other is not None:
            ours_cell = fmt(_improvement(mean(other["smoothed_length"]), ours_len))
        rows.append([f"#{g.terrain}", str(n), label, printed_cell, ours_cell])
    return rows


def _improvement_table(p: Protocol) -> str:
    rows = [row for g in p.groups for n in g.swarm_sizes for row in _improvement_rows(p, g, n)]
    header = (
        "terrain",
        "IMPSO N",
        "versus",
        "improvement % in length (printed numbers, paper's map)",
        "improvement % in smoothed length (ours, reconstructed map)",
    )
    return markdown_table(header, rows)


# ---------------------------------------------------------------------------------------------
# The report.

_TITLES = {
    1: "Terrain #1 (100 x 100): shaped like Table 2",
    2: "Terrain #2 (50 x 50): shaped like Table 3 (GA-PSO, Huang & Tsai 2011)",
    3: "Terrain #3 (400 x 400): shaped like Table 4 (Advance PSO, Deepak et al. 2014)",
    4: "Terrain #4 (20 x 20): shaped like Table 5 (FACO, Yen & Cheng 2018)",
}
_NOTES = {
    1: "Table 2 prints means of path length, processing time and smoothness per N; "
    "convergence iterations are not printed for terrain #1. N is IMPSO's swarm size; for "
    "the OMPL planners a block only sets the time budget (IMPSO's mean time at that N); each "
    "block's OMPL runs have their own seeds (derived from --seed and the block).",
    2: "Table 3 prints path length and convergence iterations (stop criterion 'Target "
    "reached'); no times, no smoothness, no population.",
    3: "Table 4 prints population, path length and runs (20 for both rows, against section "
    "4's 50); the convergence (17 iterations) is from Sect. 4.3's text.",
    4: "Table 5 prints population, path length and convergence iterations.",
}
_INTRO = (
    "**Read this first.** *ours* = measured here on the **reconstructed** maps "
    "(`worlds/terrain*.toml`, `worlds/README.md`); *printed* = the paper's numbers on its own "
    "maps (MATLAB, `compare/paper_numbers.toml`, with table references). The maps differ, so "
    "ours and printed are **not like-for-like**; the honest yardstick is each map's exact "
    "optimum L* and our gap to it. The paper's comparators that OMPL lacks (A*, Dijkstra, "
    "dynamic programming, the paper's PSO, ABC, ABC-EP, GA-PSO, Advance PSO, FACO) appear "
    "as printed rows only. RRT* is ours only (not in the paper)."
)
_COLUMNS = (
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
    "- *printed*: the paper's number (`compare/paper_numbers.toml`); — = not printed.",
)


def _terrain_section(p: Protocol, terrain: int) -> list[str]:
    lines = [f"## {_TITLES[terrain]}", "", _NOTES[terrain], ""]
    for g in (g for g in p.groups if g.terrain == terrain):
        means = ", ".join(
            f"N = {n}: {p.impso_means[g.label].get(n, math.nan):.3f} s" for n in g.swarm_sizes
        )
        lines.append(
            f"OMPL planners' time budget on `{g.label}`: **{p.budgets[g.label]:.2f} s** "
            f"(IMPSO's mean processing time here: {means}).  "
        )
    info = p.study.infos[terrain][1]
    lines.append(
        f"Exact optimum of the reconstructed map: {info.optimal_lower:.4f} <= L* <= "
        f"{info.optimal_upper:.4f}."
    )
    return [*lines, "", _terrain_table(p, terrain), ""]


def report(p: Protocol) -> str:
    """The markdown report of one run of the protocol."""
    s = p.study
    out = [
        *s.header(),
        f"Protocol: {s.args.runs} runs per planner and map, IMPSO {s.args.iterations} iterations "
        f"(time limit {s.args.impso_time:g} s) (section 4: {pn.RUNS} runs, {pn.ITERATIONS} "
        f"iterations), seed {s.args.seed}, every planner's exact solution smoothed by the "
        f"`{study.SMOOTHER}` smoother.  ",
        f"IMPSO's other parameters (the defaults of `IMPSOParams`): {impso_defaults_text()}.",
        "",
        _INTRO,
        "",
        "## Exact optimum of each map",
        "",
        _optimum_table(p),
        "",
    ]
    for terrain in sorted({g.terrain for g in p.groups}):
        out += _terrain_section(p, terrain)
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
        *_COLUMNS,
        "",
        "## Files",
        "",
        "- `paper.db`: OMPL benchmark database of every run (`compare.benchdb`); `logs/`: "
        "OMPL's logs; `runs.csv`: one row per run.",
    ]
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------------------------
# Entry point.


def _options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ompl-time",
        type=seconds,
        metavar="SECONDS",
        help="fixed time budget of the OMPL planners (default: IMPSO's mean time per map)",
    )


SPEC = study.Spec(
    name="paper",
    title="The paper's protocol on the reconstructed terrains",
    description="Run the paper's protocol (section 4) on the reconstructed terrains with "
    "IMPSO, PRM, RRT and RRT*; write tables shaped like Tables 2-5 next to the paper's "
    "printed numbers.",
    defaults={"runs": pn.RUNS, "iterations": pn.ITERATIONS},
    quick={"runs": 2, "iterations": 10},
    options=_options,
)


def _budgets(s: study.Study, groups: Sequence[Group], data: Mapping[str, Runs]) -> Protocol:
    """IMPSO's mean time per group and N, and the OMPL planners' budget per group."""
    p = Protocol(s, list(groups), {}, {}, {})
    for g in groups:
        runs = {n: data.get(g.label, {}).get(_impso(n, s.args.iterations)) for n in g.swarm_sizes}
        means = {n: mean(r["time"]) if r else math.nan for n, r in runs.items()}
        finite = [m for m in means.values() if math.isfinite(m)]
        p.impso_means[g.label] = means
        fixed = s.args.ompl_time
        p.budgets[g.label] = float(fixed) if fixed else _budget(max(finite, default=1.0))
    return p


def run(s: study.Study) -> str:
    """IMPSO on every group, then the OMPL planners at IMPSO's time budget; the report."""
    groups = [g for g in protocol_groups() if g.terrain in s.args.terrains]
    worlds = {g.label: s.infos[g.terrain] for g in groups}

    def experiment(g: Group, planners: Sequence[str], time_limit: float, tag: str) -> Experiment:
        world, info = worlds[g.label]
        info = dataclasses.replace(info, name=g.label)
        return Experiment(world, info, tuple(planners), s.settings(time_limit), tag)

    texts = {
        g.label: [f"IMPSO:N={n},it={s.args.iterations},anytime=off" for n in g.swarm_sizes]
        for g in groups
    }
    s.sweep([experiment(g, texts[g.label], s.args.impso_time, "IMPSO") for g in groups])
    p = _budgets(s, groups, s.database())
    s.sweep([experiment(g, OMPL_PLANNERS, p.budgets[g.label], "OMPL") for g in groups])
    data = s.database()
    for g in groups:
        names = [_impso(n, s.args.iterations) for n in g.swarm_sizes]
        p.data[g.label] = data.get(g.label, {})
        s.complete(p.data[g.label], [*names, *(f"geometric_{o}" for o in OMPL_PLANNERS)], g.label)
    extra = {g.label: {"terrain": g.terrain, "time_limit": p.budgets[g.label]} for g in groups}
    s.write_csv(p.data, extra)
    return report(p)


def main(argv: Sequence[str] | None = None) -> int:
    return study.main(SPEC, run, argv)


if __name__ == "__main__":
    sys.exit(main())
