"""Graded path violation measured through any OMPL ``SpaceInformation`` (the fallback objective).

IMPSO's fitness needs, for a batch of candidate paths, a violation that is 0 exactly when a
path is valid and grows with how badly it is not. In worlds built by
:func:`impso_ompl.problem.make_setup` the project's own motion validator answers that in one
vectorised call (``CapsuleMotionValidator.batch.path_violation``). Any other OMPL setup (a
3-D space, a plain Python validity function, a C++ motion validator) only offers per-state
and per-motion queries; :class:`SpaceInformationViolation` builds the same kind of graded
violation from them:

* a segment ``a -> b`` that ``si.checkMotion(a, b)`` accepts, with ``a`` and ``b`` valid and
  inside the bounds, contributes 0;
* a rejected segment contributes its length times the fraction of states, sampled along it
  at the space information's validity-checking resolution (at most :data:`GRADE_SAMPLES`
  of them), that are invalid (or out of bounds), and at least its length divided by the
  sample count, so that every segment OMPL rejects counts even when the samples miss the
  obstacle. This approximates the length of the segment that lies in collision.

So ``violation == 0`` agrees with OMPL's own motion checking segment by segment, which is
what :class:`impso_ompl.planner.IMPSO` re-verifies before it reports an exact solution.

The queries are OMPL calls, one state at a time, so this path is much slower than the
vectorised one (each ``isValid`` may be a Python callback); the sample points themselves are
computed with numpy. The object says so (``expensive = True``), and that a path's violation
is its first vertex's plus the sum of its segments' (``additive = True``, :meth:`segments`),
so that the swarm checks lazily and in chunks of segments rather than of whole paths (a
6-D path of 11 segments at 1 ms per Python ``isValid`` call is already longer than the
10 ms the planner may overshoot its time limit).
"""

from __future__ import annotations

import math
import time
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob

from impso_ompl.swarm.work import check_deadline

FloatArray = NDArray[np.float64]
T = TypeVar("T")

#: Most states sampled along a rejected segment to grade it (the verdict itself is OMPL's).
GRADE_SAMPLES = 16
#: Most segment verdicts remembered (the memo is emptied when full); the same for states.
CACHE_SIZE = 1 << 16
#: In the segment memo: rejected by OMPL, graded violation not computed yet (a verdict-only
#: check, :meth:`SpaceInformationViolation.verdict`); a graded query computes it then.
BLOCKED = -1.0

__all__ = ["SpaceInformationViolation"]


