"""compare.bench / compare.plot: OMPL's benchmark database with the project's extra columns.

The benchmark runs as a subprocess (as users run it) on a small two-rectangle world with two
runs per planner and short time limits; the database is read back with sqlite3 alone.
"""

from __future__ import annotations

import io
import itertools
import math
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from compare.benchdb import EXPERIMENT_PARAMETERS, EXTRA_RUN_COLUMNS, column_name, merge_logs
from compare.experiment import impso_seed
from compare.planners import TEST_PLANNERS_ENV, PlannerSpecError, parse_planner_list
from compare.plot import _quantiles, step_matrix
from compare.progress import ProgressBar
from impso_ompl.world import Rectangle, World

ROOT = Path(__file__).resolve().parents[1]
SEED = 7
RUNS = 2
IMPSO_ITERATIONS = 15
# the paper's protocol (anytime off): a fixed iteration budget, so runs repeat exactly
PLANNERS = f"IMPSO:N=10,it={IMPSO_ITERATIONS},anytime=off,RRT,PRM,TestRaise"
DB_PLANNERS = {
    f"geometric_IMPSO[N=10,it={IMPSO_ITERATIONS},anytime=off]",
    "geometric_RRT",
    "geometric_PRM",
    "geometric_TestRaise",
}
IMPSO_ONLY = {"convergence iteration INTEGER", "planner seed INTEGER"}

# OMPL's own columns (Benchmark.cpp and readBenchmarkLog of OMPL 2.0.1).
OMPL_EXPERIMENT_COLUMNS = {
    "id", "name", "totaltime", "timelimit", "memorylimit", "runcount", "version", "hostname",
    "cpuinfo", "date", "seed", "setup",
}  # fmt: skip
OMPL_RUN_COLUMNS = {
    "id", "experimentid", "plannerid", "time", "memory", "status", "solved",
    "approximate_solution", "solution_difference", "solution_length", "solution_smoothness",
    "solution_clearance", "solution_segments", "correct_solution", "valid_segment_fraction",
    "graph_states", "graph_motions",
}  # fmt: skip

# A 20 x 20 room; the straight start-goal line crosses both walls, so the optimum is longer
# than the straight line.
WORLD = World(
    name="tiny",
    description="two walls between start and goal",
    bounds=(0.0, 0.0, 20.0, 20.0),
    robot_radius=0.25,
    start=(2.0, 2.0),
    goal=(18.0, 18.0),
    rectangles=(Rectangle((7.0, 10.0), (2.0, 12.0)), Rectangle((13.0, 10.0), (2.0, 12.0))),
)


def _bench(out: Path, world: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, **{TEST_PLANNERS_ENV: "1"})
    cmd = [sys.executable, "-m", "compare.bench", str(world), "--runs", str(RUNS)]
    cmd += ["--time", "0.25", "--seed", str(SEED), "--out", str(out), "--no-progress", *args]
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)


def _rows(db: Path, sql: str, *params: object) -> list[sqlite3.Row]:
    conn = sqlite3.connect(db)
    conn.row_factory = sqlite3.Row
    try:
        return conn.execute(sql, params).fetchall()
    finally:
        conn.close()


def _runs(db: Path) -> list[sqlite3.Row]:
    return _rows(
        db,
        "SELECT plannerConfigs.name AS planner, runs.* FROM runs "
        "JOIN plannerConfigs ON plannerConfigs.id = runs.plannerid ORDER BY runs.id",
    )


@pytest.fixture(scope="module")
def world_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return WORLD.save(tmp_path_factory.mktemp("world") / "tiny.toml")


