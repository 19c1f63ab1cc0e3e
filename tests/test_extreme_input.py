"""Bad and extreme input (issue 13): one clear line, never a traceback, never a false "exact".

One table, :data:`CASES`: each row is a command line of ``impso-ompl`` (or of a ``compare``
script) on a world given as TOML text, the exit code it must give, a fragment of the message
it must print (stderr for exit code 2, stdout otherwise) and the wall time the row may take.
The rows run in this process (``cli.main``), with numpy's RuntimeWarnings turned into errors
and the file descriptors captured (OMPL writes its messages to fd 2): a bad-input row must
print exactly one line on stderr, and no row may print a traceback or a warning. Rows that
take the world's limits (``impso_ompl.limits``) test both sides of each: at the limit the
world plans, just beyond it the message names the field, the value and the limit.

The API rows call ``World.from_dict`` -> ``make_setup`` -> ``IMPSO`` directly. The fuzz test
throws random extreme worlds at the same pipeline (``compare.fuzz``; 30 examples here,
``python -m compare.fuzz --examples 2000`` for the benchmark).
"""

from __future__ import annotations

import math
import shlex
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from compare.fuzz import check_world, world_mappings
from impso_ompl import cli
from impso_ompl.limits import MAX_COORDINATE, MAX_SECONDS, MIN_EXTENT, RESOLUTION
from impso_ompl.world import Rectangle, World, WorldError, load_world

ROOT = Path(__file__).resolve().parents[1]


def world_toml(
    bounds: str = "[0.0, 0.0, 10.0, 10.0]",
    radius: str = "0.25",
    start: str = "[1.0, 1.0]",
    goal: str = "[9.0, 9.0]",
    rects: tuple[tuple[str, str], ...] = (("[5.0, 5.0]", "[2.0, 2.0]"),),
) -> str:
    """A world file's text; the numbers are given as TOML text, so that any value fits."""
    text = (
        f'name = "x"\ndescription = ""\nbounds = {bounds}\nrobot_radius = {radius}\n'
        f"start = {start}\ngoal = {goal}\n"
    )
    return text + "".join(f"\n[[rectangles]]\ncenter = {c}\nsize = {s}\n" for c, s in rects)


def scatter(n: int, seed: int = 0) -> World:
    """``n`` random boxes (one per 100 m^2, up to 4 m, rotated), start and goal in opposite
    corners kept clear: the many-rectangle rows."""
    rng = np.random.default_rng(seed)
    size = 10.0 * math.sqrt(n)
    start, goal = np.array([1.0, 1.0]), np.array([size - 1.0, size - 1.0])
    c = rng.uniform(0.0, size, (2 * n, 2))
    c = c[(np.hypot(*(c - start).T) > 5.0) & (np.hypot(*(c - goal).T) > 5.0)][:n]
    s = rng.uniform(0.5, 4.0, (n, 2))
    rot = rng.uniform(0.0, 90.0, n)
    rects = tuple(
        Rectangle((float(x), float(y)), (float(w), float(h)), float(a))
        for (x, y), (w, h), a in zip(c, s, rot, strict=True)
    )
    return World(f"scatter{n}", "", (0.0, 0.0, size, size), 0.25, tuple(start), tuple(goal), rects)


@dataclass(frozen=True)
class Case:
    """One row: ``argv`` (``{world}`` is the row's world file, ``{tmp}`` a scratch
    directory; ``compare.X`` as the first word runs that script), the exit code, a fragment
    of the message and the row's wall-time limit (seconds)."""

    id: str
    argv: str
    code: int
    fragment: str
    seconds: float
    world: str | None = None  # TOML text, or "scatter:N"
    absent: tuple[str, ...] = field(default=())  # must not appear in stdout or stderr


