"""Golden paths: IMPSO's exact output on fixed seeds, recorded once, reproduced bit for bit.

The paper's protocol (``anytime=False``: 100 iterations, the refinement, stop; every other
parameter at its default) of the swarm core (``SwarmOptimizer.run()``, no stop condition)
and of the OMPL adapter (``IMPSO`` in ``make_setup``, a time limit far beyond the iteration
budget) must give the very paths stored in ``tests/golden/impso_paths.json`` on the four
terrains and two random worlds. A refactoring that keeps the defaults' behaviour keeps these
numbers; a change of behaviour on purpose re-records them (and says so, with the ablation
numbers before and after):

    IMPSO_GOLDEN_RECORD=1 python -m pytest tests/test_golden.py

The check is exact (``np.array_equal`` on float64), so it also guards against a silent change
in the order of random draws.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from impso_ompl.world import World, load_world
from impso_ompl.world_gen import random_world

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden" / "impso_paths.json"
RECORD = os.environ.get("IMPSO_GOLDEN_RECORD") == "1"

#: (case name, world factory, swarm seed). The random worlds are of the two hardest kinds.
CASES: tuple[tuple[str, str, int], ...] = (
    ("terrain1", "file:terrain1", 11),
    ("terrain2", "file:terrain2", 12),
    ("terrain3", "file:terrain3", 13),
    ("terrain4", "file:terrain4", 14),
    ("corridor-7001", "random:7001:corridor", 15),
    ("maze-7002", "random:7002:maze-like", 16),
)


def _world(spec: str) -> World:
    kind, _, rest = spec.partition(":")
    if kind == "file":
        return load_world(ROOT / "worlds" / f"{rest}.toml")
    seed, _, wkind = rest.partition(":")
    return random_world(int(seed), 100.0, 25, wkind)


def _core_path(world: World, seed: int) -> np.ndarray:
    from impso_ompl.swarm import IMPSOParams, PathObjective, SwarmOptimizer

    objective = PathObjective.from_world(world)
    b = world.bounds
    opt = SwarmOptimizer(
        objective,
        world.start,
        world.goal,
        (b[0], b[1]),
        (b[2], b[3]),
        IMPSOParams(anytime=False),
        np.random.default_rng(seed),
    )
    return opt.run()


def _planner_path(world: World, seed: int) -> np.ndarray:
    from ompl import base as ob

    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), seed=seed, anytime=False)
    ss.setPlanner(planner)
    status = ss.solve(60.0)
    assert status == ob.PlannerStatus.EXACT_SOLUTION, str(status)
    path = ss.getSolutionPath()
    states = [path.getState(i) for i in range(path.getStateCount())]
    out = np.array([[s[0], s[1]] for s in states])
    del planner, ss
    return out


def _stored() -> dict[str, dict[str, list[list[float]]]]:
    if not GOLDEN.exists():
        return {}
    return json.loads(GOLDEN.read_text())


def _check(case: str, key: str, path: np.ndarray) -> None:
    stored = _stored()
    if RECORD:
        stored.setdefault(case, {})[key] = path.tolist()
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(json.dumps(stored, indent=1, sort_keys=True) + "\n")
        return
    assert case in stored and key in stored[case], f"no golden {key} path for {case}: record it"
    want = np.array(stored[case][key], dtype=np.float64)
    assert path.shape == want.shape, f"{case}/{key}: shape {path.shape} != golden {want.shape}"
    if not np.array_equal(path, want):
        diff = float(np.max(np.abs(path - want)))
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        golden = float(np.linalg.norm(np.diff(want, axis=0), axis=1).sum())
        pytest.fail(
            f"{case}/{key}: path differs from the golden one (max |delta| {diff:.3g}, "
            f"length {length!r} vs golden {golden!r})"
        )


@pytest.mark.parametrize(("case", "spec", "seed"), CASES, ids=[c[0] for c in CASES])
def test_core_reproduces_golden_path(case: str, spec: str, seed: int) -> None:
    _check(case, "core", _core_path(_world(spec), seed))


@pytest.mark.parametrize(("case", "spec", "seed"), CASES, ids=[c[0] for c in CASES])
def test_planner_reproduces_golden_path(case: str, spec: str, seed: int) -> None:
    world = _world(spec)
    path = _planner_path(world, seed)
    _check(case, "planner", path)
    if not RECORD:  # the adapter is a thin layer: it reports the core's path
        np.testing.assert_array_equal(path, _core_path(world, seed))
