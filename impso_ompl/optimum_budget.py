"""The exact optimum (:func:`impso_ompl.optimal.shortest_path`) within a time and memory budget.

The optimum is a yardstick, never the product: a world with thousands of rectangles (a ROS
map) can make it run for minutes or ask for more memory than the machine has. So the
command line computes it in a child process (``python -m impso_ompl.optimum_budget``) that

* gets the world pickled on its stdin and answers with a pickle on its stdout;
* limits its own address space (``RLIMIT_AS``) to ``memory_bytes`` before it imports
  anything heavy, so that an oversized array is a ``MemoryError`` in the child, not an
  out-of-memory kill of the caller (or of its neighbours);
* is killed when ``seconds`` have passed.

Whatever happens, :func:`bounded_optimum` returns an :class:`OptimumOutcome` (a status and a
one-line reason), never raises and never takes the caller down with it.
"""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "DEFAULT_MEMORY_FRACTION",
    "OptimumOutcome",
    "bounded_optimum",
    "default_memory_limit",
    "peak_mb",
]

#: Share of the memory available at call time that the child may use by default.
DEFAULT_MEMORY_FRACTION = 0.5
#: The child never gets less than this, whatever the machine reports (bytes).
_MIN_MEMORY = 1 << 30
#: Thread-count variables of the BLAS libraries numpy may load, set to 1 in the child.
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

STATUSES = ("ok", "no path", "timeout", "memory", "failed", "skipped", "interrupted")


@dataclass(frozen=True)
class OptimumOutcome:
    """What became of one bounded optimum computation.

    Attributes:
        status: ``"ok"`` (``optimum`` holds the result), ``"no path"`` (the world is proven
            unsolvable), ``"timeout"``, ``"memory"`` (the memory limit was hit),
            ``"failed"`` (any other error), ``"skipped"`` (not asked for) or
            ``"interrupted"`` (Ctrl-C).
        optimum: the :class:`~impso_ompl.optimal.OptimalPath` when ``status == "ok"``.
        reason: one line saying why there is no optimum ("" when there is one).
        seconds: wall time spent, child start-up included.
        budget: the time budget in seconds (``inf``: none).
        usage: what the child measured when it answered (empty when it did not):
            ``solve_seconds`` (wall time of ``shortest_path`` alone), ``cpu_seconds`` (its
            CPU time) and ``peak_mb`` (the child's peak resident memory, :func:`peak_mb`).
    """

    status: str
    optimum: Any = None
    reason: str = ""
    seconds: float = 0.0
    budget: float = math.inf
    usage: Mapping[str, float] = field(default_factory=dict)


