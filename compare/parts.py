"""Benchmark parts: one ``run_world`` call (one world, some planners), each in its own process.

Shared by :mod:`compare.bench`, :mod:`compare.paper` and :mod:`compare.ablation`. A part is a
:class:`Part` written to a JSON file and run by ``python -m compare.parts FILE`` (a fresh
process that seeds OMPL's RNG with the part's seed), so a part that crashes, even with a
segfault, loses only its own runs.

* :func:`run_processes` -- the crash-isolated scheduler: ``jobs`` worker processes at a time,
  their stdout lines and exit statuses handed to callbacks;
* :func:`run_parts` -- parts with one line per finished part and the failures returned
  (``jobs == 0``: all in this process);
* :func:`describe_exit`, :func:`error_excerpt` -- how a failed worker is reported.
"""

from __future__ import annotations

import dataclasses
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compare.experiment import BenchSettings, WorldInfo, WorldOutcome

__all__ = [
    "Part",
    "describe_exit",
    "error_excerpt",
    "part_main",
    "run_part",
    "run_parts",
    "run_processes",
]

ROOT = Path(__file__).resolve().parents[1]


@dataclasses.dataclass(frozen=True)
class Part:
    """One ``ompl.tools.Benchmark`` experiment: planners on one world, one OMPL log.

    Attributes:
        world: the world and its optimum; ``world.name`` is the experiment's name (it may
            differ from the world file's name, e.g. ``terrain1-N40``).
        planners: planner texts for :func:`compare.planners.parse_planner_list`.
        settings: runs, time limit, seed, smoother.
        log: path of the OMPL log to write.
        outcome: path of a JSON file for the best paths and problems, or ``""``. When set, the
            worker also prints progress lines (``@run NAME RUN``, ``@msg TEXT``) on stdout and
            writes OMPL's messages to the log's ``.console`` file; when empty, it prints the
            problems on stderr.
    """

    world: WorldInfo
    planners: tuple[str, ...]
    settings: BenchSettings
    log: str
    outcome: str = ""

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), indent=1)

    @classmethod
    def from_json(cls, text: str) -> Part:
        doc = json.loads(text)
        return cls(
            world=WorldInfo(**doc["world"]),
            planners=tuple(doc["planners"]),
            settings=BenchSettings(**doc["settings"]),
            log=doc["log"],
            outcome=doc.get("outcome", ""),
        )


def run_part(
    part: Part,
    *,
    console: bool = False,
    on_run: Callable[[str, int], None] | None = None,
    on_message: Callable[[str], None] | None = None,
) -> WorldOutcome:
    """Run ``part`` in this process (OMPL's RNG seeded by the caller); ``console`` writes
    OMPL's messages to the log's ``.console`` file. Returns :func:`compare.experiment.run_world`'s
    outcome."""
    from compare.experiment import run_world
    from compare.planners import parse_planner_list
    from impso_ompl.world import load_world

    world = load_world(part.world.file)
    specs = parse_planner_list(list(part.planners))
    return run_world(
        world,
        part.world,
        specs,
        part.settings,
        part.log,
        console_path=Path(part.log).with_suffix(".console") if console else None,
        on_run=on_run,
        on_message=on_message,
    )


def _outcome_json(outcome: WorldOutcome) -> str:
    best = {
        planner: {
            "run": entry["run"],
            "smoothed_length": entry["smoothed_length"],
            "raw": np.asarray(entry["raw"]).tolist(),
            "smoothed": np.asarray(entry["smoothed"]).tolist(),
        }
        for planner, entry in outcome.best.items()
    }
    return json.dumps({"planners": outcome.planners, "best": best, "problems": outcome.problems})


def part_main(part_file: Path) -> int:
    """``python -m compare.parts FILE``: run one part in a fresh process, OMPL's RNG seeded."""
    import faulthandler

    faulthandler.enable()  # a crash leaves a Python traceback in the part's .err file
    from ompl import util as ou

    part = Part.from_json(part_file.read_text(encoding="utf-8"))
    ou.RNG.setSeed(part.settings.seed)  # before anything creates an OMPL RNG
    ou.setLogLevel(ou.LOG_WARN)
    if not part.outcome:
        for text in run_part(part).problems:
            print(text, file=sys.stderr)
        return 0

    def on_run(name: str, run: int) -> None:
        print(f"@run {name} {run}", flush=True)

    def on_message(text: str) -> None:
        print("@msg " + text.replace("\n", " "), flush=True)

    outcome = run_part(part, console=True, on_run=on_run, on_message=on_message)
    Path(part.outcome).write_text(_outcome_json(outcome), encoding="utf-8")
    return 0


# ---------------------------------------------------------------------------------------------
# Worker processes.


def describe_exit(code: int) -> str:
    """``exit status N`` or ``killed by signal NAME`` for a process's return code."""
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


