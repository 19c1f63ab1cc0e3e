"""Memory and lifetime: resident memory over many solves, planners freed, no nanobind leaks.

Each check runs in a fresh subprocess: resident memory is per process, and nanobind reports
leaked instances only when the interpreter exits.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Largest RSS growth (MB) allowed over the 150 solves after a 50-solve warm-up, per loop.
#: Measured with the command below: +0.55 MB (SimpleSetup) and +0.70 MB (Benchmark, which
#: also keeps one result row per run); +0.12 / +0.04 MB with the default roadmap size. The
#: part that is a true leak is python-fcl's, about 32 B per fcl.CollisionObject made by
#: impso_ompl.collision, ~0.8 kB per solve. 5 MB (33 kB per solve) is 7x the largest measured
#: figure, yet fails if each solve kept a planner, its swarm history or its roadmap.
MAX_GROWTH_MB = 5.0

# the paper protocol (anytime off): every solve ends after its iterations, not at its limit
SMALL = ["--param", "swarm_size=5", "--param", "iterations=5", "--param", "anytime=off"]


def run(args: list[str], timeout: float = 180.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def assert_no_leak_report(proc: subprocess.CompletedProcess[str]) -> None:
    assert "leaked" not in proc.stderr, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]


def test_rss_growth_over_200_solves_and_planners_freed() -> None:
    proc = run(
        [
            "-m",
            "compare.memory",
            "--solves",
            "200",
            "--every",
            "25",
            "--warmup",
            "50",
            *SMALL,
            "--json",
            "--limit",
            str(MAX_GROWTH_MB),
        ]
    )
    assert_no_leak_report(proc)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rep = json.loads(proc.stdout)
    for loop in ("simplesetup", "benchmark"):
        g = rep[loop]
        assert [i for i, _ in g["samples"]] == list(range(0, 201, 25)), g["samples"]
        assert g["growth_mb"] < MAX_GROWTH_MB, (loop, g)
        assert g["planners_alive"] == 0, (loop, g)  # nothing keeps a finished planner


def test_scripts_exit_without_nanobind_leaks(tmp_path: Path) -> None:
    terrain = str(ROOT / "worlds" / "terrain2.toml")
    commands = [
        # the stress script, in this process and on an embedded Dask cluster
        [
            "-m",
            "compare.stress",
            "--solves",
            "2",
            "--per-world",
            "2",
            "--no-terrains",
            "--jobs",
            "0",
            *SMALL,
        ],
        [
            "-m",
            "compare.stress",
            "--solves",
            "4",
            "--per-world",
            "2",
            "--no-terrains",
            "--jobs",
            "2",
            *SMALL,
        ],
        # the CLI with a plot; ompl.tools.Benchmark with Python callbacks (compare.bench)
        [
            "-m",
            "impso_ompl",
            "plan",
            terrain,
            "--seed",
            "1",
            "--plot",
            str(tmp_path / "p.png"),
            *SMALL,
        ],
        [
            "-m",
            "compare.bench",
            terrain,
            "--planners",
            "IMPSO,RRTConnect",
            "--runs",
            "2",
            "--time",
            "0.5",
            "--out",
            str(tmp_path / "bench"),
            "--no-plot",
            "--no-progress",
        ],
    ]
    for cmd in commands:
        proc = run(cmd)
        assert_no_leak_report(proc)
        assert proc.returncode == 0, (cmd, proc.stdout[-2000:], proc.stderr[-2000:])