@pytest.fixture(scope="module")
def bench(world_file: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """The default isolated mode (one process per planner), without figures."""
    out = tmp_path_factory.mktemp("bench1")
    proc = _bench(out, world_file, "--planners", PLANNERS, "--jobs", "1", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    return out / "benchmark.db", proc.stdout + proc.stderr


# -- the database ---------------------------------------------------------------------------


def test_database_has_ompl_tables_and_columns(bench: tuple[Path, str]) -> None:
    db, _ = bench
    tables = {r[0] for r in _rows(db, "SELECT name FROM sqlite_master WHERE type = 'table'")}
    assert {"experiments", "plannerConfigs", "enums", "runs", "progress"} <= tables
    columns = {t: {r[1] for r in _rows(db, f"PRAGMA table_info({t})")} for t in tables}
    assert OMPL_EXPERIMENT_COLUMNS <= columns["experiments"]
    assert OMPL_RUN_COLUMNS <= columns["runs"]
    assert {"runid", "time"} <= columns["progress"]
    statuses = {r["description"] for r in _rows(db, "SELECT * FROM enums WHERE name='status'")}
    assert {"Exact solution", "Crash", "Timeout"} <= statuses


def test_one_row_per_run_per_planner(bench: tuple[Path, str]) -> None:
    db, _ = bench
    counts = {
        r[0]: r[1]
        for r in _rows(
            db,
            "SELECT p.name, COUNT(*) FROM runs JOIN "
            "plannerConfigs p ON p.id = plannerid GROUP BY p.id",
        )
    }
    assert counts == dict.fromkeys(DB_PLANNERS, RUNS)
    assert len(_rows(db, "SELECT id FROM experiments")) == 1  # one experiment per world


def test_experiment_parameters(bench: tuple[Path, str], world_file: Path) -> None:
    db, _ = bench
    (exp,) = _rows(db, "SELECT * FROM experiments")
    assert set(EXPERIMENT_PARAMETERS) <= set(exp.keys())
    assert exp["name"] == exp["world_name"] == "tiny"
    assert exp["world_file"] == str(world_file.resolve())
    assert exp["obstacles"] == 2
    assert exp["smoother"] == "hypocycloid"
    assert exp["robot_radius"] == pytest.approx(0.25)
    assert int(exp["seed"]) == exp["bench_seed"] == SEED  # OMPL's RNG got --seed
    assert exp["runcount"] == RUNS and exp["timelimit"] == pytest.approx(0.25)
    straight = math.dist(WORLD.start, WORLD.goal)
    assert straight < exp["optimal_lower"] <= exp["optimal_upper"]


def test_extra_columns_are_numeric_and_consistent(bench: tuple[Path, str]) -> None:
    db, _ = bench
    (exp,) = _rows(db, "SELECT optimal_lower FROM experiments")
    lower = exp["optimal_lower"]
    solved = [r for r in _runs(db) if r["solved"] == 1]
    assert {r["planner"] for r in solved} == DB_PLANNERS - {"geometric_TestRaise"}
    for r in solved:
        impso = r["planner"].startswith("geometric_IMPSO")
        for log_name in EXTRA_RUN_COLUMNS:
            value = r[column_name(log_name)]
            if log_name in IMPSO_ONLY and not impso:
                assert value is None, (r["planner"], log_name)
            else:
                assert isinstance(value, (int, float)), (r["planner"], log_name, value)
        # OMPL's own solution length (printed with 6 digits) is the same path as raw_length.
        assert r["raw_length"] == pytest.approx(r["solution_length"], rel=1e-5)
        assert r["smoothed_length"] <= r["raw_length"] * (1 + 1e-9)  # smoothing never lengthens
        assert r["smoothed_collision_free"] == 1
        assert r["min_clearance"] >= -1e-9
        gap = 100.0 * (r["smoothed_length"] - lower) / lower
        assert r["optimality_gap_percent"] == pytest.approx(gap, rel=1e-9, abs=1e-9)
        assert r["optimality_gap_percent"] >= -1e-6  # no valid path beats the lower bound
        assert 0.0 <= r["turning_angle_max"] <= r["turning_angle_sum"] + 1e-12
        assert r["turning_angle_max"] <= math.pi + 1e-12
        assert r["smoothing_time"] >= 0.0


def test_impso_seeds_and_convergence(bench: tuple[Path, str]) -> None:
    db, _ = bench
    impso = [r for r in _runs(db) if r["planner"].startswith("geometric_IMPSO")]
    assert [r["planner_seed"] for r in impso] == [impso_seed(SEED, k) for k in range(RUNS)]
    for r in impso:
        # Recomputed from the progress rows: the last iteration whose best is not yet within
        # 0.1 % of the final (feasible) best, 0 when every iteration is.
        rows = _rows(db, "SELECT * FROM progress WHERE runid = ? ORDER BY time", r["id"])
        final = rows[-1]["best_cost"]
        assert rows[-1]["best_violation"] == 0.0
        outside = [
            p["iterations"]
            for p in rows
            if p["best_violation"] > 0.0 or abs(p["best_cost"] - final) > 1e-3 * final
        ]
        assert r["convergence_iteration"] == (outside[-1] if outside else 0)


def test_progress_rows_for_impso(bench: tuple[Path, str]) -> None:
    db, _ = bench
    impso = [r for r in _runs(db) if r["planner"].startswith("geometric_IMPSO")]
    for r in impso:
        rows = _rows(db, "SELECT * FROM progress WHERE runid = ? ORDER BY time", r["id"])
        iterations = [p["iterations"] for p in rows]
        assert iterations == list(range(1, IMPSO_ITERATIONS + 1))
        times = [p["time"] for p in rows]
        assert all(0.0 <= t <= r["time"] for t in times)
        feasible = [p["best_cost"] for p in rows if p["best_violation"] == 0.0]
        assert feasible, "the swarm found no feasible path in the tiny world"
        assert all(b <= a + 1e-12 for a, b in itertools.pairwise(feasible))


def test_failing_planner_is_recorded_as_crashed_runs(bench: tuple[Path, str]) -> None:
    db, output = bench
    (crash,) = _rows(db, "SELECT value FROM enums WHERE name = 'status' AND description = 'Crash'")
    failing = [r for r in _runs(db) if r["planner"] == "geometric_TestRaise"]
    assert len(failing) == RUNS
    for r in failing:
        assert r["status"] == crash["value"] and r["solved"] == 0
        assert r["smoothed_length"] is None and r["optimality_gap_percent"] is None
    assert "TestRaise" in output and "CRASH" in output and "fails on purpose" in output
    assert "leaked" not in output  # nanobind's exit noise
    assert not list((db.parent / "parts").glob("*.err"))  # parts printed nothing to stderr


# -- modes ----------------------------------------------------------------------------------


def test_jobs_modes_give_the_same_rows(
    bench: tuple[Path, str], world_file: Path, tmp_path: Path
) -> None:
    db1, _ = bench
    proc = _bench(tmp_path / "j2", world_file, "--planners", PLANNERS, "--jobs", "2", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    db2 = tmp_path / "j2" / "benchmark.db"
    proc = _bench(tmp_path / "j0", world_file, "--planners", PLANNERS, "--jobs", "0", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    assert "leaked" not in proc.stderr  # nanobind's exit noise: objects dropped before exit
    db0 = tmp_path / "j0" / "benchmark.db"
    runs1, runs2, runs0 = _runs(db1), _runs(db2), _runs(db0)
    assert len(runs1) == len(runs2) == len(runs0) == len(DB_PLANNERS) * RUNS
    # Isolated parts are seeded alike whatever --jobs: IMPSO (seeded per run, iteration
    # budget within the time limit) and RRT (stops at its first solution) repeat exactly.
    for planner in ("geometric_IMPSO[N=10,it=15,anytime=off]", "geometric_RRT"):
        one = [r["raw_length"] for r in runs1 if r["planner"] == planner]
        two = [r["raw_length"] for r in runs2 if r["planner"] == planner]
        assert one == two, planner


def test_segfaulting_part_loses_only_its_runs(world_file: Path, tmp_path: Path) -> None:
    proc = _bench(
        tmp_path, world_file, "--planners", "RRT,TestSegfault", "--jobs", "2", "--no-plot"
    )
    assert proc.returncode == 1
    assert "TestSegfault" in proc.stderr and "SIGSEGV" in proc.stderr
    assert "FAILED: 1 part" in proc.stderr
    counts = {r["planner"] for r in _runs(tmp_path / "benchmark.db")}
    assert counts == {"geometric_RRT"}
    assert len(_runs(tmp_path / "benchmark.db")) == RUNS


def test_bad_planner_and_world_exit_2(
    world_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from compare import bench

    bad_world = tmp_path / "bad.toml"
    bad_world.write_text('name = "x"\nbounds = [0, 0, 1]\n', encoding="utf-8")
    cases = [
        ([str(world_file), "--planners", "Foo"], "'Foo'"),
        ([str(world_file), "--planners", "IMPSO:bogus=1"], "'bogus'"),
        ([str(world_file), "--planners", "IMPSO:N=0"], "swarm_size"),
        ([str(world_file), "--runs", "0"], "--runs"),
        ([str(bad_world)], "bad.toml"),
    ]
    for args, needle in cases:
        with pytest.raises(SystemExit) as exit_info:
            bench.main([*args, "--out", str(tmp_path / "out")])
        assert exit_info.value.code == 2, args
        assert needle in capsys.readouterr().err, args
    assert not (tmp_path / "out").exists()  # nothing ran


# -- figures --------------------------------------------------------------------------------


def test_plot_writes_every_figure(bench: tuple[Path, str], tmp_path: Path) -> None:
    from compare import plot

    db, _ = bench
    assert plot.main([str(db), "--out", str(tmp_path), "--formats", "png", "--dpi", "60"]) == 0
    kinds = ("time", "success", "length", "gap", "turning", "convergence", "paths")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"tiny_{k}.png" for k in kinds)
    for kind in kinds:
        png = tmp_path / f"tiny_{kind}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", kind
        assert png.stat().st_size > 5000, kind


# -- units ----------------------------------------------------------------------------------


def test_planner_parsing() -> None:
    specs = parse_planner_list("IMPSO:N=40,vrs=off,eta1=2.05,RRT, rrtstar")
    assert [s.base for s in specs] == ["IMPSO", "RRT", "RRTstar"]
    assert specs[0].params == {"swarm_size": 40, "vrs": False, "eta1": 2.05}
    assert parse_planner_list(["IMPSO:K=4,it=3", "IMPSO"])[0].params == {
        "waypoints": 4,
        "iterations": 3,
    }
    bad = {
        "Foo": "'Foo'",
        "IMPSO:bogus=1": "'bogus'",
        "IMPSO:N=abc": "'abc'",
        "IMPSO:N=0": "swarm_size",
        "IMPSO:vrs=maybe": "'maybe'",
        "IMPSO:seed=3": "'seed'",
        "RRT:range=2": "only IMPSO",
        "RRT,vrs=off": "'vrs=off'",
        "RRT,rrt": "repeats",
        "": "no planner",
    }
    for text, needle in bad.items():
        with pytest.raises(PlannerSpecError) as info:
            parse_planner_list(text)
        assert needle in str(info.value), (text, str(info.value))


def test_impso_seed_is_reproducible_and_distinct() -> None:
    seeds = [impso_seed(SEED, run) for run in range(200)]
    assert seeds == [impso_seed(SEED, run) for run in range(200)]
    assert len(set(seeds)) == 200
    assert all(1 <= s < 2**31 for s in seeds)
    assert impso_seed(SEED + 1, 0) != seeds[0]


def test_step_matrix_and_quantiles_by_hand() -> None:
    grid = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    series = [(np.array([1.0, 3.0]), np.array([5.0, 2.0])), (np.array([0.0]), np.array([7.0]))]
    m = step_matrix(series, grid)
    np.testing.assert_array_equal(m[0], [np.nan, 5.0, 5.0, 2.0, 2.0])
    np.testing.assert_array_equal(m[1], [7.0] * 5)
    # Unsolved (NaN) counts as +inf: column 1 is {inf, 2, 4} -> quartiles 2, 4, inf (-> NaN).
    q = _quantiles(np.array([[1.0, np.nan], [3.0, 2.0], [5.0, 4.0]]))
    np.testing.assert_array_equal(q[:, 0], [1.0, 3.0, 5.0])
    np.testing.assert_array_equal(q[:, 1], [2.0, 4.0, np.nan])


def test_merge_logs_rejects_other_experiments(bench: tuple[Path, str], tmp_path: Path) -> None:
    db, _ = bench
    log = db.parent / "tiny.log"
    other = tmp_path / "other.log"
    other.write_text(log.read_text().replace("Experiment tiny", "Experiment other", 1))
    with pytest.raises(ValueError, match="other"):
        merge_logs([log, other], tmp_path / "merged.log")
    merged = merge_logs([log, log], tmp_path / "twice.log").read_text()
    assert f"{2 * len(DB_PLANNERS)} planners" in merged.splitlines()


def test_progress_bar_without_terminal_prints_each_tenth() -> None:
    stream = io.StringIO()
    bar = ProgressBar(20, stream=stream)
    for _ in range(20):
        bar.advance(note="x")
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11 and lines[-1].startswith("[" + "#" * 24 + "] 20/20 runs 100%")
