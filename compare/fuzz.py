"""Fuzz: random extreme worlds through ``World.from_dict`` -> ``make_setup`` -> IMPSO ``solve``.

    python -m compare.fuzz [--examples 2000] [--time 0.2] [--slack 0.05] [--seed 0] [--strict]

Every example is a world mapping whose numbers are drawn from extremes: tiny, huge,
negative, subnormal, infinite, NaN, near-equal (start on the goal, one ulp apart, a
rectangle touching the start), at magnitudes from 1e-320 to 1e308 and offsets far from the
origin. Half the examples are shaped like a world (a scale, an offset, extents, a radius,
points inside the bounds, a few rectangles) so that many pass validation; the rest put raw
extreme floats anywhere. The contract, checked on each (:func:`check_world`):

* ``World.from_dict`` raises nothing but :class:`~impso_ompl.world.WorldError`, and
  ``make_setup`` and the planner's constructor nothing but ``ValueError``;
* ``ss.solve(time)`` returns within ``time + slack`` seconds, never ``CRASH``: in CPU time
  always (the planner's own overrun), in wall time unless the machine is loaded (on a
  shared machine a process may wait that long for a core; the benchmark counts and reports
  every wall-time overrun, ``--strict`` makes it a broken contract);
* no numpy warning is raised (warnings are errors while an example runs);
* every exact path passes the independent :func:`impso_ompl.verify.verify_path`, and is
  no shorter than the exact optimum's lower bound (:func:`impso_ompl.optimal.shortest_path`,
  computed with numpy warnings as errors too).

Hypothesis drives it (shrinking a failure to a small example, printed); a test runs 30
examples (``tests/test_extreme_input.py``). Prints the outcomes (rejected with the field
named, exact, approximate, timeout, other statuses), the slowest solve's overrun and the
load average; exits 1 on the first broken contract.
"""

from __future__ import annotations

import math
import os
import sys
import time
import warnings
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import seed as fixed_seed
from hypothesis import strategies as st

from compare.options import Parser, at_least, seconds

#: Magnitudes at and around every limit of ``impso_ompl.limits`` and of float64.
SPECIAL = (
    0.0,
    5e-324,
    1e-310,
    2.2250738585072014e-308,
    1e-300,
    1e-150,
    1.0000000000000001e-100,
    1e-100,
    9.999999999999999e-101,
    1e-50,
    1e-12,
    1e-9,
    1.0,
    1e9,
    1e50,
    9.999999999999999e99,
    1e100,
    1.0000000000000002e100,
    1e150,
    1e300,
    1.7976931348623157e308,
)


def extreme_floats() -> st.SearchStrategy[float]:
    """Any float64: the special magnitudes with either sign, a mantissa times a power of ten
    from 1e-320 to 1e308, or hypothesis' own floats (NaN and infinities included)."""
    special = st.sampled_from(SPECIAL).flatmap(lambda v: st.sampled_from((v, -v)))
    powers = st.builds(lambda m, e: m * 10.0**e, st.floats(-10.0, 10.0), st.integers(-320, 308))
    return st.one_of(special, powers, st.floats())


def _mostly(usual: st.SearchStrategy[float], rare: Sequence[float]) -> st.SearchStrategy[float]:
    """``usual`` three times in four, else one of the ``rare`` values."""
    return st.integers(0, 3).flatmap(lambda k: usual if k else st.sampled_from(rare))


