"""The layer the experiment scripts share (:mod:`compare.paper`, :mod:`compare.ablation`).

A script describes itself with a :class:`Spec` (name, defaults, quick-mode values, its own
options) and a ``run(study) -> markdown`` function; :func:`main` does the rest: the common
options (``--runs --iterations --out --seed --jobs --scheduler --quick --terrains
--impso-time``, a bad value exits 2 naming it), the terrains and their optima, one
:class:`compare.executor.Executor` for every sweep of the study, and the outputs:
``<name>.md`` (also printed), ``<name>.db``, ``logs/``, ``runs.csv``. The exit status is 1 when
a part failed (its runs are recorded as crashed).

The pieces of the reports are here too: per-run arrays read from the database and their CSV,
table cells, and what a report says about where and with what it ran.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import datetime
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from compare import executor
from compare.benchdb import PlannerResults, read_results
from compare.experiment import BenchSettings, WorldInfo
from compare.options import Parser, at_least, out_dir, seconds
from compare.sweep import Experiment, Sweep, run_experiments

FloatArray = NDArray[np.float64]

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
#: The paper's protocol (a fixed iteration budget, then the refinement, then stop): IMPSO's
#: anytime mode off in every run of the paper tables and of the ablation.
PROTOCOL: Mapping[str, Any] = {"anytime": False}


#: Time limit of an IMPSO run, seconds (``--impso-time``). IMPSO stops after its iterations
#: once it has a feasible path; until then it keeps searching, like OMPL's planners.
IMPSO_CAP = 10.0
QUICK_IMPSO_CAP = 1.0
#: The hypocycloid smoother of the paper (section 3.2.3), applied to every planner alike.
SMOOTHER = "hypocycloid"


DASH = "—"

#: Per-run arrays of :func:`planner_runs` (lengths, gaps and turns NaN for failed runs).
RUN_FIELDS: tuple[str, ...] = (
    "solved",
    "time",
    "raw_length",
    "smoothed_length",
    "raw_gap_percent",
    "gap_percent",
    "raw_turning_angle_sum",
    "turning_angle_sum",
    "raw_turning_angle_max",
    "turning_angle_max",
    "convergence_iteration",
    "smoothed_collision_free",
    "smoothing_time",
    "planner_seed",
)
_EVERY_RUN = ("time", "convergence_iteration", "planner_seed")  # kept for failed runs too


def planner_runs(planner: PlannerResults, optimum_lower: float) -> dict[str, FloatArray]:
    """Per-run (R,) float64 arrays of :data:`RUN_FIELDS` for one planner of a database.

    ``solved`` is 1.0 for an exact solution; lengths (world units), gaps (percent, against
    ``optimum_lower``), turning angles (radians) and the collision check are NaN for other
    runs; ``convergence_iteration`` and ``planner_seed`` are NaN for OMPL's planners.
    """
    ok = planner.success
    out: dict[str, FloatArray] = {"solved": ok.astype(np.float64)}
    for name in RUN_FIELDS[1:]:
        values = planner.column(name).astype(np.float64)
        out[name] = values if name in _EVERY_RUN else np.where(ok, values, np.nan)
    for gap, length in (("raw_gap_percent", "raw_length"), ("gap_percent", "smoothed_length")):
        out[gap] = 100.0 * (out[length] - optimum_lower) / optimum_lower
    return out


def write_runs_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write per-run rows (dicts with the same keys) as CSV; NaN becomes an empty cell."""
    with path.open("w", newline="", encoding="utf-8") as handle:
        if rows:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            for row in rows:
                writer.writerow(
                    {k: "" if isinstance(v, float) and math.isnan(v) else v for k, v in row.items()}
                )
    return path


# ---------------------------------------------------------------------------------------------
# Cells.


def _finite(values: FloatArray) -> FloatArray:
    return values[np.isfinite(values)]


def mean(values: FloatArray) -> float:
    """Mean of the finite values (NaN if none)."""
    finite = _finite(values)
    return float(finite.mean()) if finite.size else math.nan


def sd(values: FloatArray) -> float:
    """Sample standard deviation of the finite values (NaN for fewer than two)."""
    finite = _finite(values)
    return float(finite.std(ddof=1)) if finite.size > 1 else math.nan


def median(values: FloatArray) -> float:
    """Median of the finite values (NaN if none)."""
    finite = _finite(values)
    return float(np.median(finite)) if finite.size else math.nan


def fmt(value: float | None, digits: int = 2) -> str:
    """``value`` with ``digits`` decimals, the dash for NaN/None."""
    if value is None or not math.isfinite(value):
        return DASH
    return f"{value:.{digits}f}"


