"""OMPL benchmark databases: build the SQLite database from logs, read it back.

Only the database builder imports OMPL (``ompl.tools.readBenchmarkLog``); reading needs nothing
but :mod:`sqlite3` and numpy, so figures can be made on a machine without OMPL.

The database is OMPL's (tables ``experiments``, ``plannerConfigs``, ``enums``, ``runs``,
``progress``, plus OMPL's views). The benchmark adds run columns (:data:`EXTRA_RUN_COLUMNS`),
IMPSO progress columns and experiment columns (:data:`EXPERIMENT_PARAMETERS`); the best path of
each planner in each experiment goes to a JSON sidecar beside the database
(:func:`sidecar_path`), because paths do not belong in a table of scalars.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import sqlite3
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Run properties the benchmark adds to every run: log name ("words TYPE") -> meaning.
#: In the database the words are joined by ``_`` (``"raw length REAL"`` -> ``raw_length``).
#: Empty (NULL) when the run found no exact solution; IMPSO-only ones are NULL for others.
EXTRA_RUN_COLUMNS: Mapping[str, str] = {
    "raw length REAL": "length of the planner's solution, world units (OMPL: solution_length)",
    "smoothed length REAL": "length after the smoother, world units",
    "turning angle sum REAL": "sum of turning angles of the smoothed path, eq. (2), radians",
    "turning angle max REAL": "largest turning angle of the smoothed path, radians",
    "raw turning angle sum REAL": "sum of turning angles of the raw solution, radians",
    "raw turning angle max REAL": "largest turning angle of the raw solution, radians",
    "optimality gap percent REAL": "100 (smoothed length - optimum lower bound) / lower bound",
    "min clearance REAL": "least distance of the smoothed path to an obstacle minus the radius",
    "smoothing time REAL": "wall time of the smoother, seconds",
    "smoothed vertices INTEGER": "vertices of the smoothed path",
    "smoothed collision free BOOLEAN": "exact check of the smoothed path",
    "convergence iteration INTEGER": "IMPSO: iteration after which the best stays within 0.1 %",
    "planner seed INTEGER": "IMPSO: seed of this run (derived from --seed and the run index)",
    # the fair clock (issue 10): checks of every planner, the same unit for all
    "collision checks INTEGER": "isValid + checkMotion calls through the project's checkers "
    "during the run (one state or one motion each), plus IMPSO's segments checked in numpy "
    "batches (IMPSO.batch_checks); the smoother's checks not included",
}

#: Progress properties of IMPSO runs: log name -> key of ``IMPSO.history``. The names follow
#: OMPL's own planners (RRTstar and PRM report ``iterations INTEGER`` and ``best cost REAL``)
#: so that one ``progress`` column holds the same quantity for every planner.
IMPSO_PROGRESS_COLUMNS: Mapping[str, str] = {
    "time REAL": "time",
    "iterations INTEGER": "iteration",
    "best cost REAL": "best_cost",
    "best violation REAL": "best_violation",
    "feasible particles INTEGER": "feasible",
    "mean cost REAL": "mean_cost",
    "collision checks INTEGER": "checks",  # the swarm's batched segments so far (fair clock)
}

#: Experiment parameters (``addExperimentParameter``): name -> (SQL type, meaning).
EXPERIMENT_PARAMETERS: Mapping[str, tuple[str, str]] = {
    "world_name": ("VARCHAR(512)", "name of the world"),
    "world_file": ("VARCHAR(1024)", "absolute path of the world's TOML file"),
    "obstacles": ("INTEGER", "number of rectangles"),
    "robot_radius": ("REAL", "radius of the disc robot, world units"),
    "optimal_lower": ("REAL", "lower bound of the shortest path length, world units"),
    "optimal_upper": ("REAL", "upper bound (a valid path) of the shortest path length"),
    "smoother": ("VARCHAR(32)", "smoother applied to every solution"),
    "bench_seed": ("INTEGER", "--seed of the sweep (OMPL's RNG seed)"),
}


def column_name(log_name: str) -> str:
    """Database column of a log property: ``"smoothed length REAL"`` -> ``"smoothed_length"``."""
    return "_".join(log_name.split()[:-1])


# ---------------------------------------------------------------------------------------------
# The database.


def build_database(db: str | Path, logs: Sequence[str | Path]) -> Path:
    """Write a fresh OMPL database from ``logs`` (``ompl.tools.readBenchmarkLog``) with views.

    An existing file at ``db`` is replaced. OMPL's "Processing ..." chatter is suppressed.
    """
    from ompl import tools as ot

    target = Path(db)
    target.unlink(missing_ok=True)
    with contextlib.redirect_stdout(io.StringIO()):
        ot.readBenchmarkLog(str(target), [str(p) for p in logs], False)
        ot.computeViews(str(target), False)
    return target


# ---------------------------------------------------------------------------------------------
# Best-path sidecar.


def sidecar_path(db: str | Path) -> Path:
    """The JSON file beside ``db`` with each planner's best path: ``x.db`` -> ``x.paths.json``."""
    path = Path(db)
    return path.with_name(path.stem + ".paths.json")


def _round_xy(xy: Any) -> list[list[float]]:
    arr = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return [[float(f"{x:.7g}"), float(f"{y:.7g}")] for x, y in arr]