@st.composite
def shaped_worlds(draw: st.DrawFn) -> dict[str, Any]:
    """A world mapping of consistent shape at an extreme scale and offset (often valid)."""
    exponent = st.integers(-110, 110) | st.integers(-12, 12) | st.integers(-12, 12)
    scale = draw(st.floats(1.0, 10.0)) * 10.0 ** draw(exponent)
    offset = draw(st.sampled_from((0.0, 0.0, 1.0, 1e3, 1e6, 1e9, 1e12)))
    ox = offset * scale * draw(st.sampled_from((-1.0, 1.0)))
    oy = draw(st.sampled_from((0.0, ox)))
    w = scale * 10.0 ** draw(_mostly(st.floats(-1.0, 1.0), (-12.0, -9.0, 0.0)))
    h = w * 10.0 ** draw(st.floats(-2.0, 2.0))
    bounds = [ox, oy, ox + w, oy + h]
    radius = min(w, h) * 10.0 ** draw(_mostly(st.floats(-3.0, -0.5), (-9.0, -6.0)))
    unit = st.floats(0.0, 1.0)

    def point() -> list[float]:
        return [ox + draw(unit) * w, oy + draw(unit) * h]

    start = point()
    how = draw(st.sampled_from(("apart", "equal", "ulp")))
    goal = point() if how == "apart" else list(start)
    if how == "ulp":
        goal[0] = math.nextafter(goal[0], math.inf)
    rects = []
    for _ in range(draw(st.integers(0, 4))):
        c = point()
        size = [w * 10.0 ** draw(st.floats(-6.0, -0.5)), h * 10.0 ** draw(st.floats(-6.0, -0.5))]
        if draw(st.booleans()):  # touching the start from the right: tangency
            c = [start[0] + radius + 0.5 * size[0], start[1]]
        rects.append({"center": c, "size": size, "rotation_deg": draw(st.floats(-720.0, 720.0))})
    return {
        "name": "fuzz",
        "description": "",
        "bounds": bounds,
        "robot_radius": radius,
        "start": start,
        "goal": goal,
        "rectangles": rects,
    }


@st.composite
def world_mappings(draw: st.DrawFn) -> dict[str, Any]:
    """A shaped world, a third of the time with one to three numbers replaced by raw
    extremes."""
    mapping = draw(shaped_worlds())
    if draw(st.integers(0, 2)):
        return mapping
    for _ in range(draw(st.integers(1, 3))):
        slots: list[tuple[list[float], int]] = [
            (mapping[key], i)
            for key in ("bounds", "start", "goal")
            for i in range(len(mapping[key]))
        ]
        for rect in mapping["rectangles"]:
            slots += [
                (rect["center"], 0),
                (rect["center"], 1),
                (rect["size"], 0),
                (rect["size"], 1),
            ]
        k = draw(st.integers(0, len(slots)))
        if k == len(slots):
            mapping["robot_radius"] = draw(extreme_floats())
        else:
            container, i = slots[k]
            container[i] = draw(extreme_floats())
    return mapping


@dataclass(frozen=True)
class Outcome:
    """What one example gave: ``kind`` (``rejected``, or the planner status), the field a
    rejection named, and the solve's wall and CPU (process) time (s; 0 when rejected)."""

    kind: str
    field: str = ""
    seconds: float = 0.0
    cpu: float = 0.0


def check_world(
    mapping: dict[str, Any], time_limit: float, slack: float, strict: bool = True
) -> Outcome:
    """Run one example and assert the contract (module docstring); numpy warnings are errors.
    ``strict``: the wall time must keep the limit too (else only the CPU time).

    Raises:
        AssertionError: a broken contract (the message says which).
    """
    from impso_ompl.world import World, WorldError

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            world = World.from_dict(mapping, origin="<fuzz>")
        except WorldError as exc:
            return Outcome("rejected", exc.field.split("[")[0].split(".")[0] or "<file>")
        return _solve(world, time_limit, slack, strict)


def _solve(world: Any, time_limit: float, slack: float, strict: bool) -> Outcome:
    from ompl import base as ob
    from ompl import geometric as og

    from impso_ompl.optimal import shortest_path
    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup, path_to_array
    from impso_ompl.verify import verify_path

    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), seed=1)
    ss.setPlanner(planner)
    t0, c0 = time.perf_counter(), time.process_time()
    status = ss.solve(time_limit)
    elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
    kind = status.asString()
    assert cpu <= time_limit + slack, f"solve({time_limit}) took {cpu:.3f} s of CPU time"
    assert not strict or elapsed <= time_limit + slack, f"solve({time_limit}) took {elapsed:.3f} s"
    assert status != ob.PlannerStatus.CRASH, "IMPSO crashed (see the OMPL error above)"
    if ss.haveExactSolutionPath():
        path = path_to_array(og.PathGeometric(ss.getSolutionPath()))
        verdict = verify_path(path, world)
        assert verdict.valid, (
            f"exact path rejected by the verifier: min clearance {verdict.min_clearance!r}, "
            f"bounds margin {verdict.bounds_margin!r} (tol {verdict.tol!r})"
        )
        length = float(og.PathGeometric(ss.getSolutionPath()).length())
        optimum = shortest_path(world)  # an independent implementation's lower bound
        floor = optimum.lower * (1.0 - 1e-6) - 10.0 * verdict.tol
        assert length >= floor, f"exact path of length {length!r} below the optimum's {floor!r}"
    ss.clear()
    return Outcome(kind, "", elapsed, cpu)