T1 = str(ROOT / "worlds" / "terrain1.toml")
# The paper protocol (anytime off) stops when its iterations are done (0.1-0.3 s): the
# rows' answers do not depend on the machine's load; the anytime rows say so.
FAST = "--time 5 --no-optimum --seed 1 --param anytime=off"
ANYTIME = "--time 0.5 --no-optimum --seed 1"
C = MAX_COORDINATE

CASES = [
    # start == goal: a one-segment path of length 0 (RRT* gives the same)
    Case("start-equals-goal", f"plan {{world}} {ANYTIME}", 0, "Exact solution", 10,
         world_toml(start="[1.0, 1.0]", goal="[1.0, 1.0]")),
    Case("start-equals-goal-paper-protocol", f"plan {{world}} {FAST}", 0,
         "Exact solution", 10, world_toml(start="[1.0, 1.0]", goal="[1.0, 1.0]")),
    Case("start-one-ulp-from-goal", f"plan {{world}} {FAST}", 0, "Exact solution", 10,
         world_toml(start="[1.0, 1.0]", goal="[1.0000000000000002, 1.0]")),
    # magnitudes: coordinates whose products overflow
    Case("rectangle-1e308", f"plan {{world}} {FAST}", 2,
         "rectangles[0].center[0]: |coordinate| must be at most 1e+100", 10,
         world_toml(rects=(("[1e308, 1e308]", "[1e308, 1e308]"),))),
    Case("rectangle-reach-beyond-limit", "check {world} --no-optimum", 2,
         "rectangles[0]: corners reach |coordinate| 1.71e+100", 10,
         world_toml(rects=(("[1e100, 1e100]", "[1e100, 1e100]"),))),
    Case("bounds-pm-1e308", f"plan {{world}} {FAST}", 2,
         "bounds[0]: |coordinate| must be at most 1e+100 (products of three coordinates", 10,
         world_toml("[-1e308, -1e308, 1e308, 1e308]", "1.0", "[-1e307, -1e307]", "[1e307, 1e307]",
                    ())),
    Case("bounds-0-1e308", f"plan {{world}} {FAST}", 2, "bounds[2]: |coordinate| must be at most",
         10, world_toml("[0, 0, 1e308, 1e308]", "1e300", "[1e306, 1e306]", "[9e307, 9e307]", ())),
    Case("bounds-at-1e100", f"plan {{world}} {FAST}", 0, "Exact solution", 10,
         world_toml("[0, 0, 1e100, 1e100]", "1e98", "[1e99, 1e99]", "[9e99, 9e99]",
                    (("[5e99, 5e99]", "[2e99, 2e99]"),))),
    Case("bounds-pm-1e100", f"plan {{world}} {FAST}", 0, "Exact solution", 10,
         world_toml("[-1e100, -1e100, 1e100, 1e100]", "1e98", "[-9e99, -9e99]", "[9e99, 9e99]",
                    (("[0.0, 0.0]", "[4e99, 4e99]"),))),
    Case("radius-above-1e100", "check {world} --no-optimum", 2,
         "robot_radius: must be at most 1e+100", 10, world_toml(radius="1.01e100", rects=())),
    # tiny extents and radii
    Case("bounds-1e-300-radius-1e-310", f"plan {{world}} {FAST}", 2,
         "robot_radius: must be at least 1e-100 (products of three lengths underflow", 10,
         world_toml("[0, 0, 1e-300, 1e-300]", "1e-310", "[1e-301, 1e-301]", "[9e-301, 9e-301]",
                    ())),
    Case("bounds-below-ompl-extent", f"plan {{world}} {FAST}", 2,
         "bounds: larger extent 1e-13 must be at least 1e-12 (OMPL's state space", 10,
         world_toml("[0, 0, 1e-13, 1e-13]", "1e-15", "[1e-14, 1e-14]", "[9e-14, 9e-14]", ())),
    Case("bounds-at-ompl-extent", f"plan {{world}} {FAST}", 0, "Exact solution", 10,
         world_toml("[0, 0, 1e-12, 1e-12]", "1e-14", "[1e-13, 1e-13]", "[9e-13, 9e-13]",
                    (("[5e-13, 5e-13]", "[2e-13, 2e-13]"),))),
    Case("extent-below-resolution", "check {world} --no-optimum", 2,
         "bounds: extent 1.0 (xmax - xmin) is below floating-point resolution for coordinates "
         "of magnitude 1e+10", 10,
         world_toml("[1e10, 0.0, 10000000001.0, 100.0]", "20.0", "[1e10, 10.0]",
                    "[1e10, 90.0]", ())),
    Case("radius-below-resolution", "check {world} --no-optimum", 2,
         "robot_radius: is below floating-point resolution for coordinates of magnitude 10", 10,
         world_toml(radius="9e-9")),
    Case("radius-at-resolution", f"plan {{world}} {FAST}", 0, "Exact solution", 10,
         world_toml(radius="1e-8")),
    Case("far-from-origin", f"plan {{world}} {FAST}", 0, "verified   collision-free", 10,
         world_toml("[1e9, 1e9, 1000000100.0, 1000000100.0]", "2.0",
                    "[1000000001.0, 1000000001.0]", "[1000000099.0, 1000000099.0]",
                    (("[1000000050.0, 1000000050.0]", "[20.0, 20.0]"),))),
    # many rectangles: the plan, then the optimum within its budget, bounded in memory
    Case("1000-rectangles-plan", "plan {world} --time 2 --seed 1 --optimum-time 5", 0,
         "Exact solution", 30, "scatter:1000"),
    Case("1000-rectangles-check", "check {world}", 0, "optimum    lower", 40, "scatter:1000"),
    Case("10000-rectangles-plan", "plan {world} --time 2 --seed 1 --optimum-time 2", 0,
         "gap        ", 40, "scatter:10000"),
    # arguments
    Case("seed-2**64", f"plan {T1} --seed 18446744073709551616", 2,
         "argument --seed: expected an integer in [0, 4294967295]", 5),
    Case("seed-negative", f"plan {T1} --seed -1", 2, "argument --seed: expected an integer", 5),
    Case("seed-0", f"plan {T1} --seed 0 --time 0.5 --no-optimum", 0, "Exact solution", 10,
         absent=("Random generator seed cannot be 0",)),
    Case("seed-max", f"plan {T1} --seed 4294967295 --time 0.5 --no-optimum", 0,
         "Exact solution", 10),
    Case("time-1e10", f"plan {T1} --time 1e10", 2, "argument --time: expected at most 1e+09", 5),
    Case("time-nan", f"plan {T1} --time nan", 2, "argument --time: expected a finite number", 5),
    Case("plot-in-proc", f"plan {T1} --plot /proc/x.png", 2,
         "--plot: '/proc/x.png': cannot write in /proc", 5),
    Case("plot-under-a-file", f"plan {T1} --plot {{tmp}}/afile/x.png", 2,
         "is a file, not a directory", 5),
    Case("plot-suffix", f"plan {T1} --plot {{tmp}}/x.gif", 2, "unsupported extension '.gif'", 5),
    Case("plot-new-directory", f"plan {T1} {FAST} --plot {{tmp}}/new/dir/x.png", 0,
         "plot       ", 30),
    Case("swarm-size-1e6", f"plan {T1} --time 1 --param swarm_size=1000000", 2,
         "--param swarm_size: IMPSOParams.swarm_size: must be finite and lie in [1, 10000]", 5),
    Case("swarm-size-1e7", f"plan {T1} --time 1 --param swarm_size=10000000", 2,
         "--param swarm_size: IMPSOParams.swarm_size: must be finite and lie in [1, 10000]", 5),
    Case("swarm-waypoints-ceiling",
         f"plan {T1} --time 1 --param swarm_size=1000 --param waypoints=1000", 2,
         "IMPSOParams: swarm_size x waypoints must be at most 100,000 (the swarm's memory", 5),
    Case("waypoints-1000-time-1", f"plan {T1} --time 1 --no-optimum --param swarm_size=100 "
         "--param waypoints=1000", 0, "Exact solution", 8),
    Case("swarm-size-1e4-time-1", f"plan {T1} --time 1 --no-optimum --param swarm_size=10000", 0,
         "Exact solution", 6),
    Case("empty-world-path", "check ''", 2, "'': no world file given (the path is empty)", 5),
    Case("directory-world-path", f"check {ROOT / 'worlds'}", 2, "is a directory", 5),
    Case("unknown-argument", f"plan {T1} [--json]", 2, "unrecognized arguments: [--json]", 5),
    Case("navigate-time-per-plan", f"navigate {T1} --sensor-range 10 --time-per-plan 1e10", 2,
         "argument --time-per-plan: expected at most 1e+09", 5),
    Case("bench-out-is-a-file", f"compare.bench {T1} --out {{tmp}}/afile", 2,
         "argument --out: '", 5),
    Case("bench-out-under-a-file", f"compare.bench {T1} --out {{tmp}}/afile/sub", 2,
         "afile is a file, not a directory", 5),
    Case("bench-out-unwritable", f"compare.bench {T1} --out /proc/sub", 2, "cannot write in /proc",
         5),
    Case("bench-time-1e10", f"compare.bench {T1} --time 1e10 --out {{tmp}}/b", 2,
         "argument --time: must be at most 1e+09 seconds", 5),
    Case("compare-navigate-time-per-plan-1e10",
         "compare.navigate --time-per-plan 1e10 --out {tmp}/n", 2,
         "argument --time-per-plan: must be at most 1e+09 seconds", 5),
    Case("anytime-budget-1e10", "compare.anytime --budgets 0.1,1e10 --out {tmp}/a", 2,
         "--budgets: must be > 0 and at most 1e+09 seconds", 5),
]  # fmt: skip


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("extreme")
    (root / "afile").write_text("")
    return root


