"""Command-line entry point ``impso-ompl`` (also ``python -m impso_ompl``).

``impso-ompl plan WORLD``
    Plans with IMPSO on a world file (rectangles, or a ROS map referenced by ``map =``),
    smooths the path, and prints the status, the length, the path metrics of the smoothed
    path and the times first; then the optional parts: the plot (``--plot``) and the gap to
    the world's exact optimum. ``--json`` prints one JSON object instead.
``impso-ompl check WORLD``
    Validates a world file and prints its summary first, then its exact optimum (lower and
    upper bound).
``impso-ompl navigate WORLD --sensor-range R``
    Drives the robot through the world discovering the obstacles with its sensor (plan on
    what is known, move, sense, replan; ``impso_ompl.navigation``) and prints the metrics;
    ``--plot`` draws the final state, ``--animate`` writes a .gif (or .mp4 with ffmpeg).
    Exit code 0 when the goal is reached, 1 when not.

The optimum is a yardstick and never costs the plan: it runs in a child process bounded in
time and memory (:mod:`impso_ompl.optimum_budget`), by default for at most
``DEFAULT_OPTIMUM_TIME`` (plan) or ``DEFAULT_CHECK_OPTIMUM_TIME`` (check) seconds;
``--optimum-time SECONDS`` changes the budget, ``--optimum`` lifts it, ``--no-optimum`` skips
the optimum. When it is skipped, runs out of time or memory, or fails, one line says so.

Exit codes: 0 solved (``check``: valid, and solvable or not decided within the budget), 1 no
exact solution (``check``: valid but proven unsolvable), 2 bad input (a missing or malformed
world or map file, a bad option or parameter), with a one-line message on stderr and no
traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

import numpy as np

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_SOLVED",
    "EXIT_UNSOLVED",
    "OneLineParser",
    "UsageError",
    "main",
    "parse_params",
]

EXIT_SOLVED = 0
EXIT_UNSOLVED = 1
EXIT_BAD_INPUT = 2

SMOOTHERS = ("none", "hypocycloid", "pathsimplifier", "both")
DEFAULT_TIME = 1.0  # seconds, SimpleSetup.solve's limit: IMPSO (anytime) improves until it fires
# Time budgets of the exact optimum, seconds. Measured (2 cores): the shipped worlds take
# 0.05-0.4 s plus ~0.3 s to start the child process; 200 scattered boxes about 10 s; a ROS map
# of ~1,000 rectangles exhausts memory. So the plan's yardstick gets a few seconds by default
# and ``check``, whose job includes the optimum, more.
DEFAULT_OPTIMUM_TIME = 5.0
DEFAULT_CHECK_OPTIMUM_TIME = 30.0

#: ``run_plan``/``run_check`` call this with (stage, report) as each part is ready.
Show = Callable[[str, dict[str, Any]], None]


class UsageError(Exception):
    """Bad input found after argument parsing; the message is printed as one line."""


class OneLineParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line on stderr (``prog: error: ...``,
    exit status 2), without the usage block (``--help`` shows it); its subparsers too."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {' '.join(message.split())}\n")


# --- argument parsing ---------------------------------------------------------------------------


def _positive_seconds(text: str) -> float:
    """A time limit: a finite number of seconds in (0, :data:`~impso_ompl.limits.MAX_SECONDS`]."""
    from impso_ompl.limits import MAX_SECONDS

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a finite number of seconds > 0, got {text!r}")
    if value > MAX_SECONDS:
        raise argparse.ArgumentTypeError(
            f"expected at most {MAX_SECONDS:g} seconds (about 31.7 years; OMPL's clock "
            f"overflows beyond about 7.4e9 s), got {text!r}"
        )
    return value


#: Largest ``--seed``: the swarm's seed range (``IMPSOParams.seed``, ``0:1:4294967295``);
#: ``ompl.util.RNG.setSeed`` takes any unsigned 64-bit value but 0 (OMPL then uses 1).
MAX_SEED = 2**32 - 1


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(
            f"expected an integer in [0, {MAX_SEED}] (the swarm's seed range), got {text!r}"
        )
    return value


def parse_value(text: str) -> bool | int | float | str | tuple[Any, ...]:
    """Read an untyped ``--param`` value: ``true``/``false`` (any case), an int, a float, a
    comma-separated tuple of those, else the text itself."""
    if "," in text:
        return tuple(parse_value(part) for part in text.split(","))
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text.strip()


def parse_params(items: Sequence[str]) -> dict[str, Any]:
    """``["swarm_size=30", "vrs=off"]`` -> ``{"swarm_size": 30, "vrs": False}``.

    A parameter of IMPSO's table is read and checked by its row
    (:meth:`impso_ompl.swarm.params.Param.parse`); other names keep :func:`parse_value`'s
    guess, so that the planner rejects them with its own message.

    Raises:
        UsageError: an item without ``=``, an empty name, a name given twice, or a value
            its parameter does not accept.
    """
    from impso_ompl.swarm.params import BY_NAME

    params: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"--param: expected key=value, got {item!r}")
        if key in params:
            raise UsageError(f"--param: {key!r} given twice")
        if key not in BY_NAME:
            params[key] = parse_value(value)
            continue
        try:
            params[key] = BY_NAME[key].parse(value)
        except ValueError as exc:
            raise UsageError(f"--param {key}: {exc}") from None
    return params


def build_parser() -> argparse.ArgumentParser:
    """The ``impso-ompl`` argument parser (argparse errors exit with status 2)."""
    parser = OneLineParser(
        prog="impso-ompl",
        description="IMPSO path planning for a disc robot among rectangles, on OMPL.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="{plan,check,navigate}")
    plan = sub.add_parser("plan", help="plan a path on a world file with IMPSO")
    plan.add_argument(
        "world", help="world file (TOML: rectangles or a ROS map; schema in worlds/README.md)"
    )
    plan.add_argument(
        "--smoother",
        choices=SMOOTHERS,
        default="hypocycloid",
        help="path smoothing after planning (default: hypocycloid)",
    )
    plan.add_argument(
        "--seed",
        type=_seed,
        default=None,
        help="seed of the swarm and of OMPL's RNG (default: unseeded)",
    )
    plan.add_argument(
        "--time",
        type=_positive_seconds,
        default=DEFAULT_TIME,
        help=f"planning time limit, seconds (default: {DEFAULT_TIME:g})",
    )
    plan.add_argument(
        "--plot",
        metavar="OUT",
        default=None,
        help="write a picture of the world and paths (.png, .svg or .pdf)",
    )
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="IMPSO parameter, repeatable (e.g. swarm_size=30, vrs=false)",
    )
    _add_optimum_options(plan, DEFAULT_OPTIMUM_TIME)
    check = sub.add_parser("check", help="validate a world file and compute its exact optimum")
    check.add_argument("world", help="world file (TOML: rectangles or a ROS map)")
    check.add_argument("--json", action="store_true", help="print one JSON object")
    _add_optimum_options(check, DEFAULT_CHECK_OPTIMUM_TIME)
    _add_navigate_parser(sub)
    return parser


def _add_optimum_options(parser: argparse.ArgumentParser, default: float) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--optimum-time",
        type=_positive_seconds,
        default=None,
        metavar="SECONDS",
        help=f"time budget of the exact optimum (default: {default:g})",
    )
    group.add_argument(
        "--optimum", action="store_true", help="compute the exact optimum with no time budget"
    )
    group.add_argument("--no-optimum", action="store_true", help="skip the exact optimum")
    parser.set_defaults(default_optimum_time=default)


# --- helpers ------------------------------------------------------------------------------------


def _finite_or_none(value: Any) -> Any:
    """JSON-safe copy: NaN/inf -> None, numpy scalars and arrays -> Python values."""
    if isinstance(value, dict):
        return {str(k): _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, np.ndarray):
        return _finite_or_none(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _load(path: str) -> tuple[Any, float]:
    """(world, seconds to load it); a bad file is a ``UsageError``."""
    from impso_ompl.world import WorldError, load_world

    t0 = time.perf_counter()
    try:
        world = load_world(path)
    except WorldError as exc:
        raise UsageError(str(exc)) from None
    return world, time.perf_counter() - t0


def _optimum_budget(args: argparse.Namespace) -> float | None:
    """Seconds the optimum may take (``inf``: no limit; None: skip it)."""
    if args.no_optimum:
        return None
    if args.optimum:
        return math.inf
    return args.optimum_time if args.optimum_time is not None else args.default_optimum_time


def _optimum(world: Any, budget: float | None) -> Any:
    """The bounded optimum's :class:`~impso_ompl.optimum_budget.OptimumOutcome`."""
    from impso_ompl.optimum_budget import OptimumOutcome, bounded_optimum

    if budget is None:
        return OptimumOutcome("skipped", reason="not computed (--no-optimum)", budget=0.0)
    outcome = bounded_optimum(world, seconds=budget)
    if outcome.status == "timeout":
        hint = "--optimum" if budget >= 60.0 else "--optimum-time SECONDS or --optimum"
        reason = f"{outcome.reason} ({hint} to wait longer)"
        return OptimumOutcome(outcome.status, None, reason, outcome.seconds, outcome.budget)
    return outcome


