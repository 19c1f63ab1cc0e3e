"""compare.bench / compare.plot: OMPL's benchmark database with the project's extra columns.

The benchmark runs as a subprocess (as users run it) on a small two-rectangle world with two
runs per planner and short time limits, on real Dask components: an embedded ``LocalCluster``
(``--jobs 2``), this process (``--jobs 0``), and a ``dask scheduler`` with two ``dask worker``
processes started here (``--scheduler``); the database is read back with sqlite3 alone.
"""

from __future__ import annotations

import io
import itertools
import math
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from compare.benchdb import EXPERIMENT_PARAMETERS, EXTRA_RUN_COLUMNS, column_name, read_sidecar
from compare.executor import SCHEDULER_ENV
from compare.experiment import BenchSettings, WorldInfo, experiment_properties, impso_seed
from compare.ompl_log import merge_logs
from compare.planners import PLANNERS_ENV, PlannerSpecError, parse_planner_list
from compare.progress import ProgressBar
from impso_ompl.plotting import _quantiles, step_matrix
from impso_ompl.world import Rectangle, World

ROOT = Path(__file__).resolve().parents[1]
#: The environment that registers tests/crash_planners.py's planners in every process.
_PATH = os.pathsep.join(filter(None, (str(ROOT / "tests"), os.environ.get("PYTHONPATH"))))
CRASH_PLANNERS = {PLANNERS_ENV: "crash_planners", "PYTHONPATH": _PATH}
SEED = 7
RUNS = 2
#: Time limit per run, s: PRM uses all of it; IMPSO's 15 iterations take < 0.05 s on an idle
#: machine and must end well within it on a loaded one (the comparisons need them whole).
TIME = 1.0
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


def _bench(
    out: Path, world: Path, *args: str, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """``python -m compare.bench`` as users run it (no timeout: the results take what they take
    on a loaded machine)."""
    base = {k: v for k, v in os.environ.items() if k != SCHEDULER_ENV}
    env = {**base, **CRASH_PLANNERS, **(env or {})}
    cmd = [sys.executable, "-m", "compare.bench", str(world), "--runs", str(RUNS)]
    cmd += ["--time", str(TIME), "--seed", str(SEED), "--out", str(out), "--no-progress", *args]
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)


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
    """An embedded LocalCluster of two workers, without figures."""
    out = tmp_path_factory.mktemp("bench2")
    proc = _bench(out, world_file, "--planners", PLANNERS, "--jobs", "2", "--no-plot")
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
    assert exp["runcount"] == RUNS and exp["timelimit"] == pytest.approx(TIME)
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
    assert "distributed." not in output and "INFO" not in output  # Dask's chatter stays off


# -- modes ----------------------------------------------------------------------------------

#: Planners whose results do not depend on the machine's speed: IMPSO (seeded per run, its
#: iterations well within the time limit) and RRT (stops at its first solution).
DETERMINISTIC = ("geometric_IMPSO[N=10,it=15,anytime=off]", "geometric_RRT")


def _deterministic_rows(db: Path) -> list[tuple[object, ...]]:
    return [
        (r["planner"], r["raw_length"], r["smoothed_length"], r["planner_seed"], r["status"])
        for r in _runs(db)
        if r["planner"] in DETERMINISTIC
    ]


