"""The one ``main()`` of the experiment scripts (:mod:`compare.paper`, :mod:`compare.ablation`).

A script describes itself with a :class:`Spec` (name, defaults, quick-mode values, its own
options and their checks) and a ``run(study) -> markdown`` function; :func:`main` does the
rest: the common options (``--runs --iterations --out --seed --jobs --scheduler --quick
--terrains --impso-time``) and their checks (a bad value exits 2 naming the option), the
terrains and their optima, one :class:`compare.executor.Executor` for every sweep of the study,
and the outputs: ``<name>.md`` (also printed), ``<name>.db``, ``logs/``, ``runs.csv``. The exit
status is 1 when a part failed (its runs are recorded as crashed), 2 for a bad option.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from compare import executor
from compare.experiment import BenchSettings, WorldInfo
from compare.options import Parser, at_least, out_dir, seconds
from compare.report import csv_rows, load_average, machine_line, read_groups, write_runs_csv
from compare.sweep import Experiment, Sweep, run_experiments

__all__ = ["IMPSO_CAP", "QUICK_IMPSO_CAP", "SMOOTHER", "Spec", "Study", "impso_name", "main"]

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
#: Time limit of an IMPSO run, seconds (``--impso-time``). IMPSO stops after its iterations
#: once it has a feasible path; until then it keeps searching, like OMPL's planners.
IMPSO_CAP = 10.0
QUICK_IMPSO_CAP = 1.0
#: The hypocycloid smoother of the paper (section 3.2.3), applied to every planner alike.
SMOOTHER = "hypocycloid"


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

    def database(self) -> dict[str, dict[str, Any]]:
        """Build ``<name>.db`` of every log so far; return its per-run arrays
        (:func:`compare.report.read_groups`)."""
        from compare.benchdb import build_database

        return read_groups(build_database(self.out / f"{self.spec.name}.db", self.logs))

    def write_csv(self, data: Mapping[str, Any], extra: Mapping[str, Mapping[str, Any]]) -> None:
        """``runs.csv``: one row per run of ``data`` (``extra`` columns per experiment)."""
        write_runs_csv(self.out / "runs.csv", csv_rows(data, extra))

    def header(self) -> list[str]:
        """The report's first lines: title, command, machine, date and wall time."""
        args = " ".join(sys.argv[1:] if self.argv is None else self.argv)
        now = datetime.datetime.now(datetime.timezone.utc)
        seconds = time.monotonic() - self.started
        return [
            f"# {self.spec.title} (`compare.{self.spec.name}`)",
            "",
            f"Command: `{f'python -m compare.{self.spec.name} {args}'.strip()}`  ",
            machine_line(self.load_before),
            f"Date: {now:%Y-%m-%d %H:%M} UTC; wall time {seconds:.0f} s; parts ran in "
            f"{self.executor.where}.  ",
        ]


def impso_name(params: Mapping[str, Any]) -> str:
    """The database name of IMPSO with ``params`` (``geometric_IMPSO[N=80]``)."""
    from compare.planners import PlannerSpec

    return PlannerSpec("IMPSO", "IMPSO", dict(params)).db_name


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
    quick = args.quick
    defaults = {
        **(spec.quick if quick else spec.defaults),
        "impso_time": QUICK_IMPSO_CAP if quick else IMPSO_CAP,
    }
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