def _optimum_report(outcome: Any) -> dict[str, Any]:
    """The report's ``optimum`` entry: status, lower, upper, seconds (the optimum's own
    computation), reason (when there is no optimum) and the time budget."""
    opt = outcome.optimum
    return {
        "status": outcome.status,
        "lower": None if opt is None else opt.lower,
        "upper": None if opt is None else opt.upper,
        "seconds": None if opt is None else opt.seconds,
        "reason": outcome.reason or None,
        "budget": outcome.budget,
    }


def _gap(length: float | None, optimum: Any) -> float | None:
    if length is None or optimum is None or not math.isfinite(length):
        return None
    from impso_ompl.optimal import gap_percent

    return gap_percent(length, optimum)


def _check_plot_target(out: str | None) -> None:
    """``--plot OUT``: a known image suffix, in a writable directory (checked before any
    planning; a directory that does not exist yet is created when the figure is saved)."""
    if out is None:
        return
    from impso_ompl.outputs import check_output_file
    from impso_ompl.plotting import FORMATS

    try:
        check_output_file(out, FORMATS)
    except ValueError as exc:
        raise UsageError(f"--plot: {exc}") from None


def _fmt(value: float | None, spec: str = ".6g") -> str:
    return "n/a" if value is None or not math.isfinite(value) else format(value, spec)


