"""Command-line entry point ``impso-ompl`` (also ``python -m impso_ompl``).

``impso-ompl plan WORLD``
    Plans with IMPSO on a world file, smooths the path, and prints the status, the length,
    the path metrics of the smoothed path, the gap to the world's exact optimum and the
    times; ``--json`` prints one JSON object instead.
``impso-ompl check WORLD``
    Validates a world file and prints its summary and exact optimum (lower and upper bound).

Exit codes: 0 solved (``check``: valid and solvable), 1 no exact solution (``check``: valid
but unsolvable), 2 bad input (a missing or malformed world file, a bad option or parameter),
with a one-line message on stderr and no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["EXIT_BAD_INPUT", "EXIT_SOLVED", "EXIT_UNSOLVED", "UsageError", "main", "parse_params"]

EXIT_SOLVED = 0
EXIT_UNSOLVED = 1
EXIT_BAD_INPUT = 2

SMOOTHERS = ("none", "hypocycloid", "pathsimplifier", "both")
DEFAULT_TIME = 10.0  # seconds, the planning time limit handed to SimpleSetup.solve


class UsageError(Exception):
    """Bad input found after argument parsing; the message is printed as one line."""


# --- argument parsing ---------------------------------------------------------------------------


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a finite number of seconds > 0, got {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


_TRUE = ("true", "on", "yes", "1")
_FALSE = ("false", "off", "no", "0")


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


def typed_value(name: str, text: str, default: Any) -> Any:
    """Read ``text`` as the type of ``default`` (bool, int, float, str or a tuple of floats).

    Raises:
        UsageError: the text is not of that type (the message names the parameter).
    """
    value = text.strip()

    def fail(kind: str) -> UsageError:
        return UsageError(f"--param {name}: expected {kind}, got {text!r}")

    if isinstance(default, bool):
        if value.lower() in _TRUE + _FALSE:
            return value.lower() in _TRUE
        raise fail("true/false (or on/off, yes/no, 1/0)")
    if isinstance(default, int):
        try:
            return int(value)
        except ValueError:
            raise fail("an integer") from None
    if isinstance(default, float):
        try:
            return float(value)
        except ValueError:
            raise fail("a number") from None
    if isinstance(default, tuple):
        try:
            return tuple(float(part) for part in value.split(","))
        except ValueError:
            raise fail(f"{len(default)} comma-separated numbers") from None
    return value


def parameter_defaults() -> dict[str, Any]:
    """Name -> default of every IMPSO parameter (the swarm core's table)."""
    from impso_ompl.swarm.params import PARAMS

    return {spec.name: spec.default for spec in PARAMS}


def parse_params(items: Sequence[str], defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    """``["swarm_size=30", "vrs=off"]`` -> ``{"swarm_size": 30, "vrs": False}``.

    Values are read as the type of the parameter's default (``defaults``, by default the
    IMPSO table); names not in the table keep :func:`parse_value`'s guess, so that the
    planner itself rejects them with its own message.

    Raises:
        UsageError: an item without ``=``, an empty name, a name given twice, or a value
            not of its parameter's type.
    """
    table = parameter_defaults() if defaults is None else defaults
    params: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"--param: expected key=value, got {item!r}")
        if key in params:
            raise UsageError(f"--param: {key!r} given twice")
        params[key] = typed_value(key, value, table[key]) if key in table else parse_value(value)
    return params


def build_parser() -> argparse.ArgumentParser:
    """The ``impso-ompl`` argument parser (argparse errors exit with status 2)."""
    parser = argparse.ArgumentParser(
        prog="impso-ompl",
        description="IMPSO path planning for a disc robot among rectangles, on OMPL.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="{plan,check}")
    plan = sub.add_parser("plan", help="plan a path on a world file with IMPSO")
    plan.add_argument("world", help="world file (TOML, schema in worlds/README.md)")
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
    check = sub.add_parser("check", help="validate a world file and compute its exact optimum")
    check.add_argument("world", help="world file (TOML)")
    check.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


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


def _load(path: str) -> Any:
    from impso_ompl.world import WorldError, load_world

    try:
        return load_world(path)
    except WorldError as exc:
        raise UsageError(str(exc)) from None


def _optimum(world: Any) -> tuple[Any, str | None]:
    """(OptimalPath or None, reason when None)."""
    from impso_ompl.optimal import NoPathError, shortest_path

    try:
        return shortest_path(world), None
    except NoPathError as exc:
        return None, str(exc)


def _optimum_report(optimum: Any, why: str | None) -> dict[str, Any]:
    """The report's ``optimum`` entry: lower, upper and seconds of an ``OptimalPath``, or
    None for each and the ``reason`` when there is none (``_optimum``'s pair)."""
    if optimum is None:
        return {"lower": None, "upper": None, "seconds": None, "reason": why}
    return {"lower": optimum.lower, "upper": optimum.upper, "seconds": optimum.seconds}


def _gap(length: float | None, optimum: Any) -> float | None:
    if length is None or optimum is None:
        return None
    from impso_ompl.optimal import gap_percent

    return gap_percent(length, optimum)


def _check_plot_target(out: str | None) -> None:
    if out is None:
        return
    from impso_ompl.plotting import FORMATS

    target = Path(out)
    if target.suffix.lower() not in FORMATS:
        raise UsageError(
            f"--plot: unsupported extension {target.suffix!r} in {out!r} (use {', '.join(FORMATS)})"
        )
    if not target.parent.resolve().is_dir():
        raise UsageError(f"--plot: directory {str(target.parent)!r} does not exist")


def _fmt(value: float | None, spec: str = ".6g") -> str:
    return "n/a" if value is None or not math.isfinite(value) else format(value, spec)


# --- plan ---------------------------------------------------------------------------------------


def _make_planner(si: Any, params: dict[str, Any]) -> Any:
    from impso_ompl.planner import IMPSO

    try:
        return IMPSO(si, **params)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"--param: {exc}") from None


def run_plan(args: argparse.Namespace) -> tuple[int, dict[str, Any]]:
    """Plan on ``args.world``; returns (exit code, report)."""
    params = parse_params(args.param)
    if args.seed is not None:
        if "seed" in params:
            raise UsageError("--seed and --param seed=... both given: use one")
        params["seed"] = args.seed
    _check_plot_target(args.plot)
    world = _load(args.world)

    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)
    if args.seed is not None:
        ou.RNG.setSeed(args.seed)  # before any planner or sampler exists (OMPL_NOTES)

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
        "time": {"plan": plan_seconds, "smooth": None, "optimum": None},
        "plot": None,
    }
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
        if args.plot is not None:
            label = "IMPSO" if args.smoother == "none" else f"IMPSO + {args.smoother}"
            paths = {"IMPSO (raw)": m.raw, label: xy}
            if args.smoother == "none":
                paths = {label: xy}
            from impso_ompl.plotting import plot_world_paths

            report["plot"] = str(plot_world_paths(world, paths, args.plot))
    optimum, why = _optimum(world)
    report["optimum"] = _optimum_report(optimum, why)
    report["time"]["optimum"] = None if optimum is None else optimum.seconds
    report["gap_percent"] = _gap(report["length"], optimum) if exact else None
    ss.clear()
    del planner, ss, si
    return (EXIT_SOLVED if exact else EXIT_UNSOLVED), report