def write_sidecar(db: str | Path, best: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> Path:
    """Write ``best[experiment][planner db name] = {"run", "smoothed_length", "raw", "smoothed"}``.

    ``raw`` and ``smoothed`` are (L, 2) arrays (stored with 7 significant digits).
    """
    doc = {
        "format": "impso_ompl benchmark best paths, version 1",
        "experiments": {
            exp: {
                planner: {
                    "run": int(entry["run"]),
                    "smoothed_length": float(entry["smoothed_length"]),
                    "raw": _round_xy(entry["raw"]),
                    "smoothed": _round_xy(entry["smoothed"]),
                }
                for planner, entry in planners.items()
            }
            for exp, planners in best.items()
        },
    }
    target = sidecar_path(db)
    target.write_text(json.dumps(doc, separators=(",", ":")) + "\n", encoding="utf-8")
    return target


def read_sidecar(db: str | Path) -> dict[str, dict[str, dict[str, Any]]]:
    """Best paths beside ``db`` as arrays, ``{}`` if there is no sidecar."""
    target = sidecar_path(db)
    if not target.exists():
        return {}
    doc = json.loads(target.read_text(encoding="utf-8"))
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for exp, planners in doc.get("experiments", {}).items():
        out[exp] = {
            planner: {
                "run": entry["run"],
                "smoothed_length": entry["smoothed_length"],
                "raw": np.asarray(entry["raw"], dtype=np.float64).reshape(-1, 2),
                "smoothed": np.asarray(entry["smoothed"], dtype=np.float64).reshape(-1, 2),
            }
            for planner, entry in planners.items()
        }
    return out


# ---------------------------------------------------------------------------------------------
# Reading the database into arrays.


@dataclasses.dataclass
class PlannerResults:
    """All runs of one planner configuration in one experiment.

    Attributes:
        name: database name (``geometric_RRTstar``); ``label`` is the display name.
        runs: column -> (R,) float64 array over the runs (NULL -> NaN; booleans 0/1).
        progress: one dict per run, column -> (T,) float64 array sorted by time (empty
            list when the planner reported no progress).
        best: the sidecar entry (``raw``/``smoothed`` (L, 2) arrays, ``run``) or None.
    """

    name: str
    runs: dict[str, FloatArray]
    progress: list[dict[str, FloatArray]]
    best: dict[str, Any] | None = None

    @property
    def label(self) -> str:
        """Display name: the database's ``geometric_RRTstar`` -> ``RRTstar``."""
        return self.name.removeprefix("geometric_").removeprefix("control_")

    @property
    def run_count(self) -> int:
        return len(next(iter(self.runs.values()))) if self.runs else 0

    def column(self, name: str) -> FloatArray:
        """Column ``name`` over the runs; all NaN when the database lacks it."""
        return self.runs.get(name, np.full(self.run_count, np.nan))

    @property
    def success(self) -> FloatArray:
        """(R,) bool: OMPL's ``solved`` (an exact solution) for each run."""
        return np.nan_to_num(self.column("solved")) > 0.5


@dataclasses.dataclass
class ExperimentResults:
    """One experiment (one world): its parameters and planners in database order.

    Attributes:
        name: experiment name (the world's name).
        parameters: experiments-table values of its first row (``timelimit``, ``runcount``,
            ``world_file``, ``optimal_lower``, ...).
        planners: one entry per planner configuration.
    """

    name: str
    parameters: dict[str, Any]
    planners: list[PlannerResults]

    @property
    def optimal_lower(self) -> float:
        return _as_float(self.parameters.get("optimal_lower"))

    @property
    def optimal_upper(self) -> float:
        return _as_float(self.parameters.get("optimal_upper"))


def _as_float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _numeric(values: Sequence[Any]) -> FloatArray:
    return np.array([_as_float(v) for v in values], dtype=np.float64).reshape(-1)


def read_results(db: str | Path) -> list[ExperimentResults]:
    """Read an OMPL benchmark database (and its sidecar) into arrays, one entry per experiment.

    Experiments with the same name (one world benchmarked in several logs) are pooled.

    Raises:
        FileNotFoundError: no file at ``db``.
        ValueError: the file is not an OMPL benchmark database (the message names the table).
    """
    path = Path(db)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such database")
    conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        for table in ("experiments", "plannerConfigs", "runs"):
            if table not in tables:
                raise ValueError(f"{path}: not an OMPL benchmark database (no table {table!r})")
        conn.row_factory = sqlite3.Row
        experiments = [dict(r) for r in conn.execute("SELECT * FROM experiments ORDER BY id")]
        planner_names = dict(conn.execute("SELECT id, name FROM plannerConfigs").fetchall())
        runs = [dict(r) for r in conn.execute("SELECT * FROM runs ORDER BY id")]
        progress: dict[int, list[dict[str, Any]]] = {}
        if "progress" in tables:
            for r in conn.execute("SELECT * FROM progress ORDER BY runid, time"):
                progress.setdefault(r["runid"], []).append(dict(r))
    finally:
        conn.close()
    best = read_sidecar(path)
    exp_name = {e["id"]: e["name"] for e in experiments}
    by_name = {name: ExperimentResults(name, {}, []) for name in exp_name.values()}
    for e in reversed(experiments):  # an experiment's parameters: its first row's
        by_name[e["name"]].parameters = e
    grouped: dict[tuple[str, str], list[dict[str, Any]]] = {}  # in the order of the runs
    for r in runs:
        key = (exp_name.get(r["experimentid"], "?"), planner_names.get(r["plannerid"], "?"))
        grouped.setdefault(key, []).append(r)
    for (exp, planner), rows in grouped.items():
        columns = [c for c in rows[0] if c not in ("id", "experimentid", "plannerid")]
        arrays = {c: _numeric([row[c] for row in rows]) for c in columns}
        series = [
            {c: _numeric([p[c] for p in points]) for c in points[0] if c != "runid"}
            for row in rows
            if (points := progress.get(row["id"]))
        ]
        entry = PlannerResults(planner, arrays, series, best.get(exp, {}).get(planner))
        by_name.setdefault(exp, ExperimentResults(exp, {}, [])).planners.append(entry)
    return list(by_name.values())