class SpaceInformationViolation:
    """Graded violation of paths in a ``RealVectorStateSpace`` through OMPL's checkers.

    Args:
        si: a ``SpaceInformation`` over a ``RealVectorStateSpace`` of any dimension D. It is
            set up on the first call if it was not yet.

    Calling the object with paths ``(N, L, D)`` returns violations ``(N,) >= 0`` in the
    state space's length unit; 0 iff every vertex is valid and inside the bounds and every
    segment passes ``si.checkMotion`` (the first vertex is checked too). :meth:`verdict`
    answers only whether (0 or 1), with fewer OMPL calls.

    Every verdict is remembered (segments by their exact ends, states by their exact
    numbers; a segment OMPL accepts also certifies its end state), so no OMPL query is ever
    repeated; this assumes the validity checker does not change while this object is in use
    (the planner builds a new one for every new swarm). Inside a
    :class:`~impso_ompl.swarm.work.Batch` chunk, every new query is followed by
    :func:`~impso_ompl.swarm.work.check_deadline` (with the query's own time as the
    estimate of the next one's): a chunk of rows whose checks take long ends before the query
    that would pass its deadline, and its rerun resumes from the memo.
    """

    #: Each check is an OMPL call (often a Python callback): the optimizer checks lazily.
    expensive = True
    #: violation(path) = first-vertex term + sum of :meth:`segments` over its segments.
    additive = True

    def __init__(self, si: ob.SpaceInformation) -> None:
        space = si.getStateSpace()
        if not isinstance(space, ob.RealVectorStateSpace):
            raise TypeError(
                "SpaceInformationViolation: needs a RealVectorStateSpace, "
                f"got {type(space).__name__}"
            )
        self._si = si
        self._dim = int(space.getDimension())
        # Two scratch states reused for every query (si.allocState frees itself; no leak).
        self._a = si.allocState()
        self._b = si.allocState()
        self._queries = 0
        self._cache: dict[bytes, float] = {}  # segment (a, b) -> violation, or BLOCKED
        self._states: dict[bytes, bool] = {}  # state -> inside the bounds and valid
        self._resolution: float | None = None

    @property
    def dimension(self) -> int:
        """Dimension D of the state space."""
        return self._dim

    @property
    def queries(self) -> int:
        """Number of OMPL validity/motion queries made so far (for profiling)."""
        return self._queries

    def _load(self, state: ob.State, xy: FloatArray) -> None:
        for i, v in enumerate(xy.tolist()):
            state[i] = v

    def _state_ok(self, point: FloatArray) -> bool:
        """Vertex check: inside the bounds and valid (remembered). point: (D,) float64."""
        key = point.tobytes()
        ok = self._states.get(key)
        if ok is None:
            t = time.perf_counter()
            self._load(self._a, point)
            self._queries += 1
            ok = bool(self._si.satisfiesBounds(self._a) and self._si.isValid(self._a))
            _remember(self._states, key, ok)
            check_deadline(time.perf_counter() - t)  # (kept: a rerun resumes here)
        return ok

    def _step(self) -> float:
        """Sampling distance along a segment, the one OMPL's discrete checking uses."""
        if self._resolution is None:
            si = self._si
            if not si.isSetup():
                si.setup()
            extent = si.getStateSpace().getMaximumExtent()
            self._resolution = float(si.getStateValidityCheckingResolution() * extent)
        return self._resolution

    def segment_violation(self, a: FloatArray, b: FloatArray, graded: bool = True) -> FloatArray:
        """Violation of segments ``a[s] -> b[s]``.

        Args:
            a, b: (S, D) segment end points.
            graded: False: only the verdict, 0 (free) or 1 (rejected), without the samples
                that grade a rejected segment.

        Returns:
            (S,) violations >= 0; 0 iff ``b`` is valid and in bounds and ``si.checkMotion``
            accepts the segment (``a`` is assumed checked as the end of the previous segment
            or as the path's first vertex; a zero-length segment is the state check of
            ``b``, as OMPL's discrete motion validator makes it).

        Each distinct segment is queried once and remembered (up to :data:`CACHE_SIZE`
        segments): the swarm's refinement re-evaluates the same segments many times.
        """
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        rows = np.ascontiguousarray(np.concatenate((a, b), axis=1))  # (S, 2D)
        unique, inverse = np.unique(rows, axis=0, return_inverse=True)
        values = np.empty(len(unique), dtype=np.float64)
        d = self._dim
        for u, row in enumerate(unique):
            key = row.tobytes()
            value = self._cache.get(key)
            if value is None or (graded and value == BLOCKED):
                t = time.perf_counter()
                value = self._query_segment(row[:d], row[d:], key, graded)
                _remember(self._cache, key, value)
                check_deadline(time.perf_counter() - t)  # (kept: a rerun resumes here)
            values[u] = value
        if not graded:
            values = np.where(values == 0.0, 0.0, 1.0)
        return values[inverse.reshape(-1)]

    def known_free(self, a: FloatArray, b: FloatArray) -> bool:
        """Whether segment ``a -> b`` ((D,) ends, these exact numbers) was checked by this
        object and accepted (``si.checkMotion`` and ``b``'s bounds and validity): a path
        re-verified through OMPL may skip it."""
        key = np.concatenate((a, b)).astype(np.float64).tobytes()
        return self._cache.get(key) == 0.0

    def known_blocked(self, a: FloatArray, b: FloatArray) -> bool:
        """Whether segment ``a -> b`` was checked by this object and rejected (``b`` out of
        bounds or invalid, or ``si.checkMotion`` false): a re-verification stops there."""
        key = np.concatenate((a, b)).astype(np.float64).tobytes()
        value = self._cache.get(key)
        return value is not None and value != 0.0

    def segments(self, segs: FloatArray) -> FloatArray:
        """(S,) violation of (S, 2, D) segments (:meth:`segment_violation` of their ends)."""
        segs = np.asarray(segs, dtype=np.float64)
        return self.segment_violation(segs[:, 0], segs[:, 1])

    def _query_segment(self, a: FloatArray, b: FloatArray, key: bytes, graded: bool) -> float:
        """Segment ``key`` (ends ``a``, ``b``) through OMPL, unless the memo knows it is
        rejected: 0 if accepted (its end state is then known valid), else the sampled graded
        violation (``graded``) or :data:`BLOCKED` (which the memo holds while it grades)."""
        if self._cache.get(key) != BLOCKED:
            if np.array_equal(a, b):
                ok = self._state_ok(b)
            else:
                si = self._si
                self._load(self._a, a)
                self._load(self._b, b)
                self._queries += 1
                ok = bool(si.satisfiesBounds(self._b) and si.checkMotion(self._a, self._b))
                if ok:
                    _remember(self._states, b.tobytes(), True)
            if ok:
                return 0.0
            _remember(self._cache, key, BLOCKED)
        if not graded:
            return BLOCKED
        length = float(np.linalg.norm(b - a))
        step = self._step()
        n = min(max(1, math.ceil(length / step)), GRADE_SAMPLES) if step > 0.0 else 1
        fractions = np.arange(1, n + 1, dtype=np.float64) / n  # (n,) samples, end included
        points = a + fractions[:, None] * (b - a)  # (n, D)
        invalid = sum(1 for p in points if not self._state_ok(p))
        return max(length * invalid / n, length / n, float(np.finfo(np.float64).tiny))

    def __call__(self, paths: FloatArray) -> FloatArray:
        """Violation of whole paths.

        Args:
            paths: (N, L, D) vertices, L >= 1.

        Returns:
            (N,) sum over segments of :meth:`segment_violation`, plus 1 for a first vertex
            that is invalid or out of bounds.
        """
        paths, firsts_ok = self._firsts(paths)
        n, length, dim = paths.shape
        first_bad = np.where(firsts_ok, 0.0, 1.0)
        if length < 2:
            return first_bad
        seg = self.segment_violation(
            paths[:, :-1].reshape(-1, dim), paths[:, 1:].reshape(-1, dim)
        ).reshape(n, length - 1)
        return seg.sum(axis=1) + first_bad

    def verdict(self, paths: FloatArray) -> FloatArray:
        """(N,) 0 for each valid path of (N, L, D), 1 for the others, with fewer OMPL calls
        than the graded violation: no samples grade a rejected segment, and a path's
        segments are checked in order until one is rejected (its later ones are not asked)."""
        paths, alive = self._firsts(paths)
        for j in range(paths.shape[1] - 1):
            rows = np.flatnonzero(alive)
            if rows.size == 0:
                break
            seg = self.segment_violation(paths[rows, j], paths[rows, j + 1], graded=False)
            alive[rows[seg > 0.0]] = False
        return np.where(alive, 0.0, 1.0)

    def _firsts(self, paths: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
        """(paths (N, L, D) as float64, (N,) whether each first vertex is in bounds and
        valid), each distinct first vertex asked once."""
        paths = np.asarray(paths, dtype=np.float64)
        if paths.ndim != 3 or paths.shape[2] != self._dim:
            raise ValueError(f"paths: expected shape (N, L, {self._dim}), got {paths.shape}")
        firsts, inverse = np.unique(paths[:, 0], axis=0, return_inverse=True)
        first_ok = np.array([self._state_ok(p) for p in firsts], dtype=bool)
        return paths, first_ok[inverse.reshape(-1)]


def _remember(memo: dict[bytes, T], key: bytes, value: T) -> None:
    """``memo[key] = value``, the memo emptied first when it holds :data:`CACHE_SIZE`."""
    if len(memo) >= CACHE_SIZE and key not in memo:
        memo.clear()
    memo[key] = value


# ---------------------------------------------------------------------------------------------
# Goal regions: where a path may end.

#: A goal whose threshold is at most this (relative to the space's extent) is a point: the
#: path ends at its sample (``GoalState``'s default threshold is the machine epsilon).
POINT_GOAL = 1e-9


class BallGoal:
    """``GoalState`` / ``GoalStates`` with a threshold, vectorised: the distance of (P, D)
    points to the nearest of the (S, D) goal states (a ``RealVectorStateSpace``'s L2)."""

    def __init__(self, states: FloatArray, threshold: float) -> None:
        self.states = np.asarray(states, dtype=np.float64).reshape(-1, states.shape[-1])
        self.threshold = float(threshold)

    def distance(self, points: FloatArray) -> FloatArray:
        diff = np.asarray(points, dtype=np.float64)[:, None, :] - self.states[None, :, :]
        return np.sqrt(np.einsum("psd,psd->ps", diff, diff)).min(axis=1)


class RegionGoal:
    """Any ``ob.GoalRegion`` (a Python subclass with ``distanceGoal`` only, too): one
    ``distanceGoal`` call per point, through a scratch state."""

    def __init__(self, si: ob.SpaceInformation, goal: ob.Goal) -> None:
        self._goal = goal
        self._dim = int(si.getStateSpace().getDimension())
        self._state = si.allocState()
        self.threshold = float(goal.getThreshold())

    def distance(self, points: FloatArray) -> FloatArray:
        out = np.empty(points.shape[0])
        s = self._state
        for k, row in enumerate(np.asarray(points, dtype=np.float64).tolist()):
            for i, v in enumerate(row):
                s[i] = v
            out[k] = self._goal.distanceGoal(s)
        return out

    def satisfied(self, point: FloatArray) -> bool:
        """``distanceGoal <= threshold`` (OMPL's ``isSatisfied`` from Python; from C++ the
        bindings do not reach a Python ``distanceGoal`` override)."""
        return bool(self.distance(np.asarray(point, dtype=np.float64)[None])[0] <= self.threshold)


def goal_region(si: ob.SpaceInformation, goal: ob.Goal) -> BallGoal | RegionGoal | None:
    """The region a path may end in, for :class:`~impso_ompl.swarm.objective.PathObjective`:
    None for a point goal (a sampleable goal whose threshold is at most :data:`POINT_GOAL`
    times the space's extent), a :class:`BallGoal` for ``GoalState``/``GoalStates``, else a
    :class:`RegionGoal`."""
    threshold = float(goal.getThreshold())
    extent = float(si.getStateSpace().getMaximumExtent())
    sampleable = goal.hasType(ob.GOAL_SAMPLEABLE_REGION)
    if sampleable and threshold <= POINT_GOAL * max(extent, 1.0):
        return None
    dim = int(si.getStateSpace().getDimension())
    if goal.hasType(ob.GOAL_STATES):
        states = [goal.getState(i) for i in range(goal.getStateCount())]
        return BallGoal(np.array([[s[i] for i in range(dim)] for s in states]), threshold)
    if goal.hasType(ob.GOAL_STATE):
        s = goal.getState()
        return BallGoal(np.array([[s[i] for i in range(dim)]]), threshold)
    return RegionGoal(si, goal)
