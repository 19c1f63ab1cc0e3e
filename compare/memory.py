"""Memory and lifetime: many consecutive IMPSO solves in one process, resident memory printed.

    python -m compare.memory --solves 1000 [--every 100] [--param swarm_size=20 ...] [--json]

Two loops on one world (``--world`` file, default a 100 x 100 random clutter world):

* ``simplesetup`` -- one ``og.SimpleSetup``; per solve ``ss.clear()``, a fresh ``IMPSO``,
  ``ss.solve()``, the solution copied out with ``path_to_array``;
* ``benchmark`` -- ``ompl.tools.Benchmark`` with one IMPSO planner and ``runCount = solves``;
  resident memory is sampled from its post-run event.

Resident memory is ``VmRSS`` of ``/proc/self/status``. Growth is measured from the sample
after ``--warmup`` solves (allocator pools, caches and imports settle first) to the end; the
target is < 20 MB over 1,000 solves. The benchmark also keeps one property row per run (its
results), which is real growth of a few kB per run, not a leak.
"""

from __future__ import annotations

import contextlib
import gc
import json
import sys
import weakref
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from compare.options import Parser, at_least, checked, impso_params, seconds
from impso_ompl.world import load_world

Samples = list[tuple[int, float]]  # (solves done, RSS MB)


def rss_mb() -> float:
    """Resident set size of this process, MB: ``VmRSS`` of ``/proc/self/status`` (elsewhere the
    peak, ``ru_maxrss``)."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _growth(samples: Samples, warmup: int, alive: int) -> dict[str, Any]:
    base = next((m for i, m in samples if i >= warmup), samples[0][1])
    return {
        "planners_alive": alive,
        "samples": [[i, round(m, 2)] for i, m in samples],
        "rss_start_mb": samples[0][1],
        "rss_after_warmup_mb": base,
        "rss_end_mb": samples[-1][1],
        "growth_mb": samples[-1][1] - base,
    }


def simplesetup_loop(
    world: Any, solves: int, every: int, time_limit: float, params: dict[str, Any]
) -> tuple[Samples, int]:
    """``solves`` consecutive solves on one SimpleSetup; the RSS samples and the planners still
    alive after the loop."""
    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup, path_to_array

    ss = make_setup(world)
    si = ss.getSpaceInformation()
    samples = [(0, rss_mb())]
    refs = []
    for i in range(1, solves + 1):
        ss.clear()
        planner = IMPSO(si, seed=i, **params)
        refs.append(weakref.ref(planner))
        ss.setPlanner(planner)
        ss.solve(time_limit)
        if ss.haveSolutionPath():
            path_to_array(ss.getSolutionPath())
        del planner
        if i % every == 0 or i == solves:
            samples.append((i, rss_mb()))
    ss.clear()
    del ss, si
    gc.collect()
    return samples, sum(r() is not None for r in refs)


def benchmark_loop(
    world: Any, solves: int, every: int, time_limit: float, params: dict[str, Any]
) -> tuple[Samples, int]:
    """``solves`` runs of ``ompl.tools.Benchmark`` with one IMPSO; as :func:`simplesetup_loop`."""
    from ompl import tools as ot

    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), seed=1, **params)
    bench = ot.Benchmark(ss, "memory")
    bench.addPlanner(planner)
    ref = weakref.ref(planner)
    samples = [(0, rss_mb())]
    runs = [0]

    def post_run(_planner: Any, _run: Any) -> None:
        runs[0] += 1
        if runs[0] % every == 0 or runs[0] == solves:
            samples.append((runs[0], rss_mb()))

    bench.setPostRunEvent(post_run)
    req = ot.Request()
    req.maxTime, req.maxMem, req.runCount = time_limit, 4096.0, solves
    req.displayProgress = req.simplify = False
    req.saveConsoleOutput = False  # no ompl_<host>_<date>.console files in the cwd
    bench.benchmark(req)
    # Drop the callback's cycle (Benchmark -> post_run -> samples) before returning.
    bench.setPostRunEvent(lambda _p, _r: None)
    del bench, planner, ss
    gc.collect()
    return samples, int(ref() is not None)


def main(argv: Sequence[str] | None = None) -> int:
    """Run both loops and print RSS samples and growth; 1 if a growth exceeds ``--limit``."""
    parser = Parser(prog="python -m compare.memory", description=__doc__.split("\n")[0])
    parser.add_argument("--solves", type=at_least(1), default=1000)
    parser.add_argument("--every", type=at_least(1), default=100, help="sample RSS every N solves")
    parser.add_argument("--warmup", type=at_least(0), default=100, help="solves before the base")
    parser.add_argument("--time", type=seconds, default=10.0, help="time limit per solve, s")
    parser.add_argument(
        "--world", type=checked(load_world), help="world file (default: a random world)"
    )
    parser.add_argument("--param", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--limit", type=float, default=20.0, help="growth limit, MB")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    params = impso_params(parser, args.param)
    from ompl import util as ou

    from impso_ompl.world_gen import random_world

    ou.setLogLevel(ou.LOG_ERROR)
    world = args.world or random_world(0, size=100.0, n_obstacles=15, kind="clutter")
    warmup = min(args.warmup, args.solves)
    out: dict[str, Any] = {"solves": args.solves, "params": params, "world": world.name}
    loops = {"simplesetup": simplesetup_loop, "benchmark": benchmark_loop}
    for name, loop in loops.items():
        samples, alive = loop(world, args.solves, args.every, args.time, params)
        out[name] = _growth(samples, warmup, alive)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"world {world.name}, {args.solves} solves per loop, params {params or 'default'}")
        for name in loops:
            g = out[name]
            trail = ", ".join(f"{i}: {m:.1f}" for i, m in g["samples"])
            print(f"{name:<12} RSS MB at solves {trail}")
            print(
                f"{'':<12} growth after {warmup} warm-up solves: {g['growth_mb']:+.2f} MB (start "
                f"{g['rss_start_mb']:.1f}, end {g['rss_end_mb']:.1f}; limit {args.limit:g} MB); "
                f"planners still alive after the loop: {g['planners_alive']}"
            )
    over = [n for n in loops if not out[n]["growth_mb"] <= args.limit]  # NaN is over too
    kept = [n for n in loops if out[n]["planners_alive"]]
    if over:
        print(f"memory growth above {args.limit:g} MB: {', '.join(over)}", file=sys.stderr)
    if kept:
        print(f"planners kept alive after the loop: {', '.join(kept)}", file=sys.stderr)
    return 1 if over or kept else 0


if __name__ == "__main__":
    raise SystemExit(main())
