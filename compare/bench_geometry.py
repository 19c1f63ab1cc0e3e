"""Micro-benchmark of ``BatchChecker.path_violation`` / ``paths_valid``.

Prints CPU microseconds per call (best of 7 repeats); a script, not a timed test::

    python -m compare.bench_geometry
"""

from __future__ import annotations

import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

from impso_ompl.geometry import BatchChecker, Obstacles
from impso_ompl.world import load_world

WORLDS = Path(__file__).resolve().parents[1] / "worlds"


def cpu_us(fn: Callable[[], object], number: int = 300) -> float:
    """Best-of-7 CPU time of one call of ``fn``, in microseconds."""
    best = min(timeit.repeat(fn, number=number, repeat=7, timer=time.process_time))
    return best / number * 1e6


def report(label: str, checker: BatchChecker, paths: np.ndarray) -> None:
    """Print the cost of both batch queries on ``paths`` of shape (N, L, 2)."""
    violation = cpu_us(lambda: checker.path_violation(paths))
    valid = cpu_us(lambda: checker.paths_valid(paths))
    print(f"{label:48s} path_violation {violation:7.0f} us  paths_valid {valid:7.0f} us")


def main() -> None:
    rng = np.random.default_rng(0)
    print("synthetic 10 x 10 world, r = 0.2, rectangles 0.4-2.0 wide, random rotations")
    for m in (10, 20, 30):
        obs = Obstacles(
            rng.uniform(0, 10, (m, 2)), rng.uniform(0.2, 1.0, (m, 2)), rng.uniform(-np.pi, np.pi, m)
        )
        checker = BatchChecker(obs, 0.2, (0.0, 0.0, 10.0, 10.0))
        for n, length in ((40, 8), (160, 12)):
            line = np.linspace([0.5, 0.5], [9.5, 9.5], length)
            swarm_like = line + rng.normal(0.0, 1.0, (n, length, 2))
            uniform = rng.uniform(0, 10, (n, length, 2))
            report(f"M={m:2d} N={n:3d} L={length:2d} swarm-like", checker, swarm_like)
            report(f"M={m:2d} N={n:3d} L={length:2d} uniform", checker, uniform)
    print("terrains: waypoints scattered about the start-goal line")
    for t in range(1, 5):
        world = load_world(WORLDS / f"terrain{t}.toml")
        checker = BatchChecker.from_world(world)
        span = max(world.bounds[2] - world.bounds[0], world.bounds[3] - world.bounds[1])
        for n, length in ((40, 8), (160, 12)):
            paths = np.linspace(world.start, world.goal, length) + rng.normal(
                0.0, 0.1 * span, (n, length, 2)
            )
            paths[:, 0], paths[:, -1] = world.start, world.goal
            report(f"terrain{t} M={len(world.rectangles)} N={n} L={length}", checker, paths)


if __name__ == "__main__":
    main()