def test_jobs_0_gives_the_cluster_rows(
    bench: tuple[Path, str], world_file: Path, tmp_path: Path
) -> None:
    db2, _ = bench
    proc = _bench(tmp_path, world_file, "--planners", PLANNERS, "--jobs", "0", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    assert "leaked" not in proc.stderr  # nanobind's exit noise: objects dropped before exit
    db0 = tmp_path / "benchmark.db"
    assert len(_runs(db0)) == len(_runs(db2)) == len(DB_PLANNERS) * RUNS
    assert len(_deterministic_rows(db0)) == 2 * RUNS
    assert _deterministic_rows(db0) == _deterministic_rows(db2)
    best0, best2 = read_sidecar(db0)["tiny"], read_sidecar(db2)["tiny"]
    for name in DETERMINISTIC:  # the best paths too
        np.testing.assert_array_equal(best0[name]["smoothed"], best2[name]["smoothed"])


def _wait_for_port(port: int, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
            return
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``dask scheduler`` and two ``dask worker`` processes on free ports, stopped at the end
    (even when a test fails)."""
    from distributed import Client

    dask = Path(sys.executable).with_name("dask")
    address = f"tcp://127.0.0.1:{_free_port()}"
    env = {**os.environ, **CRASH_PLANNERS}
    logs = tmp_path_factory.mktemp("dask")
    port = address.rsplit(":")[-1]
    commands = [[str(dask), "scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"]]
    worker = [str(dask), "worker", address, "--nthreads", "1", "--no-dashboard", "--name"]
    commands += [[*worker, f"w{k}"] for k in (1, 2)]
    procs = []
    try:
        for k, command in enumerate(commands):
            log = (logs / f"{k}.log").open("w")
            procs.append(
                subprocess.Popen(
                    command, cwd=ROOT, env=env, stdout=log, stderr=log, start_new_session=True
                )
            )
            if k == 0:  # the workers start once the scheduler listens
                _wait_for_port(int(port))
        with Client(address, timeout=120) as client:
            client.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for proc in procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def test_external_cluster_gives_the_same_rows(
    bench: tuple[Path, str], world_file: Path, dask_cluster: str, tmp_path: Path
) -> None:
    from distributed import Client

    db2, _ = bench
    for how, args, env in (
        ("option", ["--scheduler", dask_cluster], {}),
        ("environment", [], {SCHEDULER_ENV: dask_cluster}),
    ):
        out = tmp_path / how
        proc = _bench(out, world_file, "--planners", PLANNERS, "--no-plot", *args, env=env)
        assert proc.returncode == 0, proc.stderr
        assert f"the parts ran in the Dask cluster at {dask_cluster}" in proc.stdout, how
        db = out / "benchmark.db"
        assert len(_runs(db)) == len(DB_PLANNERS) * RUNS
        assert _deterministic_rows(db) == _deterministic_rows(db2), how
    with Client(dask_cluster) as client:  # the parts did run there
        ran = client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.task_prefixes)
    assert "call_part" in ran


def test_a_part_that_kills_its_worker_is_recorded_as_crashed(
    world_file: Path, tmp_path: Path
) -> None:
    planners = "RRT,TestSegfault,TestExit"
    proc = _bench(tmp_path, world_file, "--planners", planners, "--jobs", "2", "--no-plot")
    assert proc.returncode == 1
    assert "FAILED: 2 part(s)" in proc.stderr
    for needle in ("TestSegfault", "SIGSEGV", "TestExit", "exited with status 70", "2 attempts"):
        assert needle in proc.stderr, needle
    assert "distributed." not in proc.stderr  # Dask's own log lines stay off the terminal
    runs = _runs(tmp_path / "benchmark.db")
    (crash,) = _rows(
        tmp_path / "benchmark.db", "SELECT value FROM enums WHERE description = 'Crash'"
    )
    by_planner = {
        name: [r for r in runs if r["planner"] == name] for name in {r["planner"] for r in runs}
    }
    assert sorted(by_planner) == ["geometric_RRT", "geometric_TestExit", "geometric_TestSegfault"]
    assert [r["solved"] for r in by_planner["geometric_RRT"]] == [1] * RUNS
    for name in ("geometric_TestExit", "geometric_TestSegfault"):
        assert [(r["status"], r["solved"]) for r in by_planner[name]] == [
            (crash["value"], 0)
        ] * RUNS
    (setup,) = _rows(tmp_path / "benchmark.db", "SELECT setup FROM experiments")
    for name in ("RRT", "TestSegfault", "TestExit"):  # the crashed ones by their stand-ins
        assert f"Planner {name} specs:" in setup["setup"], name
    assert all(r["time"] is None for r in runs if r["planner"] != "geometric_RRT")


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


@pytest.mark.parametrize(
    ("module", "needle"),
    [("no_such_planner_module", "No module named"), ("json", "no attribute 'PLANNERS'")],
)
def test_a_broken_planner_registration_is_one_line_exit_2(
    world_file: Path, tmp_path: Path, module: str, needle: str
) -> None:
    result = _bench(tmp_path / "out", world_file, env={PLANNERS_ENV: module})
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and PLANNERS_ENV in lines[0] and needle in lines[0], result.stderr
    assert repr(module) in lines[0]
    assert not (tmp_path / "out").exists()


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


def _copy_of(db: Path, tmp_path: Path, *, sidecar: bool, world_file: str | None = None) -> Path:
    """``db`` copied into ``tmp_path`` (with its best-path sidecar or without it), its
    experiments' world file replaced by ``world_file`` when given."""
    import shutil

    copy = Path(shutil.copy(db, tmp_path / "copy.db"))
    if sidecar:
        shutil.copy(db.with_name("benchmark.paths.json"), tmp_path / "copy.paths.json")
    if world_file is not None:
        conn = sqlite3.connect(copy)
        conn.execute("UPDATE experiments SET world_file = ?", (world_file,))
        conn.commit()
        conn.close()
    return copy


@pytest.mark.parametrize(
    ("sidecar", "world", "needle"),
    [
        (False, None, "copy.paths.json beside the database, which is missing"),
        (True, "/nowhere/tiny.toml", "world file /nowhere/tiny.toml not found"),
    ],
)
def test_plot_names_the_figures_it_cannot_draw(
    bench: tuple[Path, str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    sidecar: bool,
    world: str | None,
    needle: str,
) -> None:
    from compare import plot

    db = _copy_of(bench[0], tmp_path, sidecar=sidecar, world_file=world)
    out = tmp_path / "plots"
    assert plot.main([str(db), "--out", str(out), "--formats", "png", "--dpi", "40"]) == 0
    (warning,) = capsys.readouterr().err.splitlines()  # one line, naming the figure and why
    assert warning.startswith("warning: not drawn: tiny_paths: ") and needle in warning
    kinds = ("time", "success", "length", "gap", "turning", "convergence")
    assert sorted(p.name for p in out.iterdir()) == sorted(f"tiny_{k}.png" for k in kinds)


def _unwritable(tmp_path: Path) -> Path:
    """A directory this process cannot write in: a read-only one, or (root writes in any) a
    directory of the read-only /sys."""
    import tempfile

    read_only = tmp_path / "read-only"
    read_only.mkdir()
    read_only.chmod(0o555)
    for candidate in (read_only, Path("/sys")):
        try:
            with tempfile.TemporaryFile(dir=candidate):
                pass
        except OSError:
            return candidate
    pytest.skip("no directory here that this process cannot write in")


#: Every compare script that writes into a directory: (module, arguments before --out).
OUT_SCRIPTS = [
    ("bench", ["tiny.toml"]),
    ("paper", []),
    ("ablation", []),
    ("plot", ["benchmark.db"]),
    ("make_worlds", []),
    ("navigate", []),
    ("executor_targets", []),
]


@pytest.mark.parametrize(("script", "before"), OUT_SCRIPTS, ids=[s for s, _b in OUT_SCRIPTS])
@pytest.mark.parametrize(
    ("case", "needle"),
    [
        ("a file", "is a file, not a directory"),
        ("under a file", "is a file, not a directory"),
        ("unwritable", "cannot write in"),
    ],
)
def test_an_unusable_out_exits_2_with_one_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    script: str,
    before: list[str],
    case: str,
    needle: str,
) -> None:
    import importlib

    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    out = {
        "a file": a_file,
        "under a file": a_file / "sub",
        "unwritable": _unwritable(tmp_path) / "out",
    }[case]
    main = importlib.import_module(f"compare.{script}").main
    with pytest.raises(SystemExit) as info:
        main([*before, "--out", str(out)])
    assert info.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()  # one line, no usage block, no traceback
    assert f"error: argument --out: {str(out)!r}" in line and needle in line, line


@pytest.mark.parametrize(
    ("value", "needle"),
    [("dir", "is a directory, not a file"), ("file/x.csv", "is a file, not a directory")],
)
def test_an_unusable_stress_csv_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str, needle: str
) -> None:
    from compare import stress

    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("x")
    with pytest.raises(SystemExit) as info:
        stress.main(["--solves", "1", "--csv", str(tmp_path / value)])
    assert info.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "error: argument --csv:" in line and needle in line, line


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


def test_merge_logs_joins_blocks_and_rejects_other_experiments(bench: tuple[Path, str]) -> None:
    db, _ = bench
    text = (db.parent / "tiny.log").read_text()
    with pytest.raises(ValueError, match="other"):
        merge_logs([text, text.replace("Experiment tiny", "Experiment other", 1)])
    merged = merge_logs([text, text], seed=3).splitlines()
    # the blocks of one planner become one entry with the runs of both
    assert f"{len(DB_PLANNERS)} planners" in merged and f"{2 * RUNS} runs per planner" in merged
    assert merged.count(f"{2 * RUNS} runs") >= len(DB_PLANNERS) and "3 is the random seed" in merged
    assert merge_logs([text]) == text  # one log merges into itself


def test_setup_text_describes_every_planner(bench: tuple[Path, str]) -> None:
    db, _ = bench
    (exp,) = _rows(db, "SELECT setup FROM experiments")
    for name in DB_PLANNERS:
        assert f"Planner {name.removeprefix('geometric_')} specs:" in exp["setup"], name


def test_ompl_statistics_script_builds_the_same_database(
    bench: tuple[Path, str], tmp_path: Path
) -> None:
    db, _ = bench
    script = Path(sys.executable).with_name("ompl_benchmark_statistics")
    other = tmp_path / "other.db"
    command = [str(script), "-d", str(other), str(db.parent / "tiny.log")]
    subprocess.run(command, check=True, capture_output=True)
    assert other.read_bytes() == db.read_bytes()


def test_unknown_optimum_is_left_out_not_written_as_nan(
    bench: tuple[Path, str], tmp_path: Path
) -> None:
    from compare.benchdb import build_database

    info = WorldInfo("/x.toml", "x", 2, 0.25, math.nan, math.nan)
    settings = BenchSettings(1, 1.0, 1)
    props = experiment_properties(info, settings)
    assert not any(name.startswith("optimal_") for name in props) and "nan" not in props.values()
    db, _ = bench
    text = (db.parent / "tiny.log").read_text()
    lines = [line for line in text.splitlines() if not line.startswith("optimal_")]
    lines = [line.replace("8 experiment properties", "6 experiment properties") for line in lines]
    unknown = tmp_path / "unknown.log"
    unknown.write_text("\n".join(lines).replace("Experiment tiny", "Experiment unknown", 1) + "\n")
    both = build_database(tmp_path / "both.db", [db.parent / "tiny.log", unknown])
    # Planner Arena's parameter filter needs one storage class per parameter column
    for name in EXPERIMENT_PARAMETERS:
        kinds = {r[0] for r in _rows(both, f"SELECT DISTINCT typeof({name}) FROM experiments")}
        assert len(kinds - {"null"}) == 1, (name, kinds)
    types = [r[0] for r in _rows(both, "SELECT typeof(optimal_lower) FROM experiments ORDER BY id")]
    assert types == ["real", "null"]


def test_progress_bar_without_terminal_prints_each_tenth() -> None:
    stream = io.StringIO()
    bar = ProgressBar(20, stream=stream)
    for _ in range(20):
        bar.advance(note="x")
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11 and lines[-1].startswith("[" + "#" * 24 + "] 20/20 runs 100%")
