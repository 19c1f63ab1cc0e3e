"""Run a sweep's parts as Dask tasks: on an embedded cluster, an existing one, or in this process.

A sweep is a list of :class:`Part`: a module-level function and its picklable arguments,
returning plain data. :class:`Executor` runs them with ``dask.distributed`` on an embedded
``LocalCluster`` of ``jobs`` one-thread worker processes, on an existing cluster (``dask
scheduler`` + ``dask worker``, dask-jobqueue; its workers need ``pip install .`` of the same
checkout), or with ``jobs == 0`` in this process, in order (for debugging; no crash isolation).

A part whose worker process dies (a segfault inside OMPL, ``os._exit``, killed for memory) is
rescheduled once on another worker, then reported as :attr:`Outcome.crashed`; a part that
raises is retried once, then reported with the error. At most one part per worker thread is in
flight, so a dying worker takes down only its own part. Before a part runs, OMPL's seed
generator is reseeded with :func:`part_seed` ``(sweep seed, part key)``, so results are the
same with ``jobs=0``, any ``jobs`` and any cluster (times aside). ``docs/architecture.md``
shows a script that uses it.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import re
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Environment variable naming the scheduler to connect to (``--scheduler`` wins).
SCHEDULER_ENV = "IMPSO_DASK_SCHEDULER"
#: Attempts of a part whose worker dies (Dask's ``allowed-failures`` + 1).
ATTEMPTS = 2
#: Seconds to wait for the embedded cluster's workers, or for an external scheduler.
START_TIMEOUT = 120.0


@dataclass(frozen=True)
class Part:
    """One task of a sweep.

    Attributes:
        key: the part's identity in its sweep (unique; e.g. ``"terrain1/RRT/runs 0-9"``); its
            OMPL seed derives from it.
        fn: a module-level function (workers import it by name); ``fn(*args)`` returns
            picklable data.
        args: picklable arguments.
        weight: the runs (or solves) the part stands for, for the progress bar.
    """

    key: str
    fn: Callable[..., Any]
    args: tuple[Any, ...] = ()
    weight: int = 1


@dataclass(frozen=True)
class Outcome:
    """What became of a part: ``value`` when it completed, else ``error`` (and ``crashed``
    when its worker process died on every attempt)."""

    index: int
    part: Part
    value: Any = None
    error: str = ""
    crashed: bool = False

    @property
    def ok(self) -> bool:
        return not self.error


def part_seed(seed: int, key: str) -> int:
    """OMPL's seed for part ``key`` of a sweep seeded with ``seed``: 31 bits, >= 1."""
    digest = np.frombuffer(hashlib.sha256(key.encode("utf-8")).digest()[:16], dtype=np.uint32)
    state = np.random.SeedSequence([int(seed), *digest.tolist()]).generate_state(1)
    return int(state[0] >> 1) or 1


def call_part(fn: Callable[..., Any], seed: int, args: tuple[Any, ...]) -> Any:
    """Run one part: OMPL's seed generator reseeded with ``seed`` (quietly: OMPL complains
    when a process reseeds), OMPL's messages at warnings and above, then ``fn(*args)``."""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed))
    ou.setLogLevel(ou.LOG_WARN)
    return fn(*args)


def _error_text(exc: BaseException, tb: Any = None) -> str:
    text = f"{type(exc).__name__}: {exc}"
    frames = traceback.extract_tb(tb if tb is not None else exc.__traceback__)
    if frames:
        text += f" (at {frames[-1].filename}:{frames[-1].lineno})"
    return text


class _Deaths(logging.Handler):
    """Collects the embedded cluster's nannies' word on how a worker process died (by pid),
    instead of printing it."""

    _PATTERNS = (
        re.compile(r"Worker process (\d+) (.*)"),
        re.compile(r"Worker \S+ \(pid=(\d+)\) (exceeded \d+% memory budget)"),
    )

    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.by_pid: dict[int, str] = {}

    def emit(self, record: logging.LogRecord) -> None:
        for pattern in self._PATTERNS:
            match = pattern.match(record.getMessage())
            if match:
                how = match.group(2)
                signal_number = re.fullmatch(r"was killed by signal (\d+)", how)
                if signal_number:
                    with contextlib.suppress(ValueError):
                        how += f" ({signal.Signals(int(signal_number.group(1))).name})"
                self.by_pid[int(match.group(1))] = how

    def cause(self, pid: int | None, wait: float = 2.0) -> str:
        """How worker ``pid`` died, waiting up to ``wait`` s for its nanny to notice."""
        deadline = time.monotonic() + wait
        while pid is not None and pid not in self.by_pid and time.monotonic() < deadline:
            time.sleep(0.05)
        return self.by_pid.get(pid, "") if pid is not None else ""


