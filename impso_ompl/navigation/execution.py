"""Navigation in partially known terrain: plan on what is known, move, sense, replan, arrive.

The robot (the world's disc of radius r) starts knowing nothing. The loop, after D* Lite's
(Koenig & Likhachev 2002) freespace navigation:

1. **Sense** (:class:`~impso_ompl.navigation.sensing.Sensor`): every rectangle the sensor
   reports from the current position becomes known, for good.
2. **Plan** on the known world (:func:`~impso_ompl.navigation.replanners.known_world`: the
   known rectangles only, the current position as start; unknown space is assumed free) with
   the replanner. Every path is re-verified before it is followed: it must start at the
   robot, end at the goal and pass the exact check (:class:`impso_ompl.geometry.BatchChecker`)
   against the known rectangles; otherwise the navigation stops with ``"planner failed"``.
3. **Move** one step along the plan: a straight move of at most ``step`` towards the plan's
   next vertex (a step never turns a corner; reaching a vertex ends the step there). Every
   executed step is checked against the *true* world with the exact checker before it is
   taken; a failing step would be refused (``"unsafe step refused"``), which the step
   inequality below rules out.
4. Sense again. **Replan** from the current position only when the remaining plan (from the
   robot through the plan's remaining vertices) collides with a rectangle discovered by this
   sensing; otherwise keep following it.

A shorter way never appears: knowledge only adds obstacles, so any path of the current known
world was also free in the known world the plan was made on. For the ``"optimal"`` replanner
the rest of its plan therefore stays a shortest path (a sub-path of a shortest path is a
shortest path between its ends), and for the other planners a shorter way is their own
sub-optimality, not news; so only blocked plans are replanned.

Stopping (:attr:`Navigation.status`): ``"reached"`` (the robot's centre is exactly the
goal); ``"no path on the known map"`` (the known world has no path, proved by the exact
shortest path: either the ``"optimal"`` replanner's or, after another planner found nothing,
a check with :func:`impso_ompl.optimal.shortest_path`; the true world, which has more
obstacles, has none either); ``"planner failed"`` (no exact path although the known world
has one, after ``retries`` more calls with the time limit doubled each time; an invalid
path; an exception); ``"step limit"``;
``"unsafe step refused"`` (never expected). The loop ends: every replan follows a newly
discovered rectangle, so there are at most M + 1 plans, each followed for finitely many
steps (and ``max_steps`` bounds the total anyway).

Start and goal inside an inflated obstacle. Every executed position passed the exact check
of the true world, so it is a valid state of every known world (a subset of the true
rectangles, same arithmetic); the goal is valid in the true world (``World`` checks it).
Neither can lie within r of a newly known rectangle. Should a known world still be
rejected (a bug), the navigation stops with ``"planner failed"`` and says so.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impso_ompl.geometry import BatchChecker, Obstacles
from impso_ompl.metrics import turning_angles
from impso_ompl.navigation.replanners import (
    PLAN_CRASH,
    PLAN_NO_PATH,
    PlanResult,
    Replanner,
    known_world,
    make_replanner,
)
from impso_ompl.navigation.sensing import Sensor
from impso_ompl.world import World, WorldError

__all__ = [
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RETRIES",
    "DEFAULT_STEP_FRACTION",
    "DEFAULT_TIME_PER_PLAN",
    "NO_PATH",
    "PLANNER_FAILED",
    "REACHED",
    "STATUSES",
    "STEP_LIMIT",
    "UNSAFE_STEP",
    "Navigation",
    "default_step",
    "navigate",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: The default step is this fraction of the largest safe step, ``sensor_range - radius``.
DEFAULT_STEP_FRACTION = 0.25
#: Seconds each plan may take (the replanner's time limit).
DEFAULT_TIME_PER_PLAN = 1.0
#: Executed steps before a navigation gives up.
DEFAULT_MAX_STEPS = 10_000
#: Repeated calls (time limit doubled each) when a plan fails although a path exists.
DEFAULT_RETRIES = 2

REACHED = "reached"
NO_PATH = "no path on the known map"
PLANNER_FAILED = "planner failed"
STEP_LIMIT = "step limit"
UNSAFE_STEP = "unsafe step refused"
#: Every value :attr:`Navigation.status` takes.
STATUSES = (REACHED, NO_PATH, PLANNER_FAILED, STEP_LIMIT, UNSAFE_STEP)

#: Plan endpoints within this fraction of the map's size of the robot / goal are snapped.
_ENDPOINT_TOL = 1e-9


def default_step(sensor_range: float, robot_radius: float) -> float:
    """The default step, ``DEFAULT_STEP_FRACTION * (sensor_range - robot_radius)``.

    **The step inequality.** With sensor range R, radius r and step s, if ``s + r <= R``,
    no step can touch a rectangle that was unknown when it began (the robot senses after
    every step, so at a step's start c every rectangle the sensor reports from c is known).

    *Without occlusion.* The step moves the centre along a segment from c of length <= s;
    every point x of the swept disc has a centre p on it with ``|x - c| <= |p - c| + |x - p|
    <= s + r <= R``. A rectangle the step touches contains such a point, so its distance
    from c is <= R: it is known. The plan (hence the step) is valid against every known
    rectangle, so the step is valid in the true world.

    *With occlusion.* Suppose the step c -> e touches an unknown rectangle. Let ``p(t) = c +
    t (e - c)`` and t* the first t at which the centre comes within r of an unknown
    rectangle, at a point q of one, j: ``|q - p(t*)| = r`` (at t = 0 the distance is >= r,
    as c is valid). The capsule C of points within r of the segment [c, p(t*)] is convex and
    contains q, and c is interior to it, so the half-open segment [c, q) lies in C's
    interior, the points at distance < r from [c, p(t*)]. No rectangle has a point there:
    the known ones stay >= r from every p(t) (the step is valid against them), the unknown
    ones too up to t*. So the ray from c through q first meets the rectangles at q, a point
    of j, at distance ``|q - c| <= |p(t*) - c| + r <= s + r <= R``: by the occlusion rule
    j was seen from c, a contradiction.

    So ``s <= R - r`` is the largest safe step; :func:`navigate` rejects any larger one. The
    default is a quarter of it: the robot then senses at least four times while closing the
    last ``R - r`` to an obstacle and discovers each obstacle by the time it is within
    ``(3 R + r) / 4``, which keeps detours short at a cost of steps (sensing and checking
    are cheap next to planning).

    Raises:
        ValueError: ``sensor_range`` not finite or not larger than ``robot_radius``.
    """
    radius = _positive("robot_radius", robot_radius)
    rng = _positive("sensor_range", sensor_range)
    if not rng > radius:
        raise ValueError(
            f"sensor_range: must exceed the robot radius {radius:g} (a step s needs "
            f"sensor_range >= s + robot_radius), got {sensor_range!r}"
        )
    return DEFAULT_STEP_FRACTION * (rng - radius)


@dataclass(frozen=True, eq=False)
class Navigation:
    """One navigation, from the start until it stopped.

    Attributes:
        world_name: the true world's name.
        planner: the replanner's name.
        sensor_range, step: R and s, world units; occlusion: the sensor model.
        trajectory: (T, 2) executed positions, start first (T - 1 steps).
        reached: whether the robot's centre is at the goal.
        travelled: length of the trajectory, world units.
        replans: plans asked for after the first (each after a newly seen rectangle blocked
            the plan); 0 if none.
        retries: calls of the replanner that repeated a call which found no path.
        plan_times: (P,) seconds of each call of the replanner, in order (retries included).
        known: (k,) sorted indices into ``world.rectangles`` of the discovered rectangles.
        status: why it stopped, one of :data:`STATUSES`; detail: the same in a sentence.
        discovered_at: (M,) trajectory index at which each rectangle was discovered (-1:
            never).
        plans: the paths followed, each (L_i, 2), in order.
        plan_started: (len(plans),) trajectory index at which each plan was adopted.
    """

    world_name: str
    planner: str
    sensor_range: float
    step: float
    occlusion: bool
    trajectory: FloatArray
    reached: bool
    travelled: float
    replans: int
    retries: int
    plan_times: FloatArray
    known: IntArray
    status: str
    detail: str
    discovered_at: IntArray
    plans: tuple[FloatArray, ...] = field(repr=False)
    plan_started: IntArray = field(repr=False)

    @property
    def steps(self) -> int:
        """Executed steps (``len(trajectory) - 1``)."""
        return int(self.trajectory.shape[0] - 1)

    @property
    def max_turn(self) -> float:
        """Largest turning angle of the executed path, radians (0 for a straight one)."""
        turns = turning_angles(self.trajectory) if self.trajectory.shape[0] > 2 else []
        return float(np.max(turns)) if len(turns) else 0.0

    def summary(self) -> dict[str, Any]:
        """The scalar results as plain Python values (JSON-ready)."""
        times = self.plan_times
        return {
            "world": self.world_name,
            "planner": self.planner,
            "sensor_range": self.sensor_range,
            "step": self.step,
            "occlusion": self.occlusion,
            "status": self.status,
            "detail": self.detail,
            "reached": self.reached,
            "travelled": self.travelled,
            "steps": self.steps,
            "replans": self.replans,
            "retries": self.retries,
            "plans": len(self.plan_times),
            "plan_time_median": float(np.median(times)) if times.size else None,
            "plan_time_max": float(times.max()) if times.size else None,
            "plan_time_total": float(times.sum()),
            "known": int(self.known.size),
            "rectangles": int(self.discovered_at.size),
            "max_turn_deg": math.degrees(self.max_turn),
        }


def navigate(
    world: World,
    *,
    sensor_range: float,
    planner: str | Replanner = "IMPSO",
    step: float | None = None,
    time_per_plan: float = DEFAULT_TIME_PER_PLAN,
    occlusion: bool = False,
    seed: int | None = None,
    max_steps: int = DEFAULT_MAX_STEPS,
    params: dict[str, Any] | None = None,
    retries: int = DEFAULT_RETRIES,
) -> Navigation:
    """Drive the robot of ``world`` from its start to its goal, discovering the rectangles.

    Args:
        world: the true world (the robot only learns it through the sensor).
        sensor_range: R, world units; must exceed ``world.robot_radius``.
        planner: ``"IMPSO"`` (warm-started: each replan continues the previous plan's
            swarm, archive and roadmap at the new position), ``"IMPSO-cold"`` (a fresh
            swarm per plan; both stop at a refined path, the time limit is a cap),
            ``"optimal"`` (the exact shortest path of the known map: the yardstick), an OMPL
            geometric planner's name (``"RRTstar"``, ``"BITstar"``, ...), or a
            :class:`~impso_ompl.navigation.replanners.Replanner`.
        step: largest move between two sensings, world units, ``<= sensor_range -
            robot_radius`` (:func:`default_step` proves why); None: :func:`default_step`.
        time_per_plan: time limit of each plan, seconds (``"optimal"`` ignores it).
        occlusion: the sensor needs a line of sight (:mod:`~impso_ompl.navigation.sensing`).
        seed: base seed of every plan (None: unseeded).
        max_steps: executed steps before giving up (status ``"step limit"``).
        params: IMPSO parameters for the IMPSO planners.
        retries: calls repeated when a plan finds no path although the known world has one
            (decided by the exact optimum), each with twice the previous time limit.

    Returns:
        A :class:`Navigation`. An unreachable goal gives ``reached = False`` and the status
        ``"no path on the known map"``; nothing is raised for a planner's failure.

    Raises:
        ValueError: a bad argument (the message names it and its value): ``sensor_range``
            not a finite number above the radius, ``step`` not in ``(0, sensor_range -
            robot_radius]``, ``time_per_plan`` not > 0, ``max_steps`` not an integer >= 1,
            ``seed`` not None or an integer >= 0, ``retries`` not an integer >= 0, an
            unknown planner name.
        TypeError: ``world`` is not a ``World``.
    """
    if not isinstance(world, World):
        raise TypeError(f"world: expected an impso_ompl World, got {type(world).__name__}")
    step_len = _check_step(world, sensor_range, step)
    time_limit = _positive("time_per_plan", time_per_plan)
    steps = _integer("max_steps", max_steps, lowest=1)
    retries = _integer("retries", retries, lowest=0)
    if seed is not None:
        seed = _integer("seed", seed, lowest=0)
    replanner = make_replanner(planner, seed=seed, params=params)
    sensor = Sensor(world.obstacles, float(sensor_range), occlusion=bool(occlusion))
    run = _Run(world, sensor, replanner, step_len, time_limit, steps, retries)
    status = run.execute()
    return Navigation(
        world_name=world.name,
        planner=replanner.name,
        sensor_range=float(sensor_range),
        step=step_len,
        occlusion=bool(occlusion),
        trajectory=np.array(run.trajectory, dtype=np.float64).reshape(-1, 2),
        reached=status == REACHED,
        travelled=run.travelled,
        replans=max(0, run.plan_requests - 1),
        retries=run.retried,
        plan_times=np.array(run.plan_times, dtype=np.float64),
        known=np.flatnonzero(run.known),
        status=status,
        detail=run.detail,
        discovered_at=run.discovered_at.copy(),
        plans=tuple(run.plans),
        plan_started=np.array(run.plan_started, dtype=np.intp),
    )


# --------------------------------------------------------------------------- the loop


class _Run:
    """The state of one navigation and its loop (:func:`navigate` builds the result)."""

    def __init__(
        self,
        world: World,
        sensor: Sensor,
        replanner: Replanner,
        step: float,
        time_per_plan: float,
        max_steps: int,
        retries: int,
    ) -> None:
        self.world = world
        self.retries = retries
        self.plan_requests = 0  # plans asked for (the first and every replan)
        self.retried = 0  # calls that repeated a failed one
        self.sensor = sensor
        self.replanner = replanner
        self.step = step
        self.time_per_plan = time_per_plan
        self.max_steps = max_steps
        self.truth = BatchChecker.from_world(world)
        self.goal = np.array(world.goal, dtype=np.float64)
        self.pos = np.array(world.start, dtype=np.float64)
        m = len(world.rectangles)
        self.known = np.zeros(m, dtype=bool)
        self.discovered_at = np.full(m, -1, dtype=np.intp)
        self.trajectory: list[FloatArray] = [self.pos.copy()]
        self.travelled = 0.0
        self.plan = np.zeros((0, 2))
        self.next = 0  # index of the plan vertex the robot heads for
        self.plans: list[FloatArray] = []
        self.plan_started: list[int] = []
        self.plan_times: list[float] = []
        self.detail = ""
        xmin, ymin, xmax, ymax = world.bounds
        self.tol = _ENDPOINT_TOL * max(xmax - xmin, ymax - ymin)

    def at_goal(self) -> bool:
        return bool(np.array_equal(self.pos, self.goal))

    def execute(self) -> str:
        """Sense, plan, then step, sense and replan when blocked; returns the status."""
        self.replanner.reset()
        self.sense()
        if self.at_goal():
            return self._stop(REACHED, "the start is the goal")
        status = self.replan()
        while status is None:
            if len(self.trajectory) - 1 >= self.max_steps:
                return self._stop(STEP_LIMIT, f"{self.max_steps} steps taken without arriving")
            status = self.advance()
            if status is not None:
                break
            new = self.sense()
            if self.at_goal():
                return self._stop(REACHED, f"goal reached in {len(self.trajectory) - 1} steps")
            if new.size and self.blocked(new):
                status = self.replan()
        return status

    def _stop(self, status: str, detail: str) -> str:
        self.detail = detail
        return status

    def sense(self) -> IntArray:
        """Discover what the sensor reports here; returns the indices newly known."""
        new = np.flatnonzero(self.sensor.visible(self.pos) & ~self.known)
        self.known[new] = True
        self.discovered_at[new] = len(self.trajectory) - 1
        return new

    def blocked(self, new: IntArray) -> bool:
        """Whether the rest of the plan collides with one of the rectangles ``new``."""
        rest = np.vstack([self.pos[None], self.plan[self.next :]])
        if rest.shape[0] < 2:
            return False
        obs = self.world.obstacles
        subset = Obstacles(obs.centers[new], obs.half_sizes[new], obs.rotations[new])
        checker = BatchChecker(subset, self.world.robot_radius, self.world.bounds)
        return not bool(checker.paths_valid(rest[None])[0])

    def advance(self) -> str | None:
        """One step towards the plan's next vertex (None, or the status if refused)."""
        k = self.next
        while k < self.plan.shape[0] and np.array_equal(self.plan[k], self.pos):
            k += 1
        self.next = k
        if k == self.plan.shape[0]:  # cannot happen: the plan ends at the goal
            return self._stop(PLANNER_FAILED, "the plan ended before the goal")
        delta = self.plan[k] - self.pos
        dist = float(np.hypot(delta[0], delta[1]))
        if dist <= self.step:
            end, self.next = self.plan[k].copy(), k + 1
        else:
            end = self.pos + delta * (self.step / dist)
        segment = np.stack([self.pos, end])[None]
        if not (self.truth.states_valid(end[None])[0] and self.truth.paths_valid(segment)[0]):
            return self._stop(
                UNSAFE_STEP,
                f"the step {self.pos.tolist()} -> {end.tolist()} collides with the true world",
            )
        self.travelled += float(np.hypot(*(end - self.pos)))
        self.pos = end
        self.trajectory.append(end.copy())
        return None

    def replan(self) -> str | None:
        """Plan from here on the known world; None when a verified path is adopted.

        A call that finds no path is retried (up to ``retries`` times, the time limit
        doubled each time) unless the known world provably has no path."""
        self.plan_requests += 1
        self._existence: tuple[bool | None, str] | None = None
        try:
            known = known_world(self.world, self.known, self.pos)
        except WorldError as exc:  # ruled out by the exact step check (module docstring)
            return self._stop(PLANNER_FAILED, f"the known world is invalid: {exc}")
        limit = self.time_per_plan
        for attempt in range(self.retries + 1):
            result = self._call(known, limit)
            if result.path is not None:
                break
            status = self._no_plan(known, result, last=attempt == self.retries)
            if status is not None:
                return status
            self.retried += 1
            limit *= 2.0
        path, problem = self._accept(result.path, known)
        if path is None:
            return self._stop(PLANNER_FAILED, f"{self.replanner.name} {problem}")
        self.plan, self.next = path, 1
        self.plans.append(path)
        self.plan_started.append(len(self.trajectory) - 1)
        return None

    def _call(self, known: World, time_limit: float) -> PlanResult:
        try:
            result = self.replanner.plan(known, time_limit)
        except Exception as exc:  # a custom replanner raised: stop, never crash
            result = PlanResult(None, PLAN_CRASH, 0.0, f"{type(exc).__name__}: {exc}")
        self.plan_times.append(float(result.seconds))
        return result

    def _no_plan(self, known: World, result: PlanResult, *, last: bool) -> str | None:
        """The status after a call without a path: NO_PATH when the known world has none
        (proved by the exact optimum), PLANNER_FAILED on the ``last`` attempt, else None
        (retry)."""
        where = f"from {self.pos.tolist()} with {int(self.known.sum())} rectangles known"
        if result.status == PLAN_NO_PATH:
            return self._stop(NO_PATH, f"{where}: {result.message}")
        why = f"{result.status}" + (f": {result.message}" if result.message else "")
        if self._existence is None:  # decided once per replan
            self._existence = _path_exists(known)
        exists, reason = self._existence
        if exists is False:
            return self._stop(NO_PATH, f"{where}: {self.replanner.name} ({why}); proved: {reason}")
        if not last:
            return None
        calls = self.retries + 1
        return self._stop(
            PLANNER_FAILED,
            f"{self.replanner.name} found no path {where} in {calls} call"
            + ("s" if calls > 1 else "")
            + f" (last: {why}); "
            + ("one exists" if exists else f"whether one exists is undecided ({reason})"),
        )

    def _accept(self, raw: Any, known: World) -> tuple[FloatArray | None, str]:
        """The planner's path with its ends snapped to the robot and the goal, if it is a
        valid (L >= 2, 2) path of the known world from here to the goal."""
        path = np.array(raw, dtype=np.float64)
        if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 2:
            return None, f"returned a path of shape {path.shape}, not (L >= 2, 2)"
        if not np.all(np.isfinite(path)):
            return None, "returned a path with non-finite coordinates"
        for end, want, name in ((0, self.pos, "robot"), (-1, self.goal, "goal")):
            gap = float(np.hypot(*(path[end] - want)))
            if gap > self.tol:
                return None, f"returned a path whose end is {gap:.3g} from the {name}"
            path[end] = want
        if not BatchChecker.from_world(known).paths_valid(path[None])[0]:
            return None, "returned a path that collides with the known map"
        return path, ""


def _path_exists(known: World) -> tuple[bool | None, str]:
    """(whether the known world has a path, None if undecided; the reason when not)."""
    from impso_ompl.optimal import NoPathError, shortest_path

    try:
        shortest_path(known)
    except NoPathError as exc:
        return False, str(exc)
    except Exception as exc:  # cannot decide
        return None, f"{type(exc).__name__}: {exc}"
    return True, ""


# --------------------------------------------------------------------------- arguments


def _positive(name: str, value: Any) -> float:
    """``value`` as a finite float > 0, else ``ValueError`` naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return x


def _integer(name: str, value: Any, *, lowest: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}: must be an integer >= {lowest}, got {value!r}")
    if value < lowest:
        raise ValueError(f"{name}: must be an integer >= {lowest}, got {value!r}")
    return int(value)


def _check_step(world: World, sensor_range: Any, step: Any) -> float:
    """The step to use: ``step`` checked against the step inequality, or the default."""
    default = default_step(sensor_range, world.robot_radius)
    if step is None:
        return default
    s = _positive("step", step)
    largest = float(sensor_range) - float(world.robot_radius)
    if s > largest:
        raise ValueError(
            f"step: must be <= sensor_range - robot_radius = {largest:g} so that no unseen "
            f"obstacle can be hit within one step, got {step!r}"
        )
    return s
