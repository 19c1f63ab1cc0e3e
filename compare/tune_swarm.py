"""Measure the IMPSO swarm core against the exact optimum (no OMPL involved).

For every configuration (the defaults and named alternatives) and every world (the four
terrains in ``worlds/`` when present, plus random worlds of each kind from
``impso_ompl.world_gen.random_world``), run the swarm ``--runs`` times with seeds 0..runs-1
and print: success rate (feasible path found), median and worst gap of the path length
(before smoothing) to the exact optimum's certain lower bound (``optimal.gap_percent``),
median wall time per solve (collision checks included) and median convergence iteration.

Random-world seeds: ``--seed-base`` (default 5000) is the hold-out set (the defaults were
chosen on seeds 1000.., ``docs/algorithm.md``); 9000.. is a second hold-out. ``--time-limit S``
stops each solve S seconds after it began (as the OMPL adapter's ``ptc`` does);
``roadmap_only`` is the initialisation and the final refinement without an iteration.

Examples::

    python -m compare.tune_swarm                      # defaults + standard alternatives
    python -m compare.tune_swarm --runs 10 --only default paper_eta
    python -m compare.tune_swarm --alt "k16:waypoints=16" --alt "n160:swarm_size=160"
    # unseen maps: 30 hold-out worlds, 5 s limit
    python -m compare.tune_swarm --no-terrains --random 10 --seed-base 9000 --runs 3 \
        --time-limit 5 --only default paper
"""

from __future__ import annotations

import argparse
import ast
import os
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from impso_ompl.optimal import OptimalPath, gap_percent, shortest_path
from impso_ompl.swarm import IMPSOParams, PathObjective, SwarmOptimizer
from impso_ompl.world import World, load_world
from impso_ompl.world_gen import KINDS, random_world

ROOT = Path(__file__).resolve().parents[1]

#: Named alternatives to the defaults: name -> parameter overrides.
ALTERNATIVES: dict[str, dict[str, Any]] = {
    "default": {},
    "paper_eta": {"eta1": 1.5, "eta2": 1.5},
    "clerc_w1": {"inertia": 1.0},
    "no_vrs": {"vrs": False},
    "no_neighbourhood": {"neighbourhood": False},
    "standard_pso": {"vrs": False, "neighbourhood": False},
    "paper_init": {"init": "uniform"},
    "no_roadmap": {"init_roadmap": 0.0},
    "gbest": {"topology": "gbest"},
    "no_refine": {"refine": False},
    "swarm_only": {"init_roadmap": 0.0, "refine": False},
    "paper": {
        "eta1": 1.5,
        "eta2": 1.5,
        "topology": "gbest",
        "init": "uniform",
        "init_roadmap": 0.0,
        "refine": False,
    },
    "roadmap_only": {},  # no iterations: see INIT_ONLY
}
#: Alternatives run as initialisation + final refinement only (no swarm iteration).
INIT_ONLY = frozenset({"roadmap_only"})
#: Run by default (the rest with --only).
DEFAULT_SET = (
    "default",
    "paper_eta",
    "no_vrs",
    "no_neighbourhood",
    "standard_pso",
    "no_roadmap",
    "no_refine",
    "swarm_only",
    "roadmap_only",
    "paper",
)


def parse_alt(text: str) -> tuple[str, dict[str, Any]]:
    """``"name:field=value,field=value"`` -> (name, overrides); values are Python literals."""
    name, _, body = text.partition(":")
    overrides: dict[str, Any] = {}
    for item in filter(None, body.split(",")):
        key, _, value = item.partition("=")
        try:
            overrides[key.strip()] = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError):
            overrides[key.strip()] = value.strip()
    return name.strip(), overrides


def load_worlds(
    n_random: int,
    seed_base: int,
    size: float,
    n_obstacles: int,
    terrains: bool = True,
    kinds: Sequence[str] = KINDS,
) -> list[World]:
    """Terrains found in ``worlds/`` (if ``terrains``) plus ``n_random`` random worlds of
    each of ``kinds``."""
    worlds = []
    if terrains:
        worlds = [load_world(p) for p in sorted((ROOT / "worlds").glob("terrain*.toml"))]
    for kind in kinds:
        for k in range(n_random):
            worlds.append(random_world(seed_base + k, size, n_obstacles, kind))
    return worlds


def solve_once(
    world: World,
    params: IMPSOParams,
    seed: int,
    time_limit: float | None = None,
    init_only: bool = False,
) -> tuple[bool, float, float, float, int]:
    """One solve: (feasible, length, wall s, CPU s (both including the collision checks and
    building the objective), convergence iteration).

    ``time_limit``: seconds, a stop condition for the whole solve (None: none).
    ``init_only``: initialisation and final refinement, no iteration."""
    t = time.perf_counter()
    c = time.process_time()
    should_stop = None
    if time_limit is not None:
        deadline = t + time_limit

        def should_stop() -> bool:
            return time.perf_counter() >= deadline

    objective = PathObjective.from_world(world)
    b = np.asarray(world.bounds, dtype=np.float64)
    opt = SwarmOptimizer(
        objective, world.start, world.goal, b[:2], b[2:], params, np.random.default_rng(seed)
    )
    if init_only:
        opt.initialise(should_stop)
        opt.finish(should_stop)
    else:
        opt.run(should_stop)
    seconds = time.perf_counter() - t
    cpu = time.process_time() - c
    return opt.best_violation <= 0.0, opt.best_cost, seconds, cpu, opt.convergence_iteration()


