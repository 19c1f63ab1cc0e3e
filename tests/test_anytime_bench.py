"""The anytime benchmark's pieces (``compare.anytime``) and the fair clock
(``compare.fair_clock``): statistics by hand, the world list, one task's rows, the ablation
constants, the generic 6-D setup, and the check counts measured two independent ways."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from ompl import util as ou

from compare import anytime, fair_clock
from impso_ompl.collision import CapsuleMotionValidator, DiscValidityChecker
from impso_ompl.swarm import classes, optimizer
from impso_ompl.swarm.violation import PenetrationViolation
from impso_ompl.world import load_world

ou.setLogLevel(ou.LOG_ERROR)

ROOT = Path(__file__).resolve().parents[1]
TERRAIN4 = ROOT / "worlds" / "terrain4.toml"


def _row(world: str, budget: float, gap: float, run: int = 0, planner: str = "IMPSO") -> dict:
    return {
        "kind": "clutter",
        "world": world,
        "planner": planner,
        "run": run,
        "budget": budget,
        "gap": gap,
        "solved": math.isfinite(gap),
        "checks": 10.0 * budget,
        "overshoot": 0.001,
        "wall": budget,
    }


def test_quantile_is_the_nearest_rank_and_unsolved_counts_as_largest() -> None:
    values = [3.0, 1.0, math.inf, 2.0]
    assert anytime.quantile(values, 0.5) == 2.0  # rank ceil(0.5 * 4) = 2
    assert anytime.quantile(values, 0.95) == math.inf  # rank 4
    assert anytime.quantile([5.0], 0.95) == 5.0
    assert math.isnan(anytime.quantile([], 0.5))


def test_summary_and_its_table_by_hand() -> None:
    rows = [_row("a", 1.0, g, run=i) for i, g in enumerate((0.5, 0.1, math.inf, 0.2))]
    rows.append(_row("a", 1.0, 0.3, planner="RRTstar"))
    table = anytime.summary(rows)
    cell = table[("clutter", 1.0, "IMPSO")]
    assert cell["median"] == 0.2 and cell["p95"] == math.inf
    assert cell["solved"] == 0.75 and cell["runs"] == 4.0 and cell["checks"] == 10.0
    text = anytime.summary_markdown(table)
    assert "| budget | IMPSO | RRTstar |" in text  # IMPSO first, then the others by name
    assert "| 1 s | 0.20 / inf | 0.30 / 0.30 |" in text


def test_monotone_violations_name_the_runs_whose_gap_grew() -> None:
    rows = [_row("a", b, g) for b, g in ((0.1, 3.0), (1.0, 1.0), (10.0, 1.0))]
    rows += [_row("b", b, g) for b, g in ((0.1, math.inf), (1.0, 0.5), (10.0, 0.7))]
    rows += [_row("b", 0.1, 9.0, planner="RRTstar"), _row("b", 1.0, 12.0, planner="RRTstar")]
    assert anytime.monotone_violations(rows) == ["b run 0: inf, 0.50, 0.70"]
    assert anytime.monotone_violations(rows, "RRTstar") == ["b run 0: 9.00, 12.00"]


def test_target_cells_and_the_clock_table_by_hand() -> None:
    rows = [_row("a", 1.0, g, run=i) for i, g in enumerate((0.1, 0.2))]  # IMPSO: 0.1 / 0.2
    rows += [_row("a", 1.0, g, run=i, planner="RRTstar") for i, g in enumerate((0.3, 0.15))]
    rows += [_row("a", 1.0, 9.0, planner="IMPSO[no-polish]")]  # a variant is no rival
    # IMPSO's median 0.1 <= RRT*'s 0.15 and p95 0.2 <= 0.3: no cell is worse
    assert anytime.target_cells(rows) == []
    rows.append(_row("a", 1.0, 0.01, run=2, planner="BITstar"))
    assert anytime.target_cells(rows) == ["clutter 1 s: 0.10 / 0.20 against 0.01 / 0.01"]
    for r in rows:
        r["cpu_share"] = 0.5
    text = anytime.clock_markdown(rows)
    assert "| 1 s | 10 | 10 | 10 | 10 |" in text  # median checks (10 per second of budget)
    assert "| 1 s | 1.0 / 1 |" in text and "IMPSO 0.50" in text


def test_world_specs_give_each_kind_its_count_of_distinct_worlds() -> None:
    specs = anytime.world_specs(("terrain", "clutter", "maze-like"), 2, anytime.TUNING_SEEDS)
    kinds = [s.kind for s in specs]
    assert kinds.count("terrain") == 4 and kinds.count("clutter") == kinds.count("maze-like") == 2
    for spec in specs:
        if spec.kind != "terrain":
            assert spec.seed >= anytime.TUNING_SEEDS and 30 <= spec.obstacles <= 60
            assert len(spec.load().rectangles) == spec.obstacles
    assert len({s.name for s in specs}) == len(specs)


def test_a_variant_sets_its_constants_and_puts_them_back() -> None:
    before = (optimizer.POLISH_MAX_VERTICES, classes.MAX_LANDMARKS)
    with anytime._variant("no-polish") as params:
        assert params == {} and optimizer.POLISH_MAX_VERTICES == 0
    with anytime._variant("no-swarm") as params:
        assert params == {"iterations": 0} and optimizer.IMPROVE_ITERATIONS == 0
    with pytest.raises(RuntimeError), anytime._variant("no-classes"):
        assert classes.MAX_LANDMARKS == 0
        raise RuntimeError("a failing part")
    assert (optimizer.POLISH_MAX_VERTICES, classes.MAX_LANDMARKS) == before
    assert optimizer.IMPROVE_ITERATIONS == 20


def test_a_task_gives_one_row_per_budget_with_gaps_to_the_optimum() -> None:
    spec = anytime.WorldSpec("terrain", "terrain4", file=str(TERRAIN4))
    lower = anytime.optimum_lower(spec)
    assert lower == pytest.approx(27.3074, abs=1e-3)  # the exact optimum of terrain #4
    for planner in ("IMPSO", "RRTstar"):
        task = anytime.Task(spec, lower, planner, run=0, budgets=(0.05, 0.15))
        rows = anytime.run_task(task)
        assert [r["budget"] for r in rows] == [0.05, 0.15]
        for r in rows:
            assert r["planner"] == planner and r["kind"] == "terrain" and r["checks"] > 0
            assert 0.0 < r["cpu_share"] <= 1.5  # (OMPL may use a second thread: at most 2)
            if r["solved"]:  # the gap is to the exact optimum's lower bound
                assert r["length"] >= lower * (1 - 1e-9)
                assert r["gap"] == pytest.approx(100 * (r["length"] - lower) / lower)
            else:
                assert r["gap"] == math.inf
    assert anytime._seed(task) == anytime._seed(anytime.Task(spec, lower, planner, 0))
    assert anytime._seed(task) != anytime._seed(anytime.Task(spec, lower, planner, 1))


def test_the_generic_setup_is_balls_in_the_unit_cube() -> None:
    ss, calls = anytime.generic_setup(1000)
    si = ss.getSpaceInformation()
    assert si.getStateDimension() == anytime.GENERIC_DIM
    state = si.allocState()

    def valid(x: list[float]) -> bool:
        for i, v in enumerate(x):
            state[i] = v
        return bool(si.isValid(state))

    d = anytime.GENERIC_DIM
    assert not valid([0.5] * d)  # the ball on the diagonal
    assert valid([0.05] * d) and valid([0.95] * d)  # start and goal
    assert calls[0] == 3
    rows = anytime.run_generic(1000, "RRTstar", budgets=(0.05,))
    (row,) = rows
    assert row["isValid_calls"] > 0 and 0.0 < row["cpu_share"] <= 1.5
    if math.isfinite(row["length"]):  # the straight line is blocked: strictly longer
        assert row["length"] > 0.9 * math.sqrt(d)
    assert "| 0.05 s | RRTstar |" in anytime.generic_markdown(rows)


@pytest.mark.parametrize("planner", ["RRTstar", "IMPSO"])
def test_the_fair_clock_counts_the_calls_the_checkers_count(planner: str) -> None:
    methods = (DiscValidityChecker.isValid, CapsuleMotionValidator.checkMotion)
    row = fair_clock.timed_solve(load_world(TERRAIN4), planner, 0.1)
    assert (DiscValidityChecker.isValid, CapsuleMotionValidator.checkMotion) == methods
    assert "__call__" in PenetrationViolation.__dict__  # put back, not deleted
    # the timed wrappers and the checkers' own counters are independent counts
    assert row["isValid_calls"] + row["checkMotion_calls"] == row["counted"] > 0
    if planner == "IMPSO":
        assert row["segments"] > 0 and row["batch_calls"] > 0 and row["batch_share"] > 0
    else:
        assert row["segments"] == 0 and row["batch_calls"] == 0
    assert 0.0 < row["checkMotion_share"] + row["batch_share"] < 1.0


def test_binding_cost_measures_each_way() -> None:
    cost = fair_clock.binding_cost(load_world(TERRAIN4), n=200)
    assert set(cost) == {"ompl", "direct", "batch"}
    assert all(np.isfinite(v) and v > 0 for v in cost.values())
    assert cost["batch"] < cost["direct"]  # one numpy call per batch against one per motion
