"""IMPSO as a navigation replanner, cold or warm-started, on the swarm core directly.

Both IMPSO navigators plan with :class:`impso_ompl.swarm.SwarmOptimizer` (pure numpy) on the
project's exact checker of the known world (``PathObjective.from_checker(BatchChecker.
from_world(known), ...)``), with no OMPL setup per plan: the OMPL adapter
(:class:`impso_ompl.planner.IMPSO`) runs the same core, and the navigator re-verifies every
path with the exact checker anyway. Putting both on the same code path makes the warm
start's saving the only difference between them.

**Protocol: the paper's, a verified path that stops.** IMPSO's default is anytime (it uses
its whole time limit, as RRT* and BIT* do), which is what a single query with a budget
wants; a robot waiting for its next plan wants the plan as soon as it has one that no longer
improves. So both navigators run the paper protocol (``anytime = False``): a plan's
iterations, the persistence rounds while no path is feasible, the final refinement
(shortcuts and chord pulls), then stop. The time per plan is only a cap (a stop on the
clock keeps the best path reached; without a feasible one the plan fails and the navigator
retries with twice the time). A user's ``params`` may change this (``anytime=True`` makes
both navigators use their whole time per plan).

* ``"IMPSO-cold"``: a fresh optimizer per plan, ``iterations`` = 100 (the paper's budget,
  the parameter's default): the phase-1 cold navigator, on the core.
* ``"IMPSO"`` (warm start): its first plan is the cold one. Every later plan continues the
  previous plan's optimizer, moved to the robot's position, under the objective of the newly
  known world (:meth:`SwarmOptimizer.warm_start` with ``added``): its best path and its
  feasible archive paths, re-rooted at the point nearest to the robot, join the new archive;
  its roadmap is kept whole (:meth:`Roadmap.rerooted`): the nodes and free edges are
  re-checked against the *newly discovered rectangles only* (knowledge only adds
  obstacles, so a motion the old roadmap accepted is valid iff it clears the new ones), the
  old start node is replaced by the robot joined to its nearest nodes, and the
  initialisation takes :data:`WARM_ROADMAP_SHARE` of the cold plans' roadmap paths from it
  without drawing a new one (and one initial path per particle). A short budget of
  :data:`WARM_ITERATIONS` iterations (the swarm starts from paths that were already
  refined), then a lighter refinement (``optimizer.WARM_REFINE_*``: the candidates are
  roadmap detours of a plan refined already). A failed warm plan (no feasible path by the
  time limit) drops the kept state, so the navigator's retry is a cold start. The warm
  start is used only when the new known world contains the previous one's rectangles (same
  bounds, radius and goal); otherwise the plan is cold.

A plan whose time limit fires before the swarm has any feasible path (its initialisation
builds the roadmap before it evaluates a path: a heavily loaded machine, a tiny limit)
falls back to the straight line when that is free (then it is the optimum), else it fails
(and the navigator retries with twice the time); no state is kept from it.

Seeds: plan ``i`` draws from ``numpy.random.default_rng(plan_seed(seed, i))`` (the warm
start's new random stream too), so a navigation repeats exactly with its seed unless a time
limit cuts a plan short.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impso_ompl.geometry import BatchChecker, Obstacles
from impso_ompl.navigation.replanners import (
    PLAN_CRASH,
    PLAN_EXACT,
    PlanResult,
    base_seed,
    plan_seed,
)
from impso_ompl.world import Rectangle, World

__all__ = ["COLD", "WARM", "WARM_ITERATIONS", "IMPSOReplanner"]

FloatArray = NDArray[np.float64]

#: Names of the two IMPSO navigators.
WARM, COLD = "IMPSO", "IMPSO-cold"
#: Iterations of a warm-started replan (the cold plans use ``params.iterations``, 100).
WARM_ITERATIONS = 5
#: Share of the cold plans' ``init_roadmap`` a warm-started replan draws from the kept
#: roadmap (its archive; the roadmap's detours around the new rectangles are its best
#: candidates, and half of them cost half the simplification and refinement screen).
WARM_ROADMAP_SHARE = 0.5
#: Margin of the region where a warm start adds roadmap samples (fraction of the diagonal).
REGION_MARGIN = 0.05
#: Plan status when the time limit passed without a feasible path.
PLAN_TIMEOUT = "no feasible path within the time limit"
#: Message of a plan that fell back to the free straight line (the optimum) in that case.
STRAIGHT = "the straight line (free: the optimum), the swarm had no path by the time limit"


class IMPSOReplanner:
    """IMPSO on the swarm core, a fresh optimizer per plan (``"IMPSO-cold"``) or warm-started
    from the previous plan (``"IMPSO"``); module docstring.

    Args:
        name: ``"IMPSO"`` (warm start) or ``"IMPSO-cold"``.
        seed: base seed; plan ``i`` uses ``plan_seed(seed, i)``; None: drawn once.
        params: IMPSO parameters (``IMPSOParams`` names), over the navigators' protocol
            (``anytime=False``); e.g. ``{"swarm_size": 80}``.
        warm_iterations: iterations of a warm-started plan (>= 1).

    Attributes:
        checks: segments checked by each plan, in order (its objective's, plus a warm
            start's re-checks of the kept roadmap against the new rectangles): the collision
            checks of a plan, the machine-independent measure of its work.
        warm: per plan, whether it was warm-started.
        optimizer: the last plan's :class:`~impso_ompl.swarm.SwarmOptimizer` (None before
            the first plan or after a crash).
    """

    def __init__(
        self,
        name: str = WARM,
        seed: int | None = None,
        params: Mapping[str, Any] = (),
        warm_iterations: int = WARM_ITERATIONS,
    ) -> None:
        from impso_ompl.swarm.params import IMPSOParams

        if name not in (WARM, COLD):
            raise ValueError(f"name: expected {WARM!r} or {COLD!r}, got {name!r}")
        if isinstance(warm_iterations, bool) or not isinstance(warm_iterations, int):
            raise ValueError(f"warm_iterations: must be an integer >= 1, got {warm_iterations!r}")
        if warm_iterations < 1:
            raise ValueError(f"warm_iterations: must be an integer >= 1, got {warm_iterations!r}")
        self.name = name
        self.params = dict(params)
        chosen = {"anytime": False, **self.params}
        self._cold = IMPSOParams().replace(**chosen)  # ValueError naming a bad parameter
        self._warm = self._cold.replace(
            iterations=warm_iterations, init_roadmap=WARM_ROADMAP_SHARE * self._cold.init_roadmap
        )
        self._seed = base_seed(seed)
        self._count = 0
        self._kept: tuple[Any, World] | None = None  # (optimizer, the world it planned on)
        self.checks: list[int] = []
        self.warm: list[bool] = []
        self.optimizer: Any = None
        self._added: _AddedViolation | None = None

    def reset(self) -> None:
        """Forget the kept optimizer and restart the plan counter (seeds repeat)."""
        self._count = 0
        self._kept = None
        self.checks, self.warm = [], []
        self.optimizer = None

    def plan(self, known: World, time_limit: float) -> PlanResult:
        """Plan on ``known`` (cold, or warm from the previous plan) for at most
        ``time_limit`` s; an exact (collision-free) path or None."""
        t0 = time.perf_counter()
        seed = plan_seed(self._seed, self._count)
        self._count += 1
        kept, self._kept = self._kept, None
        self.optimizer = None
        try:
            opt, warm = self._optimizer(known, kept, seed)
            opt.run(lambda: time.perf_counter() - t0 >= time_limit)
        except Exception as exc:  # a planner must never crash the navigation
            message = f"{type(exc).__name__}: {exc}"
            return PlanResult(None, PLAN_CRASH, time.perf_counter() - t0, message)
        self.optimizer = opt
        self.checks.append(opt.checks + (self._added.segments if warm else 0))
        self.warm.append(warm)
        if not opt.feasible:  # (a clock that fired before the swarm had a path)
            straight = np.array([known.start, known.goal], dtype=np.float64)
            seconds = time.perf_counter() - t0
            if BatchChecker.from_world(known).paths_valid(straight[None])[0]:
                return PlanResult(straight, PLAN_EXACT, seconds, STRAIGHT)
            return PlanResult(None, PLAN_TIMEOUT, seconds, f"none in {time_limit:g} s")
        seconds = time.perf_counter() - t0
        if self.name == WARM:
            self._kept = (opt, known)
        return PlanResult(opt.best_path(), PLAN_EXACT, seconds)

    def _optimizer(self, known: World, kept: tuple[Any, World] | None, seed: int) -> Any:
        """(optimizer for this plan, whether it is warm-started)."""
        from impso_ompl.swarm.objective import PathObjective
        from impso_ompl.swarm.optimizer import SwarmOptimizer

        objective = PathObjective.from_checker(
            BatchChecker.from_world(known), known.start, known.goal
        )
        rng = np.random.default_rng(seed)
        added = None if kept is None else _added_rectangles(kept[1], known)
        if kept is not None and added is not None:
            self._added = _AddedViolation(known, added)
            opt = kept[0].warm_start(
                objective,
                known.start,
                params=self._warm,
                rng=rng,
                added=self._added,
                region=_region(known, added),
            )
            return opt, True
        xmin, ymin, xmax, ymax = known.bounds
        lower, upper = np.array([xmin, ymin]), np.array([xmax, ymax])
        opt = SwarmOptimizer(objective, known.start, known.goal, lower, upper, self._cold, rng)
        return opt, False


def _added_rectangles(before: World, now: World) -> tuple[Rectangle, ...] | None:
    """The rectangles of ``now`` that ``before`` lacks, or None when ``now`` is not
    ``before`` with more rectangles (other bounds, radius, goal, or a rectangle removed)."""
    same = (before.bounds, before.robot_radius, before.goal) == (
        now.bounds, now.robot_radius, now.goal
    )  # fmt: skip
    if not same:
        return None
    old = set(before.rectangles)
    if not old <= set(now.rectangles):
        return None
    return tuple(r for r in now.rectangles if r not in old)


def _region(
    known: World, rectangles: tuple[Rectangle, ...]
) -> tuple[FloatArray, FloatArray] | None:
    """``(lower, upper)`` (2,) each: the box of the new ``rectangles`` grown by the robot's
    radius plus :data:`REGION_MARGIN` of the map's diagonal (where detours around them run);
    None when there are none."""
    if not rectangles:
        return None
    corners = Obstacles.from_rectangles(rectangles).corners().reshape(-1, 2)
    xmin, ymin, xmax, ymax = known.bounds
    grow = known.robot_radius + REGION_MARGIN * float(np.hypot(xmax - xmin, ymax - ymin))
    return corners.min(axis=0) - grow, corners.max(axis=0) + grow


class _AddedViolation:
    """The graded violation ``(B, L, 2) -> (B,)`` of ``rectangles`` alone (in ``known``'s
    bounds, with its radius): what the newly known world adds to the previous one; counts
    the segments it checks (``segments``, as ``PathObjective`` does)."""

    def __init__(self, known: World, rectangles: tuple[Rectangle, ...]) -> None:
        from impso_ompl.swarm.violation import PenetrationViolation

        obstacles = Obstacles.from_rectangles(rectangles) if rectangles else Obstacles.empty()
        checker = BatchChecker(obstacles, known.robot_radius, known.bounds)
        self._violation = PenetrationViolation(checker)
        self.segments = 0

    def __call__(self, paths: FloatArray) -> FloatArray:
        self.segments += paths.shape[0] * max(paths.shape[1] - 1, 1)
        return np.asarray(self._violation(paths), dtype=np.float64)
