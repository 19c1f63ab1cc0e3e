"""IMPSO with a validity checker the project did not build: a plain Python ``isValid`` of a
fixed cost in 6-D (issue #10, docs/algorithm.md section 11). The work between two stop
checks stays a few milliseconds (chunks end at a wall-clock deadline; the overshoot itself
is measured by the benchmark, ``compare.anytime --generic``), the swarm iterates within a
second of CPU, and the fallback objective's verdict-only checks agree with its graded
violation with fewer OMPL calls."""

from __future__ import annotations

import math
import time

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from compare.anytime import GENERIC_DIM, generic_setup
from impso_ompl.ompl_objective import SpaceInformationViolation
from impso_ompl.planner import IMPSO
from impso_ompl.swarm import work as work_module
from impso_ompl.swarm.work import Batch, Overrun, check_deadline, complete

ou.setLogLevel(ou.LOG_ERROR)

DIM = GENERIC_DIM
#: CPU seconds each isValid call spends (a busy wait), on top of its ball test.
CALL_SECONDS = 20e-6


def spin(seconds: float) -> None:
    end = time.thread_time() + seconds
    while time.thread_time() < end:
        pass


def slow_setup(seed: int = 0) -> tuple[og.SimpleSetup, list[int]]:
    """compare.anytime's generic 6-D setup (the unit 6-cube, a ball of radius 0.22 at its
    centre on the start-goal diagonal 0.05 -> 0.95) with 8 more balls drawn from ``seed`` and
    an isValid of fixed cost (:data:`CALL_SECONDS`) that counts."""
    return generic_setup(seed, balls=8, on_call=lambda: spin(CALL_SECONDS))


class Clock:
    """A stop condition for ``IMPSO.solve`` that records the CPU time (this thread) between
    consecutive calls and fires after ``wall`` seconds of wall time (OMPL's timed
    condition) or ``cpu`` seconds of this thread's CPU time."""

    def __init__(self, wall: float = math.inf, cpu: float = math.inf) -> None:
        self.inner = ob.timedPlannerTerminationCondition(wall) if math.isfinite(wall) else None
        self.cpu_end = time.thread_time() + cpu
        self.last: float | None = None
        self.longest = 0.0
        self.fired: float | None = None  # thread CPU time when it first fired

    def __call__(self) -> bool:
        now = time.thread_time()
        if self.last is not None:
            self.longest = max(self.longest, now - self.last)
        self.last = now
        done = now >= self.cpu_end or (self.inner is not None and bool(self.inner()))
        if done and self.fired is None:
            self.fired = now
        return done


def test_a_chunk_past_its_deadline_is_rerun_from_what_it_kept() -> None:
    # A memoising batch function of very uneven row costs: each chunk ends at its deadline
    # (Overrun), the rerun resumes from the memo, and the result is the unchunked one.
    memo: dict[int, float] = {}
    cost = np.where(np.arange(60) % 7 == 0, 2e-3, 1e-5)  # every 7th row 2 ms, the rest 10 us
    calls = [0]

    def fn(rows: np.ndarray) -> np.ndarray:
        calls[0] += 1
        out = []
        for r in rows.tolist():
            if r not in memo:
                t = time.perf_counter()
                spin(float(cost[r]))
                memo[r] = float(r) ** 2
                check_deadline(time.perf_counter() - t)
            out.append(memo[r])
        return np.array(out)

    batch = Batch(fn)
    batch.rows = 60  # one chunk would take 18 ms
    gaps, gen = [], batch(np.arange(60))
    t = time.thread_time()
    try:
        next(gen)
        while True:
            now = time.thread_time()
            gaps.append(now - t)
            t = now
            next(gen)
    except StopIteration as end:
        out = end.value
    np.testing.assert_array_equal(out, np.arange(60.0) ** 2)
    assert len(memo) == 60 and calls[0] > 3  # rerun, never a row computed twice
    assert max(gaps) < work_module.CHUNK_SECONDS + 2.5e-3, max(gaps)
    check_deadline()  # outside a chunk: never an Overrun
    try:
        with_deadline = work_module._DEADLINE.set(time.perf_counter() - 1.0)
        check_deadline()
        raise AssertionError("no Overrun past the deadline")
    except Overrun:
        pass
    finally:
        work_module._DEADLINE.reset(with_deadline)