def default_memory_limit() -> int:
    """``DEFAULT_MEMORY_FRACTION`` of the memory available now (bytes, at least 1 GiB)."""
    available = None
    try:
        with open("/proc/meminfo", encoding="ascii") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    available = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if available is None:
        try:
            available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            available = 4 * _MIN_MEMORY
    return max(_MIN_MEMORY, int(available * DEFAULT_MEMORY_FRACTION))


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def bounded_optimum(
    world: Any, *, seconds: float = math.inf, memory_bytes: int | None = None
) -> OptimumOutcome:
    """``shortest_path(world)`` in a child process limited to ``seconds`` and ``memory_bytes``.

    Args:
        world: a :class:`~impso_ompl.world.World` (picklable).
        seconds: wall-time budget (> 0; ``inf`` for none), child start-up included.
        memory_bytes: address-space limit of the child (default
            :func:`default_memory_limit`).

    Returns:
        An :class:`OptimumOutcome`; it never raises (but for ``KeyboardInterrupt``, which
        kills the child and returns status ``"interrupted"``).
    """
    limit = default_memory_limit() if memory_bytes is None else int(memory_bytes)
    t0 = time.perf_counter()

    def outcome(
        status: str, reason: str = "", optimum: Any = None, usage: Any = None
    ) -> OptimumOutcome:
        spent = time.perf_counter() - t0
        return OptimumOutcome(status, optimum, _one_line(reason), spent, seconds, usage or {})

    try:
        payload = pickle.dumps(world, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # a world that cannot travel: report, do not raise
        return outcome("failed", f"cannot hand the world to the optimum process: {exc}")
    command = [sys.executable, "-m", "impso_ompl.optimum_budget", str(limit)]
    # One BLAS thread: the optimum does not use BLAS, and per-thread buffers would take
    # address space from the limit (OpenBLAS aborts when they cannot be allocated).
    env = {**os.environ, **dict.fromkeys(_THREAD_VARIABLES, "1")}
    try:
        child = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
        )
    except OSError as exc:
        return outcome("failed", f"cannot start the optimum process: {exc}")
    timeout = None if math.isinf(seconds) else max(0.0, seconds)
    try:
        out, err = child.communicate(payload, timeout=timeout)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        return outcome("timeout", f"not computed within the {seconds:g} s budget")
    except KeyboardInterrupt:
        child.kill()
        child.communicate()
        return outcome("interrupted", "interrupted")
    if child.returncode != 0 or not out:
        last = err.decode("utf-8", "replace").strip().splitlines()
        if any(_looks_like_memory(line) for line in last[-3:]):  # a native allocation failed
            why = f"needs more than the {limit / 2**30:.3g} GiB memory limit ({last[-1]})"
            return outcome("memory", why)
        if child.returncode and child.returncode < 0:
            why = f"the optimum process died of signal {-child.returncode}"
        else:
            why = f"the optimum process failed: {last[-1] if last else child.returncode}"
        return outcome("failed", why)
    try:
        status, value, usage = pickle.loads(out)
    except Exception as exc:
        return outcome("failed", f"unreadable answer from the optimum process: {exc}")
    if status == "ok":
        return outcome("ok", optimum=value, usage=usage)
    if status == "memory":
        value = f"needs more than the {limit / 2**30:.3g} GiB memory limit ({value})"
    return outcome(status, value, usage=usage)


def _looks_like_memory(line: str) -> bool:
    """Whether a line of the child's stderr reports a failed allocation (MemoryError, or a
    native library's own message such as OpenBLAS's "Memory allocation still failed")."""
    low = line.lower()
    return "memoryerror" in low or "memory allocation" in low or "out of memory" in low


def peak_mb() -> float:
    """This process's peak resident memory (MB): Linux's ``VmHWM``, the high-water mark of
    this program alone (``ru_maxrss`` also counts the pages of the process that forked it,
    e.g. a Dask worker that has solved big maps); ``ru_maxrss`` elsewhere (0 without
    ``resource``)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    try:
        import resource
    except ImportError:
        return 0.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _cpu_seconds() -> float:
    """This process's CPU time (user + system, s; ``getrusage``'s microseconds where there is
    ``resource``, ``os.times``' clock ticks elsewhere)."""
    try:
        import resource
    except ImportError:
        times = os.times()
        return times.user + times.system
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _child(limit: int) -> int:
    """The child's side: read the world, solve, write ``(status, value, usage)``."""
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    except (ImportError, ValueError, OSError):  # not POSIX or not allowed: run unlimited
        pass
    answer: tuple[str, Any]
    cpu0, t0 = _cpu_seconds(), time.perf_counter()
    try:
        world = pickle.loads(sys.stdin.buffer.read())
        from impso_ompl.optimal import NoPathError, shortest_path

        cpu0, t0 = _cpu_seconds(), time.perf_counter()
        try:
            answer = ("ok", shortest_path(world))
        except NoPathError as exc:
            answer = ("no path", str(exc))
    except MemoryError as exc:
        answer = ("memory", _one_line(exc) or "MemoryError")
    except Exception as exc:
        answer = ("failed", f"{type(exc).__name__}: {_one_line(exc)}")
    usage = {
        "solve_seconds": time.perf_counter() - t0,
        "cpu_seconds": _cpu_seconds() - cpu0,
        "peak_mb": peak_mb(),
    }
    sys.stdout.buffer.write(pickle.dumps((*answer, usage), protocol=pickle.HIGHEST_PROTOCOL))
    sys.stdout.buffer.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(_child(int(sys.argv[1])))