# --- plan ---------------------------------------------------------------------------------------


def _make_planner(si: Any, params: dict[str, Any]) -> Any:
    from impso_ompl.planner import IMPSO

    try:
        return IMPSO(si, **params)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"--param: {exc}") from None


def run_plan(args: argparse.Namespace, show: Show | None = None) -> tuple[int, dict[str, Any]]:
    """Plan on ``args.world``; returns (exit code, report).

    ``show("plan", report)`` is called as soon as the plan, its smoothing and metrics are
    known, before the optional parts (plot, optimum); ``show("optimum", report)`` at the end.
    """
    params = parse_params(args.param)
    if args.seed is not None:
        if "seed" in params:
            raise UsageError("--seed and --param seed=... both given: use one")
        params["seed"] = args.seed
    _check_plot_target(args.plot)
    world, load_seconds = _load(args.world)

    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)
    if args.seed is not None:  # before any planner or sampler exists (OMPL_NOTES)
        ou.RNG.setSeed(max(args.seed, 1))  # OMPL refuses 0 (warns, then uses 1)

    from impso_ompl.measure import measure_solution
    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    si = ss.getSpaceInformation()
    planner = _make_planner(si, params)
    ss.setPlanner(planner)
    status = ss.solve(args.time)
    plan_seconds = float(ss.getLastPlanComputationTime())
    exact = bool(ss.haveExactSolutionPath())
    report: dict[str, Any] = {
        "command": "plan",
        "world": world.name,
        "file": str(args.world),
        "source": world.source,
        "rectangles": len(world.rectangles),
        "planner": planner.getName(),
        "params": params,
        "status": status.asString(),
        "exact": exact,
        "smoother": args.smoother,
        "raw_length": None,
        "length": None,
        "metrics": None,
        "verified": None,
        "min_clearance": None,
        "path": None,
        "time": {"load": load_seconds, "plan": plan_seconds, "smooth": None, "optimum": None},
        "plot": None,
    }
    plot_paths: dict[str, Any] = {}
    if ss.haveSolutionPath():
        m = measure_solution(ss.getSolutionPath(), world=world, si=si, smoother=args.smoother)
        xy = m.smoothed
        report["time"]["smooth"] = m.smoothing_time
        report.update(
            raw_length=m.raw_length,
            length=m.length,
            metrics=m.metrics,
            verified=m.verified,
            min_clearance=m.verdict.min_clearance,
            path=xy,
        )
        label = "IMPSO" if args.smoother == "none" else f"IMPSO + {args.smoother}"
        plot_paths = {label: xy} if args.smoother == "none" else {"IMPSO (raw)": m.raw, label: xy}
    ss.clear()
    del planner, ss, si
    if show is not None:
        show("plan", report)
    _plan_optional_parts(args, world, report, plot_paths)
    if show is not None:
        show("optimum", report)
    # An exact solution counts only when the independent verifier accepts it too.
    return (EXIT_SOLVED if exact and report["verified"] else EXIT_UNSOLVED), report


