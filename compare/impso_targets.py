"""IMPSO's measured targets, as the OMPL planner, in ``SimpleSetup`` via ``make_setup``.

    python -m compare.impso_targets [--seeds 50] [--iterations 100]

Prints, over ``--seeds`` seeds (median and 90th percentile):

* solve time on terrain 1 for N = 40 and N = 160 (targets: median <= 0.3 s and <= 1.0 s),
  split into the swarm core's share, the OMPL re-verification and the adapter's set-up;
* per terrain (N = 40, the default; terrain 1 also N = 160): exact-solution rate, median
  path length and the gap to the exact optimum's lower bound
  (:func:`impso_ompl.optimal.shortest_path`; target <= 3 %).

Wall times depend on the machine and on what else runs on it: the load average is printed
at the start and after each row (``load1``, 1-minute load when the row finished), with the
median process CPU time per solve (``cpu``) next to the wall time; ``swarm`` and
``verify`` are the wall-time shares of :attr:`IMPSO.last_solve_profile`. The exact-solution
rate counts ``EXACT_SOLUTION`` statuses (target: every seed).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from ompl import base as ob
from ompl import util as ou

from impso_ompl.optimal import gap_percent, shortest_path
from impso_ompl.planner import IMPSO
from impso_ompl.problem import make_setup
from impso_ompl.world import load_world

ROOT = Path(__file__).resolve().parents[1]
TIME_TARGETS = {40: 0.3, 160: 1.0}  # N -> median seconds on terrain 1
GAP_TARGET = 3.0  # percent


@dataclass
class Runs:
    """Per-seed results of one configuration on one world."""

    times: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)  # process CPU time: robust to other load
    swarm: list[float] = field(default_factory=list)
    verify: list[float] = field(default_factory=list)
    exact: list[bool] = field(default_factory=list)
    lengths: list[float] = field(default_factory=list)  # exact runs only


def run_seeds(terrain: Path, swarm_size: int, iterations: int, seeds: int) -> Runs:
    """Solve ``terrain`` once per seed with one IMPSO planner (``clear`` between runs)."""
    ss = make_setup(load_world(terrain))
    planner = IMPSO(ss.getSpaceInformation(), swarm_size=swarm_size, iterations=iterations)
    ss.setPlanner(planner)
    ss.setup()
    out = Runs()
    for seed in range(seeds):
        ss.clear()
        planner.setSeed(seed)
        c0, t0 = time.process_time(), time.perf_counter()
        status = ss.solve(60.0).getStatus()
        out.times.append(time.perf_counter() - t0)
        out.cpu.append(time.process_time() - c0)
        profile = planner.last_solve_profile
        out.swarm.append(profile.get("swarm", float("nan")))
        out.verify.append(profile.get("verify", float("nan")))
        exact = status == ob.PlannerStatus.EXACT_SOLUTION
        out.exact.append(exact)
        if exact:
            out.lengths.append(ss.getSolutionPath().length())
    return out


def _q(values: Sequence[float], q: float) -> float:
    return float(np.quantile(values, q)) if len(values) else float("nan")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50, help="seeds per configuration")
    parser.add_argument("--iterations", type=int, default=100, help="swarm iterations")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.iterations < 1:
        parser.error(f"--seeds and --iterations must be >= 1, got {args.seeds}, {args.iterations}")
    ou.setLogLevel(ou.LOG_WARN)
    terrains = sorted((ROOT / "worlds").glob("terrain*.toml"))
    load = os.getloadavg()
    print(
        f"# IMPSO targets: {args.seeds} seeds, {args.iterations} iterations; "
        f"{os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f}; "
        f"Python {platform.python_version()}, numpy {np.__version__}"
    )

    results: dict[tuple[str, int], Runs] = {}
    print("\n## Solve time on terrain1 (ss.solve wall time, seconds)")
    print(
        f"{'N':>5} {'median':>8} {'p90':>8} {'cpu':>8} {'swarm':>8} {'verify':>8} "
        f"{'target':>8} {'load1':>6}  verdict (on the wall-time median)"
    )
    for n, target in TIME_TARGETS.items():
        runs = run_seeds(terrains[0], n, args.iterations, args.seeds)
        results[(terrains[0].stem, n)] = runs
        med = _q(runs.times, 0.5)
        print(
            f"{n:>5} {med:8.3f} {_q(runs.times, 0.9):8.3f} {_q(runs.cpu, 0.5):8.3f} "
            f"{_q(runs.swarm, 0.5):8.3f} {_q(runs.verify, 0.5):8.4f} {target:8.2f} "
            f"{os.getloadavg()[0]:6.2f}  {'ok' if med <= target else 'MISSED'}"
        )

    print("\n## Quality per terrain (N = 40; terrain1/160: N = 160)")
    print(
        f"{'terrain':<12} {'exact':>7} {'median L':>10} {'L* lower':>10} {'gap %':>7} "
        f"{'p90 gap %':>9} {'target':>7} {'wall s':>7} {'cpu s':>6} {'load1':>6}  verdict"
    )
    rows = [(t, 40) for t in terrains] + [(terrains[0], 160)]
    for terrain, n in rows:
        runs = results.get((terrain.stem, n)) or run_seeds(terrain, n, args.iterations, args.seeds)
        optimum = shortest_path(load_world(terrain))
        gaps = [gap_percent(length, optimum) for length in runs.lengths]
        med_gap = _q(gaps, 0.5)
        label = terrain.stem if n == 40 else f"{terrain.stem}/{n}"
        print(
            f"{label:<12} {sum(runs.exact):>3}/{len(runs.exact):<3} "
            f"{_q(runs.lengths, 0.5):10.3f} {optimum.lower:10.3f} {med_gap:7.2f} "
            f"{_q(gaps, 0.9):9.2f} {GAP_TARGET:7.1f} {_q(runs.times, 0.5):7.3f} "
            f"{_q(runs.cpu, 0.5):6.3f} {os.getloadavg()[0]:6.2f}  "
            f"{'ok' if med_gap <= GAP_TARGET else 'MISSED'}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
