"""Planners a navigating robot calls on what it knows: one small protocol, four kinds.

A :class:`Replanner` plans on a *known world*: a :class:`~impso_ompl.world.World` with the
true world's bounds, radius and goal, the rectangles discovered so far and the robot's
position as its start (:func:`known_world`). ``plan(known, time_limit)`` returns a
:class:`PlanResult` ``(path, status, seconds, message)``; ``reset()`` forgets everything
kept between plans (a navigation calls it once before its first plan). The navigator
re-verifies every path it gets (:mod:`impso_ompl.navigation.execution`), so a replanner
need not be trusted.

Kinds (:func:`make_replanner` by name):

* ``"optimal"`` (:class:`OptimalReplanner`): the exact shortest path of the known world
  (:func:`impso_ompl.optimal.shortest_path`, its certified upper-bound path). Deterministic,
  ignores the time limit; ``NoPathError`` gives the status ``"no path"``, a proof that the
  known world, hence the true one (it has more obstacles), has no path.
* any OMPL geometric planner by class name (``"RRTstar"``, ``"BITstar"``, ``"PRM"``, ...;
  case-insensitive; :class:`OMPLReplanner`): a fresh ``make_setup(known)`` and planner per
  plan, solved for ``time_limit`` seconds; only an exact solution counts.
* ``"IMPSO-cold"`` and ``"IMPSO"``
  (:class:`~impso_ompl.navigation.swarm_replanner.IMPSOReplanner`): IMPSO on the swarm core
  directly (pure numpy, the project's exact checker of the known world, no OMPL setup), in
  the paper's protocol (iterations, refinement, stop: a plan ends when it has a refined
  path, the time limit is a cap). ``"IMPSO-cold"`` starts a fresh optimizer per plan;
  ``"IMPSO"`` warm-starts every replan from the previous plan's optimizer
  (``SwarmOptimizer.warm_start``: its best and archive paths re-rooted at the robot, its
  roadmap kept and re-checked against the newly known rectangles only, then a short
  iteration budget). :mod:`~impso_ompl.navigation.swarm_replanner` says how and why.

Seeds. Plan ``i`` of a navigation with seed ``s`` uses :func:`plan_seed` ``(s, i)`` for
IMPSO's generator and for OMPL's global seed sequence (``ompl.util.RNG.setSeed``, called
just before the plan's setup and planner are created, so every OMPL random generator of the
plan is drawn from it). A planner that stops at its first solution (RRT, RRTConnect) then
repeats exactly; an anytime planner that uses its whole time limit (RRT*, BIT*, PRM) does as
many iterations as the clock allows and does not. The IMPSO replanners draw from
``numpy.random.default_rng(plan_seed(s, i))`` and repeat exactly (their work is counted in
iterations, not seconds) unless the time limit cuts a plan short.
``seed=None`` draws a base seed from the operating system once per replanner.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator, Mapping
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.world import World

__all__ = [
    "IMPSO_NAMES",
    "OPTIMAL",
    "PLAN_CRASH",
    "PLAN_EXACT",
    "PLAN_NO_PATH",
    "WARM_START_AVAILABLE",
    "OMPLReplanner",
    "OptimalReplanner",
    "PlanResult",
    "Replanner",
    "base_seed",
    "known_world",
    "make_replanner",
    "ompl_planner_names",
    "plan_seed",
    "planner_names",
]

FloatArray = NDArray[np.float64]

#: Name of the exact shortest-path replanner (the yardstick navigator).
OPTIMAL = "optimal"
#: The IMPSO replanners: warm-started and cold.
IMPSO_NAMES = ("IMPSO", "IMPSO-cold")
#: Whether ``"IMPSO"`` keeps its swarm, archive and roadmap across replans (it does).
WARM_START_AVAILABLE = True

#: Plan statuses of :class:`PlanResult` besides OMPL's own status strings.
PLAN_EXACT = "exact"
PLAN_NO_PATH = "no path"
PLAN_CRASH = "crash"


class PlanResult(NamedTuple):
    """What one call of :meth:`Replanner.plan` gives.

    Attributes:
        path: (L, 2) collision-free path from the known world's start to its goal, world
            units, or None.
        status: ``"exact"`` with a path; ``"no path"`` when the planner proved that none
            exists; otherwise why there is none (OMPL's status string, ``"crash"``).
        seconds: wall time of the call (set-up, planning and path extraction).
        message: details in words (empty when there is nothing to add).
    """

    path: FloatArray | None
    status: str
    seconds: float
    message: str = ""


@runtime_checkable
class Replanner(Protocol):
    """A planner a navigation calls again and again on a growing known world."""

    name: str

    def plan(self, known: World, time_limit: float) -> PlanResult:
        """Plan from ``known.start`` to ``known.goal`` among ``known.rectangles``."""
        ...

    def reset(self) -> None:
        """Forget everything kept between plans (called before a navigation's first plan)."""
        ...


def known_world(world: World, known: ArrayLike, position: ArrayLike) -> World:
    """The world as the robot knows it: ``world`` with only the rectangles ``known`` and
    ``position`` as its start.

    Args:
        world: the true world.
        known: (M,) bool mask or (k,) indices of the discovered rectangles.
        position: (2,) the robot's centre (must be a valid state of the true world, hence of
            the known one, which has fewer obstacles).

    Raises:
        WorldError: ``position`` is out of bounds or collides with a known rectangle.
    """
    mask = np.asarray(known)
    idx = np.flatnonzero(mask) if mask.dtype == bool else mask.astype(np.intp).reshape(-1)
    x, y = (float(v) for v in np.asarray(position, dtype=np.float64).reshape(2))
    return World(
        name=f"{world.name} (known)",
        description=f"{idx.size} of the {len(world.rectangles)} rectangles of {world.name}",
        bounds=world.bounds,
        robot_radius=world.robot_radius,
        start=(x, y),
        goal=world.goal,
        rectangles=tuple(world.rectangles[int(i)] for i in idx),
        source=world.source,
    )


def plan_seed(seed: int, index: int) -> int:
    """Seed in [1, 2**31 - 1] of plan ``index`` of a navigation seeded ``seed`` (both >= 0)."""
    state = np.random.SeedSequence([int(seed), int(index)]).generate_state(1)[0]
    return int(state) % (2**31 - 1) + 1


@contextlib.contextmanager
def _ompl_log(at_least: Any) -> Iterator[None]:
    """OMPL's log level raised to ``at_least`` (if lower) for the block, then restored."""
    from ompl import util as ou

    level = ou.getLogLevel()
    if level.value < at_least.value:
        ou.setLogLevel(at_least)
    try:
        yield
    finally:
        ou.setLogLevel(level)


def _seed_ompl(seed: int) -> None:
    """Re-seed OMPL's global seed sequence (OMPL re-seeds it even after the first draw)."""
    from ompl import util as ou

    with _ompl_log(ou.LOG_NONE):  # after the first draw OMPL logs a (harmless) error
        ou.RNG.setSeed(seed)


def base_seed(seed: int | None) -> int:
    """``seed``, or one drawn from the operating system when it is None."""
    if seed is None:
        return int(np.random.SeedSequence().generate_state(1)[0])
    return int(seed)


class OptimalReplanner:
    """The exact shortest path on the known world at every plan (the yardstick)."""

    name = OPTIMAL

    def reset(self) -> None:
        """Nothing is kept between plans."""

    def plan(self, known: World, time_limit: float) -> PlanResult:
        """``shortest_path(known).path``; ``time_limit`` is ignored (the method is exact)."""
        from impso_ompl.optimal import NoPathError, shortest_path

        t0 = time.perf_counter()
        try:
            optimum = shortest_path(known)
        except NoPathError as exc:
            return PlanResult(None, PLAN_NO_PATH, time.perf_counter() - t0, str(exc))
        path = np.array(optimum.path, dtype=np.float64)
        return PlanResult(path, PLAN_EXACT, time.perf_counter() - t0)


class OMPLReplanner:
    """An OMPL geometric planner (``ompl.geometric.<name>``) on a fresh setup per plan.

    Args:
        name: the planner's class name in ``ompl.geometric`` (exact spelling).
        seed: base seed (module docstring); None: drawn once from the operating system.
    """

    def __init__(self, name: str, seed: int | None = None) -> None:
        from ompl import geometric as og

        self.name = name
        self._cls = getattr(og, name)
        self._seed = base_seed(seed)
        self._count = 0

    def reset(self) -> None:
        """Restart the plan counter (plan seeds repeat from the first)."""
        self._count = 0

    def plan(self, known: World, time_limit: float) -> PlanResult:
        """Solve a fresh ``make_setup(known)`` for ``time_limit`` s; exact solutions only.
        OMPL's ``Info:`` lines are held back (log level at least ``LOG_WARN``)."""
        from ompl import util as ou

        t0 = time.perf_counter()
        seed = plan_seed(self._seed, self._count)
        self._count += 1
        try:
            with _ompl_log(ou.LOG_WARN):
                path, status = self._solve(known, time_limit, seed)
        except Exception as exc:  # a planner must never crash the navigation
            message = f"{type(exc).__name__}: {exc}"
            return PlanResult(None, PLAN_CRASH, time.perf_counter() - t0, message)
        seconds = time.perf_counter() - t0
        if path is None:
            return PlanResult(None, status, seconds, f"no exact solution in {time_limit:g} s")
        return PlanResult(path, PLAN_EXACT, seconds)

    def _solve(self, known: World, time_limit: float, seed: int) -> tuple[FloatArray | None, str]:
        """(exact path or None, OMPL's status string) of one fresh setup and planner."""
        from ompl import geometric as og

        from impso_ompl.problem import make_setup, path_to_array

        _seed_ompl(seed)  # before the setup and planner create their random generators
        ss = make_setup(known)
        planner = self._cls(ss.getSpaceInformation())
        ss.setPlanner(planner)
        status = ss.solve(float(time_limit))
        path = None
        if ss.haveExactSolutionPath():
            path = path_to_array(og.PathGeometric(ss.getSolutionPath()))  # a copy
        text = status.asString()
        ss.clear()
        del planner, ss
        return path, text


def ompl_planner_names() -> tuple[str, ...]:
    """Class names of the geometric planners ``ompl.geometric`` exposes, sorted."""
    from ompl import base as ob
    from ompl import geometric as og

    names = []
    for name in dir(og):
        cls = getattr(og, name)
        if isinstance(cls, type) and issubclass(cls, ob.Planner) and cls is not ob.Planner:
            names.append(name)
    return tuple(sorted(names))


def planner_names() -> tuple[str, ...]:
    """Every name :func:`make_replanner` accepts (OMPL's in their canonical spelling)."""
    return (OPTIMAL, *IMPSO_NAMES, *ompl_planner_names())


def make_replanner(
    planner: str | Replanner,
    *,
    seed: int | None = None,
    params: Mapping[str, Any] | None = None,
) -> Replanner:
    """The replanner called ``planner`` (case-insensitive), or ``planner`` itself if it is one.

    Args:
        planner: ``"optimal"``, ``"IMPSO"``, ``"IMPSO-cold"``, an OMPL planner class name, or
            any object with ``name``, ``plan`` and ``reset`` (:class:`Replanner`).
        seed: base seed of the plans (module docstring).
        params: IMPSO parameters (IMPSO planners only).

    Raises:
        ValueError: unknown name (the message lists the choices), ``params`` for a planner
            that takes none, or an impossible IMPSO parameter.
    """
    if not isinstance(planner, str):
        if isinstance(planner, Replanner):
            return planner
        raise ValueError(f"planner: expected a planner name or a Replanner, got {planner!r}")
    key = planner.strip().lower()
    if key in ("impso", "impso-cold"):
        from impso_ompl.navigation.swarm_replanner import IMPSOReplanner

        name = "IMPSO" if key == "impso" else "IMPSO-cold"
        return IMPSOReplanner(name, seed=seed, params=params or {})
    if params:
        raise ValueError(f"params: only IMPSO planners take parameters, got {dict(params)!r}")
    if key == OPTIMAL:
        return OptimalReplanner()
    for name in ompl_planner_names():
        if name.lower() == key:
            return OMPLReplanner(name, seed=seed)
    raise ValueError(f"planner: unknown planner {planner!r}; choose one of {_choices()}")


def _choices() -> str:
    return ", ".join(planner_names())