def _plan_optional_parts(
    args: argparse.Namespace, world: Any, report: dict[str, Any], plot_paths: dict[str, Any]
) -> None:
    """After the plan: the plot (``--plot``) and the bounded optimum with the gap."""
    if args.plot is not None and plot_paths:
        from impso_ompl.plotting import plot_world_paths

        try:
            report["plot"] = str(plot_world_paths(world, plot_paths, args.plot))
        except OSError as exc:  # checked before planning; the disk may still fail now
            report["plot"] = f"n/a: cannot write {args.plot!r} ({exc.strerror or exc})"
    outcome = _optimum(world, _optimum_budget(args))
    report["optimum"] = _optimum_report(outcome)
    report["time"]["optimum"] = report["optimum"]["seconds"]
    solved = report["exact"] and report["verified"]
    report["gap_percent"] = _gap(report["length"], outcome.optimum) if solved else None


def _status_note(report: dict[str, Any]) -> str:
    if not report["exact"]:
        return " (no exact solution)"
    if report["verified"] is False:
        return " (rejected by the independent verifier: not counted as solved)"
    return ""


def _plan_lines(report: dict[str, Any]) -> list[str]:
    """The plan itself: world, planner, status, length, metrics, verdict, times."""
    t = report["time"]
    lines = [
        f"world      {report['world']} ({report['file']}; {report['rectangles']} rectangles, "
        f"loaded in {_fmt(t['load'], '.3f')} s)",
        f"planner    {report['planner']}",
        f"status     {report['status']}" + _status_note(report),
    ]
    if report["length"] is not None:
        lines.append(
            f"length     {_fmt(report['length'])} (smoother: {report['smoother']}; "
            f"raw {_fmt(report['raw_length'])})"
        )
        m = report["metrics"]
        lines.append(
            "metrics    "
            f"vertices {m['n_vertices']}, turning sum {_fmt(m['turning_angle_sum'], '.4g')} rad, "
            f"turning max {_fmt(m['turning_angle_max'], '.4g')} rad, "
            f"OMPL smoothness {_fmt(m['ompl_smoothness'], '.4g')}, "
            f"clearance min {_fmt(m['clearance_min'], '.4g')} / "
            f"mean {_fmt(m['clearance_mean'], '.4g')}"
        )
        lines.append(
            f"verified   {'collision-free' if report['verified'] else 'COLLIDING'} "
            f"(independent exact check; min clearance {_fmt(report['min_clearance'], '.4g')})"
        )
    lines.append(f"time       plan {_fmt(t['plan'], '.3f')} s, smooth {_fmt(t['smooth'], '.3f')} s")
    return lines


