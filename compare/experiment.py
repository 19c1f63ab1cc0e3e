"""One ``ompl.tools.Benchmark`` experiment: a world, a list of planners, the same smoother for all.

:func:`run_world` builds the problem (:func:`impso_ompl.problem.make_setup`), adds the planners,
runs OMPL's benchmark and writes OMPL's log. Around each run it

* before the run (pre-run event): gives IMPSO its seed for this run,
  :func:`impso_seed` ``(--seed, run index)``, so runs differ and the sweep is reproducible;
* after the run (post-run event): copies the solution (``ss.getSolutionPath()`` is borrowed),
  applies the smoother to every planner's exact solution alike, measures the raw and smoothed
  paths (:func:`impso_ompl.metrics.path_metrics`, the optimality gap against
  :func:`impso_ompl.optimal.shortest_path`) and, for IMPSO, keeps its convergence history.

The post-run event only receives a copy of OMPL's run record, so the measurements are added to
``getRecordedExperimentData()`` after the benchmark and before the log is saved: the run
columns of :data:`compare.benchdb.EXTRA_RUN_COLUMNS` on every run (empty when the run found no
exact solution) and IMPSO's history as OMPL progress rows
(:data:`compare.benchdb.IMPSO_PROGRESS_COLUMNS`). Events never raise (an exception escaping
into OMPL would abort the whole benchmark): a failed measurement leaves that run's columns
empty and is reported through ``on_message``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from compare.benchdb import EXPERIMENT_PARAMETERS, EXTRA_RUN_COLUMNS, IMPSO_PROGRESS_COLUMNS
from compare.planners import PlannerSpec

FloatArray = NDArray[np.float64]

__all__ = [
    "BenchSettings",
    "WorldInfo",
    "WorldOutcome",
    "impso_seed",
    "run_world",
    "world_info",
]

#: Smoothers accepted by the benchmark (``impso_ompl.smoothing.METHODS``).
SMOOTHERS = ("none", "hypocycloid", "pathsimplifier", "both")


@dataclasses.dataclass(frozen=True)
class BenchSettings:
    """Settings shared by every experiment of a sweep.

    Attributes:
        runs: runs per planner (>= 1).
        time_limit: seconds per run (> 0).
        seed: seed of the sweep (OMPL's RNG and IMPSO's per-run seeds).
        smoother: one of :data:`SMOOTHERS`, applied to every planner's solution.
        memory_mb: OMPL's memory limit per run, MB.
    """

    runs: int
    time_limit: float
    seed: int
    smoother: str = "hypocycloid"
    memory_mb: float = 4096.0

    def __post_init__(self) -> None:
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise ValueError(f"runs: must be an integer >= 1, got {self.runs!r}")
        if not (isinstance(self.time_limit, (int, float)) and math.isfinite(self.time_limit)):
            raise ValueError(f"time_limit: must be a finite number, got {self.time_limit!r}")
        if self.time_limit <= 0:
            raise ValueError(f"time_limit: must be > 0 seconds, got {self.time_limit!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 1:
            raise ValueError(f"seed: must be an integer >= 1 (OMPL ignores 0), got {self.seed!r}")
        if self.smoother not in SMOOTHERS:
            raise ValueError(
                f"smoother: must be one of {', '.join(SMOOTHERS)}, got {self.smoother!r}"
            )


@dataclasses.dataclass(frozen=True)
class WorldInfo:
    """What an experiment records about its world (computed once per world).

    Attributes:
        file: absolute path of the world file.
        name: the world's name (the experiment's name).
        obstacles: number of rectangles.
        robot_radius: world units.
        optimal_lower, optimal_upper: bracket of the shortest path length, world units.
    """

    file: str
    name: str
    obstacles: int
    robot_radius: float
    optimal_lower: float
    optimal_upper: float


@dataclasses.dataclass
class WorldOutcome:
    """What :func:`run_world` returns besides the log.

    Attributes:
        planners: database names (``geometric_<name>``) in benchmark order.
        best: planner database name -> best run (``run``, ``smoothed_length``, ``raw`` and
            ``smoothed`` (L, 2) arrays): the shortest collision-free smoothed exact solution.
        problems: human-readable problems met (planner errors, failed measurements).
    """

    planners: list[str]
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
        print(
            f"warning: {file}: no optimum ({type(exc).__name__}: {exc}); gaps left empty",
            file=sys.stderr,
        )
        lower = upper = math.nan
    info = WorldInfo(
        file=str(file),
        name=world.name,
        obstacles=len(world.rectangles),
        robot_radius=float(world.robot_radius),
        optimal_lower=lower,
        optimal_upper=upper,
    )
    return world, info


class _Optimum(NamedTuple):
    """The bracket of :class:`impso_ompl.optimal.OptimalPath` that ``gap_percent`` reads."""

    lower: float
    upper: float


def impso_seed(seed: int, run: int) -> int:
    """IMPSO's seed for run ``run`` of a sweep seeded with ``seed``: a 31-bit integer >= 1,
    different for every run, the same for every planner configuration (common random numbers).
    """
    state = np.random.SeedSequence([int(seed), int(run)]).generate_state(1, dtype=np.uint32)
    return int(state[0] >> 1) or 1


def _real(value: float) -> str:
    value = float(value)
    return repr(value) if math.isfinite(value) else ""


def _history_series(history: Mapping[str, Any]) -> list[dict[str, str]]:
    """IMPSO's history dict of (T,) arrays as OMPL progress points (all keys on every point)."""
    arrays = {
        log: np.asarray(history.get(key, ()), dtype=np.float64).ravel()
        for log, key in IMPSO_PROGRESS_COLUMNS.items()
    }
    count = max((len(a) for a in arrays.values()), default=0)
    points = []
    for t in range(count):
        point = {}
        for log, values in arrays.items():
            if t >= len(values) or not math.isfinite(values[t]):
                point[log] = ""
            elif log.endswith(" INTEGER"):
                point[log] = str(round(values[t]))
            else:
                point[log] = repr(float(values[t]))
        points.append(point)
    return points


