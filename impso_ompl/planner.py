"""IMPSO as an OMPL planner: a thin ``ompl.base.Planner`` adapter over the numpy swarm core.

The search itself is :class:`impso_ompl.swarm.SwarmOptimizer` (pure numpy, tested without
OMPL). This module only does what ties it to OMPL, in the shape of OMPL's ``RRT.cpp``:

* ``setup()`` and ``clear()`` chain to ``ob.Planner`` (``clear`` also forgets the swarm, so
  every run of an ``ompl.tools.Benchmark`` starts afresh); a second ``solve()`` continues
  the current swarm.
* ``solve(ptc)``: ``checkValidity()``; the start from the planner input states
  (``nextStart()``: the first valid one; a start in collision or out of bounds gives
  ``INVALID_START``); the goal must be a ``GoalSampleableRegion`` (``GoalState``,
  ``GoalStates``, ...; anything else gives ``UNRECOGNIZED_GOAL_TYPE``) and the swarm aims
  at its first valid sample (``nextGoal()``, which checks bounds and validity as OMPL does;
  none gives ``INVALID_GOAL``). If ``ptc`` has already fired before a new swarm is
  initialised, ``solve`` returns ``TIMEOUT`` at once. Otherwise the core
  (``SwarmOptimizer.run``) runs with ``should_stop = lambda: bool(ptc())``: the
  initialisation (roadmap + particles), ``iterations`` iterations (per ``solve`` call;
  0 = no limit, until ``ptc``), then, like OMPL's planners, it keeps working while no
  feasible path is known: the roadmap doubles (bounded memory), the worst particles are
  re-seeded from its paths and more iterations run, until a path is feasible or ``ptc``
  fires (so an unsolvable problem costs its whole time limit, as with RRT); then the final
  refinement. The core asks ``ptc`` between units of work of a few milliseconds (roadmap
  blocks, chunks of each batch evaluation, refinement half sweeps), so ``solve`` returns
  within a few ms of ``ptc`` firing, with the best path found so far (an
  ``APPROXIMATE_SOLUTION`` if it is not valid, see below). With ``iterations = 0`` the
  search only ends when ``ptc`` fires, so the refinement gets no time: use an iteration
  budget for refined paths.
* The best path is re-verified with OMPL's own checkers (``si.satisfiesBounds`` and
  ``si.isValid`` on every vertex, ``si.checkMotion`` on every segment). Only a path that
  passes all of them and ends in the goal is an ``EXACT_SOLUTION``. Otherwise the longest
  valid prefix, cut at its vertex closest to the goal, is an ``APPROXIMATE_SOLUTION``
  (difference = that vertex's distance to the goal), or ``TIMEOUT`` when no vertex beyond
  the start gets closer. Every path goes to ``pdef.addSolutionPath(path, approximate,
  difference, getName())``.
* As with OMPL's planners, call ``clear()`` (``ss.clear()``) after changing the start or the
  goal: the start and goal are read once per run from the planner input states.
* No exception escapes ``solve`` (it would abort a whole Benchmark): it is logged with
  ``OMPL_ERROR`` and ``CRASH`` is returned.

Fitness: when the motion validator is the project's own
(:class:`impso_ompl.collision.CapsuleMotionValidator`) the swarm uses its vectorised
``batch`` checker (``PathObjective.from_checker(batch, start, goal)``); with any other OMPL
setup (any dimension, a Python validity function, a C++ motion validator) it falls back
to :class:`impso_ompl.ompl_objective.SpaceInformationViolation`.

Parameters: one ``setX``/``getX`` pair per row of :data:`IMPSO.PARAMS` (the core's table),
generated from it (``swarm_size`` -> ``setSwarmSize``/``getSwarmSize``, ``seed`` ->
``setSeed``/``getSeed``); keyword arguments of the constructor take the same names. A bad
value raises ``ValueError`` naming the parameter and the value. The planner's name encodes
the non-default settings but the seed (``IMPSO[N=80,vrs=off]``), so Benchmark
configurations stay apart.

Randomness: one ``numpy.random.Generator`` per swarm, seeded with the planner's seed. When no
seed is set, each new swarm draws its seed from an ``ompl.util.RNG`` created with the
planner, so ``ompl.util.RNG.setSeed(s)`` (called before any planner exists) makes IMPSO
reproducible too; :meth:`IMPSO.getSeed` then tells the seed of the current swarm.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from impso_ompl.collision import CapsuleMotionValidator
from impso_ompl.ompl_objective import (
    BallGoal,
    RegionGoal,
    SpaceInformationViolation,
    goal_region,
)
from impso_ompl.swarm.objective import PathObjective
from impso_ompl.swarm.optimizer import SwarmOptimizer
from impso_ompl.swarm.params import PARAMS, IMPSOParams, Param

FloatArray = NDArray[np.float64]

__all__ = ["IMPSO", "accessor_names", "configuration_name"]

#: Name of the planner with every parameter at its default.
BASE_NAME = "IMPSO"
#: Short labels used in the configuration name (other parameters appear under their name).
SHORT_LABELS = {"swarm_size": "N", "waypoints": "K", "iterations": "it"}
#: Largest seed drawn from ``ompl.util.RNG`` when no seed is set (C++ ``int`` range).
MAX_DRAWN_SEED = 2**31 - 1
#: Intermediate reports (OMPL verification + ``addSolutionPath``) may take at most this share
#: of a solve's time; the best path is always reported when ``solve`` ends. The core's
#: trajectory does not depend on it (reports only read the core's best path).
PUBLISH_SHARE = 0.05
#: A goal without samples (only ``distanceGoal``): uniform states drawn to find one inside,
#: in chunks between ptc checks; their random stream is the swarm seed's second one.
AIM_DRAWS = 8192
AIM_CHUNK = 256
AIM_STREAM = 1
#: Most seconds :func:`warm_up` spends (it stops after two improvement rounds, ~30 ms).
WARM_SECONDS = 0.1


def accessor_names(name: str) -> tuple[str, str]:
    """``("setX", "getX")`` for a parameter name: ``swarm_size`` -> ``setSwarmSize``."""
    suffix = "".join(part[:1].upper() + part[1:] for part in name.split("_"))
    return f"set{suffix}", f"get{suffix}"


def label_value(value: object) -> str:
    """A parameter value as configuration names and planner texts write it (``on``/``off``,
    ``a/b/c``, ``%g``)."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, (tuple, list)):
        return "/".join(label_value(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def configuration_name(params: IMPSOParams, base: str = BASE_NAME) -> str:
    """``base`` plus the non-default settings but the seed, e.g. ``IMPSO[N=80,vrs=off]``."""
    changed = {k: v for k, v in params.non_default().items() if k != "seed"}
    if not changed:
        return base
    parts = [f"{SHORT_LABELS.get(k, k)}={label_value(v)}" for k, v in changed.items()]
    return f"{base}[{','.join(parts)}]"


def _status(kind: Any) -> ob.PlannerStatus:
    return ob.PlannerStatus(kind)


class IMPSO(ob.Planner):
    """The IMPSO path planner (Kumar & Sikander 2022) for a ``RealVectorStateSpace``.

    Args:
        si: space information over a ``RealVectorStateSpace`` of any dimension D with
            finite bounds (the waypoints' search box).
        **params: any :class:`~impso_ompl.swarm.params.IMPSOParams` field, e.g.
            ``swarm_size=80, vrs=False, seed=1`` (seed None: drawn from ``ompl.util.RNG``).

    Raises:
        TypeError: the state space is not a ``RealVectorStateSpace``.
        ValueError: a parameter or the seed is impossible (message names it and its value).
    """

    #: The parameter table (name, default, range, equation, source, doc) of the core.
    PARAMS: ClassVar[tuple[Param, ...]] = PARAMS

    def __init__(self, si: ob.SpaceInformation, **params: Any) -> None:
        super().__init__(si, BASE_NAME)
        space = si.getStateSpace()
        if not isinstance(space, ob.RealVectorStateSpace):
            raise TypeError(
                f"IMPSO: needs a RealVectorStateSpace, got {type(space).__name__} "
                f"(state space {space.getName()!r})"
            )
        self._params = IMPSOParams().replace(**params)
        # Created now, like RRT's rng_: its seed comes from OMPL's global seed sequence.
        self._ompl_rng = ou.RNG()
        self._auto_name = True
        self._forget_problem()
        self._rename()

    # ------------------------------------------------------------------ OMPL lifecycle

    def setup(self) -> None:
        """Chain to ``ob.Planner.setup`` (sets the space information up if needed); the
        first setup in a process also warms the swarm core up (:func:`warm_up`), outside
        any time limit (``SimpleSetup.solve`` sets up before its clock starts)."""
        ob.Planner.setup(self)
        warm_up()

    def clear(self) -> None:
        """Forget the swarm, start and goal (chains to ``ob.Planner.clear``)."""
        ob.Planner.clear(self)
        self._forget_problem()

    def solve(self, ptc: ob.PlannerTerminationCondition) -> ob.PlannerStatus:
        """Run (or continue) the swarm: ``iterations`` (0: until ``ptc``), more while nothing
        is feasible, the refinement; ``ptc`` interrupts any stage.

        Returns ``EXACT_SOLUTION``, ``APPROXIMATE_SOLUTION``, ``TIMEOUT``, ``INVALID_START``,
        ``INVALID_GOAL``, ``UNRECOGNIZED_GOAL_TYPE`` or ``CRASH`` (an exception, logged).
        """
        try:
            return self._solve(ptc)
        except Exception as exc:  # an exception escaping solve aborts a whole Benchmark
            ou.OMPL_ERROR(f"{self.getName()}: solve failed: {type(exc).__name__}: {exc}")
            return _status(ob.PlannerStatus.CRASH)

    def setName(self, name: str) -> None:
        """Set a fixed name (parameter changes no longer rename the planner)."""
        self._auto_name = False
        ob.Planner.setName(self, name)

    # ------------------------------------------------------------------ parameters

    @property
    def params(self) -> IMPSOParams:
        """The current (validated, frozen) parameters."""
        return self._params

    def setParams(self, **changes: Any) -> None:
        """Set several parameters at once (validated together)."""
        new = self._params.replace(**changes)
        if new != self._params:
            budget_only = set(changes) <= {"iterations"}
            self._params = new
            if not budget_only:
                self._optimizer = None  # takes effect with a fresh swarm
            self._rename()

    def setSeed(self, seed: int | None) -> None:
        """Seed of the swarm's generator; None draws one from ``ompl.util.RNG`` per swarm.
        The next ``solve`` starts a fresh swarm from it."""
        self.setParams(seed=seed)
        self._optimizer = None
        self._swarm_seed = None

    def getSeed(self) -> int | None:
        """The seed set, or (none set) the seed drawn for the current swarm, else None."""
        return self._params.seed if self._params.seed is not None else self._swarm_seed

    # ------------------------------------------------------------------ results

    @property
    def optimizer(self) -> SwarmOptimizer | None:
        """The current swarm (None before the first ``solve`` and after ``clear``)."""
        return self._optimizer

    @property
    def objective_kind(self) -> str | None:
        """``"batch"`` (the project's vectorised checker) or ``"ompl"`` (per-query fallback)."""
        return self._objective_kind

    @property
    def history(self) -> dict[str, FloatArray]:
        """Per-iteration arrays of the current swarm (``iteration``, ``time``, ``best_cost``,
        ``best_violation``, ``feasible``, ``mean_cost``); empty before the first ``solve``."""
        return {} if self._optimizer is None else self._optimizer.history

    def convergence_iteration(self, rel_tol: float = 1e-3) -> int:
        """First iteration after which the best cost stays within ``rel_tol`` (relative) of
        its final value (see ``SwarmOptimizer.convergence_iteration``)."""
        if self._optimizer is None:
            raise RuntimeError(f"{self.getName()}: convergence_iteration needs a solve() first")
        return self._optimizer.convergence_iteration(rel_tol)

    @property
    def batch_checks(self) -> int:
        """Segments the swarm checked in numpy batches (the project's vectorised checker;
        a zero-length segment is a state check) since the swarm was created; 0 with the
        fallback objective, whose checks are OMPL's ``isValid``/``checkMotion`` calls. With
        the project's checkers, IMPSO's collision checks are this plus the OMPL calls its
        verification made (``problem.collision_checks``)."""
        opt = self._optimizer
        return 0 if opt is None or self._objective_kind != "batch" else opt.checks

    @property
    def improvements(self) -> dict[str, FloatArray]:
        """The current swarm's improvements of the best cost (``time`` since the swarm was
        created, ``iteration``, ``checks``, ``cost``); empty before the first ``solve``."""
        return {} if self._optimizer is None else self._optimizer.improvements

    @property
    def iterations_last_solve(self) -> int:
        """Swarm iterations run by the last ``solve`` call (persistence rounds' included)."""
        return self._last_iterations

    @property
    def last_solve_profile(self) -> dict[str, float]:
        """Seconds of the last ``solve`` that got to the swarm: ``total``, ``swarm`` (the
        core's iterations and refinement) and ``verify`` (OMPL re-check and path output);
        the rest of ``total`` is the adapter's own set-up."""
        return dict(self._last_profile)

    # ------------------------------------------------------------------ internals

    def _forget_problem(self) -> None:
        self._optimizer: SwarmOptimizer | None = None
        self._objective_kind: str | None = None
        self._start: FloatArray | None = None
        self._goal: FloatArray | None = None
        self._swarm_seed: int | None = None
        self._seed_fresh = False  # drawn for a goal search, for the swarm made next
        self._region: BallGoal | RegionGoal | None = None
        self._last_iterations = 0
        self._last_profile: dict[str, float] = {}
        self._published_cost = float("inf")  # best cost added to the problem definition
        self._exact = False  # an exact solution of the current swarm was added
        self._satisfied = False  # the objective's isSatisfied held for the last one added
        self._last_publish = 0.0
        self._verify_last = 0.0
        self._verify_seconds = 0.0

    def _rename(self) -> None:
        if self._auto_name:
            ob.Planner.setName(self, configuration_name(self._params))

    def _set_param(self, name: str, value: Any) -> None:
        self.setParams(**{name: value})

    def _dimension(self) -> int:
        return int(self.getSpaceInformation().getStateSpace().getDimension())

    def _bounds(self) -> tuple[FloatArray, FloatArray]:
        b = self.getSpaceInformation().getStateSpace().getBounds()
        lower = np.array(list(b.low), dtype=np.float64)
        upper = np.array(list(b.high), dtype=np.float64)
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError(f"state space bounds must be finite, got {lower} .. {upper}")
        return lower, upper

    def _read(self, state: ob.State) -> FloatArray:
        return np.array([state[i] for i in range(self._dimension())], dtype=np.float64)

    def _take_start(self, pis: ob.PlannerInputStates) -> FloatArray | None:
        """First valid start not yet seen (OMPL checks bounds and validity); the rest are
        consumed. The state is borrowed: its numbers are copied out at once."""
        first = None
        st = pis.nextStart()
        while st is not None:
            if first is None:
                first = self._read(st)
            else:
                ou.OMPL_WARN(f"{self.getName()}: uses the first valid start state only")
            st = pis.nextStart()
        return first

    def _take_goal(
        self, pis: ob.PlannerInputStates, goal: ob.Goal, ptc: ob.PlannerTerminationCondition
    ) -> FloatArray | None:
        """First valid goal sample. ``nextGoal()`` without ``ptc`` never waits; only a goal
        that samples lazily in the background is waited for (until ``ptc``)."""
        st = pis.nextGoal()
        while st is None and pis.haveMoreGoalStates() and not ptc():
            st = pis.nextGoal()
        if st is None and goal.hasType(ob.GOAL_LAZY_SAMPLES):
            st = pis.nextGoal(ptc)
        return None if st is None else self._read(st)

    def _find_goal_state(
        self, goal: ob.Goal, ptc: ob.PlannerTerminationCondition
    ) -> FloatArray | None:
        """A goal without samples (only ``distanceGoal``): of up to :data:`AIM_DRAWS`
        uniform states (drawn from the swarm's seed, in chunks between ``ptc`` checks), the
        valid one in the region nearest to the start; if none is in it, the valid one
        nearest to the region (the swarm then aims there and the answer is approximate)."""
        si = self.getSpaceInformation()
        lower, upper = self._bounds()
        self._swarm_seed = None
        rng = np.random.default_rng([self._draw_seed(), AIM_STREAM])
        self._seed_fresh = True  # the swarm about to be made uses this seed too
        region = self._region
        assert region is not None and self._start is not None
        best, best_key = None, (True, math.inf)
        scratch = si.allocState()
        for _ in range(0, AIM_DRAWS, AIM_CHUNK):
            if ptc():
                break
            pts = rng.uniform(lower, upper, size=(AIM_CHUNK, lower.shape[0]))
            dist = region.distance(pts)
            for k in np.argsort(dist, kind="stable"):
                key = (
                    bool(dist[k] > region.threshold),
                    float(np.linalg.norm(pts[k] - self._start)),
                )
                if key[0] and not best_key[0]:
                    break  # outside, and an inside state is known
                if not key < best_key:
                    continue
                for i, v in enumerate(pts[k].tolist()):
                    scratch[i] = v
                if si.satisfiesBounds(scratch) and si.isValid(scratch):
                    if key[0]:  # outside: only the nearest to the region matters
                        key = (True, float(dist[k]))
                        if key < best_key:
                            best, best_key = pts[k].copy(), key
                        break
                    best, best_key = pts[k].copy(), key
        return best

    def _satisfies(self, goal: ob.Goal, state: ob.State) -> bool:
        """Whether ``state`` is in the goal (through the Python ``distanceGoal`` of a
        ``GoalRegion`` subclass, which OMPL's C++ ``isSatisfied`` does not reach)."""
        if isinstance(self._region, RegionGoal):
            d = self._dimension()
            return self._region.satisfied(np.array([state[i] for i in range(d)]))
        return bool(goal.isSatisfied(state))

    def _make_objective(self, start: FloatArray, goal: FloatArray) -> PathObjective:
        si = self.getSpaceInformation()
        mv = si.getMotionValidator()
        region = self._region
        if isinstance(mv, CapsuleMotionValidator) and start.shape == (2,):
            self._objective_kind = "batch"
            objective = PathObjective.from_checker(mv.batch, start, goal)
            objective.goal_region = region
            return objective
        self._objective_kind = "ompl"
        return PathObjective(start, goal, SpaceInformationViolation(si), goal_region=region)

    def _draw_seed(self) -> int:
        """The seed of the current swarm: the one set, or one drawn from ``ompl.util.RNG``
        (once per swarm)."""
        if self._swarm_seed is None:
            seed = self._params.seed
            if seed is None:
                seed = int(self._ompl_rng.uniformInt(0, MAX_DRAWN_SEED))
            self._swarm_seed = seed
        return self._swarm_seed

    def _new_optimizer(self) -> SwarmOptimizer:
        assert self._start is not None and self._goal is not None
        if not self._seed_fresh:  # a new swarm draws a new seed (unless one is set)
            self._swarm_seed = None
        seed = self._draw_seed()
        self._seed_fresh = False
        lower, upper = self._bounds()
        objective = self._make_objective(self._start, self._goal)
        rng = np.random.default_rng(seed)
        return SwarmOptimizer(objective, self._start, self._goal, lower, upper, self._params, rng)

    def _solve(self, ptc: ob.PlannerTerminationCondition) -> ob.PlannerStatus:
        t_begin = time.perf_counter()
        self.checkValidity()
        name = self.getName()
        pdef = self.getProblemDefinition()
        pis = self.getPlannerInputStates()

        start = self._take_start(pis)
        if start is not None and (self._start is None or not np.array_equal(start, self._start)):
            self._start, self._optimizer = start, None
        if self._start is None:
            ou.OMPL_ERROR(f"{name}: There are no valid initial states!")
            return _status(ob.PlannerStatus.INVALID_START)

        goal = pdef.getGoal()
        if not goal.hasType(ob.GOAL_REGION):
            ou.OMPL_ERROR(f"{name}: Unknown type of goal (needs a GoalRegion)")
            return _status(ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE)
        if self._goal is None:
            self._region = goal_region(self.getSpaceInformation(), goal)
            if goal.hasType(ob.GOAL_SAMPLEABLE_REGION):
                self._goal = self._take_goal(pis, goal, ptc)
            else:
                self._goal = self._find_goal_state(goal, ptc)
            self._optimizer = None
            if self._goal is None:
                ou.OMPL_ERROR(f"{name}: There are no valid goal states!")
                return _status(ob.PlannerStatus.INVALID_GOAL)

        if self._optimizer is None:
            self._optimizer = self._new_optimizer()
            self._published_cost, self._exact = float("inf"), False
        opt = self._optimizer
        t_swarm = time.perf_counter()
        self._last_iterations = 0
        if not opt.initialised and ptc():  # no time to build anything
            elapsed = time.perf_counter() - t_begin
            self._last_profile = {"total": elapsed, "swarm": 0.0, "verify": 0.0}
            return _status(ob.PlannerStatus.TIMEOUT)

        self._verify_seconds = 0.0
        self._satisfied = False
        objective = pdef.getOptimizationObjective() if pdef.hasOptimizationObjective() else None

        def should_stop() -> bool:  # the core's one stop check; improvements go out here
            if opt.feasible and opt.best_cost < self._published_cost and self._publish_now():
                self._publish(opt, goal, objective)
            return self._satisfied or bool(ptc())

        before = opt.iteration
        opt.params = self._params  # differs from the swarm's at most in the budget, iterations
        opt.run(should_stop)
        self._last_iterations = opt.iteration - before
        t_verify = time.perf_counter()
        status = self._finish(opt, goal, objective)
        t_end = time.perf_counter()
        self._last_profile = {
            "total": t_end - t_begin,
            "swarm": t_verify - t_swarm - self._verify_seconds,
            "verify": t_end - t_verify + self._verify_seconds,
        }
        return status

    def _publish_now(self) -> bool:
        """Whether an intermediate report is due: its verification may cost at most
        :data:`PUBLISH_SHARE` of the time since the last one (a report at the end of
        ``solve`` is always made)."""
        return time.perf_counter() - self._last_publish >= self._verify_last / PUBLISH_SHARE

    def _publish(self, opt: SwarmOptimizer, goal: ob.Goal, objective: Any) -> bool:
        """Verify the core's best path with OMPL's checkers and add it to the problem
        definition as an exact solution (False, and nothing added, if OMPL rejects it);
        checks the objective's ``isSatisfied`` on its cost."""
        t = time.perf_counter()
        cost = opt.best_cost
        path = _without_trailing_copies(opt.best_path())
        solution, valid = self._verified(path)
        if valid == path.shape[0] and self._satisfies(goal, solution.getState(valid - 1)):
            self.getProblemDefinition().addSolutionPath(solution, False, 0.0, self.getName())
            self._published_cost = cost
            if objective is not None:
                self._satisfied = bool(objective.isSatisfied(solution.cost(objective)))
            accepted = True
        else:
            self._published_cost = min(self._published_cost, cost)  # do not retry this one
            ou.OMPL_WARN(f"{self.getName()}: OMPL's checkers reject a path the swarm accepts")
            accepted = False
        self._last_publish = time.perf_counter()
        self._verify_last = self._last_publish - t
        self._verify_seconds += self._verify_last
        self._exact = self._exact or accepted
        return accepted

    def _finish(self, opt: SwarmOptimizer, goal: ob.Goal, objective: Any) -> ob.PlannerStatus:
        """The status of a solve: the best path published if it is not yet; an exact solution
        if one was ever published; else the valid prefix of the best path (approximate)."""
        if opt.feasible and opt.best_cost < self._published_cost:
            self._publish(opt, goal, objective)
        if self._exact:
            return _status(ob.PlannerStatus.EXACT_SOLUTION)
        return self._report(opt.best_path(), goal)

    def _verified(self, path: FloatArray) -> tuple[og.PathGeometric, int]:
        """``(solution, valid)``: the longest prefix of ``path`` (L, D) whose vertices pass
        ``si.satisfiesBounds`` and ``si.isValid`` and whose segments pass ``si.checkMotion``,
        as an ``og.PathGeometric`` of ``valid`` states (``valid == L``: all of it)."""
        si = self.getSpaceInformation()
        states = [si.allocState(), si.allocState()]
        dim = path.shape[1]
        rows = path.tolist()

        def load(k: int) -> ob.State:
            s = states[k % 2]
            for i in range(dim):
                s[i] = rows[k][i]
            return s

        # the fallback objective's memo: segments OMPL accepted or rejected in the search are
        # not asked again (the same checker's verdict on the same numbers)
        violation = getattr(getattr(self._optimizer, "objective", None), "violation_fn", None)
        known = getattr(violation, "known_free", None)
        blocked = getattr(violation, "known_blocked", None)
        solution = og.PathGeometric(si)
        valid = 0
        for k in range(path.shape[0]):
            s = load(k)
            if k > 0 and known is not None and known(path[k - 1], path[k]):
                solution.append(s)
                valid = k + 1
                continue
            if k > 0 and blocked is not None and blocked(path[k - 1], path[k]):
                break  # (rejected by the same checker: OMPL would stop here too)
            if not (si.satisfiesBounds(s) and si.isValid(s)):
                break
            if k > 0 and not si.checkMotion(load(k - 1), s):
                break
            solution.append(s)  # append copies the state
            valid = k + 1
        return solution, valid

    def _report(self, path: FloatArray, goal: ob.Goal) -> ob.PlannerStatus:
        """No exact solution: add the valid prefix of ``path`` (L, D), cut at its vertex
        closest to the goal, as an approximate solution (``TIMEOUT`` when no vertex beyond
        the start gets closer)."""
        solution, valid = self._verified(_without_trailing_copies(path))
        distances = [goal.distanceGoal(solution.getState(k)) for k in range(valid)]
        best = int(np.argmin(distances)) if distances else 0
        if best == 0:  # no vertex beyond the start gets closer to the goal
            return _status(ob.PlannerStatus.TIMEOUT)
        prefix = og.PathGeometric(self.getSpaceInformation())
        for k in range(best + 1):
            prefix.append(solution.getState(k))
        self.getProblemDefinition().addSolutionPath(
            prefix, True, float(distances[best]), self.getName()
        )
        return _status(ob.PlannerStatus.APPROXIMATE_SOLUTION)


_WARM = False


def warm_up() -> None:
    """Run the swarm core once on a tiny 2-D problem (0.1 s of work at most, once per
    process), so that a process's first ``solve`` does not pay numpy's and the core's
    first-call costs (lazy imports, first uses of ``np.unique`` on complex rows and the
    like: measured 10 ms of a first 0.1 s solve) inside its time limit."""
    global _WARM
    if _WARM:
        return
    _WARM = True
    from impso_ompl.geometry import BatchChecker, Obstacles

    box = Obstacles(np.array([[5.0, 5.0]]), np.array([[1.0, 3.0]]), np.zeros(1))
    checker = BatchChecker(box, 0.1, (0.0, 0.0, 10.0, 10.0))
    start, goal = np.array([1.0, 5.0]), np.array([9.0, 5.0])
    objective = PathObjective.from_checker(checker, start, goal)
    params = IMPSOParams(swarm_size=6, seed=0)
    opt = SwarmOptimizer(objective, start, goal, np.zeros(2), np.full(2, 10.0), params)
    t0 = time.perf_counter()
    opt.run(lambda: opt.improve_rounds >= 2 or time.perf_counter() - t0 > WARM_SECONDS)


def _without_trailing_copies(path: FloatArray) -> FloatArray:
    """(L', D) ``path`` without the copies of its last vertex at its end (a path that ends
    in a goal region has its tail collapsed onto the entry vertex); at least two vertices
    are kept (start == goal: the path of two equal states, as OMPL's RRT* reports it)."""
    last = path.shape[0] - 1
    while last > 1 and np.array_equal(path[last - 1], path[-1]):
        last -= 1
    return path[: last + 1]


def _install_accessors(cls: type[IMPSO]) -> None:
    """Add ``setX``/``getX`` for every row of ``cls.PARAMS`` the class does not define."""
    for spec in cls.PARAMS:
        set_name, get_name = accessor_names(spec.name)
        if set_name in vars(cls) or get_name in vars(cls):
            continue

        def getter(self: IMPSO, _name: str = spec.name) -> Any:
            return getattr(self._params, _name)

        def setter(self: IMPSO, value: Any, _name: str = spec.name) -> None:
            self._set_param(_name, value)

        for fn, fname, doc in (
            (getter, get_name, f"{spec.doc} (default {spec.default!r}; {spec.equation})."),
            (setter, set_name, f"Set {spec.doc} (range {spec.range}); ValueError if impossible."),
        ):
            fn.__name__ = fname
            fn.__qualname__ = f"{cls.__name__}.{fname}"
            fn.__doc__ = doc
            setattr(cls, fname, fn)


_install_accessors(IMPSO)
