"""The ``impso-ompl`` command line, run in subprocesses: exit codes, JSON fields, messages."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(sys.executable).parent / "impso-ompl"

# A 20 x 10 room split by a wall x in [9, 11], y in [0, 8]; the only way round is over its
# top, through the 2-unit gap below y = 10. Disc radius 0.5.
WALL = """
name = "wall"
description = "One wall with a gap above it."
bounds = [0.0, 0.0, 20.0, 10.0]
robot_radius = 0.5
start = [2.0, 2.0]
goal = [18.0, 2.0]

[[rectangles]]
center = [10.0, 4.0]
size = [2.0, 8.0]
"""

# The exact optimum of WALL: tangent from the start to the circle of radius r about the wall's
# corner (9, 8), an arc, the straight top (9, 8.5)-(11, 8.5), and the mirror image. The
# tangent leaves at angle atan2(6, 7) + asin(r / d) above the horizontal (d = |corner -
# start| = sqrt(85)), and the arc turns through that same angle back to horizontal.
_D = math.sqrt(85.0)
_TURN = math.atan2(6.0, 7.0) + math.asin(0.5 / _D)
WALL_OPTIMUM = 2.0 * math.sqrt(_D**2 - 0.25) + 2.0 * 0.5 * _TURN + 2.0

# The same room with the wall across its whole height.
CLOSED = (
    WALL.replace('name = "wall"', 'name = "closed"')
    .replace("[10.0, 4.0]", "[10.0, 5.0]")
    .replace("[2.0, 8.0]", "[2.0, 10.0]")
)


def run(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(SCRIPT), *args], capture_output=True, text=True, timeout=timeout, check=False
    )


def assert_clean(proc: subprocess.CompletedProcess[str]) -> None:
    assert "Traceback" not in proc.stderr, proc.stderr
    assert "leaked" not in proc.stderr, proc.stderr


@pytest.fixture(scope="module")
def worlds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("worlds")
    files = {
        "wall": WALL,
        "closed": CLOSED,
        "syntax": WALL.replace("robot_radius = 0.5", "robot_radius = = 0.5"),
        "schema": WALL.replace("robot_radius = 0.5", "robot_radius = -0.5"),
    }
    out = {}
    for name, text in files.items():
        out[name] = root / f"{name}.toml"
        out[name].write_text(text)
    return out


@pytest.fixture(scope="module")
def planned(worlds: dict[str, Path], tmp_path_factory: pytest.TempPathFactory):
    png = tmp_path_factory.mktemp("plot") / "wall.png"
    proc = run(
        "plan", str(worlds["wall"]), "--seed", "3", "--time", "10", "--json", "--plot", str(png)
    )
    return proc, png


def test_console_script_is_installed() -> None:
    assert SCRIPT.exists(), f"{SCRIPT} missing: install the package (pip install -e .)"


def test_plan_json_reports_a_verified_near_optimal_path(planned, worlds) -> None:
    proc, png = planned
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1  # one JSON object and nothing else on stdout
    rep = json.loads(lines[0])
    assert rep["command"] == "plan" and rep["world"] == "wall" and rep["exact"] is True
    assert rep["status"] == "Exact solution" and rep["smoother"] == "hypocycloid"
    assert rep["params"] == {"seed": 3}
    assert rep["verified"] is True and rep["min_clearance"] >= -1e-9
    opt = rep["optimum"]
    assert opt["lower"] <= WALL_OPTIMUM + 1e-6 and opt["upper"] >= WALL_OPTIMUM - 1e-6
    # A valid path is never shorter than the optimum; smoothing never lengthens it.
    assert rep["length"] >= WALL_OPTIMUM - 1e-6
    assert rep["length"] <= rep["raw_length"] + 1e-9
    assert rep["gap_percent"] == pytest.approx(100 * (rep["length"] - opt["lower"]) / opt["lower"])
    path = rep["path"]
    assert path[0] == pytest.approx([2.0, 2.0]) and path[-1] == pytest.approx([18.0, 2.0])
    assert max(p[1] for p in path) >= 8.5 - 1e-6  # it went over the wall
    m = rep["metrics"]
    assert m["length"] == pytest.approx(rep["length"]) and m["collision_free"] is True
    assert m["n_vertices"] == len(path)
    assert rep["time"]["plan"] > 0.0 and rep["time"]["optimum"] > 0.0
    assert rep["plot"] == str(png) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_text_output_and_python_m(worlds) -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "impso_ompl",
            "plan",
            str(worlds["wall"]),
            "--seed",
            "4",
            "--smoother",
            "none",
            "--time",
            "10",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    for key in ("status", "length", "metrics", "verified", "gap", "time"):
        assert any(line.startswith(key) for line in proc.stdout.splitlines()), proc.stdout
    assert "collision-free" in proc.stdout and "smoother: none" in proc.stdout


def test_check_reports_summary_and_optimum(worlds) -> None:
    proc = run("check", str(worlds["wall"]), "--json")
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads(proc.stdout)
    assert rep["rectangles"] == 1 and rep["robot_radius"] == 0.5 and rep["solvable"] is True
    assert rep["bounds"] == [0.0, 0.0, 20.0, 10.0] and rep["straight_line"] == 16.0
    opt = rep["optimum"]
    assert opt["lower"] <= WALL_OPTIMUM + 1e-6 <= opt["upper"] + 2e-6
    assert opt["upper"] - opt["lower"] < 1e-2 * WALL_OPTIMUM
    text = run("check", str(worlds["wall"]))
    assert text.returncode == 0 and "valid" in text.stdout and "optimum" in text.stdout


def test_unsolvable_world_exits_1(worlds) -> None:
    check = run("check", str(worlds["closed"]), "--json")
    assert_clean(check)
    assert check.returncode == 1
    rep = json.loads(check.stdout)
    assert rep["solvable"] is False and rep["optimum"]["lower"] is None
    assert "closed" in rep["optimum"]["reason"]
    plan = run("plan", str(worlds["closed"]), "--seed", "1", "--time", "1", "--json")
    assert_clean(plan)
    assert plan.returncode == 1, plan.stderr
    rep = json.loads(plan.stdout)
    assert rep["exact"] is False and rep["gap_percent"] is None


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("plan", "{missing}"), "no such world file"),
        (("check", "{missing}"), "no such world file"),
        (("plan", "{syntax}"), "invalid TOML"),
        (("check", "{schema}"), "robot_radius"),
        (("plan", "{wall}", "--param", "swarm_size=-3"), "swarm_size"),
        (("plan", "{wall}", "--param", "no_such_parameter=1"), "no_such_parameter"),
        (("plan", "{wall}", "--param", "oops"), "key=value"),
        (("plan", "{wall}", "--plot", "out.txt"), ".txt"),
        (("plan", "{wall}", "--seed", "1", "--param", "seed=2"), "seed"),
        (("plan", "{wall}", "--smoother", "bezier"), "invalid choice"),
        (("plan", "{wall}", "--time", "0"), "--time"),
        (("frobnicate",), "invalid choice"),
    ],
)
def test_bad_input_exits_2_with_one_line(worlds, tmp_path, args, needle) -> None:
    names = {k: str(v) for k, v in worlds.items()} | {"missing": str(tmp_path / "nope.toml")}
    proc = run(*(a.format(**names) for a in args))
    assert_clean(proc)
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert needle in proc.stderr
    assert proc.stdout == ""
    if not any(a in ("--smoother", "--time", "frobnicate") for a in args):  # not argparse
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_param_values_take_the_type_of_their_default() -> None:
    from impso_ompl.cli import UsageError, parse_params

    got = parse_params(
        ["swarm_size=30", "vrs=off", "p_a=0.1,0.2,0.3,0.4", "eta1=2", "init=mixed", "zz=1,2"]
    )
    assert got == {
        "swarm_size": 30,
        "vrs": False,
        "p_a": (0.1, 0.2, 0.3, 0.4),
        "eta1": 2.0,
        "init": "mixed",
        "zz": (1, 2),  # unknown to the table: left for the planner to reject
    }
    assert isinstance(got["eta1"], float) and type(got["swarm_size"]) is int
    for bad, needle in (("swarm_size=abc", "swarm_size"), ("vrs=maybe", "vrs"), ("=3", "key")):
        with pytest.raises(UsageError, match=needle):
            parse_params([bad])


# ---------------------------------------------------------------------------------------------
# ROS map worlds and the bounded optimum.

ROOT = Path(__file__).resolve().parents[1]
WAREHOUSE = ROOT / "worlds" / "warehouse.toml"


def test_plan_on_a_map_world_prints_the_plan_first(tmp_path) -> None:
    png = tmp_path / "warehouse.png"
    proc = run("plan", str(WAREHOUSE), "--seed", "1", "--plot", str(png))
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    keys = [line.split()[0] for line in proc.stdout.splitlines()]
    # The plan (status, length, metrics, verdict, times) before the optional parts.
    assert keys == ["world", "planner", "status", "length", "metrics", "verified", "time",
                    "plot", "gap"]  # fmt: skip
    assert "23 rectangles" in proc.stdout.splitlines()[0]
    assert "% vs optimum [" in proc.stdout and png.read_bytes()[:4] == b"\x89PNG"
    rep = json.loads(run("plan", str(WAREHOUSE), "--seed", "1", "--json").stdout)
    assert rep["verified"] is True and rep["rectangles"] == 23 and rep["exact"] is True
    assert rep["source"].startswith("map ") and "warehouse.yaml" in rep["source"]
    assert rep["optimum"]["status"] == "ok" and rep["optimum"]["budget"] == 5.0
    assert rep["length"] >= rep["optimum"]["lower"] and rep["time"]["load"] > 0.0


def test_optimum_options_and_one_line_outcomes(worlds) -> None:
    skipped = run("plan", str(worlds["wall"]), "--seed", "3", "--no-optimum", "--json")
    assert_clean(skipped)
    rep = json.loads(skipped.stdout)
    assert skipped.returncode == 0 and rep["verified"] is True
    assert rep["optimum"]["status"] == "skipped" and rep["gap_percent"] is None
    assert rep["time"]["optimum"] is None
    late = run("plan", str(worlds["wall"]), "--seed", "3", "--optimum-time", "0.001")
    assert_clean(late)
    assert late.returncode == 0 and late.stdout.splitlines()[-1] == (
        "gap        n/a: optimum timeout: not computed within the 0.001 s budget "
        "(--optimum-time SECONDS or --optimum to wait longer)"
    )
    check = run("check", str(worlds["wall"]), "--optimum-time", "0.001", "--json")
    rep = json.loads(check.stdout)
    assert check.returncode == 0 and rep["solvable"] is None
    assert rep["optimum"]["status"] == "timeout" and rep["optimum"]["lower"] is None
    full = run("check", str(worlds["wall"]), "--optimum")
    assert full.returncode == 0 and full.stdout.splitlines()[-1].startswith("optimum    lower ")
    both = run("check", str(worlds["wall"]), "--optimum", "--no-optimum")
    assert both.returncode == 2 and "not allowed with" in both.stderr


def test_check_on_a_map_world_names_the_map(tmp_path) -> None:
    proc = run("check", str(ROOT / "worlds" / "office.toml"))
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("world      office (") and ": valid (loaded in " in lines[0]
    assert any(line.startswith("source     map ") and "office.yaml" in line for line in lines)
    assert "obstacles  31 rectangles (0 rotated)" in lines
    assert lines[-1].startswith("optimum    lower ")


@pytest.mark.parametrize(
    ("toml", "yaml", "needle"),
    [
        ("map = 'absent.yaml'", None, "absent.yaml: no such map YAML file"),
        ("map = 'm.yaml'", "resolution: -1", "m.yaml: resolution: must be > 0"),
        ("map = 'm.yaml'", "image: nothing.pgm", "m.yaml: image: no such image file"),
        ("map = 'm.yaml'", "free_thresh: 0.9", "m.yaml: free_thresh: must be smaller than"),
        ("map = 'm.yaml'\nbounds = [0, 0, 1, 1]", None, "bounds: must be absent"),
        # The map shifted 3 m left: the goal (16, 13.5) lands in the unexplored corner.
        ("map = 'm.yaml'", "origin: [-3.0, 0.0, 0.0]", "goal: lies in blocked cell (row 14"),
    ],
    ids=["no yaml", "resolution", "no image", "thresholds", "bounds too", "goal blocked"],
)
def test_bad_map_input_exits_2_with_one_line(tmp_path, toml, yaml, needle) -> None:
    image = ROOT / "worlds" / "warehouse.pgm"
    lines = dict(line.split(": ", 1) for line in (ROOT / "worlds" / "warehouse.yaml")
                 .read_text().splitlines())  # fmt: skip
    lines["image"] = str(image)
    if yaml is not None:
        key, value = yaml.split(": ", 1)
        lines[key] = value
    (tmp_path / "m.yaml").write_text("".join(f"{k}: {v}\n" for k, v in lines.items()))
    world = tmp_path / "w.toml"
    world.write_text(f"{toml}\nrobot_radius = 0.25\nstart = [3.5, 13.5]\ngoal = [16.0, 13.5]\n")
    for command in ("plan", "check"):
        proc = run(command, str(world))
        assert_clean(proc)
        assert proc.returncode == 2 and proc.stdout == "", (proc.stdout, proc.stderr)
        assert len(proc.stderr.strip().splitlines()) == 1 and needle in proc.stderr


def test_bench_runs_on_a_map_world(tmp_path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "compare.bench", str(WAREHOUSE), "--planners", "IMPSO",
         "--runs", "1", "--time", "1", "--no-plot", "--no-progress", "--out", str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    assert "warehouse" in proc.stdout and "1/1" in proc.stdout
    assert (tmp_path / "benchmark.db").stat().st_size > 0
