"""One ``ompl.tools.Benchmark`` experiment: a world, some planners, the same smoother for all.

:func:`run_world` builds the problem (:func:`impso_ompl.problem.make_setup`), adds the planners,
runs OMPL's benchmark and returns its log as text (a :class:`PartResult`). Before each run it
gives IMPSO its seed, :func:`impso_seed` ``(--seed, run index)`` (run i is paired across
planners); after each run it measures the exact solution with
:func:`impso_ompl.measure.measure_solution` (the smoother applied to every planner alike) and
keeps IMPSO's history. OMPL hands the post-run event a copy of its run record, so the
measurements are written into ``getRecordedExperimentData()`` after the benchmark, as the run
columns of :data:`compare.benchdb.EXTRA_RUN_COLUMNS` (empty without an exact solution) and
progress rows (:data:`compare.benchdb.IMPSO_PROGRESS_COLUMNS`). The events never raise (that
would abort the whole benchmark): a failed measurement leaves its columns empty and becomes a
problem of the outcome.

:func:`benchmark_part` is the part function of :mod:`compare.sweep` (planners by their text, so
that a part may run on another machine).
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compare import benchdb
from compare.planners import STAND_IN, PlannerSpec, parse_planner_list

#: Log name of each measured column (``raw_length`` -> ``"raw length REAL"``).
_LOG_NAMES = {benchdb.column_name(log): log for log in benchdb.EXTRA_RUN_COLUMNS}


@dataclasses.dataclass(frozen=True)
class BenchSettings:
    """Settings shared by every experiment of a sweep, as the command lines checked them
    (:mod:`compare.options`; ``bench --smoother`` takes ``impso_ompl.smoothing.METHODS``).

    Attributes:
        runs: runs per planner (>= 1).
        time_limit: seconds per run (> 0).
        seed: seed of the sweep (>= 1: OMPL's RNG per part, IMPSO's per-run seeds).
        smoother: one of ``impso_ompl.smoothing.METHODS``, applied to every planner's solution.
        memory_mb: OMPL's memory limit per run, MB.
    """

    runs: int
    time_limit: float
    seed: int
    smoother: str = "hypocycloid"
    memory_mb: float = 4096.0


@dataclasses.dataclass(frozen=True)
class WorldInfo:
    """What an experiment records about its world (computed once per world).

    Attributes:
        file: absolute path of the world file (as the client sees it).
        name: the experiment's name (the world's, or e.g. ``terrain1-N40``).
        obstacles: number of rectangles.
        robot_radius: world units.
        optimal_lower, optimal_upper: bracket of the shortest path length, world units (NaN
            when unknown).
    """

    file: str
    name: str
    obstacles: int
    robot_radius: float
    optimal_lower: float
    optimal_upper: float

    @property
    def lower(self) -> float:
        """The optimum's lower bound (a ``WorldInfo`` serves as the optimum of a gap)."""
        return self.optimal_lower


@dataclasses.dataclass(frozen=True)
class PartResult:
    """What :func:`run_world` (and :func:`benchmark_part`) returns.

    Attributes:
        log: the OMPL benchmark log (text).
        console: OMPL's messages during the runs ("" when there were none).
        best: planner database name (``geometric_<name>``) -> best run (``run``,
            ``smoothed_length``, ``raw`` and ``smoothed`` (L, 2) arrays): the shortest
            collision-free smoothed exact solution.
        problems: human-readable problems met (planner errors, failed measurements).
    """

    log: str
    console: str
    best: dict[str, dict[str, Any]]
    problems: list[str]


def world_info(path: str | Path) -> tuple[Any, WorldInfo]:
    """Load a world file and bracket its optimum.

    Raises:
        impso_ompl.world.WorldError: bad world file.
        impso_ompl.optimal.NoPathError: the world has no path.
    """
    from impso_ompl.optimal import NoPathError, shortest_path
    from impso_ompl.world import load_world

    file = Path(path).resolve()
    world = load_world(file)
    try:
        optimum = shortest_path(world)
        lower, upper = float(optimum.lower), float(optimum.upper)
    except NoPathError:
        raise
    except Exception as exc:  # the optimum is one metric among many: warn, go on without it
        text = f"warning: {file}: no optimum ({type(exc).__name__}: {exc}); gaps left empty"
        print(text, file=sys.stderr)
        lower = upper = math.nan
    radius = float(world.robot_radius)
    return world, WorldInfo(str(file), world.name, len(world.rectangles), radius, lower, upper)


def experiment_properties(info: WorldInfo, settings: BenchSettings) -> dict[str, str]:
    """The experiment parameters of the log (:data:`compare.benchdb.EXPERIMENT_PARAMETERS`):
    ``"name TYPE"`` -> value text. An unknown optimum is left out (OMPL's reader would store
    ``nan`` as text in a REAL column, which Planner Arena's parameter filter cannot compare)."""
    values = {
        "world_name": info.name,
        "world_file": info.file,
        "obstacles": str(info.obstacles),
        "robot_radius": repr(info.robot_radius),
        "optimal_lower": repr(info.optimal_lower),
        "optimal_upper": repr(info.optimal_upper),
        "smoother": settings.smoother,
        "bench_seed": str(settings.seed),
    }
    return {
        f"{name} {sql_type}": values[name]
        for name, (sql_type, _meaning) in benchdb.EXPERIMENT_PARAMETERS.items()
        if values[name] != "nan"
    }


