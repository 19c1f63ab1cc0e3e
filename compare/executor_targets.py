"""The executor's measured targets: overhead per part, and the README benchmark's speed-up.

    python -m compare.executor_targets [--jobs 2] [--parts 200] [--runs 20] [--time 1]
                                       [--skip-bench] [--out DIR]

1. Overhead: ``--parts`` empty parts (a part function that returns at once, through the whole
   path: submission, OMPL reseeding, scheduling, result transfer, the client's bookkeeping) on
   an embedded cluster of ``--jobs`` workers, after a warm-up. Printed: the cluster's start
   and close, the wall time per part times the workers (what one worker slot spends on the
   machinery per part; target < 50 ms) and the round trip of one part alone.
2. The README benchmark: ``python -m compare.bench`` on the four terrains with IMPSO, PRM, RRT,
   RRTstar, ``--runs`` runs of ``--time`` s, with ``--jobs 0`` and then ``--jobs J`` in this
   session. Printed: both wall times, their ratio (target <= 0.55 with 2 workers on 2 cores)
   and the load average before and after each step.
3. Identical results: the same bench with the planners whose results do not depend on the
   machine's speed, :data:`DETERMINISTIC` (RRT, which stops at its first solution, and IMPSO
   with the paper protocol, ``anytime=off``; the default IMPSO, like PRM and RRT*, uses its
   whole time limit), with ``--jobs 0`` and ``--jobs J``, ``--runs`` runs under a time limit
   that never fires (:data:`IDENTITY_TIME`). Printed: whether every row (raw and smoothed
   length, planner seed) of the two databases is the same.
"""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from compare.executor import Executor, Part
from compare.options import Parser, out_dir, seconds

ROOT = Path(__file__).resolve().parents[1]

#: The README benchmark's planners (``compare.bench``'s default).
README_PLANNERS = "IMPSO,PRM,RRT,RRTstar"

#: Planners that stop by themselves, so that their rows do not depend on the machine's speed.
DETERMINISTIC = "IMPSO:anytime=off,RRT"

#: The identity check's time limit (s): far above what the :data:`DETERMINISTIC` planners
#: need (IMPSO's paper protocol takes about 0.2 s a run), so that it never fires, even on a
#: loaded machine; a run it cut short would end where the machine's speed says.
IDENTITY_TIME = 30.0


def empty_part() -> None:
    """A part with nothing to do."""


def rng_part() -> int:
    """A part that returns a draw of a new OMPL RNG: the same for the same part key and seed
    wherever the part runs (``compare.executor.call_part`` reseeds OMPL per part)."""
    from ompl import util as ou

    return int(ou.RNG().uniformInt(0, 2**30))


def _load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def overhead(jobs: int, parts: int) -> None:
    """Print the executor's cost per empty part on an embedded cluster of ``jobs`` workers."""
    print(f"# Overhead per part: {parts} empty parts, {jobs} workers; load {_load()}")
    t0 = time.perf_counter()
    with Executor(jobs) as ex:
        started = time.perf_counter()
        ex.run([Part(f"warm {k}", empty_part) for k in range(4 * jobs)], seed=1)
        t1 = time.perf_counter()
        ex.run([Part(f"empty {k}", empty_part) for k in range(parts)], seed=1)
        wall = time.perf_counter() - t1
        t2 = time.perf_counter()
        for k in range(20):
            ex.run([Part(f"alone {k}", empty_part)], seed=1)
        alone = (time.perf_counter() - t2) / 20
        t3 = time.perf_counter()
    closed = time.perf_counter() - t3
    print(f"cluster start {started - t0:.2f} s, close {closed:.2f} s")
    per_part = 1e3 * wall * jobs / parts
    print(f"{parts} parts in {wall:.3f} s: {per_part:.1f} ms per part and worker (target < 50 ms)")
    print(f"one part alone: {1e3 * alone:.1f} ms round trip")
    print(f"load {_load()}")