def print_plan(report: dict[str, Any]) -> None:
    """Human-readable form of a ``plan`` report."""
    t = report["time"]
    opt = report["optimum"]
    lines = [
        f"world      {report['world']} ({report['file']})",
        f"planner    {report['planner']}",
        f"status     {report['status']}" + ("" if report["exact"] else " (no exact solution)"),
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
    if opt["lower"] is not None:
        lines.append(
            f"gap        {_fmt(report['gap_percent'], '+.3f')} % vs optimum "
            f"[{_fmt(opt['lower'])}, {_fmt(opt['upper'])}]"
        )
    else:
        lines.append(f"gap        n/a: {opt.get('reason')}")
    lines.append(
        f"time       plan {_fmt(t['plan'], '.3f')} s, smooth {_fmt(t['smooth'], '.3f')} s, "
        f"optimum {_fmt(t['optimum'], '.3f')} s"
    )
    if report["plot"]:
        lines.append(f"plot       {report['plot']}")
    print("\n".join(lines))


# --- check --------------------------------------------------------------------------------------


def run_check(args: argparse.Namespace) -> tuple[int, dict[str, Any]]:
    """Validate ``args.world`` and bracket its optimum; returns (exit code, report)."""
    world = _load(args.world)
    optimum, why = _optimum(world)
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
        "solvable": optimum is not None,
        "optimum": _optimum_report(optimum, why),
    }
    return (EXIT_SOLVED if optimum is not None else EXIT_UNSOLVED), report


def print_check(report: dict[str, Any]) -> None:
    """Human-readable form of a ``check`` report."""
    b = report["bounds"]
    opt = report["optimum"]
    lines = [
        f"world      {report['world']} ({report['file']}): valid",
        f"about      {report['description']}",
        f"bounds     [{b[0]:g}, {b[2]:g}] x [{b[1]:g}, {b[3]:g}], robot radius "
        f"{report['robot_radius']:g}",
        f"start      ({report['start'][0]:g}, {report['start'][1]:g}), goal "
        f"({report['goal'][0]:g}, {report['goal'][1]:g}), straight line "
        f"{report['straight_line']:.6g}",
        f"obstacles  {report['rectangles']} rectangles ({report['rotated']} rotated)",
    ]
    if opt["lower"] is not None:
        lines.append(
            f"optimum    lower {opt['lower']:.6g}, upper {opt['upper']:.6g} "
            f"({opt['seconds']:.3f} s)"
        )
    else:
        lines.append(f"optimum    none: {opt['reason']}")
    print("\n".join(lines))


# --- entry point --------------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``impso-ompl`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    try:
        if args.command == "plan":
            code, report = run_plan(args)
        else:
            code, report = run_check(args)
    except UsageError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the exception text holds
        print(f"impso-ompl {args.command}: error: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.json:
        print(json.dumps(_finite_or_none(report), allow_nan=False))
    elif args.command == "plan":
        print_plan(report)
    else:
        print_check(report)
    return code