@pytest.fixture(scope="module")
def world_files(scratch: Path) -> Callable[[str], Path]:
    made: dict[str, Path] = {}

    def get(spec: str) -> Path:
        if spec not in made:
            path = scratch / f"world{len(made)}.toml"
            if spec.startswith("scatter:"):
                scatter(int(spec.split(":")[1])).save(path)
            else:
                path.write_text(spec, encoding="utf-8")
            made[spec] = path
        return made[spec]

    return get


def run_main(argv: list[str]) -> int:
    """``impso-ompl`` or a ``compare`` script in this process; the exit code."""
    if argv[0].startswith("compare."):
        import importlib

        module = importlib.import_module(argv[0])
        try:
            return int(module.main(argv[1:]) or 0)
        except SystemExit as exc:  # argparse errors
            return int(exc.code or 0)
    return cli.main(argv)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_extreme_input(
    case: Case, world_files: Callable[[str], Path], scratch: Path, capfd: pytest.CaptureFixture
) -> None:
    world = str(world_files(case.world)) if case.world is not None else ""
    argv = [a.format(world=world, tmp=scratch) for a in shlex.split(case.argv)]
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # numpy's overflow/invalid warnings
        code = run_main(argv)
    elapsed = time.perf_counter() - t0
    out, err = capfd.readouterr()
    assert code == case.code, f"exit {code}\nstdout:\n{out}\nstderr:\n{err}"
    assert "Traceback" not in err and "Warning" not in err, err
    if case.code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert case.fragment in lines[0], lines[0]
    else:
        assert case.fragment in out, out
    if case.code == 0 and argv[0] == "plan":  # every exact path the verifier's
        assert "verified   collision-free (independent exact check" in out, out
    for text in case.absent:
        assert text not in out + err
    assert elapsed <= case.seconds, f"{elapsed:.2f} s > {case.seconds} s"


