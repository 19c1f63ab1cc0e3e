"""compare.paper / compare.ablation in quick mode, and the paper's printed numbers as data.

Both scripts run once, as users run them (``python -m ...``, in a scratch directory, both at
the same time), with one run per configuration and 10 IMPSO iterations; the tests then read
the markdown tables, the CSV and the database they wrote. The expected values come from
``compare.paper_numbers`` (printed cells), from ``impso_ompl.optimal.shortest_path`` (every
length is at least the map's optimum lower bound) and from invariants (the smoother never
lengthens a path, a rate lies in [0, 1], the "no hypocycloid" row reuses the full runs).
"""

from __future__ import annotations

import csv
import math
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from compare import paper_numbers as pn
from compare.ablation import CLAIMS, VARIANTS, compare_paired, sign_test
from compare.benchdb import PlannerResults, read_results
from compare.paper import OMPL_PLANNERS, protocol_groups
from compare.study import planner_runs
from impso_ompl.metrics import improvement

ROOT = Path(__file__).resolve().parents[1]
DASH = "—"


# ---------------------------------------------------------------------------------------------
# Running the scripts once.


@pytest.fixture(scope="module")
def outputs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Path]]:
    base = tmp_path_factory.mktemp("paper_ablation")
    commands = {
        "paper": ["compare.paper", "--quick", "--runs", "1", "--jobs", "0", "--ompl-time", "0.02"],
        "ablation": ["compare.ablation", "--quick", "--runs", "1", "--jobs", "0"],
    }
    procs = {}
    for name, args in commands.items():
        out = base / name
        procs[name] = subprocess.Popen(
            [sys.executable, "-m", *args, "--out", str(out)],
            cwd=base,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
    for name, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, f"{name}: exit {proc.returncode}\n{stderr[-3000:]}"
        assert stdout.startswith("# "), f"{name}: the report is printed on stdout"
    yield {name: base / name for name in commands}


@pytest.fixture(scope="module")
def optimum_lower() -> dict[int, float]:
    from impso_ompl.optimal import shortest_path
    from impso_ompl.world import load_world

    return {
        t: float(shortest_path(load_world(ROOT / "worlds" / f"terrain{t}.toml")).lower)
        for t in (1, 2, 3, 4)
    }


# ---------------------------------------------------------------------------------------------
# Markdown helpers.


def tables(markdown: str) -> list[tuple[list[str], list[list[str]]]]:
    """Every markdown table of ``markdown`` as (header, rows) of stripped cells."""
    found = []
    block: list[str] = []
    for line in [*markdown.splitlines(), ""]:
        if line.startswith("|"):
            block.append(line)
            continue
        if block:
            cells = [[c.strip() for c in row.strip().strip("|").split("|")] for row in block]
            assert set(block[1].replace("|", "")) == {"-"}, f"no separator row: {block[1]}"
            found.append((cells[0], cells[2:]))
            block = []
    return found


def number(cell: str) -> float | None:
    """The first number of a cell; None for the dash; NaN for a printed NaN."""
    if cell == DASH:
        return None
    if cell == "NaN":
        return math.nan
    match = re.match(r"-?\d+(\.\d+)?", cell)
    assert match, f"cell {cell!r} does not start with a number"
    return float(match.group(0))


def table_with(markdown: str, first: str, contains: str) -> tuple[list[str], list[list[str]]]:
    hits = [t for t in tables(markdown) if t[0][0] == first and any(contains in c for c in t[0])]
    assert hits, f"no table whose header starts with {first!r} and has {contains!r}"
    return hits[0]


def section(markdown: str, title_start: str) -> str:
    parts = markdown.split("\n## ")
    hits = [p for p in parts if p.startswith(title_start)]
    assert len(hits) == 1, f"expected one section starting {title_start!r}, got {len(hits)}"
    return hits[0]


# ---------------------------------------------------------------------------------------------
# The paper's printed numbers.


#: Every number of the former ``compare/paper_numbers.py`` (commit 82ea1cd, before the numbers
#: moved to ``compare/paper_numbers.toml``), as (terrain, method, quantity, N, value, reference).
NAN = math.nan


def _rows(table: dict[str, list[float]]) -> dict[str, tuple[float, ...]]:
    return {method: tuple(float(v) for v in values) for method, values in table.items()}


# The data file's tables as Python values (Table 2's NaN smoothness of RRT is math.nan).
TABLE2 = {int(n[1:]): _rows(rows) for n, rows in pn.DATA["table2"]["rows"].items()}
TABLE3, TABLE4, TABLE5 = (_rows(pn.DATA[f"table{k}"]["rows"]) for k in (3, 4, 5))
CLAIMED_IMPROVEMENTS = {  # name -> (claimed %, conventional, proposed, reference)
    name: (c["claimed"], c["conventional"], c["proposed"], c["ref"])
    for name, c in pn.DATA["claimed_improvements"].items()
}
NOT_IN_OMPL = tuple(pn.DATA["ompl"]["not_in_ompl"])  # the paper's planners OMPL lacks
_TABLE2 = {  # N -> method -> (length, time, smoothness)
    40: {"RRT": (237.52, 59.44, NAN), "Dynamic programming": (197.09, 124.73, 2.7949),
         "A-star": (193.74, 98.65, 2.3746), "Dijkstra": (193.74, 104.30, 2.3746),
         "PRM": (174.12, 2.20, 1.6244), "PSO": (168.82, 38.41, 1.2027),
         "ABC": (128.81, 34.11, 1.3182), "ABC-EP": (124.05, 29.07, 1.1031),
         "Proposed IMPSO": (112.59, 14.07, 0.8391)},
    80: {"RRT": (255.17, 67.31, NAN), "Dynamic programming": (166.96, 143.81, 2.6718),
         "A-star": (156.63, 110.11, 2.2743), "Dijkstra": (156.63, 115.02, 2.2743),
         "PRM": (146.07, 3.53, 1.5702), "PSO": (143.48, 41.97, 1.1232),
         "ABC": (130.18, 35.19, 1.3702), "ABC-EP": (125.82, 30.20, 1.1488),
         "Proposed IMPSO": (111.14, 17.82, 0.8835)},
    120: {"RRT": (264.34, 71.85, NAN), "Dynamic programming": (148.04, 160.90, 2.6182),
          "A-star": (139.19, 122.59, 2.1963), "Dijkstra": (139.19, 128.67, 2.1963),
          "PRM": (132.38, 5.75, 1.5562), "PSO": (128.64, 43.66, 1.1022),
          "ABC": (132.91, 37.90, 1.4290), "ABC-EP": (125.99, 31.78, 1.1921),
          "Proposed IMPSO": (107.50, 22.68, 0.8527)},
    160: {"RRT": (285.10, 80.21, NAN), "Dynamic programming": (139.19, 193.36, 2.5790),
          "A-star": (131.23, 133.61, 2.1005), "Dijkstra": (131.23, 141.25, 2.1005),
          "PRM": (121.07, 6.01, 1.5151), "PSO": (117.73, 48.98, 1.0918),
          "ABC": (132.91, 41.52, 1.4521), "ABC-EP": (127.09, 34.16, 1.2305),
          "Proposed IMPSO": (106.74, 23.97, 0.7739)},
}  # fmt: skip
PAPER_NUMBERS = [
    *(
        (1, method, quantity, n, value, f"Table 2, N = {n}")
        for n, rows in _TABLE2.items()
        for method, values in rows.items()
        for quantity, value in zip(("length", "time", "smoothness"), values, strict=True)
    ),
    (2, "GA-PSO", "length", None, 76.94, "Table 3"),
    (2, "GA-PSO", "convergence", None, 90.0, "Table 3"),
    (2, "Proposed IMPSO", "length", None, 72.18, "Table 3"),
    (2, "Proposed IMPSO", "convergence", None, 21.0, "Table 3"),
    (3, "Advance PSO", "population", None, 80.0, "Table 4"),
    (3, "Advance PSO", "length", None, 659.8, "Table 4"),
    (3, "Advance PSO", "runs", None, 20.0, "Table 4"),
    (3, "Proposed IMPSO", "population", None, 80.0, "Table 4"),
    (3, "Proposed IMPSO", "length", None, 543.71, "Table 4"),
    (3, "Proposed IMPSO", "runs", None, 20.0, "Table 4"),
    (3, "Proposed IMPSO", "convergence", None, 17.0, "Sect. 4.3 text (Fig. 13b)"),
    (4, "FACO", "population", None, 50.0, "Table 5"),
    (4, "FACO", "length", None, 29.3848, "Table 5"),
    (4, "FACO", "convergence", None, 23.0, "Table 5"),
    (4, "Proposed IMPSO", "population", None, 50.0, "Table 5"),
    (4, "Proposed IMPSO", "length", None, 27.9647, "Table 5"),
    (4, "Proposed IMPSO", "convergence", None, 19.0, "Table 5"),
]


def test_every_number_of_the_paper_is_in_the_data_file() -> None:
    for terrain, method, quantity, n, value, ref in PAPER_NUMBERS:
        got = pn.printed(terrain, method, quantity, n)
        assert got.ref == ref, (terrain, method, quantity, n)
        assert got.value == value or (math.isnan(got.value) and math.isnan(value)), got
    assert pn.TABLE2_METHODS == tuple(_TABLE2[40])
    assert all(tuple(TABLE2[n]) == pn.TABLE2_METHODS for n in TABLE2)
    assert (pn.RUNS, pn.ITERATIONS) == (50, 100)
    assert pn.POPULATION_TEXT == {1: (40, 80, 120, 160), 2: (50,), 3: (15,), 4: (15,)}
    assert pn.POPULATION_TABLE == {3: 80, 4: 50}
    claimed = {name: c[:3] for name, c in CLAIMED_IMPROVEMENTS.items()}
    assert claimed == {
        "length vs GA-PSO": (6.18, 76.94, 72.18),
        "length vs Advance PSO": (17.59, 659.8, 543.71),
        "length vs FACO": (4.83, 29.3848, 27.9647),
        "convergence vs GA-PSO": (76.66, 90.0, 21.0),
        "convergence vs FACO": (17.39, 23.0, 19.0),
    }
    assert len(pn.INCONSISTENCIES) == 6 and all("." in text for text in pn.INCONSISTENCIES)


def test_claimed_improvements_follow_from_the_printed_numbers_by_eq3() -> None:
    for name, (claimed, conventional, proposed, _ref) in CLAIMED_IMPROVEMENTS.items():
        value = improvement(conventional, proposed)
        # The paper truncates to two decimals (6.1866 -> 6.18).
        assert math.floor(value * 100.0 + 1e-9) / 100.0 == pytest.approx(claimed), name


def test_printed_returns_every_table_cell_and_refuses_unprinted_ones() -> None:
    for n, methods in TABLE2.items():
        assert tuple(methods) == pn.TABLE2_METHODS
        for method, (length, seconds, smooth) in methods.items():
            assert pn.printed(1, method, "length", n).value == length
            assert pn.printed(1, method, "time", n).value == seconds
            got = pn.printed(1, method, "smoothness", n).value
            assert got == smooth or (math.isnan(got) and math.isnan(smooth))
            assert pn.printed(1, method, "time", n).ref == f"Table 2, N = {n}"
    assert pn.printed(2, "GA-PSO", "convergence").value == TABLE3["GA-PSO"][1]
    assert pn.printed(3, "Proposed IMPSO", "population").value == pn.POPULATION_TABLE[3]
    assert pn.printed(4, "Proposed IMPSO", "population").value == pn.POPULATION_TABLE[4]
    assert pn.printed(3, "Proposed IMPSO", "convergence").ref.startswith("Sect. 4.3")
    for terrain, method, quantity in ((2, "Proposed IMPSO", "time"), (3, "Advance PSO", "time")):
        with pytest.raises(KeyError, match=f"terrain #{terrain}"):
            pn.printed(terrain, method, quantity)
    with pytest.raises(KeyError, match="N = 50"):
        pn.printed(1, "PRM", "length", 50)
    with pytest.raises(ValueError, match="quantity"):
        pn.printed(1, "PRM", "energy", 40)


def test_the_paper_comparators_without_ompl_counterpart_are_all_listed() -> None:
    in_tables = set(pn.TABLE2_METHODS) | set(TABLE3) | set(TABLE4) | set(TABLE5)
    assert in_tables - {"Proposed IMPSO"} == set(NOT_IN_OMPL) | set(pn.OMPL_COUNTERPART)
    assert not set(NOT_IN_OMPL) & set(pn.OMPL_COUNTERPART)


# ---------------------------------------------------------------------------------------------
# Pure helpers.


def test_sign_test_matches_the_binomial_tail() -> None:
    assert sign_test(3, 0) == pytest.approx(1 / 8)
    assert sign_test(0, 0) == 1.0
    assert sign_test(2, 2) == pytest.approx(11 / 16)  # P(X >= 2), X ~ B(4, 1/2)
    for n in (1, 5, 12):
        for k in range(1, n + 1):  # P(X >= k) + P(X <= k - 1) = 1 and P(X <= j) = P(X >= n - j)
            assert sign_test(k, n - k) + sign_test(n - k + 1, k - 1) == pytest.approx(1.0)


def test_compare_paired_counts_failures_as_worse_and_drops_ties() -> None:
    a = np.array([1.0, 2.0, np.nan, np.nan, 5.0, 3.0])
    b = np.array([2.0, 2.0, 1.0, np.nan, np.nan, 1.0])
    c = compare_paired(a, b)
    # pairs: a better, tie, a failed, both failed (tie), b failed, b better
    assert (c.wins, c.losses) == (2, 2)
    assert c.median_a == pytest.approx(2.5) and c.median_b == pytest.approx(1.5)
    assert c.p_better == pytest.approx(sign_test(2, 2))
    with pytest.raises(ValueError, match="shapes"):
        compare_paired(a, b[:2])


def test_planner_runs_gaps_against_the_lower_bound_and_blanks_failed_runs() -> None:
    runs = {
        "solved": np.array([1.0, 0.0, 1.0]),
        "time": np.array([0.5, 0.7, 0.6]),
        "raw_length": np.array([110.0, 150.0, 120.0]),
        "smoothed_length": np.array([105.0, 140.0, 120.0]),
        "convergence_iteration": np.array([3.0, 9.0, 4.0]),
    }
    got = planner_runs(PlannerResults("geometric_X", runs, []), 100.0)
    np.testing.assert_allclose(got["gap_percent"], [5.0, np.nan, 20.0])
    np.testing.assert_allclose(got["raw_gap_percent"], [10.0, np.nan, 20.0])
    np.testing.assert_allclose(got["time"], runs["time"])  # kept for failed runs too
    np.testing.assert_allclose(got["convergence_iteration"], [3.0, 9.0, 4.0])
    assert np.isnan(got["turning_angle_max"]).all()  # column absent from the database


def test_bad_arguments_name_the_option(capsys: pytest.CaptureFixture[str]) -> None:
    from compare import ablation, paper

    for main, args, option in (
        (paper.main, ["--terrains", "5"], "--terrains"),
        (paper.main, ["--ompl-time", "-1"], "--ompl-time"),
        (paper.main, ["--iterations", "0"], "--iterations"),
        (ablation.main, ["--swarm-size", "0"], "--swarm-size"),
        (ablation.main, ["--runs", "0"], "runs"),
        (ablation.main, ["--impso-time", "0"], "--impso-time"),
    ):
        with pytest.raises(SystemExit) as info:
            main(args)
        assert info.value.code == 2, args
        assert option in capsys.readouterr().err, args


# ---------------------------------------------------------------------------------------------
# compare.paper --quick.


def _check_ours(header: list[str], row: list[str], lower: float) -> None:
    col = {name: k for k, name in enumerate(header)}
    success = number(row[col["success (ours)"]])
    assert success is not None and 0.0 <= success <= 1.0, row
    raw = number(row[col["length raw (ours)"]])
    smooth = number(row[col["length smoothed ± sd (ours)"]])
    if success == 0.0:
        assert raw is None and smooth is None
        return
    assert raw is not None and smooth is not None
    assert smooth >= lower - 1e-6 and raw >= lower - 1e-6, (row, lower)
    assert smooth <= raw + 1e-2, row  # the smoother never lengthens (cells are rounded)
    gap = number(row[col["gap % to L* (ours)"]])
    assert gap is not None and gap >= 0.0
    # the mean gap is linear in the mean length; both cells are rounded to 2 decimals
    assert gap == pytest.approx(100.0 * (smooth - lower) / lower, abs=0.5 / lower + 0.005 + 1e-9)
    for name in ("time s (ours)", "turn sum raw rad (ours)", "max turn smoothed rad (ours)"):
        value = number(row[col[name]])
        assert value is not None and value >= 0.0, (name, row)
    max_turn = number(row[col["max turn smoothed rad (ours)"]])
    assert max_turn is not None and max_turn <= math.pi + 1e-3


def _check_printed(header: list[str], row: list[str], terrain: int, method: str, n: int | None):
    col = {name: k for k, name in enumerate(header)}
    for name, quantity in (
        ("length (printed)", "length"),
        ("time s (printed)", "time"),
        ("smoothness rad (printed)", "smoothness"),
        ("conv. it. (printed)", "convergence"),
    ):
        try:
            expected: float | None = pn.printed(terrain, method, quantity, n).value
        except KeyError:
            expected = None
        got = number(row[col[name]])
        if expected is None:
            assert got is None, (name, row)
        elif math.isnan(expected):
            assert got is not None and math.isnan(got), (name, row)
        else:
            assert got == expected, (name, row)


def test_paper_terrain1_table_is_shaped_like_table2(outputs, optimum_lower) -> None:
    md = (outputs["paper"] / "paper.md").read_text(encoding="utf-8")
    header, rows = table_with(section(md, "Terrain #1"), "N (Table 2 block)", "length (printed)")
    assert "length smoothed ± sd (ours)" in header and "turn sum smoothed rad (ours)" in header
    col = {name: k for k, name in enumerate(header)}
    expected = [(n, m) for n in TABLE2 for m in (*pn.TABLE2_METHODS, "RRT*")]
    assert [(int(r[0]), r[col["method"]]) for r in rows] == expected
    for row in rows:
        n, method = int(row[0]), row[col["method"]]
        if method in NOT_IN_OMPL:
            assert row[col["rows"]].startswith("printed only")
            assert row[col["success (ours)"]] == DASH
        else:
            _check_ours(header, row, optimum_lower[1])
        if method == "RRT*":
            assert row[col["length (printed)"]] == DASH
        else:
            _check_printed(header, row, 1, method, n)
        if method == "Proposed IMPSO":
            assert int(row[col["N (ours)"]]) == n
            conv = number(row[col["conv. it. (ours)"]])
            assert conv is not None and conv >= 0.0


@pytest.mark.parametrize(
    ("terrain", "comparator"), [(2, "GA-PSO"), (3, "Advance PSO"), (4, "FACO")]
)
def test_paper_terrain_tables_are_shaped_like_tables_3_to_5(
    outputs, optimum_lower, terrain: int, comparator: str
) -> None:
    md = (outputs["paper"] / "paper.md").read_text(encoding="utf-8")
    header, rows = table_with(section(md, f"Terrain #{terrain}"), "method", "length (printed)")
    col = {name: k for k, name in enumerate(header)}
    group = next(g for g in protocol_groups() if g.terrain == terrain)
    methods = [r[col["method"]] for r in rows]
    impso_rows = ["Proposed IMPSO"] * len(group.swarm_sizes)
    assert methods == [comparator, *impso_rows, "PRM", "RRT", "RRT*"]
    assert [int(r[col["N (ours)"]]) for r in rows if r[0] == "Proposed IMPSO"] == list(
        group.swarm_sizes
    )
    for row in rows:
        method = row[col["method"]]
        if method == comparator:
            assert row[col["success (ours)"]] == DASH
            _check_printed(header, row, terrain, method, None)
        elif method == "Proposed IMPSO":
            _check_ours(header, row, optimum_lower[terrain])
            _check_printed(header, row, terrain, method, None)
            printed_n = re.findall(r"\d+", row[col["N printed"]].split("(")[0])
            assert int(printed_n[0]) == pn.POPULATION_TEXT[terrain][0]
        else:
            _check_ours(header, row, optimum_lower[terrain])
            assert row[col["length (printed)"]] == DASH


def test_paper_optimum_and_improvement_tables(outputs, optimum_lower) -> None:
    md = (outputs["paper"] / "paper.md").read_text(encoding="utf-8")
    header, rows = table_with(md, "terrain", "L* lower (exact optimum)")
    col = {name: k for k, name in enumerate(header)}
    assert [r[0] for r in rows] == ["#1", "#2", "#3", "#4"]
    for k, row in enumerate(rows, start=1):
        assert number(row[col["L* lower (exact optimum)"]]) == pytest.approx(
            optimum_lower[k], abs=1e-4
        )
    header, rows = table_with(md, "terrain", "versus")
    col = {name: k for k, name in enumerate(header)}
    printed_col = next(h for h in header if h.startswith("improvement % in length (printed"))
    for row in rows:
        terrain, n, versus = int(row[0][1:]), int(row[col["IMPSO N"]]), row[col["versus"]]
        paper_method = versus if versus in NOT_IN_OMPL or versus in pn.OMPL_COUNTERPART else None
        got = number(row[col[printed_col]])
        if paper_method is None or (terrain > 1 and paper_method in pn.OMPL_COUNTERPART):
            assert got is None, row
            continue
        table_n = n if terrain == 1 else None
        expected = improvement(
            pn.printed(terrain, paper_method, "length", table_n).value,
            pn.printed(terrain, "Proposed IMPSO", "length", table_n).value,
        )
        assert got == pytest.approx(expected, abs=0.006), row


def test_paper_writes_the_runs_as_csv_and_ompl_database(outputs, optimum_lower) -> None:
    out = outputs["paper"]
    with (out / "runs.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    groups = protocol_groups()
    planners = sum(len(g.swarm_sizes) + len(OMPL_PLANNERS) for g in groups)
    assert len(rows) == planners  # one run each
    for row in rows:
        assert row["solved"] in ("0", "1")
        if row["solved"] == "1":
            lower = optimum_lower[int(row["terrain"])]
            assert float(row["raw_length"]) >= lower - 1e-9
            assert float(row["smoothed_length"]) <= float(row["raw_length"]) + 1e-9
            assert row["smoothed_collision_free"] == "1"
    experiments = {e.name: e for e in read_results(out / "paper.db")}
    assert set(experiments) == {g.label for g in groups}
    for g in groups:
        assert len(experiments[g.label].planners) == len(g.swarm_sizes) + len(OMPL_PLANNERS)


# ---------------------------------------------------------------------------------------------
# compare.ablation --quick.


def test_ablation_tables_have_every_variant_and_plausible_numbers(outputs, optimum_lower) -> None:
    md = (outputs["ablation"] / "ablation.md").read_text(encoding="utf-8")
    for terrain in (1, 2, 3, 4):
        header, rows = table_with(section(md, f"Terrain #{terrain}"), "variant", "final length")
        col = {name: k for k, name in enumerate(header)}
        assert [r[0] for r in rows] == [v.key for v in VARIANTS]
        by_key = {r[0]: r for r in rows}
        for row in rows:
            success = number(row[col["success"]])
            assert success is not None and 0.0 <= success <= 1.0
            final, raw = number(row[col["final length"]]), number(row[col["raw length"]])
            if success > 0:
                assert final is not None and raw is not None
                assert min(final, raw) >= optimum_lower[terrain] - 1e-6
                assert final <= raw + 1e-2
                assert re.fullmatch(r"\S+ \[\S+, \S+\]", row[col["final length"]])
            conv = number(row[col["conv. it."]])
            # IMPSO keeps iterating while nothing is feasible (up to the time limit)
            assert conv is not None and conv >= 0 and conv == int(conv)
        # "-hypocycloid" is the full IMPSO's runs before smoothing.
        full, unsmoothed = by_key["IMPSO"], by_key["IMPSO -hypocycloid"]
        assert unsmoothed[col["raw length"]] == full[col["raw length"]]
        assert unsmoothed[col["final length"]] == full[col["raw length"]]
        assert unsmoothed[col["conv. it."]] == full[col["conv. it."]]


def test_ablation_gives_one_verdict_per_claim(outputs) -> None:
    md = (outputs["ablation"] / "ablation.md").read_text(encoding="utf-8")
    verdicts = section(md, "Verdicts").splitlines()
    for claim in CLAIMS:
        lines = [line for line in verdicts if line.startswith(f"- **{claim.name}**")]
        assert len(lines) == 1, claim.name
        assert re.search(r"\*\*: (supported|partly supported|not supported) by this", lines[0])
        assert "sign test p = " in lines[0]