def group_of(world: World) -> str:
    """Report group: a terrain's own name, or ``random-<kind>``."""
    return world.name if not world.name.startswith("random-") else world.name.rsplit("-", 1)[0]


def measure(
    worlds: Sequence[World],
    optima: dict[str, OptimalPath],
    params: IMPSOParams,
    runs: int,
    time_limit: float | None = None,
    init_only: bool = False,
) -> dict[str, dict[str, float]]:
    """Per group: success, median/worst gap (%), median time (s), median convergence."""
    rows: dict[str, list[tuple[bool, float, float, float, int]]] = {}
    for world in worlds:
        opt = optima[world.name]
        for seed in range(runs):
            ok, length, sec, cpu, conv = solve_once(world, params, seed, time_limit, init_only)
            gap = gap_percent(length, opt) if ok else float("nan")
            rows.setdefault(group_of(world), []).append((ok, gap, sec, cpu, conv))
    rows["all"] = [row for group in list(rows) for row in rows[group]]
    out = {}
    for group, r in rows.items():
        gaps = [g for ok, g, *_ in r if ok]
        out[group] = {
            "success": sum(ok for ok, *_ in r) / len(r),
            "median_gap": statistics.median(gaps) if gaps else float("nan"),
            "worst_gap": max(gaps) if gaps else float("nan"),
            "within3": sum(g <= 3.0 for g in gaps) / len(r),
            "time": statistics.median(row[2] for row in r),
            "cpu": statistics.median(row[3] for row in r),
            "cpu_max": max(row[3] for row in r),
            "conv": statistics.median(row[4] for row in r),
            "n": len(r),
        }
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--runs", type=int, default=5, help="seeds per world (default 5)")
    ap.add_argument("--random", type=int, default=3, help="random worlds per kind (default 3)")
    ap.add_argument("--seed-base", type=int, default=5000, help="first random-world seed")
    ap.add_argument("--size", type=float, default=100.0, help="random world side")
    ap.add_argument("--obstacles", type=int, default=15, help="rectangles per random world")
    ap.add_argument("--only", nargs="*", default=None, help="names from ALTERNATIVES / --alt")
    ap.add_argument("--alt", action="append", default=[], help='"name:field=value,..."')
    ap.add_argument("--set", action="append", default=[], help='base overrides "field=value,..."')
    ap.add_argument("--time-limit", type=float, default=None, help="stop condition, s per solve")
    ap.add_argument("--no-terrains", action="store_true", help="random worlds only")
    ap.add_argument("--kinds", nargs="*", default=list(KINDS), help="random world kinds")
    args = ap.parse_args(argv)
    if args.time_limit is not None and not args.time_limit > 0:
        ap.error(f"--time-limit: must be > 0, got {args.time_limit}")
    unknown = [k for k in args.kinds if k not in KINDS]
    if unknown:
        ap.error(f"--kinds: unknown {unknown}; choose from {', '.join(KINDS)}")

    alts = dict(ALTERNATIVES)
    for text in args.alt:
        name, over = parse_alt(text)
        alts[name] = over
    names = args.only if args.only else [*DEFAULT_SET, *(parse_alt(t)[0] for t in args.alt)]
    unknown = [name for name in names if name not in alts]
    if unknown:
        ap.error(f"--only: unknown configuration(s) {unknown}; known: {', '.join(alts)}")
    base_over: dict[str, Any] = {}
    for text in args.set:
        base_over.update(parse_alt("base:" + text)[1])
    base = IMPSOParams().replace(**base_over)

    worlds = load_worlds(
        args.random, args.seed_base, args.size, args.obstacles, not args.no_terrains, args.kinds
    )
    optima = {w.name: shortest_path(w) for w in worlds}
    load = os.getloadavg()
    limit = "none" if args.time_limit is None else f"{args.time_limit:g} s"
    print(
        f"# {len(worlds)} worlds, {args.runs} runs each; base overrides {base_over or 'none'}; "
        f"time limit {limit}; random seeds {args.seed_base}..{args.seed_base + args.random - 1}; "
        f"load average {load[0]:.2f} {load[1]:.2f} ({os.cpu_count()} CPUs)"
    )
    header = f"{'config':18s} {'group':22s} {'ok%':>5s} {'<=3%':>5s} {'med gap%':>9s} "
    header += f"{'worst%':>8s} {'wall s':>7s} {'cpu s':>6s} {'max':>6s} {'conv':>5s}"
    print(header)
    for name in names:
        params = base.replace(**alts[name])
        res = measure(worlds, optima, params, args.runs, args.time_limit, name in INIT_ONLY)
        for group, m in res.items():
            print(
                f"{name:18s} {group:22s} {100 * m['success']:5.0f} {100 * m['within3']:5.0f} "
                f"{m['median_gap']:9.2f} {m['worst_gap']:8.2f} {m['time']:7.3f} "
                f"{m['cpu']:6.3f} {m['cpu_max']:6.3f} {m['conv']:5.0f}"
            )
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