# --------------------------------------------------------------------------- the Python API


def test_api_rejects_what_the_command_line_rejects() -> None:
    base = World.from_dict(_mapping(world_toml()))
    bad = {
        "rectangles[0].center[0]": world_toml(rects=(("[1e308, 0.0]", "[1.0, 1.0]"),)),
        "bounds[0]": world_toml("[-1e101, 0, 10, 10]", rects=()),
        "robot_radius": world_toml(radius="1e-310"),
        "bounds": world_toml("[0, 0, 1e-13, 1e-13]", "1e-15", "[0, 0]", "[1e-13, 0]", ()),
    }
    for name, text in bad.items():
        with pytest.raises(WorldError) as info:
            World.from_dict(_mapping(text), origin="<api>")
        assert info.value.field == name and str(info.value).startswith("<api>: ")
    with pytest.raises(WorldError, match="<World>: robot_radius: is below floating-point"):
        World(base.name, "", (1e6, 0.0, 1e6 + 100.0, 100.0), 1e-4, (1e6 + 1, 1.0), (1e6 + 2, 1.0))
    with pytest.raises(WorldError, match="<Rectangle>: center: corners reach"):
        Rectangle((1e100, 0.0), (1e100, 1e100))
    with pytest.raises(WorldError, match="'': no world file given"):
        load_world("")