def error_excerpt(path: Path, lines: int = 8) -> str:
    """The informative end of a part's stderr: the top of a fatal-error dump (innermost frames
    first), else the last lines (a Python traceback ends with the exception)."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace").strip().splitlines()
    except OSError:
        return ""
    fatal = next((k for k, line in enumerate(text) if line.startswith("Fatal Python error")), None)
    chosen = text[fatal : fatal + lines] if fatal is not None else text[-lines:]
    return "\n".join("    " + line for line in chosen)


def _pump(stream: Any, key: int, sink: queue.Queue[tuple[int, str]]) -> None:
    for line in stream:
        sink.put((key, line.rstrip("\n")))
    stream.close()


def run_processes(
    part_files: Sequence[Path],
    jobs: int,
    on_line: Callable[[int, str], None],
    on_exit: Callable[[int, int], None],
) -> None:
    """Run ``python -m compare.parts FILE`` for every file of ``part_files``, ``jobs`` (>= 1)
    at a time, in this process's working directory (relative paths in a part mean the same to
    the worker as to the caller); worker ``k``'s stderr goes to
    ``part_files[k].with_suffix(".err")``.

    ``on_line(k, line)`` receives each stdout line of worker ``k`` (without its newline);
    ``on_exit(k, return code)`` is called once worker ``k`` has ended and all its lines have
    been handed on.
    """
    lines: queue.Queue[tuple[int, str]] = queue.Queue()
    running: dict[int, tuple[subprocess.Popen[str], threading.Thread, Any]] = {}
    pending = list(range(len(part_files)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH", "")]))

    def drain(timeout: float) -> None:
        try:
            key, line = lines.get(timeout=timeout)
        except queue.Empty:
            return
        while True:
            on_line(key, line)
            try:
                key, line = lines.get_nowait()
            except queue.Empty:
                return

    while pending or running:
        while pending and len(running) < jobs:
            k = pending.pop(0)
            err = part_files[k].with_suffix(".err").open("w", encoding="utf-8")
            proc = subprocess.Popen(
                [sys.executable, "-m", "compare.parts", str(part_files[k])],
                stdout=subprocess.PIPE,
                stderr=err,
                text=True,
                env=env,
            )
            reader = threading.Thread(target=_pump, args=(proc.stdout, k, lines), daemon=True)
            reader.start()
            running[k] = (proc, reader, err)
        drain(0.1)
        for k in [k for k, (proc, _r, _e) in running.items() if proc.poll() is not None]:
            proc, reader, err = running.pop(k)
            reader.join()
            err.close()
            drain(0.0)
            on_exit(k, proc.returncode)


def run_parts(
    parts: Sequence[Part],
    jobs: int,
    work: Path,
    say: Callable[[str], None] = lambda text: print(text, file=sys.stderr, flush=True),
) -> list[str]:
    """Run ``parts``; ``jobs`` worker processes at a time (files in ``work``), or all in this
    process when ``jobs == 0`` (the caller has seeded OMPL's RNG).

    A part that fails (an exception, a crash of its process) loses only its own log; its
    failure is returned (and said). ``say`` receives one line per finished part.
    """
    failures: list[str] = []
    total = len(parts)
    started = time.monotonic()

    def done(k: int, part: Part, note: str = "") -> None:
        say(
            f"[{k + 1}/{total}] {part.world.name}: {', '.join(part.planners)} "
            f"({time.monotonic() - started:.0f} s){note}"
        )

    if jobs == 0:
        for k, part in enumerate(parts):
            try:
                problems = run_part(part).problems
            except Exception as exc:  # one part failing must not lose the others
                failures.append(f"{part.world.name} x {part.planners}: {type(exc).__name__}: {exc}")
                done(k, part, " FAILED")
                continue
            done(k, part, f"; {len(problems)} problems" if problems else "")
        return failures

    work.mkdir(parents=True, exist_ok=True)
    files = []
    for k, part in enumerate(parts):
        file = work / f"part{k:03d}.json"
        file.write_text(part.to_json(), encoding="utf-8")
        Path(part.log).unlink(missing_ok=True)
        files.append(file)

    def on_exit(k: int, code: int) -> None:
        part = parts[k]
        error_file = files[k].with_suffix(".err")
        if code == 0 and Path(part.log).is_file():
            text = error_file.read_text(encoding="utf-8", errors="replace").strip()
            done(k, part, f"; problems: {text.splitlines()[0]} ..." if text else "")
            error_file.unlink()
            files[k].unlink()
        else:
            failures.append(
                f"{part.world.name} x {part.planners}: exit status {code} (stderr: {error_file})"
            )
            done(k, part, " FAILED")

    run_processes(files, jobs, on_line=lambda _k, _line: None, on_exit=on_exit)
    if not any(work.iterdir()):
        work.rmdir()
    return failures


if __name__ == "__main__":
    sys.exit(part_main(Path(sys.argv[1])))