def success_cell(solved: FloatArray) -> str:
    """``rate (solved/runs)`` of (R,) 0/1 ``solved`` flags."""
    return f"{solved.mean():.2f} ({int(solved.sum())}/{solved.size})"


def iqr_cell(values: FloatArray, digits: int) -> str:
    """``median [25th, 75th percentile]`` of the finite values, the dash if none."""
    finite = _finite(values)
    if not finite.size:
        return DASH
    q1, med, q3 = np.percentile(finite, [25, 50, 75])
    return f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A GitHub markdown table (cells must not contain ``|``)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"markdown_table: row has {len(row)} cells, header {len(header)}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Where and with what.


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, or ``unknown``."""
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def impso_defaults_text(
    skip: Sequence[str] = ("swarm_size", "iterations", "seed", *PROTOCOL),
) -> str:
    """Every default of ``IMPSOParams`` but ``skip``, as ``name=value`` text."""
    from impso_ompl.planner import label_value
    from impso_ompl.swarm.params import IMPSOParams

    defaults = IMPSOParams()
    return ", ".join(
        f"{f.name}={label_value(getattr(defaults, f.name))}"
        for f in dataclasses.fields(defaults)
        if f.name not in skip
    )


# ---------------------------------------------------------------------------------------------
# The command line and the run.


@dataclasses.dataclass(frozen=True)
class Spec:
    """What an experiment script declares.

    Attributes:
        name: ``python -m compare.<name>``; output stem (``<name>.md``, ``<name>.db``).
        title: the report's title.
        description: the ``--help`` text.
        defaults, quick: ``runs``, ``iterations`` and the script's own numeric options,
            normally and with ``--quick``.
        options: adds the script's own options to the parser (their ``type=`` checks them).
    """

    name: str
    title: str
    description: str
    defaults: Mapping[str, int]
    quick: Mapping[str, int]
    options: Callable[[argparse.ArgumentParser], None] | None = None


@dataclasses.dataclass
class Study:
    """One run of an experiment script: its options, the terrains' worlds, executor and logs.

    ``args`` holds every option, resolved: an option not given has its default (the quick one
    with ``--quick``); ``args.terrains`` is a list of terrain numbers.
    """

    spec: Spec
    args: argparse.Namespace
    argv: Sequence[str] | None
    infos: dict[int, tuple[Any, WorldInfo]] = dataclasses.field(default_factory=dict)
    executor: Any = None
    failures: list[str] = dataclasses.field(default_factory=list)
    logs: list[Path] = dataclasses.field(default_factory=list)
    started: float = dataclasses.field(default_factory=time.monotonic)
    load_before: str = dataclasses.field(default_factory=load_average)

    @property
    def out(self) -> Path:
        return Path(self.args.out)

    def settings(self, time_limit: float) -> BenchSettings:
        return BenchSettings(self.args.runs, time_limit, self.args.seed, SMOOTHER)

    def sweep(self, experiments: Sequence[Experiment]) -> Sweep:
        """Run ``experiments`` on the study's executor; their logs go to ``logs/``."""
        result = run_experiments(self.executor, experiments, self.out / "logs")
        self.failures += result.failures
        self.logs += result.logs
        return result

    def database(self) -> dict[str, dict[str, dict[str, FloatArray]]]:
        """Build ``<name>.db`` of every log so far; return its per-run arrays, experiment ->
        planner database name -> :func:`planner_runs` (gaps against each experiment's optimum,
        as recorded in the database)."""
        from compare.benchdb import build_database

        db = build_database(self.out / f"{self.spec.name}.db", self.logs)
        return {
            exp.name: {p.name: planner_runs(p, exp.optimal_lower) for p in exp.planners}
            for exp in read_results(db)
        }

    def complete(
        self, runs: dict[str, dict[str, FloatArray]], names: Iterable[str], where: str
    ) -> None:
        """Keep in ``runs`` (planner name -> per-run arrays) only the planners of ``names``
        with all ``--runs`` runs; each other one is a failure (e.g. the code changed IMPSO's
        defaults, so its names, during the study)."""
        for name in names:
            count = runs[name]["solved"].size if name in runs else 0
            if count != self.args.runs:
                self.failures.append(
                    f"{where}: {name}: expected {self.args.runs} runs, found {count}"
                )
                runs.pop(name, None)

    def write_csv(self, data: Mapping[str, Any], extra: Mapping[str, Mapping[str, Any]]) -> None:
        """``runs.csv``: one row per run of ``data`` (experiment -> planner -> per-run arrays):
        experiment, ``extra[experiment]``, planner, run index, the :data:`RUN_FIELDS`."""
        rows = []
        for exp, planners in data.items():
            for planner, runs in planners.items():
                for i in range(runs["solved"].size):
                    row = {"experiment": exp, **extra.get(exp, {}), "planner": planner, "run": i}
                    for name in RUN_FIELDS:
                        value = float(runs[name][i])
                        row[name] = int(value) if value.is_integer() else value
                    rows.append(row)
        write_runs_csv(self.out / "runs.csv", rows)

    def header(self) -> list[str]:
        """The report's first lines: title, command, machine, date and wall time."""
        from importlib.metadata import PackageNotFoundError, version

        try:
            ompl = version("ompl")
        except PackageNotFoundError:
            ompl = "unknown"
        args = " ".join(sys.argv[1:] if self.argv is None else self.argv)
        now = datetime.datetime.now(datetime.timezone.utc)
        seconds = time.monotonic() - self.started
        return [
            f"# {self.spec.title} (`compare.{self.spec.name}`)",
            "",
            f"Command: `{f'python -m compare.{self.spec.name} {args}'.strip()}`  ",
            f"Machine: {os.cpu_count()} cores ({platform.machine()}, {platform.system()} "
            f"{platform.release()}), Python {platform.python_version()}, ompl {ompl}; load "
            f"average (1, 5, 15 min) {self.load_before} at the start, {load_average()} at the "
            "end (the machine is shared: other work may have run).  ",
            f"Date: {now:%Y-%m-%d %H:%M} UTC; wall time {seconds:.0f} s; parts ran in "
            f"{self.executor.where}.  ",
        ]