def test_limits_at_and_beyond_each_boundary() -> None:
    """Each limit of impso_ompl.limits accepted at the limit, rejected one step beyond."""
    ok = {
        "coordinate": world_toml(f"[0, 0, {C!r}, {C!r}]", "1e98", "[1e99, 1e99]", "[9e99, 9e99]"),
        "extent": world_toml(f"[0, 0, {MIN_EXTENT!r}, {MIN_EXTENT!r}]", "1e-14",
                             "[0, 0]", "[1e-13, 0]", ()),
        "resolution": world_toml("[0, 0, 10, 10]", repr(RESOLUTION * 10.0), rects=()),
    }  # fmt: skip
    for text in ok.values():
        World.from_dict(_mapping(text))
    beyond = {
        "coordinate": ok["coordinate"].replace(repr(C), repr(math.nextafter(C, math.inf)), 1),
        "extent": ok["extent"].replace(repr(MIN_EXTENT), "9.99e-13"),
        "resolution": ok["resolution"].replace(repr(RESOLUTION * 10.0), "9.99e-09"),
    }
    field_named = {"coordinate": "bounds[2]", "extent": "bounds", "resolution": "robot_radius"}
    for what, text in beyond.items():
        with pytest.raises(WorldError) as info:
            World.from_dict(_mapping(text))
        assert info.value.field == field_named[what], (what, str(info.value))


def test_time_limits_at_and_beyond_the_maximum() -> None:
    from compare.options import seconds

    assert cli._positive_seconds(repr(MAX_SECONDS)) == MAX_SECONDS
    assert seconds(repr(MAX_SECONDS)) == MAX_SECONDS
    for parse in (cli._positive_seconds, seconds):
        with pytest.raises(Exception, match="at most 1e\\+09"):
            parse("1.0000001e9")


def test_readme_command_lines_parse_as_printed() -> None:
    """Every ``impso-ompl`` line in README.md's code blocks is accepted by the parser as
    pasted (no ``[--json]``-style placeholders)."""
    parser = cli.build_parser()
    lines = [
        line.strip()
        for block in (ROOT / "README.md").read_text().split("```")[1::2]
        for line in block.splitlines()
        if line.strip().startswith("impso-ompl ")
    ]
    assert len(lines) >= 4
    for line in lines:
        parser.parse_args(shlex.split(line.split("#")[0])[1:])


def _mapping(text: str) -> dict[str, Any]:
    import tomllib

    return tomllib.loads(text)


