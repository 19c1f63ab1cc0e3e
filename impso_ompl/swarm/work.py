"""Interruptible work: the core's long stages are generators, and one driver stops them.

A stage (the initialisation, an iteration, a persistence round, the refinement, and the
roadmap and refinement helpers they call) is a generator that ``yield``\\ s between units of
work: a chunk of a batch evaluation, a block of a nearest-neighbour search, a shortest-path
sweep, a refinement half sweep. It never sees the stop condition. :func:`drive` runs it and
asks ``should_stop()`` at every ``yield``; once that fires (it is not asked again), it
throws :class:`Stop` into the stage at each of its later ``yield``\\ s until the stage ends.
A stage that keeps a partial result catches :class:`Stop` where it can and finishes without
yielding (through :func:`complete`); anything else unwinds, and nothing is committed that
was not complete. A stage's value is its generator's return value
(``value = yield from stage``).

:class:`Batch` applies a row-independent batch function (row i of the result depends on
row i of the input only) to row chunks of about :data:`CHUNK_SECONDS`, with a ``yield``
before each chunk. Chunking never changes a result, and :func:`drive` with or without a stop
condition runs the very same code, so a run that is not stopped is identical either way.
A batch function whose rows cost very different times (a Python validity checker behind a
memo: a known segment is free, a long new one costs a millisecond) may end a chunk early at
its deadline (:func:`check_deadline` raises :class:`Overrun` after work it keeps); the
Batch then yields and runs the chunk's rows again, in smaller chunks, so that a chunk takes
about :data:`CHUNK_SECONDS` of wall time whatever its rows cost.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator
from contextvars import ContextVar
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")
#: A stage: yields ``None`` between units of work, returns its value.
Work = Generator[None, None, T]
#: ``should_stop() -> True`` once the caller wants the core to return (OMPL: the ``ptc``).
StopFn = Callable[[], bool]

#: Target duration of one chunk of a batch evaluation (seconds): the latency of a stop there.
#: Each chunk is one call of the batch function, whose fixed cost dominates small batches:
#: measured, 2 ms chunks cost +25 % CPU time at N = 160 when every call began with a small
#: chunk; 3 ms with the chunk size learned per call site costs no measurable time.
CHUNK_SECONDS = 0.003
#: Most rows of one chunk (bounds the memory of a very cheap function's chunk).
MAX_CHUNK_ROWS = 1 << 20
#: Largest growth of a chunk over the last one requested, so that a run of cheap rows (a
#: memoised segment costs nothing) cannot size the next chunk far beyond its time. Measured
#: on the terrains (one process, interleaved): 2 costs 4-8 % CPU per default solve (more
#: chunks after each slow measurement), 4 costs 1-2.5 %, no bound 0.
CHUNK_GROWTH = 4


class Stop(Exception):
    """Thrown into a stage by :func:`drive` once the stop condition has fired."""


class Overrun(Exception):
    """Raised by a batch function past the deadline of the :class:`Batch` chunk it runs in
    (:func:`check_deadline`), after keeping the work it has done (e.g. in a memo), so that
    running the same rows again resumes it: the Batch yields (a stop check) and does so."""


#: The wall-clock time (``time.perf_counter``) by which the running chunk should end; None
#: outside a :class:`Batch` chunk (a direct call never overruns). Per thread (a context).
_DEADLINE: ContextVar[float | None] = ContextVar("impso_chunk_deadline", default=None)


def check_deadline(next_seconds: float = 0.0) -> None:
    """For a batch function after an expensive step whose result it keeps: raise
    :class:`Overrun` if the chunk it runs in would pass its deadline with one more step of
    ``next_seconds`` (e.g. as long as the last one); nothing outside a chunk."""
    deadline = _DEADLINE.get()
    if deadline is not None and time.perf_counter() + next_seconds > deadline:
        raise Overrun


def drive(work: Work[T], should_stop: StopFn | None = None) -> tuple[T | None, bool]:
    """Run ``work`` to its end, asking ``should_stop`` at each of its ``yield``\\ s.

    Returns:
        ``(value, stopped)``: the stage's return value (None if :class:`Stop` unwound it)
        and whether the stop condition fired.
    """
    stopped = False
    try:
        next(work)
        while True:
            stopped = stopped or (should_stop is not None and bool(should_stop()))
            if stopped:
                work.throw(Stop())
            else:
                next(work)
    except StopIteration as end:
        return end.value, stopped
    except Stop:
        return None, True


def complete(work: Work[T]) -> T:
    """The value of ``work`` run to its end without a stop condition."""
    value, _ = drive(work)
    return value  # type: ignore[return-value]


class Batch:
    """``fn`` over row chunks of its first argument, as a stage (``out = yield from b(x)``).

    The first chunk is one row; each later chunk is sized for :data:`CHUNK_SECONDS` at the
    rate the previous chunk measured, but at most :data:`CHUNK_GROWTH` times as large (a run
    of cheap rows, such as memoised segments, must not make the next chunk overshoot), and
    the size carries over to the next call. A chunk whose ``fn`` raises :class:`Overrun`
    (its deadline, :data:`CHUNK_SECONDS` after the chunk began, has passed) is run again
    after a ``yield``, with half as many rows. So a batch function that is slow per row (a
    Python validity checker in 6-D) is cut as finely as a fast one, and a call site pays for
    the learning once.

    Args:
        fn: ``fn(x (B, ...)) -> (B,)`` array or a tuple of (B,) arrays, row-independent.
    """

    def __init__(self, fn: Callable[[Any], Any]) -> None:
        self.fn = fn
        self.rows = 1

    def __call__(self, x: Any, prepare: Callable[[Any], Any] | None = None) -> Work[Any]:
        """``fn`` of ``x`` in chunks; ``prepare`` (optional) maps each chunk of ``x`` to
        ``fn``'s input first (e.g. edge indices to segments, so that a large batch's input is
        built a chunk at a time)."""
        out, _ = yield from self._chunks(x, keep=False, prepare=prepare)
        return out

    def prefix(self, x: Any, partial: bool = True) -> Work[tuple[Any, int]]:
        """Like calling the batch, but ``(out, m)``: ``out`` the results of rows ``0 .. m-1``
        (None when m = 0), all of them unless ``partial``, where a :class:`Stop` ends it
        with the rows done so far. Whoever catches the stop must then finish without
        yielding (see the module docstring)."""
        return (yield from self._chunks(x, keep=partial))

    def _chunks(
        self, x: Any, keep: bool, prepare: Callable[[Any], Any] | None = None
    ) -> Work[tuple[Any, int]]:
        x = np.asarray(x)
        parts: list[Any] = []
        i = 0
        while i < x.shape[0] or not parts:  # an empty batch still calls fn once (its shape)
            try:
                yield
            except Stop:
                if not keep:
                    raise
                return (_joined(parts) if parts else None), i
            j = min(x.shape[0], i + self.rows)
            t = time.perf_counter()
            token = _DEADLINE.set(t + CHUNK_SECONDS)
            try:
                parts.append(self.fn(x[i:j] if prepare is None else prepare(x[i:j])))
            except Overrun:  # the work done is kept by fn: the same rows again, fewer at once
                self.rows = max(1, (j - i) // 2)
                continue
            finally:
                _DEADLINE.reset(token)
            if j > i:  # at the measured rate, at most CHUNK_GROWTH times the last request
                rate = (j - i) / max(time.perf_counter() - t, 1e-6)
                self.rows = int(
                    min(max(rate * CHUNK_SECONDS, 1), CHUNK_GROWTH * self.rows, MAX_CHUNK_ROWS)
                )
            i = j
            if x.shape[0] == 0:
                break
        return _joined(parts), i


def _joined(parts: list[Any]) -> Any:
    """One result from the chunks' results (arrays, or tuples of arrays)."""
    if len(parts) == 1:
        return parts[0]
    if isinstance(parts[0], tuple):
        return tuple(np.concatenate(cols) for cols in zip(*parts, strict=True))
    return np.concatenate([np.asarray(p) for p in parts])
