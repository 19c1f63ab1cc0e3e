"""Benchmark sweeps on the executor: experiments -> parts -> one OMPL log per experiment.

:func:`run_experiments` cuts each :class:`Experiment` into parts (one planner x one block of at
most ``block`` runs, run by :func:`compare.experiment.benchmark_part`) on a
:class:`compare.executor.Executor` and merges each experiment's parts into one OMPL log
(:func:`compare.ompl_log.merge_logs`). The runs of a failed part (its worker died, say) are
recorded as crashed (:meth:`compare.planners.PlannerSpec.stand_in`), so the database always
has every run of the sweep. Used by :mod:`compare.bench`, :mod:`compare.paper` and
:mod:`compare.ablation`.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from compare.benchdb import build_database, write_sidecar
from compare.executor import Executor, Outcome, Part
from compare.experiment import BenchSettings, PartResult, WorldInfo, benchmark_part, run_world
from compare.ompl_log import merge_logs
from compare.planners import parse_planner
from compare.progress import ProgressBar

#: Runs per part (a planner's runs are split into blocks of at most this many).
DEFAULT_BLOCK = 5


@dataclasses.dataclass(frozen=True)
class Experiment:
    """One OMPL experiment of a sweep.

    Attributes:
        world: the :class:`impso_ompl.world.World` (shipped to the workers).
        info: its name in the database (``info.name``), file and optimum.
        planners: planner texts (``"RRT"``, ``"IMPSO:N=80"``).
        settings: runs, time limit, seed, smoother.
        tag: added to the log's name (``<name>__<tag>.log``) when one name has several logs.
    """

    world: Any
    info: WorldInfo
    planners: tuple[str, ...]
    settings: BenchSettings
    tag: str = ""

    @property
    def log_name(self) -> str:
        """``<name>[__<tag>].log``, other characters than ``A-Za-z0-9_.=+-`` as ``_``."""
        name = self.info.name + (f"__{self.tag}" if self.tag else "")
        return (re.sub(r"[^A-Za-z0-9_.=+-]+", "_", name).strip("_") or "x") + ".log"


@dataclasses.dataclass
class Sweep:
    """What :func:`run_experiments` produced.

    Attributes:
        logs: the merged OMPL log of each experiment, in experiment order.
        best: experiment name -> planner database name -> best run (see ``PartResult``).
        problems: problems the parts reported (planner errors, failed measurements).
        failures: parts that failed or crashed (their runs are recorded as crashed).
    """

    logs: list[Path] = dataclasses.field(default_factory=list)
    best: dict[str, dict[str, dict[str, Any]]] = dataclasses.field(default_factory=dict)
    problems: list[str] = dataclasses.field(default_factory=list)
    failures: list[str] = dataclasses.field(default_factory=list)

    def database(self, db: Path) -> Path:
        """Build OMPL's database of :attr:`logs` at ``db`` and the best-path sidecar."""
        build_database(db, self.logs)
        write_sidecar(db, self.best)
        return db


def _parts(experiments: Sequence[Experiment], block: int) -> list[tuple[int, Part]]:
    parts = []
    for e, exp in enumerate(experiments):
        for planner in exp.planners:
            for first in range(0, exp.settings.runs, block):
                runs = min(block, exp.settings.runs - first)
                key = f"{exp.info.name}/{planner}/runs {first}-{first + runs - 1}"
                args = (exp.world, exp.info, (planner,), exp.settings, first, runs)
                parts.append((e, Part(key, benchmark_part, args, weight=runs)))
    return parts


def _stand_in(exp: Experiment, part: Part) -> str:
    """The log of a crashed part: its runs, each with status CRASH (run in this process)."""
    planner, first, runs = part.args[2][0], part.args[4], part.args[5]
    spec = parse_planner(planner).stand_in()
    return run_world(exp.world, exp.info, [spec], exp.settings, first_run=first, runs=runs).log


def _keep_best(sweep: Sweep, name: str, best: dict[str, dict[str, Any]]) -> None:
    mine = sweep.best.setdefault(name, {})
    for planner, entry in best.items():
        if planner not in mine or entry["smoothed_length"] < mine[planner]["smoothed_length"]:
            mine[planner] = entry


def run_experiments(
    executor: Executor,
    experiments: Sequence[Experiment],
    logs_dir: Path,
    *,
    block: int = DEFAULT_BLOCK,
    progress: bool = True,
) -> Sweep:
    """Run every experiment's parts on ``executor``; write each merged log (and OMPL's
    messages, ``.console``, when there were any) to ``logs_dir``. A progress bar on stderr
    counts runs as parts finish (``progress``); failed parts are said as they end."""
    numbered = _parts(experiments, block)
    total = sum(part.weight for _e, part in numbered)
    bar = ProgressBar(total, enabled=progress)
    sweep = Sweep()

    def done(outcome: Outcome) -> None:
        bar.advance(outcome.part.weight, note=outcome.part.key)
        if not outcome.ok:
            text = f"part {outcome.part.key}: {outcome.error}; its runs are recorded as crashed"
            sweep.failures.append(text)
            bar.message("error: " + text)

    seeds = {exp.settings.seed for exp in experiments}
    if len(seeds) > 1:
        raise ValueError(f"run_experiments: one seed per sweep, got {sorted(seeds)}")
    seed = seeds.pop() if seeds else 1
    outcomes = executor.run([part for _e, part in numbered], seed=seed, on_done=done)
    bar.close()
    logs_dir.mkdir(parents=True, exist_ok=True)
    for e, exp in enumerate(experiments):
        texts, console = [], []
        for (pe, part), outcome in zip(numbered, outcomes, strict=True):
            if pe != e:
                continue
            if outcome.ok:
                result: PartResult = outcome.value
                texts.append(result.log)
                console.append(result.console)
                sweep.problems.extend(result.problems)
                _keep_best(sweep, exp.info.name, result.best)
            else:
                texts.append(_stand_in(exp, part))
        if not texts:
            continue
        log = logs_dir / exp.log_name
        log.write_text(merge_logs(texts, seed=exp.settings.seed, origin=str(log)), encoding="utf-8")
        if "".join(console).strip():
            log.with_suffix(".console").write_text("".join(console), encoding="utf-8")
        sweep.logs.append(log)
    return sweep
