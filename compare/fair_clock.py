"""A fair clock: what one collision check costs each planner, and what share of a solve it is.

    python -m compare.fair_clock --budget 1 --out /tmp/fair_clock

OMPL's planners check one state (``isValid``) or one motion (``checkMotion``) per call,
and with :func:`impso_ompl.problem.make_setup` every call is a C++ -> Python callback into
the project's FCL checkers (``collision.DiscValidityChecker``,
``collision.CapsuleMotionValidator``). IMPSO checks segments in numpy batches
(``geometry.BatchChecker`` behind ``swarm.violation.PenetrationViolation``) and re-verifies
its answers through the same OMPL calls. For every terrain and planner, one
``SimpleSetup.solve(budget)`` with those methods timed (``time.perf_counter`` around each
call; the timer's own cost, about 0.1 us, is inside the figures): calls, microseconds per
call inside Python, and the share of the solve's wall time spent there. Separately, the
cost of crossing the binding: ``si.checkMotion`` called from a Python loop (Python -> C++
-> Python) against the validator's Python method called directly, on the same segments.

Written to ``--out``: ``fair_clock.csv`` (one row per solve) and ``fair_clock.md`` (the
table of docs/results.md).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from compare.options import Parser, out_dir, seconds
from compare.study import write_runs_csv

__all__ = ["binding_cost", "main", "timed_solve"]

ROOT = Path(__file__).resolve().parents[1]
PLANNERS = ("IMPSO", "BITstar", "RRTstar", "PRMstar", "InformedRRTstar")
#: Segments of the binding measurement (random motions of up to this share of the map).
BINDING_SEGMENTS = 2000
BINDING_REACH = 0.1


class _Meter:
    """Calls and seconds accumulated by the timed methods, per name."""

    def __init__(self) -> None:
        self.calls: dict[str, int] = {}
        self.seconds: dict[str, float] = {}

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any) -> Any:
            t = time.perf_counter()
            try:
                return fn(*args)
            finally:
                self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t
                self.calls[name] = self.calls.get(name, 0) + 1

        return timed


@contextmanager
def _timed_checkers(meter: _Meter) -> Iterator[None]:
    """The checkers' methods timed for the duration (class attributes: nanobind's
    trampolines look the override up on the type), put back afterwards."""
    from impso_ompl.collision import CapsuleMotionValidator, DiscValidityChecker
    from impso_ompl.swarm.violation import PenetrationViolation

    sites = (
        (DiscValidityChecker, "isValid"),
        (CapsuleMotionValidator, "checkMotion"),
        (PenetrationViolation, "__call__"),
    )
    saved = [(cls, name, cls.__dict__[name]) for cls, name in sites]
    try:
        for cls, name, fn in saved:
            setattr(cls, name, meter.wrap(name, fn))
        yield
    finally:
        for cls, name, fn in saved:
            setattr(cls, name, fn)


def timed_solve(world: Any, planner: str, budget: float, seed: int = 1) -> dict[str, Any]:
    """One ``SimpleSetup.solve(budget)`` of ``planner`` on ``world`` with the checkers timed:
    a row of calls, microseconds per call and the share of the wall time per check kind
    (``isValid``, ``checkMotion``, ``batch``: IMPSO's numpy batches, ``segments`` of them;
    ``counted``: the checkers' own call counters, ``problem.collision_checks``)."""
    from ompl import geometric as og
    from ompl import util as ou

    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import collision_checks, make_setup

    ou.setLogLevel(ou.LOG_ERROR)
    meter = _Meter()
    with _timed_checkers(meter):
        ss = make_setup(world)
        si = ss.getSpaceInformation()
        p = IMPSO(si, seed=seed) if planner == "IMPSO" else getattr(og, planner)(si)
        ss.setPlanner(p)
        ss.setup()
        meter.calls.clear()
        meter.seconds.clear()
        collision_checks(ss, reset=True)
        t0 = time.perf_counter()
        ss.solve(budget)
        wall = time.perf_counter() - t0
        segments = int(getattr(p, "batch_checks", 0))
        counted = collision_checks(ss)
    row: dict[str, Any] = {"world": world.name, "planner": planner, "budget": budget}
    row["wall"] = wall
    row["length"] = float(ss.getSolutionPath().length()) if ss.haveExactSolutionPath() else None
    for name, label in (("isValid",) * 2, ("checkMotion",) * 2, ("__call__", "batch")):
        calls, secs = meter.calls.get(name, 0), meter.seconds.get(name, 0.0)
        row[f"{label}_calls"] = calls
        row[f"{label}_us"] = 1e6 * secs / calls if calls else 0.0
        row[f"{label}_share"] = secs / wall
    row["segments"] = segments
    row["counted"] = counted  # the checkers' own counters (the benchmark's column, OMPL part)
    row["batch_us_per_segment"] = 1e6 * meter.seconds.get("__call__", 0.0) / max(segments, 1)
    del p, ss
    return row


def binding_cost(world: Any, n: int = BINDING_SEGMENTS, seed: int = 0) -> dict[str, float]:
    """Microseconds per motion check of ``n`` random short motions (up to
    :data:`BINDING_REACH` of the map per axis): ``si.checkMotion`` from Python (through the
    binding, both ways) and the validator's Python method called directly; and per segment
    in one numpy batch (``BatchChecker.segments_valid``)."""
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    si = ss.getSpaceInformation()
    mv = ss.impso_refs[3]
    rng = np.random.default_rng(seed)
    lo = np.array([world.bounds[0], world.bounds[1]], dtype=np.float64)
    hi = np.array([world.bounds[2], world.bounds[3]], dtype=np.float64)
    a = rng.uniform(lo, hi, (n, 2))
    b = np.clip(a + rng.uniform(-1, 1, (n, 2)) * BINDING_REACH * (hi - lo), lo, hi)
    s1, s2 = si.allocState(), si.allocState()
    rows = [(float(p[0]), float(p[1]), float(q[0]), float(q[1])) for p, q in zip(a, b, strict=True)]

    def through_ompl() -> None:
        for x1, y1, x2, y2 in rows:
            s1[0], s1[1], s2[0], s2[1] = x1, y1, x2, y2
            si.checkMotion(s1, s2)

    def direct() -> None:
        for x1, y1, x2, y2 in rows:
            s1[0], s1[1], s2[0], s2[1] = x1, y1, x2, y2
            mv.checkMotion(s1, s2)

    def batch() -> None:
        mv.batch.segments_valid(a, b)

    out = {}
    for name, fn in (("ompl", through_ompl), ("direct", direct), ("batch", batch)):
        best = min(_seconds(fn) for _ in range(3))
        out[name] = 1e6 * best / n
    return out


def _seconds(fn: Callable[[], None]) -> float:
    t = time.process_time()
    fn()
    return time.process_time() - t


def markdown(
    rows: Sequence[dict[str, Any]], binding: Sequence[tuple[str, dict[str, float]]]
) -> str:
    """Per planner (medians over the worlds): calls, us per call and wall share per kind."""
    lines = [
        "| planner | isValid calls | us/call | checkMotion calls | us/call | batch segments "
        "| us/segment | share of the solve in checks |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for planner in dict.fromkeys(r["planner"] for r in rows):
        g = [r for r in rows if r["planner"] == planner]

        def med(key: str, g: list[dict[str, Any]] = g) -> float:
            return float(np.median([float(r[key]) for r in g]))

        share = float(
            np.median([r["isValid_share"] + r["checkMotion_share"] + r["batch_share"] for r in g])
        )
        lines.append(
            f"| {planner} | {med('isValid_calls'):,.0f} | {med('isValid_us'):.1f} | "
            f"{med('checkMotion_calls'):,.0f} | {med('checkMotion_us'):.1f} | "
            f"{med('segments'):,.0f} | "
            f"{med('batch_us_per_segment'):.2f} | {100 * share:.0f} % |"
        )
    lines += [
        "",
        "| world | checkMotion through OMPL from Python (us) | the Python method alone (us) "
        "| one numpy batch (us/segment) |",
        "|---|---|---|---|",
    ]
    for name, b in binding:
        lines.append(f"| {name} | {b['ompl']:.1f} | {b['direct']:.1f} | {b['batch']:.2f} |")
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="python -m compare.fair_clock", description=__doc__.split("\n\n")[0])
    parser.add_argument("--budget", type=seconds, default=1.0, help="seconds per solve")
    parser.add_argument("--planners", default=",".join(PLANNERS))
    parser.add_argument("--out", type=out_dir, default=Path("results/fair_clock"))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from impso_ompl.world import load_world

    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    bad = [p for p in planners if p not in PLANNERS]
    if bad or not planners:
        parser.error(f"--planners: unknown {bad or args.planners!r}; choose from {PLANNERS}")
    worlds = [load_world(f) for f in sorted((ROOT / "worlds").glob("terrain*.toml"))]
    rows = [timed_solve(w, p, args.budget) for w in worlds for p in planners]
    binding = [(w.name, binding_cost(w)) for w in worlds]
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    write_runs_csv(out / "fair_clock.csv", rows)
    text = markdown(rows, binding)
    (out / "fair_clock.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