def _gap_lines(report: dict[str, Any]) -> list[str]:
    """The optional parts: the plot and the gap to the optimum (one line whatever happened)."""
    opt = report["optimum"]
    lines = [f"plot       {report['plot']}"] if report["plot"] else []
    if opt["lower"] is None:
        lines.append(f"gap        n/a: optimum {opt['status']}: {opt['reason']}")
    elif report["gap_percent"] is None:
        lines.append(
            f"gap        n/a: no exact solution; optimum [{_fmt(opt['lower'])}, "
            f"{_fmt(opt['upper'])}] ({_fmt(opt['seconds'], '.3f')} s)"
        )
    else:
        lines.append(
            f"gap        {_fmt(report['gap_percent'], '+.3f')} % vs optimum "
            f"[{_fmt(opt['lower'])}, {_fmt(opt['upper'])}] ({_fmt(opt['seconds'], '.3f')} s)"
        )
    return lines


def print_plan(report: dict[str, Any]) -> None:
    """Human-readable form of a complete ``plan`` report."""
    print("\n".join(_plan_lines(report) + _gap_lines(report)))


# --- check --------------------------------------------------------------------------------------


def run_check(args: argparse.Namespace, show: Show | None = None) -> tuple[int, dict[str, Any]]:
    """Validate ``args.world`` and bracket its optimum; returns (exit code, report).

    ``show("summary", report)`` is called once the world is validated, before the optimum;
    ``show("optimum", report)`` at the end.
    """
    world, load_seconds = _load(args.world)
    report = {
        "command": "check",
        "world": world.name,
        "file": str(args.world),
        "description": world.description,
        "source": world.source,
        "bounds": list(world.bounds),
        "robot_radius": world.robot_radius,
        "start": list(world.start),
        "goal": list(world.goal),
        "rectangles": len(world.rectangles),
        "rotated": sum(1 for r in world.rectangles if r.rotation_deg % 90.0 != 0.0),
        "straight_line": float(np.hypot(*np.subtract(world.goal, world.start))),
        "load_seconds": load_seconds,
        "solvable": None,
        "optimum": None,
    }
    if show is not None:
        show("summary", report)
    outcome = _optimum(world, _optimum_budget(args))
    report["optimum"] = _optimum_report(outcome)
    report["solvable"] = {"ok": True, "no path": False}.get(outcome.status)
    if show is not None:
        show("optimum", report)
    return (EXIT_UNSOLVED if report["solvable"] is False else EXIT_SOLVED), report


def _check_lines(report: dict[str, Any]) -> list[str]:
    b = report["bounds"]
    lines = [
        f"world      {report['world']} ({report['file']}): valid "
        f"(loaded in {report['load_seconds']:.3f} s)",
        f"about      {report['description']}",
    ]
    if report["source"]:
        lines.append(f"source     {report['source']}")
    lines += [
        f"bounds     [{b[0]:g}, {b[2]:g}] x [{b[1]:g}, {b[3]:g}], robot radius "
        f"{report['robot_radius']:g}",
        f"start      ({report['start'][0]:g}, {report['start'][1]:g}), goal "
        f"({report['goal'][0]:g}, {report['goal'][1]:g}), straight line "
        f"{report['straight_line']:.6g}",
        f"obstacles  {report['rectangles']} rectangles ({report['rotated']} rotated)",
    ]
    return lines


def _check_optimum_lines(report: dict[str, Any]) -> list[str]:
    opt = report["optimum"]
    if opt["lower"] is not None:
        return [
            f"optimum    lower {opt['lower']:.6g}, upper {opt['upper']:.6g} "
            f"({opt['seconds']:.3f} s)"
        ]
    if opt["status"] == "no path":
        return [f"optimum    none: {opt['reason']}"]
    return [f"optimum    {opt['status']}: {opt['reason']}"]


def print_check(report: dict[str, Any]) -> None:
    """Human-readable form of a complete ``check`` report."""
    print("\n".join(_check_lines(report) + _check_optimum_lines(report)))


_STAGE_LINES: dict[str, Callable[[dict[str, Any]], list[str]]] = {
    "plan": _plan_lines,
    "summary": _check_lines,
}