def test_hundred_thousand_rectangles_through_the_api() -> None:
    """100,000 rectangles: ``solve(2.0)`` keeps its time limit and iterates."""
    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup

    world = scatter(100_000)
    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), seed=1)
    ss.setPlanner(planner)
    t0 = time.perf_counter()
    status = ss.solve(2.0)
    elapsed = time.perf_counter() - t0
    assert elapsed <= 2.0 + 0.1, elapsed
    assert planner.iterations_last_solve > 0, status.asString()


# --------------------------------------------------------------------------- the fuzz test


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(world_mappings())
def test_fuzz_extreme_worlds_keep_the_contract(mapping: dict[str, Any]) -> None:
    """Random extreme worlds: only WorldError/ValueError, the time limit within 50 ms, every
    exact path verified (``compare.fuzz.check_world``)."""
    check_world(mapping, time_limit=0.2, slack=0.05, strict=False)  # CPU time: load-proof


# --------------------------------------------------------------------------- the planner core


@pytest.mark.parametrize("anytime", [True, False])
def test_start_equals_goal_through_the_api(anytime: bool) -> None:
    """start == goal: an exact path of two equal states (length 0, as RRT* reports it), at
    once, under either protocol; the core's run() and step() give the K waypoints there."""
    from ompl import geometric as og

    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup, path_to_array
    from impso_ompl.verify import verify_path

    world = World.from_dict(_mapping(world_toml(start="[1.0, 1.0]", goal="[1.0, 1.0]")))
    ss = make_setup(world)
    planner = IMPSO(ss.getSpaceInformation(), seed=1, anytime=anytime)
    ss.setPlanner(planner)
    t0 = time.perf_counter()
    assert ss.solve(1.0).asString() == "Exact solution"
    assert time.perf_counter() - t0 < 0.5  # nothing to search: no waiting for the limit
    path = path_to_array(og.PathGeometric(ss.getSolutionPath()))
    assert path.tolist() == [[1.0, 1.0], [1.0, 1.0]]
    assert verify_path(path, world).valid
    opt = planner.optimizer
    assert opt is not None and opt.trivial and opt.best_cost == 0.0 and opt.feasible
    assert opt.best_path().shape == (opt.k + 2, 2) and np.all(opt.best_path() == 1.0)
    opt.step()  # a caller's own iteration: nothing to move either
    assert opt.best_cost == 0.0


def test_start_equals_goal_in_collision_is_not_feasible() -> None:
    """The core on start == goal inside a rectangle: the stay-put path, infeasible."""
    from impso_ompl.geometry import BatchChecker, Obstacles
    from impso_ompl.swarm.objective import PathObjective
    from impso_ompl.swarm.optimizer import SwarmOptimizer
    from impso_ompl.swarm.params import IMPSOParams

    box = Obstacles(np.array([[5.0, 5.0]]), np.array([[1.0, 1.0]]), np.zeros(1))
    here = np.array([5.0, 5.0])
    objective = PathObjective.from_checker(BatchChecker(box, 0.25, (0, 0, 10, 10)), here, here)
    opt = SwarmOptimizer(objective, here, here, np.zeros(2), np.full(2, 10.0), IMPSOParams())
    opt.run(lambda: False)
    assert opt.best_cost == 0.0 and not opt.feasible


@pytest.mark.parametrize("scale", [1e-13, 1e99])
def test_worlds_at_the_limits_are_solved_by_both_protocols(scale: float) -> None:
    """A box between start and goal at the smallest (extent 1e-12) and largest (1e100)
    scale the limits allow: an exact, verified path within 2 % of the scale-free one's
    length (11.47 at scale 1: around the 2 x 2 box, radius 0.1)."""
    from ompl import geometric as og

    from impso_ompl.optimal import shortest_path
    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup, path_to_array
    from impso_ompl.verify import verify_path

    s = scale
    world = World("limits", "", (0.0, 0.0, 10 * s, 10 * s), 0.1 * s, (s, s), (9 * s, 9 * s),
                  (Rectangle((5 * s, 5 * s), (2 * s, 2 * s)),))  # fmt: skip
    optimum = shortest_path(world).lower
    for anytime in (True, False):
        ss = make_setup(world)
        ss.setPlanner(IMPSO(ss.getSpaceInformation(), seed=1, anytime=anytime))
        assert ss.solve(1.0).asString() == "Exact solution", (scale, anytime)
        path = path_to_array(og.PathGeometric(ss.getSolutionPath()))
        assert verify_path(path, world).valid
        length = og.PathGeometric(ss.getSolutionPath()).length()
        assert optimum <= length * (1 + 1e-9) and length <= 1.02 * optimum, (length, optimum)