def impso_seed(seed: int, run: int) -> int:
    """IMPSO's seed for run ``run`` of a sweep seeded with ``seed``: a 31-bit integer >= 1,
    different for every run, the same for every planner configuration (common random numbers).
    """
    state = np.random.SeedSequence([int(seed), int(run)]).generate_state(1, dtype=np.uint32)
    return int(state[0] >> 1) or 1


def _text(value: float | int | bool) -> str:
    """A run property's text: booleans 1/0, integers, floats by repr; "" for NaN/inf."""
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return repr(float(value)) if math.isfinite(value) else ""


def _history_series(history: Mapping[str, Any]) -> list[dict[str, str]]:
    """IMPSO's history dict of (T,) arrays as OMPL progress points (all keys on every point)."""
    arrays = {
        log: np.asarray(history.get(key, ()), dtype=np.float64).ravel()
        for log, key in benchdb.IMPSO_PROGRESS_COLUMNS.items()
    }
    points = []
    for t in range(max((len(a) for a in arrays.values()), default=0)):
        point = {}
        for log, values in arrays.items():
            finite = t < len(values) and math.isfinite(values[t])
            value = round(values[t]) if log.endswith(" INTEGER") and finite else values[t]
            point[log] = _text(value) if finite else ""
        points.append(point)
    return points