def run(
    examples: int, time_limit: float, slack: float, seed: int, strict: bool = False
) -> list[Outcome]:
    """``examples`` hypothesis examples (reproducible from ``seed``); the outcomes in order.
    ``strict``: a wall-time overrun breaks the contract (else it is counted).

    Raises:
        AssertionError: the first broken contract, after hypothesis shrank it.
    """
    outcomes: list[Outcome] = []

    @fixed_seed(seed)
    @settings(
        max_examples=examples,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
        print_blob=True,
    )
    @given(world_mappings())
    def one(mapping: dict[str, Any]) -> None:
        outcomes.append(check_world(mapping, time_limit, slack, strict))

    one()
    return outcomes


def summary(outcomes: Sequence[Outcome], time_limit: float, slack: float) -> list[str]:
    """Lines: counts per outcome, per rejected field, and the solves' overruns (wall time:
    largest, 99th percentile, how many beyond ``slack``; CPU time: largest)."""
    kinds = Counter(o.kind for o in outcomes)
    fields = Counter(o.field for o in outcomes if o.kind == "rejected")
    solved = [o for o in outcomes if o.kind != "rejected"]
    lines = [f"examples   {len(outcomes)}"]
    lines += [f"  {kind:<22} {n}" for kind, n in kinds.most_common()]
    lines.append("rejected by field: " + ", ".join(f"{f} {n}" for f, n in fields.most_common()))
    if solved:
        over = sorted(1000.0 * (o.seconds - time_limit) for o in solved)
        p99 = over[min(len(over) - 1, int(0.99 * len(over)))]
        beyond = sum(1 for v in over if v > 1000.0 * slack)
        cpu = 1000.0 * (max(o.cpu for o in solved) - time_limit)
        lines.append(
            f"solves     {len(solved)} of {time_limit:g} s; wall-time overrun: largest "
            f"{over[-1]:.1f} ms, 99th percentile {p99:.1f} ms, {beyond} beyond "
            f"{1000.0 * slack:g} ms; CPU-time overrun: largest {cpu:.1f} ms"
        )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = Parser(prog="python -m compare.fuzz", description=__doc__.split("\n\n")[0])
    parser.add_argument("--examples", type=at_least(1), default=2000, help="examples to run")
    parser.add_argument("--time", type=seconds, default=0.2, help="each solve's time limit")
    parser.add_argument("--slack", type=seconds, default=0.05, help="allowed overrun, seconds")
    parser.add_argument("--seed", type=at_least(0), default=0, help="hypothesis' seed")
    parser.add_argument(
        "--strict", action="store_true", help="a wall-time overrun breaks the contract"
    )
    args = parser.parse_args(argv)
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} (1, 5 min)", flush=True)
    t0 = time.perf_counter()
    try:
        outcomes = run(args.examples, args.time, args.slack, args.seed, args.strict)
    except Exception as exc:  # the contract's assertion, or anything that escaped
        for failure in getattr(exc, "exceptions", (exc,)):  # hypothesis: one per distinct bug
            why = " ".join(f"{type(failure).__name__}: {failure}".split())
            print(f"python -m compare.fuzz: contract broken: {why}")
            for note in getattr(failure, "__notes__", ()):  # the falsifying example
                print(note)
        return 1
    print("\n".join(summary(outcomes, args.time, args.slack)))
    print(f"wall time  {time.perf_counter() - t0:.0f} s; contract held on every example")
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} (1, 5 min)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