class _Recorder:
    """The pre-/post-run events of one benchmark and what they measure."""

    def __init__(
        self,
        ss: Any,
        world: Any,
        info: WorldInfo,
        settings: BenchSettings,
        planners: Sequence[Any],
        specs: Sequence[PlannerSpec],
        on_run: Callable[[str, int], None] | None,
        on_message: Callable[[str], None] | None,
    ) -> None:
        from ompl import base as ob

        self.ss = ss
        self.si = ss.getSpaceInformation()
        self.world = world
        self.info = info
        self.settings = settings
        self.planners = list(planners)  # keeps the Python planners alive while OMPL holds them
        self.specs = list(specs)
        self.index = {p.getName(): i for i, p in enumerate(planners)}
        self.columns: list[list[dict[str, str]]] = [[] for _ in planners]
        self.series: list[list[list[dict[str, str]]]] = [[] for _ in planners]
        self.best: dict[int, dict[str, Any]] = {}
        self.problems: list[str] = []
        self.crashes = [0] * len(planners)
        self.first_error: list[str | None] = [None] * len(planners)
        self._crash = str(ob.PlannerStatus.CRASH.value)  # "status ENUM" value of a crash
        self.console: str | None = None
        self.on_run = on_run
        self.on_message = on_message

    def _say(self, text: str) -> None:
        self.problems.append(text)
        if self.on_message is not None:
            self.on_message(text)

    # -- events (never raise) -----------------------------------------------------------------

    def pre_run(self, planner: Any) -> None:
        try:
            i = self.index[planner.getName()]
            run = len(self.columns[i])
            if self.specs[i].is_impso:
                self.planners[i].setSeed(impso_seed(self.settings.seed, run))
            from impso_ompl.problem import collision_checks  # the fair clock: count afresh

            collision_checks(self.ss, reset=True)
        except Exception as exc:
            self._say(f"{self.info.name}: pre-run event failed: {type(exc).__name__}: {exc}")

    def post_run(self, planner: Any, run_properties: Any) -> None:
        try:
            self._post_run(planner, run_properties)
        except Exception as exc:  # an exception escaping into OMPL aborts the benchmark
            self._say(f"{self.info.name}: post-run event failed: {type(exc).__name__}: {exc}")

    def _post_run(self, planner: Any, run_properties: Any) -> None:
        i = self.index[planner.getName()]  # names are unique (checked in run_world)
        run = len(self.columns[i])
        try:
            columns, series = self._measure(i, run)
        except Exception as exc:
            columns, series = {}, []
            self._say(
                f"{self.info.name}: {planner.getName()} run {run}: measuring failed: "
                f"{type(exc).__name__}: {exc}"
            )
        try:
            if "status ENUM" in run_properties and run_properties["status ENUM"] == self._crash:
                self.crashes[i] += 1
        except Exception:  # the run record is OMPL's copy; reading it must not stop the run
            pass
        full = dict.fromkeys(EXTRA_RUN_COLUMNS, "")
        full.update(columns)
        self.columns[i].append(full)
        self.series[i].append(series)
        error = getattr(self.planners[i], "last_error", None)
        if error:
            self.first_error[i] = self.first_error[i] or error
            self.planners[i].last_error = None
        if self.on_run is not None:
            try:
                self.on_run(planner.getName(), run)
            except Exception as exc:  # a progress display must not stop the benchmark
                self._say(f"progress display failed: {type(exc).__name__}: {exc}")

    # -- measurements -------------------------------------------------------------------------

    def _measure(self, i: int, run: int) -> tuple[dict[str, str], list[dict[str, str]]]:
        from ompl import geometric as og

        from impso_ompl.metrics import path_metrics
        from impso_ompl.optimal import gap_percent
        from impso_ompl.problem import collision_checks, path_to_array
        from impso_ompl.smoothing import smooth

        columns: dict[str, str] = {}
        series: list[dict[str, str]] = []
        planner = self.planners[i]
        checks = collision_checks(self.ss) + int(getattr(planner, "batch_checks", 0))
        columns["collision checks INTEGER"] = str(checks)  # before the smoother checks
        if self.specs[i].is_impso:
            columns["planner seed INTEGER"] = str(impso_seed(self.settings.seed, run))
            history = getattr(planner, "history", None)
            if history:
                series = _history_series(history)
                iteration = planner.convergence_iteration()
                if iteration is not None:
                    columns["convergence iteration INTEGER"] = str(int(iteration))
        if not self.ss.haveExactSolutionPath():
            return columns, series
        raw = og.PathGeometric(self.ss.getSolutionPath())
        start = time.perf_counter()
        smoothed = smooth(raw, self.settings.smoother, si=self.si, world=self.world)
        seconds = time.perf_counter() - start
        m_raw = path_metrics(raw, self.world)
        m_smooth = path_metrics(smoothed, self.world)
        optimum = _Optimum(self.info.optimal_lower, self.info.optimal_upper)
        columns.update(
            {
                "raw length REAL": _real(m_raw["length"]),
                "smoothed length REAL": _real(m_smooth["length"]),
                "turning angle sum REAL": _real(m_smooth["turning_angle_sum"]),
                "turning angle max REAL": _real(m_smooth["turning_angle_max"]),
                "raw turning angle sum REAL": _real(m_raw["turning_angle_sum"]),
                "raw turning angle max REAL": _real(m_raw["turning_angle_max"]),
                "optimality gap percent REAL": _real(gap_percent(m_smooth["length"], optimum)),
                "min clearance REAL": _real(m_smooth["clearance_min"]),
                "smoothing time REAL": _real(seconds),
                "smoothed vertices INTEGER": str(int(m_smooth["n_vertices"])),
                "smoothed collision free BOOLEAN": "1" if m_smooth["collision_free"] else "0",
            }
        )
        best = self.best.get(i)
        if m_smooth["collision_free"] and (
            best is None or m_smooth["length"] < best["smoothed_length"]
        ):
            self.best[i] = {
                "run": run,
                "smoothed_length": float(m_smooth["length"]),
                "raw": path_to_array(raw),
                "smoothed": path_to_array(smoothed),
            }
        return columns, series

    # -- after the benchmark ------------------------------------------------------------------

    def finish(self) -> None:
        """Report planners whose runs ended with OMPL's CRASH status."""
        for i, count in enumerate(self.crashes):
            if count:
                first = f" (first error: {self.first_error[i]})" if self.first_error[i] else ""
                where = f"; OMPL's messages: {self.console}" if self.console else ""
                self._say(
                    f"{self.info.name}: {self.planners[i].getName()}: {count} of "
                    f"{len(self.columns[i])} runs ended with status CRASH{first}{where}"
                )

    def write_back(self, bench: Any) -> None:
        """Add the measured columns and IMPSO's progress to OMPL's recorded experiment."""
        exp = bench.getRecordedExperimentData()
        planners = exp.planners
        for i, pe in enumerate(planners):
            runs = pe.runs
            if len(runs) != len(self.columns[i]):
                self._say(
                    f"{self.info.name}: {pe.name}: OMPL recorded {len(runs)} runs, the events "
                    f"saw {len(self.columns[i])}; extra columns left out"
                )
                continue
            for properties, columns in zip(runs, self.columns[i], strict=True):
                for name, value in columns.items():
                    properties[name] = value
            pe.runs = runs
            if self.specs[i].is_impso and any(self.series[i]):
                pe.progressPropertyNames = sorted(IMPSO_PROGRESS_COLUMNS)
                pe.runsProgressData = self.series[i]
            planners[i] = pe
        exp.planners = planners