def _print_stage(stage: str, report: dict[str, Any]) -> None:
    """Print one stage of a report and flush, so that nothing later can lose it."""
    if stage == "optimum":
        lines = _gap_lines(report) if report["command"] == "plan" else _check_optimum_lines(report)
    else:
        lines = _STAGE_LINES[stage](report)
    print("\n".join(lines), flush=True)


# --- navigate -----------------------------------------------------------------------------------


def _sensor_range(text: str) -> tuple[float, bool]:
    """``"12.5"`` -> (12.5, False) world units; ``"10%"`` -> (10.0, True) percent of the map."""
    body = text.strip()
    percent = body.endswith("%")
    try:
        value = float(body[:-1] if percent else body)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a length or a percentage of the map (e.g. 10%), got {text!r}"
        ) from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a finite value > 0, got {text!r}")
    return value, percent


def _positive_length(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a length, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a finite length > 0, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def _add_navigate_parser(sub: Any) -> None:
    """Register ``impso-ompl navigate``."""
    from impso_ompl.navigation import DEFAULT_MAX_STEPS, DEFAULT_TIME_PER_PLAN

    nav = sub.add_parser(
        "navigate",
        help="drive the robot through partially known terrain: sense, plan, move, replan",
    )
    nav.add_argument("world", help="world file (TOML); its obstacles are discovered on the way")
    nav.add_argument(
        "--sensor-range",
        type=_sensor_range,
        required=True,
        metavar="R",
        help="sensor range: a length in world units, or a percentage of the map's larger side "
        "(e.g. 10%%)",
    )
    nav.add_argument(
        "--planner",
        default="IMPSO",
        help="IMPSO (warm-started: each replan continues the previous plan's swarm and "
        "roadmap), IMPSO-cold, optimal (exact shortest path on the known map), or an OMPL "
        "planner (RRTstar, BITstar, ...); default IMPSO",
    )
    nav.add_argument(
        "--step",
        type=_positive_length,
        default=None,
        help="largest move between two sensings, <= R - robot radius (default: a quarter of it)",
    )
    nav.add_argument(
        "--time-per-plan",
        type=_positive_seconds,
        default=DEFAULT_TIME_PER_PLAN,
        help=f"time limit of each plan, seconds (default: {DEFAULT_TIME_PER_PLAN:g})",
    )
    nav.add_argument(
        "--occlusion", action="store_true", help="the sensor needs a line of sight to see"
    )
    nav.add_argument("--seed", type=_seed, default=None, help="seed of every plan")
    nav.add_argument(
        "--max-steps",
        type=_positive_int,
        default=DEFAULT_MAX_STEPS,
        help=f"steps before giving up (default: {DEFAULT_MAX_STEPS})",
    )
    nav.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="IMPSO parameter, repeatable (IMPSO planners only)",
    )
    nav.add_argument("--plot", metavar="OUT", help="picture of the final state (.png/.svg/.pdf)")
    nav.add_argument("--animate", metavar="OUT", help="animation of the run (.gif, or .mp4)")
    nav.add_argument("--fps", type=_positive_int, default=10, help="animation frame rate")
    nav.add_argument(
        "--frames",
        type=_positive_int,
        default=200,
        help="most animation frames (steps beyond are skipped evenly; default 200)",
    )
    nav.add_argument("--json", action="store_true", help="print one JSON object")


def _check_animation_target(out: str | None) -> None:
    if out is None:
        return
    from impso_ompl.outputs import check_output_file
    from impso_ompl.plotting import animation_writer

    try:
        animation_writer(out, 10)
        check_output_file(out)
    except ValueError as exc:
        raise UsageError(f"--animate: {exc}") from None


def _navigation_pictures(args: argparse.Namespace, world: Any, nav: Any) -> dict[str, Any]:
    from impso_ompl.navigation import sensor_rings
    from impso_ompl.plotting import animate_navigation, plot_navigation

    style = {"rings": sensor_rings(nav.sensor_range), "title": f"{world.name}, {nav.planner}"}
    out: dict[str, Any] = {"plot": None, "animation": None}
    if args.plot is not None:
        out["plot"] = str(plot_navigation(world, nav, args.plot, **style))
    if args.animate is not None:
        frames = max(2, args.frames)
        path = animate_navigation(
            world, nav, args.animate, fps=args.fps, max_frames=frames, **style
        )
        out["animation"] = str(path)
    return out