def _bench(planners: str, jobs: int, runs: int, seconds: float, out: Path) -> float:
    worlds = [str(ROOT / "worlds" / f"terrain{k}.toml") for k in range(1, 5)]
    command = [sys.executable, "-m", "compare.bench", *worlds, "--planners", planners]
    command += ["--runs", str(runs)]
    command += ["--time", str(seconds), "--jobs", str(jobs), "--out", str(out)]
    command += ["--no-plot", "--no-progress"]
    start = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def _rows(db: Path) -> list[tuple[object, ...]]:
    with sqlite3.connect(db) as conn:
        return conn.execute(
            "SELECT e.name, p.name, r.raw_length, r.smoothed_length, r.planner_seed FROM runs r "
            "JOIN plannerConfigs p ON p.id = r.plannerid JOIN experiments e ON "
            "e.id = r.experimentid ORDER BY e.name, p.name, r.id"
        ).fetchall()


def speedup(jobs: int, runs: int, seconds: float, out: Path) -> None:
    """Print the README benchmark's wall time in this process and on ``jobs`` workers."""
    print(f"\n# README benchmark: 4 terrains x 4 planners x {runs} runs x {seconds:g} s")
    walls = {}
    for j in (0, jobs):
        before = _load()
        walls[j] = _bench(README_PLANNERS, j, runs, seconds, out / f"jobs{j}")
        print(f"--jobs {j}: {walls[j]:.1f} s wall (load {before} -> {_load()})")
    print(f"ratio --jobs {jobs} / --jobs 0: {walls[jobs] / walls[0]:.3f} (target <= 0.55)")


def identity(jobs: int, runs: int, out: Path) -> None:
    """Print whether the :data:`DETERMINISTIC` planners give the same rows in this process and
    on ``jobs`` workers (time limit :data:`IDENTITY_TIME`)."""
    limit = IDENTITY_TIME
    print(f"\n# Identical results: {DETERMINISTIC} on 4 terrains x {runs} runs x {limit:g} s")
    rows = {}
    for j in (0, jobs):
        before = _load()
        wall = _bench(DETERMINISTIC, j, runs, limit, out / f"same{j}")
        rows[j] = _rows(out / f"same{j}" / "benchmark.db")
        print(f"--jobs {j}: {wall:.1f} s wall (load {before} -> {_load()})")
    differ = sum(a != b for a, b in zip(rows[0], rows[jobs], strict=False))
    differ += abs(len(rows[0]) - len(rows[jobs]))
    print(f"{len(rows[0])} rows with --jobs 0, {len(rows[jobs])} with --jobs {jobs}: ", end="")
    print("identical" if differ == 0 else f"{differ} differ")


def main(argv: Sequence[str] | None = None) -> int:
    parser = Parser(prog="python -m compare.executor_targets", description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="workers (default 2)")
    parser.add_argument("--parts", type=int, default=200, help="empty parts (default 200)")
    parser.add_argument("--runs", type=int, default=20, help="README benchmark runs")
    parser.add_argument("--time", type=seconds, default=1.0, help="README benchmark time limit")
    parser.add_argument("--skip-bench", action="store_true", help="only the overhead")
    parser.add_argument(
        "--out", type=out_dir, help="where the benchmarks write (default: a temp dir)"
    )
    args = parser.parse_args(argv)
    if args.jobs < 1 or args.parts < 1:
        parser.error(f"--jobs and --parts must be >= 1, got {args.jobs}, {args.parts}")
    print(f"{os.cpu_count()} CPUs; Python {sys.version.split()[0]}")
    overhead(args.jobs, args.parts)
    if not args.skip_bench:
        with tempfile.TemporaryDirectory() as tmp:
            out = args.out or Path(tmp)
            speedup(args.jobs, args.runs, args.time, out)
            identity(args.jobs, args.runs, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
