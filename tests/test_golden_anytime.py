"""Golden runs of the DEFAULT protocol (``anytime=True``), stopped by a count, not a time.

``tests/test_golden.py`` pins the paper's protocol (``anytime=False``); this file pins the
default: ``SwarmOptimizer.run(should_stop)`` with every parameter at its default, on fixed
seeds, stopped once :attr:`SwarmOptimizer.improve_rounds` reaches :data:`ROUNDS` (the stop
fires at the first stop check of that round's polish, a point fixed by the code, not by
the clock: chunk sizes move the stop checks between chunks, never a result). The best path
and the sequence of improvements (cost and iteration of each better feasible cost) must be
the ones stored in ``tests/golden/anytime_paths.json``, bit for bit, on two terrains and one
random world, and on the slow-checker path (a Python ``isValid`` behind OMPL's
``SpaceInformation`` in 6-D: the fallback objective, the lazy roadmap, segment chunks with
wall-clock deadlines, whose reruns from the memo change no result). Re-record with

    IMPSO_GOLDEN_RECORD=1 python -m pytest tests/test_golden_anytime.py

only for a change of behaviour on purpose (and say so).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from test_golden import _world

from impso_ompl.swarm import IMPSOParams, PathObjective, SwarmOptimizer

GOLDEN = Path(__file__).resolve().parent / "golden" / "anytime_paths.json"
RECORD = os.environ.get("IMPSO_GOLDEN_RECORD") == "1"
#: The run stops at the start of this improvement round (after ROUNDS - 1 whole rounds and
#: the round after the initialisation, which has no improvement step).
ROUNDS = 3

#: (case name, world factory as in test_golden, swarm seed).
CASES: tuple[tuple[str, str, int], ...] = (
    ("terrain1", "file:terrain1", 21),
    ("terrain3", "file:terrain3", 23),
    ("corridor-7001", "random:7001:corridor", 25),
)


def _counted_run(opt: SwarmOptimizer) -> dict[str, list]:
    path = opt.run(lambda: opt.improve_rounds >= ROUNDS)
    assert opt.improve_rounds == ROUNDS and opt.feasible
    imp = opt.improvements
    return {
        "path": path.tolist(),
        "cost": imp["cost"].tolist(),
        "iteration": imp["iteration"].astype(int).tolist(),
        "iterations": opt.iteration,
    }


def _world_run(spec: str, seed: int) -> dict[str, list]:
    world = _world(spec)
    b = world.bounds
    opt = SwarmOptimizer(
        PathObjective.from_world(world),
        world.start,
        world.goal,
        (b[0], b[1]),
        (b[2], b[3]),
        IMPSOParams(),
        np.random.default_rng(seed),
    )
    return _counted_run(opt)


def _slow_run(seed: int) -> dict[str, list]:
    from test_slow_checker import DIM, slow_setup

    from impso_ompl.ompl_objective import SpaceInformationViolation

    ss, calls = slow_setup(seed)
    si = ss.getSpaceInformation()
    si.setup()
    start, goal = np.full(DIM, 0.05), np.full(DIM, 0.95)
    objective = PathObjective(start, goal, SpaceInformationViolation(si))
    opt = SwarmOptimizer(
        objective,
        start,
        goal,
        np.zeros(DIM),
        np.ones(DIM),
        IMPSOParams(),
        np.random.default_rng(seed),
    )
    out = _counted_run(opt)
    assert calls[0] > 0 and opt._expensive  # the slow-checker branches ran
    return out


def _check(case: str, got: dict[str, list]) -> None:
    stored = json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
    if RECORD:
        stored[case] = got
        GOLDEN.write_text(json.dumps(stored, indent=1, sort_keys=True) + "\n")
        return
    assert case in stored, f"no golden anytime run for {case}: record it"
    want = stored[case]
    assert got["iterations"] == want["iterations"], (case, got["iterations"])
    assert got["iteration"] == want["iteration"], (case, got["iteration"], want["iteration"])
    assert np.array_equal(np.array(got["cost"]), np.array(want["cost"])), (case, got["cost"])
    path, golden = np.array(got["path"]), np.array(want["path"])
    assert path.shape == golden.shape, f"{case}: shape {path.shape} != golden {golden.shape}"
    if not np.array_equal(path, golden):
        pytest.fail(f"{case}: path differs (max |delta| {np.max(np.abs(path - golden)):.3g})")


@pytest.mark.parametrize(("case", "spec", "seed"), CASES, ids=[c[0] for c in CASES])
def test_anytime_default_reproduces_golden_run(case: str, spec: str, seed: int) -> None:
    _check(case, _world_run(spec, seed))


def test_anytime_slow_checker_reproduces_golden_run() -> None:
    _check("slow-6d", _slow_run(7))