def test_bends_are_found_at_any_scale() -> None:
    """The corner test is scale-free: a zig-zag scaled to 1e-13 keeps its corners (a fixed
    1e-12 threshold took them for repeats), an exact repeat is not a corner."""
    from impso_ompl.swarm.refine import bends

    zigzag = np.array([[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [3.0, 1.0]]])
    expected = [True, True, False]  # the goal's repeat is no turn
    for scale in (1.0, 1e-13, 1e90):
        assert bends(zigzag * scale)[0].tolist() == expected, scale


def test_shortcut_groups_long_paths_with_the_same_result(monkeypatch: pytest.MonkeyPatch) -> None:
    """The all-pairs shortcut, grouped to bound its memory, gives the ungrouped result."""
    from impso_ompl.geometry import BatchChecker, Obstacles
    from impso_ompl.swarm import refine
    from impso_ompl.swarm.work import Batch, complete

    box = Obstacles(np.array([[5.0, 5.0]]), np.array([[2.0, 4.0]]), np.zeros(1))
    checker = BatchChecker(box, 0.25, (0.0, 0.0, 10.0, 10.0))
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 40)[None, :, None]
    paths = np.array([1.0, 1.0]) + t * np.array([8.0, 8.0]) + rng.normal(0, 0.05, (6, 40, 2))
    paths[:, 0], paths[:, -1] = (1.0, 1.0), (9.0, 9.0)
    check = Batch(checker.path_violation)
    whole = complete(refine.shortcut(paths, check))
    monkeypatch.setattr(refine, "ANCHOR_PAIRS", 1)  # one path per group
    grouped = complete(refine.shortcut(paths, check))
    assert np.array_equal(whole[0], grouped[0]) and np.array_equal(whole[1], grouped[1])