def run_navigate(args: argparse.Namespace) -> tuple[int, dict[str, Any]]:
    """Navigate ``args.world`` with the sensor; returns (exit code, report)."""
    params = parse_params(args.param) if args.param else None
    _check_plot_target(args.plot)
    _check_animation_target(args.animate)
    world, _ = _load(args.world)
    value, percent = args.sensor_range
    xmin, ymin, xmax, ymax = world.bounds
    sensor_range = value / 100.0 * max(xmax - xmin, ymax - ymin) if percent else value

    from ompl import util as ou

    from impso_ompl.navigation import navigate
    from impso_ompl.verify import verify_path

    ou.setLogLevel(ou.LOG_WARN)
    try:
        nav = navigate(
            world,
            sensor_range=sensor_range,
            planner=args.planner,
            step=args.step,
            time_per_plan=args.time_per_plan,
            occlusion=args.occlusion,
            seed=args.seed,
            max_steps=args.max_steps,
            params=params,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    verdict = verify_path(nav.trajectory, world)
    outcome = _optimum(world, DEFAULT_OPTIMUM_TIME)
    optimum = outcome.optimum
    report: dict[str, Any] = {"command": "navigate", "file": str(args.world), **nav.summary()}
    report.update(
        verified=verdict.valid,
        colliding_steps=int(verdict.colliding_segments.size),
        optimum=_optimum_report(outcome),
        travelled_over_optimum=None if optimum is None else nav.travelled / optimum.lower,
        plan_times=nav.plan_times,
        trajectory=nav.trajectory,
    )
    report.update(_navigation_pictures(args, world, nav))
    return (EXIT_SOLVED if nav.reached else EXIT_UNSOLVED), report


def print_navigate(report: dict[str, Any]) -> None:
    """Human-readable form of a ``navigate`` report."""
    opt = report["optimum"]
    ratio = report["travelled_over_optimum"]
    lines = [
        f"world      {report['world']} ({report['file']})",
        f"planner    {report['planner']}, sensor range {report['sensor_range']:.6g}"
        + (" (line of sight)" if report["occlusion"] else "")
        + f", step {report['step']:.4g}",
        f"status     {report['status']}: {report['detail']}",
        f"travelled  {_fmt(report['travelled'])} in {report['steps']} steps"
        + (
            f"; {ratio:.4f} x the full-knowledge optimum {_fmt(opt['lower'])}"
            if ratio is not None
            else f"; optimum n/a: {opt.get('reason')}"
        ),
        f"replans    {report['replans']} ({report['retries']} retried calls); plan time median "
        f"{_fmt(report['plan_time_median'], '.3f')} s, "
        f"max {_fmt(report['plan_time_max'], '.3f')} s, "
        f"total {_fmt(report['plan_time_total'], '.3f')} s",
        f"known      {report['known']} of {report['rectangles']} obstacles discovered",
        f"turn max   {_fmt(report['max_turn_deg'], '.1f')} deg",
        f"verified   {'collision-free' if report['verified'] else 'COLLIDING'} "
        f"({report['colliding_steps']} colliding steps, independent exact check)",
    ]
    for key in ("plot", "animation"):
        if report[key]:
            lines.append(f"{key:<10} {report[key]}")
    print("\n".join(lines))


# --- entry point --------------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``impso-ompl`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    show = None if args.json else _print_stage
    try:
        if args.command == "plan":
            code, report = run_plan(args, show)
        elif args.command == "navigate":
            code, report = run_navigate(args)
        else:
            code, report = run_check(args, show)
    except UsageError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the exception text holds
        print(f"impso-ompl {args.command}: error: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError as exc:  # a world or configuration too large for this machine
        why = " ".join(str(exc).split()) or "MemoryError"
        print(f"impso-ompl {args.command}: error: out of memory ({why})", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"impso-ompl {args.command}: interrupted", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(_finite_or_none(report), allow_nan=False))
    elif args.command == "navigate":
        print_navigate(report)
    return code