class Executor:
    """Runs :class:`Part` lists; a context manager that starts and closes its cluster.

    Args:
        jobs: worker processes of the embedded cluster; 0 = run in this process.
        scheduler: address of an existing scheduler (default: :data:`SCHEDULER_ENV`, else
            the embedded cluster).
    """

    def __init__(self, jobs: int = 1, scheduler: str | None = None) -> None:
        if jobs < 0:
            raise ValueError(f"jobs: must be >= 0, got {jobs}")
        self.jobs = jobs
        self.scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
        self.client: Any = None
        self._cluster: Any = None
        self._previous_failures: int | None = None
        self._deaths = _Deaths()

    @property
    def where(self) -> str:
        """Where the parts run, for messages."""
        if self.scheduler:
            return f"the Dask cluster at {self.scheduler}"
        if self.jobs == 0:
            return "this process"
        return f"an embedded Dask cluster of {self.jobs} worker process" + "es" * (self.jobs > 1)

    def __enter__(self) -> Executor:
        if self.jobs == 0 and not self.scheduler:
            return self
        import dask
        from distributed import Client, LocalCluster

        config = {
            "distributed.scheduler.allowed-failures": ATTEMPTS - 1,
            "distributed.worker.profile.enabled": False,  # no stack sampling under the GIL
            # one part per worker thread at a time (Dask's 1.1 queues two on a 1-thread
            # worker): a worker that dies takes down only the part it was running, so a
            # crash is not charged to a part that merely waited behind it
            "distributed.scheduler.worker-saturation": 1.0,
        }
        with dask.config.set(config):
            if self.scheduler:
                self.client = Client(self.scheduler, timeout=START_TIMEOUT)
            else:
                # Dask's own messages stay off the terminal: the sweep reports what matters
                self._cluster = LocalCluster(
                    n_workers=self.jobs,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.CRITICAL,
                )
                nanny = logging.getLogger("distributed.nanny")
                nanny.setLevel(logging.INFO)
                nanny.propagate = False
                nanny.addHandler(self._deaths)
                self.client = Client(self._cluster)
                self.client.wait_for_workers(self.jobs, timeout=START_TIMEOUT)
        try:  # the same rule on any scheduler: one reschedule of a part whose worker died
            self._previous_failures = self.client.run_on_scheduler(_swap_failures, ATTEMPTS - 1)
        except Exception as exc:  # e.g. a scheduler that blocks run_function
            text = f"could not set the scheduler's allowed-failures to {ATTEMPTS - 1} ({exc})"
            print(f"warning: {text}; crashed parts are retried as its config says", file=sys.stderr)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            with contextlib.suppress(Exception):
                previous = self._previous_failures
                if self.scheduler and previous is not None:
                    self.client.run_on_scheduler(_swap_failures, previous)
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            logging.getLogger("distributed.nanny").removeHandler(self._deaths)
        self.client = self._cluster = None

    def run(
        self,
        parts: Sequence[Part],
        seed: int,
        on_done: Callable[[Outcome], None] | None = None,
    ) -> list[Outcome]:
        """Run ``parts`` (``seed``: the sweep's); returns their outcomes in part order.
        ``on_done(outcome)`` is called as each part ends (in completion order)."""
        outcomes: list[Outcome | None] = [None] * len(parts)
        source = (
            self._in_process(parts, seed) if self.client is None else self._on_dask(parts, seed)
        )
        for outcome in source:
            outcomes[outcome.index] = outcome
            if on_done is not None:
                on_done(outcome)
        return [o for o in outcomes if o is not None]

    def _in_process(self, parts: Sequence[Part], seed: int) -> Iterator[Outcome]:
        for index, part in enumerate(parts):
            outcome = None
            for _attempt in range(2):  # like retries=1 on the cluster
                try:
                    value = call_part(part.fn, part_seed(seed, part.key), part.args)
                    outcome = Outcome(index, part, value)
                    break
                except Exception as exc:  # one part failing must not lose the others
                    outcome = Outcome(index, part, error=_error_text(exc))
            yield outcome

    def _on_dask(self, parts: Sequence[Part], seed: int) -> Iterator[Outcome]:
        from distributed import KilledWorker, as_completed

        pending = list(enumerate(parts))[::-1]
        index_of: dict[str, int] = {}
        running = as_completed()
        slots = max(1, sum(self.client.nthreads().values()))

        def submit() -> None:
            index, part = pending.pop()
            future = self.client.submit(
                call_part, part.fn, part_seed(seed, part.key), part.args, pure=False, retries=1
            )
            index_of[future.key] = index
            running.add(future)

        while pending and running.count() < slots:
            submit()
        for future in running:
            index = index_of.pop(future.key)
            if future.status == "finished":
                yield Outcome(index, parts[index], future.result())
            else:
                try:
                    exc, tb = future.exception(), future.traceback()
                except Exception as err:  # cancelled: the cluster lost it
                    exc, tb = err, None
                if isinstance(exc, KilledWorker):
                    how = self._deaths.cause(getattr(exc.last_worker, "pid", None))
                    text = f"its worker process died on {ATTEMPTS} attempts" + (
                        f" (last: {how})"
                        if how
                        else " (a crash inside the part, or os._exit, or killed for memory)"
                    )
                    yield Outcome(index, parts[index], error=text, crashed=True)
                else:
                    yield Outcome(index, parts[index], error=_error_text(exc, tb))
            future.release()  # results are with the client: free the worker's copy
            while pending and running.count() < slots:
                submit()


def _swap_failures(value: int, dask_scheduler: Any = None) -> int:
    """On the scheduler: set its ``allowed_failures``, return the previous value."""
    previous = dask_scheduler.allowed_failures
    dask_scheduler.allowed_failures = value
    return previous


def add_arguments(parser: Any) -> None:
    """The ``--jobs`` (>= 0; default: the CPU count) and ``--scheduler`` options of a sweep."""
    from compare.options import at_least

    default = max(1, os.cpu_count() or 1)
    parser.add_argument(
        "--jobs",
        type=at_least(0),
        default=default,
        metavar="J",
        help=f"worker processes of the embedded Dask cluster (default {default}: the CPU "
        "count); 0 = everything in this process (no crash isolation)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=os.environ.get(SCHEDULER_ENV) or None,
        help=f"run on an existing Dask cluster, e.g. tcp://host:8786 (default: ${SCHEDULER_ENV})",
    )