def test_the_verdict_agrees_with_the_graded_violation_with_fewer_calls() -> None:
    ss, calls = slow_setup(1)
    si = ss.getSpaceInformation()
    si.setup()
    rng = np.random.default_rng(2)
    paths = rng.uniform(0.0, 1.0, (60, 4, DIM))
    paths[:20] = np.linspace(0.05, 0.3, 4)[None, :, None]  # short paths near the start: free
    paths[20:40, 2] = 0.5 + 0.05 * rng.standard_normal((20, DIM))  # inside the central ball
    graded, verdict = SpaceInformationViolation(si), SpaceInformationViolation(si)
    calls[0] = 0
    g = graded(paths)
    graded_calls, calls[0] = calls[0], 0
    v = verdict.verdict(paths)
    assert 0 < calls[0] < graded_calls  # no grading samples, no segment after a rejected one
    np.testing.assert_array_equal(v, (g > 0.0).astype(float))
    assert 10 <= int((g == 0.0).sum()) <= 50  # both kinds
    calls[0] = 0
    np.testing.assert_array_equal(verdict(paths), g)  # grades after verdicts: the same
    np.testing.assert_array_equal(verdict.verdict(paths), v)
    again = calls[0]
    verdict(paths)
    assert calls[0] == again  # everything remembered
    free = np.flatnonzero(g == 0.0)[0]
    assert verdict.known_free(paths[free, 0], paths[free, 1])
    blocked = np.flatnonzero(g > 0.0)[0]
    segs = verdict.segment_violation(paths[blocked, :-1], paths[blocked, 1:])
    j = int(np.flatnonzero(segs > 0.0)[0])
    assert verdict.known_blocked(paths[blocked, j], paths[blocked, j + 1])
    assert not verdict.known_free(paths[blocked, j], paths[blocked, j + 1])


#: CPU bounds of the stop test. compare.anytime --generic measures the real figures on an
#: idle core (longest unit 3-4 ms, worst overshoot 2.8 ms); on a shared CI machine the same
#: work takes up to 2-3x the CPU time (8.6 ms seen for a unit), so the test's bounds are set
#: to catch what was fixed, a stretch of work with no stop check (19-24 ms before), not noise.
LONGEST_UNIT_CPU = 15e-3
OVERSHOOT_CPU = 20e-3


def test_a_slow_python_checker_in_6d_checks_its_stop_condition_every_few_ms() -> None:
    for limit in (0.15, 0.4):
        ss, calls = slow_setup(3)
        planner = IMPSO(ss.getSpaceInformation(), seed=4)
        ss.setPlanner(planner)
        ss.setup()
        clock = Clock(wall=limit)
        t0 = time.perf_counter()
        status = planner.solve(clock)
        end_wall, end_cpu = time.perf_counter(), time.thread_time()
        # The overshoot in CPU time: at most the longest unit of work between two stop
        # checks (the one under way when the limit passed) plus the work after the stop
        # fired (the final verification and report). In wall time it is that over the
        # share of a core the process gets (measured on an idle core by compare.anytime
        # --generic; here the tests share the machine).
        assert clock.fired is not None and end_wall - t0 >= limit
        assert clock.longest < LONGEST_UNIT_CPU, clock.longest
        assert clock.longest + (end_cpu - clock.fired) < OVERSHOOT_CPU, (clock.longest, end_cpu)
        assert calls[0] > 0
        if status == ob.PlannerStatus.EXACT_SOLUTION:  # (a busy machine may give no CPU)
            path = og.PathGeometric(ss.getSolutionPath())
            assert path.check() and path.length() > 0.9 * math.sqrt(DIM)
        else:
            assert status in (ob.PlannerStatus.APPROXIMATE_SOLUTION, ob.PlannerStatus.TIMEOUT)


def test_a_slow_python_checker_in_6d_lets_the_swarm_iterate_within_a_cpu_second() -> None:
    ss, calls = slow_setup(5)
    planner = IMPSO(ss.getSpaceInformation(), seed=6)
    ss.setPlanner(planner)
    ss.setup()
    status = planner.solve(Clock(cpu=1.0))
    opt = planner.optimizer
    assert status == ob.PlannerStatus.EXACT_SOLUTION
    assert opt is not None and opt.iteration > 0, calls[0]
    imp = planner.improvements
    assert imp["cost"].size >= 2 and np.all(np.diff(imp["cost"]) < 0.0)
    assert imp["time"][0] < imp["time"][-1]  # the first answer came first, then better ones
    # every candidate of an iteration against a feasible personal best needs a verdict only;
    # no candidate was decided without a check and then counted as feasible
    assert np.all(opt.pb_viol[np.isfinite(opt.pb_viol)] >= 0.0)
    length = og.PathGeometric(ss.getSolutionPath()).length()
    assert math.isclose(length, opt.best_cost, rel_tol=1e-12)
    empty = complete(opt._segment_check(np.zeros((0, 3, DIM)), False))
    assert empty[0].shape == (0,) and empty[1].shape == (0,)