def test_the_swarm_ceiling_names_both_parameters() -> None:
    from impso_ompl.swarm.params import MAX_SWARM_WAYPOINTS, IMPSOParams

    IMPSOParams(swarm_size=10_000, waypoints=MAX_SWARM_WAYPOINTS // 10_000)  # at the ceiling
    with pytest.raises(ValueError, match=r"swarm_size x waypoints .* got 1000 x 101 = 101,000"):
        IMPSOParams(swarm_size=1000, waypoints=101)


def test_the_verifier_prunes_far_rectangles_with_the_same_verdict(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Many rectangles: the verifier evaluates only those that can be nearest, and gives the
    full matrix's least distances and nearest rectangles bit for bit, at any scale."""
    from impso_ompl import verify

    rng = np.random.default_rng(0)
    for scale in (1e-12, 1.0, 1e90):
        m, s = 400, 30
        centers = rng.uniform(0, 100, (m, 2)) * scale
        sizes, rots = rng.uniform(0.1, 20, (m, 2)) * scale, rng.uniform(0, 360, m)
        pts = rng.uniform(0, 100, (s + 1, 2)) * scale
        a, b = pts[:-1], pts[1:]
        full = verify.segment_rectangle_signed_distances(a, b, centers, sizes, rots)
        monkeypatch.setattr(verify, "PRUNE_PAIRS", 0)
        least, nearest = verify.nearest_rectangles(a, b, centers, sizes, rots)
        monkeypatch.undo()
        assert np.array_equal(nearest, np.argmin(full, axis=1))
        assert np.array_equal(least, full.min(axis=1))


def test_api_arguments_beyond_the_limits(capfd: pytest.CaptureFixture) -> None:
    """The command line's argument rows through the API: ValueError naming the parameter.
    A time limit OMPL's clock overflows on (``ss.solve(1e10)``) is OMPL's own: its
    termination condition fires within milliseconds; the planner stops cleanly (the command
    line and the compare scripts refuse limits above 1e9 s)."""
    from ompl import base as ob

    from impso_ompl.planner import IMPSO
    from impso_ompl.problem import make_setup

    ss = make_setup(load_world(T1))
    si = ss.getSpaceInformation()
    with pytest.raises(ValueError, match=r"IMPSOParams.swarm_size: .* got 1000000"):
        IMPSO(si, swarm_size=1_000_000)
    with pytest.raises(ValueError, match=r"IMPSOParams.seed: .* got 18446744073709551616"):
        IMPSO(si, seed=2**64)
    planner = IMPSO(si, waypoints=100, seed=1)
    with pytest.raises(ValueError, match="swarm_size x waypoints must be at most 100,000"):
        planner.setSwarmSize(10_000)
    ss.setPlanner(planner)
    t0 = time.perf_counter()
    status = ss.solve(1e10)
    assert time.perf_counter() - t0 < 1.0 and status != ob.PlannerStatus.CRASH
    assert "Traceback" not in capfd.readouterr().err


@pytest.mark.parametrize(
    "start, goal",
    [((1.0, 1.0), (1.0, 1.0)), ((5e-323, 0.0), (5e-323, 0.0)), ((5e-323, 0.0), (0.0, 0.0))],
)
def test_the_optimum_of_start_on_the_goal_is_zero(start: tuple, goal: tuple) -> None:
    """The exact optimum with the start on the goal (or a subnormal gap away, 0 to rounding),
    beside a tangent rectangle: length 0, certified, no warning (fuzz regressions: a
    NoPathError and an overflow)."""
    from impso_ompl.optimal import shortest_path

    world = World("stay", "", (0.0, 0.0, 10.0, 10.0), 0.5, start, goal,
                  (Rectangle((1.0, 0.0), (1.0, 1.0)),))  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = shortest_path(world)
    assert result.lower == result.upper == 0.0 and result.certified
    assert result.path.tolist() == [list(start), list(goal)]


def test_the_fuzz_summary_counts_outcomes_and_overruns() -> None:
    from compare.fuzz import Outcome, summary

    outcomes = [
        Outcome("rejected", "bounds"),
        Outcome("rejected", "robot_radius"),
        Outcome("rejected", "bounds"),
        Outcome("Exact solution", "", 0.23, 0.19),
        Outcome("Timeout", "", 0.31, 0.21),
    ]
    lines = summary(outcomes, time_limit=0.2, slack=0.05)
    assert lines[0] == "examples   5"
    assert "  rejected               3" in lines
    assert "rejected by field: bounds 2, robot_radius 1" in lines
    assert lines[-1] == (
        "solves     2 of 0.2 s; wall-time overrun: largest 110.0 ms, 99th percentile 110.0 ms, "
        "1 beyond 50 ms; CPU-time overrun: largest 10.0 ms"
    )


def test_the_verifier_takes_a_subnormal_segment_without_warning() -> None:
    """A segment 5e-324 long beside a rectangle (fuzz regression: overflow in the clipping)."""
    from impso_ompl.verify import verify_polyline

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        verdict = verify_polyline(
            [[0.0, 1e-12], [5e-324, 1e-12]], [[0.0, 0.0]], [[1e-13, 1e-13]], [0.0], 1e-21,
            (0.0, 0.0, 1e-12, 1e-12),
        )  # fmt: skip
    assert verdict.valid and verdict.min_clearance > 9e-13