def _benchmark_with_console(bench: Any, request: Any, console: Path) -> None:
    """``bench.benchmark(request)`` with OMPL's console file (written to the working directory
    under a name of OMPL's choosing) moved to ``console``."""
    console.parent.mkdir(parents=True, exist_ok=True)
    workdir = Path(tempfile.mkdtemp(prefix=console.name + ".", dir=console.parent))
    previous = Path.cwd()
    os.chdir(workdir)
    try:
        bench.benchmark(request)
    finally:
        os.chdir(previous)
    produced = sorted(workdir.glob("*.console"))
    text = "".join(f.read_text(encoding="utf-8", errors="replace") for f in produced)
    for f in produced:
        f.unlink()
    workdir.rmdir()
    if text.strip():
        console.write_text(text, encoding="utf-8")
    else:
        console.unlink(missing_ok=True)


def run_world(
    world: Any,
    info: WorldInfo,
    specs: Sequence[PlannerSpec],
    settings: BenchSettings,
    log_path: str | Path,
    *,
    console_path: str | Path | None = None,
    on_run: Callable[[str, int], None] | None = None,
    on_message: Callable[[str], None] | None = None,
) -> WorldOutcome:
    """Benchmark ``specs`` on ``world`` and write OMPL's log to ``log_path``.

    ``ompl.util.RNG.setSeed(settings.seed)`` must have been called by the caller before anything
    created an OMPL RNG. ``on_run(planner name, run index)`` is called after every run,
    ``on_message(text)`` for every problem met. OMPL silences its console while it benchmarks;
    with ``console_path`` its messages of the runs (at the current log level) are kept in that
    file instead (removed when empty).

    Raises:
        ValueError: two planners with the same name.
    """
    from ompl import tools as ot

    from impso_ompl.problem import make_setup

    ss = make_setup(world)
    si = ss.getSpaceInformation()
    planners = [spec.create(si) for spec in specs]
    names = [p.getName() for p in planners]
    for k, name in enumerate(names):
        if name in names[:k]:
            raise ValueError(
                f"{info.name}: planners {specs[names.index(name)].text!r} and "
                f"{specs[k].text!r} have the same name {name!r}"
            )
    bench = ot.Benchmark(ss, info.name)
    for planner in planners:
        bench.addPlanner(planner)
    values = {
        "world_name": info.name,
        "world_file": info.file,
        "obstacles": str(info.obstacles),
        "robot_radius": repr(info.robot_radius),
        "optimal_lower": repr(info.optimal_lower),  # "nan" when unknown (never empty: OMPL's
        "optimal_upper": repr(info.optimal_upper),  # log reader needs a value after " = ")
        "smoother": settings.smoother,
        "bench_seed": str(settings.seed),
    }
    for name, (sql_type, _meaning) in EXPERIMENT_PARAMETERS.items():
        bench.addExperimentParameter(name, sql_type, values[name])
    recorder = _Recorder(ss, world, info, settings, planners, specs, on_run, on_message)
    recorder.console = None if console_path is None else str(console_path)
    bench.setPreRunEvent(recorder.pre_run)
    bench.setPostRunEvent(recorder.post_run)
    request = ot.Request()
    request.maxTime = float(settings.time_limit)
    request.maxMem = float(settings.memory_mb)
    request.runCount = int(settings.runs)
    request.displayProgress = False
    request.saveConsoleOutput = console_path is not None
    request.simplify = False
    if console_path is None:
        bench.benchmark(request)
    else:
        _benchmark_with_console(bench, request, Path(console_path))
    recorder.finish()
    recorder.write_back(bench)
    log = Path(log_path)
    log.parent.mkdir(parents=True, exist_ok=True)
    if not bench.saveResultsToFile(str(log)):
        raise OSError(f"{log}: OMPL could not write the benchmark log")
    outcome = WorldOutcome(
        planners=[f"geometric_{name}" for name in names],
        best={f"geometric_{names[i]}": entry for i, entry in recorder.best.items()},
        problems=recorder.problems,
    )
    # Drop the C++ objects in dependency order (the benchmark refers to the setup) and break
    # the Benchmark -> event -> recorder references before the interpreter exits.
    del bench
    recorder.ss = recorder.si = None
    recorder.planners = []
    del planners, si, ss
    return outcome