def impso_name(params: Mapping[str, Any]) -> str:
    """The database name of IMPSO with ``params`` under :data:`PROTOCOL`
    (``geometric_IMPSO[N=80,anytime=off]``)."""
    from compare.planners import PlannerSpec

    return PlannerSpec("IMPSO", "IMPSO", {**PROTOCOL, **params}).db_name


def _terrains(text: str) -> list[int]:
    """``--terrains``: numbers 1..4 separated by commas."""
    try:
        terrains = sorted({int(t) for t in text.split(",") if t.strip()})
    except ValueError:
        terrains = []
    if not terrains or not all(t in (1, 2, 3, 4) for t in terrains):
        raise argparse.ArgumentTypeError(f"expected numbers 1..4 separated by commas, got {text!r}")
    return terrains


def build_parser(spec: Spec) -> argparse.ArgumentParser:
    """The common options and the script's own."""
    parser = Parser(prog=f"python -m compare.{spec.name}", description=spec.description)
    d, q = spec.defaults, spec.quick
    runs = f"runs per configuration (default {d['runs']}; quick {q['runs']})"
    parser.add_argument("--runs", type=at_least(1), help=runs)
    its = f"IMPSO iterations (default {d['iterations']}; quick {q['iterations']})"
    parser.add_argument("--iterations", type=at_least(1), help=its)
    parser.add_argument("--out", type=out_dir, default=f"results/{spec.name}", metavar="DIR")
    parser.add_argument("--quick", action="store_true", help="the quick values (for tests)")
    parser.add_argument("--seed", type=at_least(1), default=1, help="seed (default 1)")
    parser.add_argument(
        "--terrains", type=_terrains, default="1,2,3,4", help="terrains (default 1,2,3,4)"
    )
    cap = f"time limit of an IMPSO run (default {IMPSO_CAP:g}; quick {QUICK_IMPSO_CAP:g})"
    parser.add_argument("--impso-time", type=seconds, metavar="SECONDS", help=cap)
    executor.add_arguments(parser)
    if spec.options is not None:
        spec.options(parser)
    return parser


def main(spec: Spec, run: Callable[[Study], str], argv: Sequence[str] | None = None) -> int:
    """Parse, check, run ``run(study)`` on one executor, write and print its report."""
    from compare.experiment import world_info

    args = build_parser(spec).parse_args(argv)
    defaults = dict(spec.quick if args.quick else spec.defaults)
    defaults["impso_time"] = QUICK_IMPSO_CAP if args.quick else IMPSO_CAP
    for name, value in defaults.items():
        if getattr(args, name) is None:
            setattr(args, name, value)
    study = Study(spec, args, argv)
    study.infos = {k: world_info(WORLDS / f"terrain{k}.toml") for k in args.terrains}
    with executor.Executor(args.jobs, args.scheduler) as ex:
        study.executor = ex
        text = run(study)
    if study.failures:
        text += "\n## Failed parts\n\n" + "".join(f"- {t}\n" for t in study.failures)
    report = study.out / f"{spec.name}.md"
    report.write_text(text, encoding="utf-8")
    print(text)
    print(f"wrote {report}, {report.with_suffix('.db')}, {study.out / 'runs.csv'}", file=sys.stderr)
    if study.failures:
        print(f"FAILED: {len(study.failures)} part(s)", file=sys.stderr)
        return 1
    return 0