@dataclasses.dataclass
class _Recorder:
    """The pre-/post-run events of one benchmark and what they measure."""

    ss: Any
    world: Any
    info: WorldInfo
    settings: BenchSettings
    planners: list[Any]  # keeps the Python planners alive while OMPL holds them
    specs: list[PlannerSpec]
    first_run: int
    columns: list[list[dict[str, str]]] = dataclasses.field(default_factory=list)
    series: list[list[list[dict[str, str]]]] = dataclasses.field(default_factory=list)
    best: dict[int, dict[str, Any]] = dataclasses.field(default_factory=dict)
    problems: list[str] = dataclasses.field(default_factory=list)
    errors: dict[int, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        self.index = {p.getName(): i for i, p in enumerate(self.planners)}
        self.columns = [[] for _ in self.planners]
        self.series = [[] for _ in self.planners]

    def pre_run(self, planner: Any) -> None:
        try:
            i = self.index[planner.getName()]
            if self.specs[i].is_impso:
                run = self.first_run + len(self.columns[i])
                self.planners[i].setSeed(impso_seed(self.settings.seed, run))
            from impso_ompl.problem import collision_checks  # the fair clock: count afresh

            collision_checks(self.ss, reset=True)
        except Exception as exc:
            self.problems.append(f"{self.info.name}: pre-run event failed: {exc!r}")

    def post_run(self, planner: Any, _run_properties: Any) -> None:
        try:
            i = self.index[planner.getName()]  # names are unique (parse_planner_list)
            run = self.first_run + len(self.columns[i])
            try:
                columns, series = self._measure(i, run)
            except Exception as exc:
                columns, series = {}, []
                self.problems.append(
                    f"{self.info.name}: {planner.getName()} run {run}: measuring failed: {exc!r}"
                )
            self.columns[i].append({**dict.fromkeys(benchdb.EXTRA_RUN_COLUMNS, ""), **columns})
            self.series[i].append(series)
            error = getattr(self.planners[i], "last_error", None)
            if error:
                self.errors.setdefault(i, error)
                self.planners[i].last_error = None
        except Exception as exc:  # an exception escaping into OMPL aborts the benchmark
            self.problems.append(f"{self.info.name}: post-run event failed: {exc!r}")

    def _measure(self, i: int, run: int) -> tuple[dict[str, str], list[dict[str, str]]]:
        from impso_ompl.measure import measure_solution
        from impso_ompl.problem import collision_checks

        columns: dict[str, str] = {}
        series: list[dict[str, str]] = []
        planner = self.planners[i]
        checks = collision_checks(self.ss) + int(getattr(planner, "batch_checks", 0))
        columns["collision checks INTEGER"] = str(checks)  # before the smoother checks
        if self.specs[i].is_impso:
            columns["planner seed INTEGER"] = str(impso_seed(self.settings.seed, run))
            if getattr(planner, "history", None):
                series = _history_series(planner.history)
                iteration = planner.convergence_iteration()
                if iteration is not None:
                    columns["convergence iteration INTEGER"] = str(int(iteration))
        if not self.ss.haveExactSolutionPath():
            return columns, series
        m = measure_solution(
            self.ss.getSolutionPath(),
            world=self.world,
            si=self.ss.getSpaceInformation(),
            smoother=self.settings.smoother,
            optimum=self.info,
        )
        columns.update({_LOG_NAMES[name]: _text(v) for name, v in m.columns().items()})
        best = self.best.get(i)
        if m.metrics["collision_free"] and (best is None or m.length < best["smoothed_length"]):
            self.best[i] = {"run": run, "smoothed_length": m.length, "raw": m.raw}
            self.best[i]["smoothed"] = m.smoothed
        return columns, series

    def write_back(self, bench: Any) -> None:
        """Add the measured columns and IMPSO's progress to OMPL's recorded experiment; report
        planners whose runs ended with OMPL's CRASH status."""
        from ompl import base as ob

        crash = str(ob.PlannerStatus.CRASH.value)
        exp = bench.getRecordedExperimentData()
        planners = exp.planners
        for i, pe in enumerate(planners):
            runs = pe.runs
            crashes = sum("status ENUM" in r and r["status ENUM"] == crash for r in runs)
            if crashes:
                first = f" (first error: {self.errors[i]})" if i in self.errors else ""
                self.problems.append(
                    f"{self.info.name}: {pe.name.removeprefix('geometric_')}: {crashes} of "
                    f"{len(runs)} runs ended with status CRASH{first}"
                )
            if len(runs) != len(self.columns[i]):
                self.problems.append(
                    f"{self.info.name}: {pe.name}: OMPL recorded {len(runs)} runs, the events "
                    f"saw {len(self.columns[i])}; extra columns left out"
                )
                continue
            stand_in = self.specs[i].base == STAND_IN  # its runs took no time: leave it empty
            for properties, columns in zip(runs, self.columns[i], strict=True):
                for name, value in {**columns, **({"time REAL": ""} if stand_in else {})}.items():
                    properties[name] = value
            pe.runs = runs
            if self.specs[i].is_impso and any(self.series[i]):
                pe.progressPropertyNames = sorted(benchdb.IMPSO_PROGRESS_COLUMNS)
                pe.runsProgressData = self.series[i]
            planners[i] = pe
        exp.planners = planners


def run_world(
    world: Any,
    info: WorldInfo,
    specs: Sequence[PlannerSpec],
    settings: BenchSettings,
    *,
    first_run: int = 0,
    runs: int | None = None,
) -> PartResult:
    """Benchmark ``specs`` (distinct names, as :func:`compare.planners.parse_planner_list`
    makes them) on ``world`` (``runs`` runs each, default ``settings.runs``, numbered from
    ``first_run``); OMPL's RNG is seeded by the caller (:func:`compare.executor.call_part`).

    Raises:
        OSError: OMPL could not write its log.
    """
    from ompl import tools as ot

    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    planners = [spec.create(ss.getSpaceInformation()) for spec in specs]
    names = [p.getName() for p in planners]
    bench = ot.Benchmark(ss, info.name)
    for planner in planners:
        bench.addPlanner(planner)
    for name, value in experiment_properties(info, settings).items():
        bench.addExperimentParameter(*name.split(" "), value)
    recorder = _Recorder(ss, world, info, settings, planners, list(specs), first_run)
    bench.setPreRunEvent(recorder.pre_run)
    bench.setPostRunEvent(recorder.post_run)
    request = ot.Request()
    request.maxTime, request.maxMem = float(settings.time_limit), float(settings.memory_mb)
    request.runCount = int(settings.runs if runs is None else runs)
    request.displayProgress = request.simplify = False
    request.saveConsoleOutput = True  # OMPL's messages, written to the working directory
    with tempfile.TemporaryDirectory(prefix="impso-bench-") as workdir:
        previous = Path.cwd()
        os.chdir(workdir)
        try:
            bench.benchmark(request)
        finally:
            os.chdir(previous)
        consoles = sorted(Path(workdir).glob("*.console"))
        console = "".join(f.read_text(encoding="utf-8", errors="replace") for f in consoles)
        recorder.write_back(bench)
        log = Path(workdir) / "part.log"
        if not bench.saveResultsToFile(str(log)):
            raise OSError(f"{info.name}: OMPL could not write the benchmark log")
        text = log.read_text(encoding="utf-8")
    best = {f"geometric_{names[i]}": entry for i, entry in recorder.best.items()}
    # Break the Benchmark -> event -> recorder cycle and drop the C++ objects in dependency
    # order (the benchmark refers to the setup) before the interpreter exits.
    bench.setPreRunEvent(lambda _p: None)
    bench.setPostRunEvent(lambda _p, _r: None)
    del bench
    recorder.ss, recorder.planners = None, []
    del planners, ss
    return PartResult(text, console, best, recorder.problems)


def benchmark_part(
    world: Any,
    info: WorldInfo,
    planners: Sequence[str],
    settings: BenchSettings,
    first_run: int,
    runs: int,
) -> PartResult:
    """The part function of a benchmark sweep: runs ``first_run .. first_run + runs - 1`` of
    ``planners`` (planner texts) on ``world``."""
    specs = parse_planner_list(list(planners))
    return run_world(world, info, specs, settings, first_run=first_run, runs=runs)
