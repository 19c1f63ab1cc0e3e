"""Stop conditions for the swarm core (pure Python, no OMPL).

The core's long operations (roadmap growth, the swarm's evaluations, the final refinement)
take an optional ``should_stop: () -> bool``; the OMPL adapter passes its
``PlannerTerminationCondition`` (``lambda: bool(ptc())``, ~50 ns a call). Between the
natural steps of an operation the core calls it directly; inside one large batch evaluation
it goes through :class:`StoppableBatch`, which splits the batch into row chunks of about
:data:`CHUNK_SECONDS` each and raises :class:`Interrupted` before a chunk once
``should_stop()`` is True. Every batch function the core uses is row-independent (row i of
the result depends on row i of the input only), so chunking never changes a result, and a
run that is not stopped is identical with or without a stop condition.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

#: ``should_stop() -> True`` once the caller wants the core to return.
StopFn = Callable[[], bool]

#: Target duration of one chunk of a batch evaluation (seconds): the latency of a stop.
#: Each chunk is one call of the wrapped function, whose fixed cost is a large part of a
#: small batch's: shorter chunks cost throughput (2 ms: +25 % CPU time at N = 160 when a
#: new wrapper started every call with a small chunk).
CHUNK_SECONDS = 0.003
#: Rows of a wrapper's first chunk; later chunks are sized from the measured rate.
FIRST_CHUNK_ROWS = 64


class Interrupted(Exception):
    """Raised by :class:`StoppableBatch` (and by core helpers) once ``should_stop()`` is True.

    It never leaves :class:`~impso_ompl.swarm.optimizer.SwarmOptimizer`'s public methods:
    they catch it and keep the best state reached so far.
    """


def never() -> bool:
    """The stop condition that never fires."""
    return False


class StoppableBatch:
    """``fn`` applied to row chunks of its first argument, checking ``should_stop`` first.

    Args:
        fn: ``fn(x (B, ...)) -> (B,)`` array or a tuple of (B,) arrays, row-independent.
        should_stop: the stop condition.

    Attributes:
        stopped: True once ``should_stop()`` returned True (it is not asked again).
    """

    def __init__(self, fn: Callable[[Any], Any], should_stop: StopFn) -> None:
        self.fn = fn
        self.should_stop = should_stop
        self.stopped = False
        self._rows = FIRST_CHUNK_ROWS

    def bind(self, should_stop: StopFn) -> StoppableBatch:
        """Use ``should_stop`` from now on (and forget a previous stop); the chunk size
        learned so far is kept, so one wrapper serves many calls without a small first chunk
        each time. Returns ``self``."""
        self.should_stop = should_stop
        self.stopped = False
        return self

    def check(self) -> None:
        """Raise :class:`Interrupted` if the stop condition has fired."""
        if self.stopped or self.should_stop():
            self.stopped = True
            raise Interrupted

    def __getattr__(self, name: str) -> Any:
        # attributes of the wrapped function (e.g. ``evaluations`` of an objective)
        return getattr(self.fn, name)

    def __call__(self, x: Any) -> Any:
        x = np.asarray(x)
        b = x.shape[0]
        parts: list[Any] = []
        i = 0
        while i < b or not parts:  # an empty batch still calls fn once (for its shape)
            self.check()
            j = min(b, i + self._rows)
            t = time.perf_counter()
            parts.append(self.fn(x[i:j]))
            dt = time.perf_counter() - t
            if j > i:  # next chunk sized for CHUNK_SECONDS at the rate just measured
                rate = (j - i) / max(dt, 1e-6)
                self._rows = int(min(max(rate * CHUNK_SECONDS, 1), 1 << 20))
            i = j
            if b == 0:
                break
        if len(parts) == 1:
            return parts[0]
        if isinstance(parts[0], tuple):
            return tuple(np.concatenate(cols) for cols in zip(*parts, strict=True))
        return np.concatenate([np.asarray(p) for p in parts])


def stoppable(fn: Callable[[Any], Any], should_stop: StopFn | None) -> Callable[[Any], Any]:
    """``fn`` itself without a stop condition, else a :class:`StoppableBatch` around it."""
    return fn if should_stop is None else StoppableBatch(fn, should_stop)


class BatchSites:
    """One :class:`StoppableBatch` per call site, so that each keeps the chunk size learned
    on its own kind of rows (a roadmap edge is much cheaper to check than a segment across
    the map) and a call does not start with a small first chunk every time.

    Args:
        fn: the row-independent batch function all sites wrap.
    """

    def __init__(self, fn: Callable[[Any], Any]) -> None:
        self.fn = fn
        self._sites: dict[str, StoppableBatch] = {}

    def get(self, site: str, should_stop: StopFn | None) -> Callable[[Any], Any]:
        """``fn`` itself without a stop condition, else site's wrapper bound to it."""
        if should_stop is None:
            return self.fn
        batch = self._sites.get(site)
        if batch is None:
            batch = self._sites[site] = StoppableBatch(self.fn, should_stop)
        return batch.bind(should_stop)

    def stopped(self) -> bool:
        """Whether any site's stop condition has fired since it was last bound."""
        return any(b.stopped for b in self._sites.values())


def check(should_stop: StopFn | None) -> None:
    """Raise :class:`Interrupted` if ``should_stop`` is given and fires."""
    if should_stop is not None and should_stop():
        raise Interrupted
