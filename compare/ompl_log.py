"""OMPL benchmark logs as text: merge the logs of a sweep's parts, write the log of crashed runs.

The format is OMPL's (``Benchmark::saveResultsToStream``, the EBNF of OMPL's
``doc/markdown/benchmark.md``), read by ``ompl_benchmark_statistics.py`` and Planner Arena.

* :func:`merge_logs` -- the parts of one experiment (planners, blocks of runs) as one log: the
  blocks of a planner become one planner entry (runs in part order, the union of the run
  properties), the setup text lists every planner, and the totals are the sweep's;
* :func:`crash_log` -- a complete log whose runs all have status ``Crash``, for a part whose
  worker died (no log of its own survives).
"""

from __future__ import annotations

import dataclasses
import datetime
import re
import socket
from collections.abc import Mapping, Sequence

__all__ = ["crash_log", "merge_logs"]

_SETUP_PLANNERS = "Properties of benchmarked planners:"
_CRASHED = "No setup recorded: the part's worker died"
_TOTAL = re.compile(r"^\S+ seconds spent to collect the data$")
_RUNS = re.compile(r"^\d+ runs per planner$")
_SEED = re.compile(r"^\d+ is the random seed$")


@dataclasses.dataclass
class _Planner:
    """One planner entry of a log."""

    name: str
    common: list[str]  # "name = value" lines
    properties: list[str]  # "words TYPE"
    runs: list[list[str]]  # one value list per run
    progress: list[str]  # progress property names, [] without progress
    series: list[str]  # one line per run ("v,v,...,;v,v,...,;")


def _count(line: str, what: str, origin: str) -> int:
    words = line.split()
    if not words or not words[0].isdigit() or what not in line:
        raise ValueError(f"{origin}: expected '<n> {what}', got {line!r}")
    return int(words[0])


def _parse(text: str, origin: str) -> tuple[list[str], list[_Planner]]:
    """(header lines up to '<k> planners', planners) of one log."""
    lines = text.splitlines()
    if (
        len(lines) < 2
        or not lines[0].startswith("OMPL version")
        or not lines[1].startswith("Experiment ")
    ):
        raise ValueError(f"{origin}: not an OMPL benchmark log (first lines {lines[:2]!r})")
    at = next((i for i, line in enumerate(lines) if re.fullmatch(r"\d+ planners", line)), None)
    if at is None:
        raise ValueError(f"{origin}: truncated OMPL benchmark log (no '<k> planners' line)")
    planners, k = [], at + 1

    def take(n: int) -> list[str]:
        nonlocal k
        if k + n > len(lines):
            raise ValueError(f"{origin}: truncated OMPL benchmark log")
        k += n
        return lines[k - n : k]

    for _ in range(_count(lines[at], "planners", origin)):
        (name,) = take(1)
        common = take(_count(take(1)[0], "common properties", origin))
        properties = take(_count(take(1)[0], "properties for each run", origin))
        runs = [line.split("; ")[:-1] for line in take(_count(take(1)[0], "runs", origin))]
        (line,) = take(1)
        progress, series = [], []
        if line != ".":
            progress = take(_count(line, "progress properties", origin))
            series = take(_count(take(1)[0], "runs", origin))
            if take(1) != ["."]:
                raise ValueError(f"{origin}: planner {name!r} does not end with '.'")
        planners.append(_Planner(name, common, properties, runs, progress, series))
    return lines[:at], planners


def _remap(rows: list[list[str]], names: list[str], target: list[str]) -> list[list[str]]:
    if names == target:
        return rows
    return [[dict(zip(names, row, strict=True)).get(t, "") for t in target] for row in rows]


def _series(p: _Planner, target: list[str]) -> list[str]:
    lines = p.series + [""] * (len(p.runs) - len(p.series))  # a run without progress
    if p.progress == target:
        return lines
    out = []
    for line in lines:
        points = [point.split(",")[:-1] for point in line.split(";")[:-1]]
        remapped = _remap(points, p.progress, target)
        out.append("".join(",".join(values) + ",;" for values in remapped))
    return out


def _merge_planner(parts: list[_Planner]) -> _Planner:
    """The blocks of one planner as one entry (common properties of the fullest block)."""
    properties = sorted({name for p in parts for name in p.properties})
    progress = next((p.progress for p in parts if p.progress), [])
    runs = [row for p in parts for row in _remap(p.runs, p.properties, properties)]
    series = [line for p in parts for line in _series(p, progress)] if progress else []
    common = max((p.common for p in parts), key=len)
    return _Planner(parts[0].name, common, properties, runs, progress, series)


def _planner_lines(p: _Planner) -> list[str]:
    lines = [p.name, f"{len(p.common)} common properties", *p.common]
    lines += [f"{len(p.properties)} properties for each run", *p.properties]
    lines += [f"{len(p.runs)} runs", *("".join(v + "; " for v in row) for row in p.runs)]
    if p.progress:
        lines += [f"{len(p.progress)} progress properties for each run", *p.progress]
        lines += [f"{len(p.series)} runs", *p.series]
    return [*lines, "."]


def _setup_sections(header: list[str]) -> tuple[list[str], list[str]]:
    """The setup text's lines before the planners' section, and that section's lines."""
    start = header.index("<<<|") + 1
    end = header.index("|>>>", start)
    setup = header[start:end]
    cut = setup.index(_SETUP_PLANNERS) + 1 if _SETUP_PLANNERS in setup else len(setup)
    return setup[:cut], setup[cut:]


def _merged_header(headers: list[list[str]], runs: int, seed: int | None) -> list[str]:
    """The first header with the setup text of every part, the summed time, ``runs`` runs
    per planner and, given, ``seed`` as the random seed."""
    total = sum(float(line.split()[0]) for h in headers for line in h if _TOTAL.match(line))
    first = next((h for h in headers if _CRASHED not in h), headers[0])
    base, _ = _setup_sections(first)
    sections: list[str] = []
    for header in headers:
        section = _setup_sections(header)[1]
        if "\n".join(section) not in "\n".join(sections):
            sections += section
    start, end = first.index("<<<|") + 1, first.index("|>>>")
    out = [*first[:start], *base, *sections, *first[end:]]
    for k, line in enumerate(out):
        if _TOTAL.match(line):
            out[k] = f"{total!r} seconds spent to collect the data"
        elif _RUNS.match(line):
            out[k] = f"{runs} runs per planner"
        elif seed is not None and _SEED.match(line):
            out[k] = f"{seed} is the random seed"
    return out


def merge_logs(texts: Sequence[str], *, seed: int | None = None, origin: str = "log") -> str:
    """Merge the OMPL logs of one experiment's parts into one log (see the module docstring).

    Planners keep the order in which they first appear; ``seed`` (the sweep's) replaces the
    random seed line of the first log.

    Raises:
        ValueError: no logs, a log that is not a complete OMPL log, or logs of different
            experiments (the message names them).
    """
    if not texts:
        raise ValueError("merge_logs: no logs given")
    parsed = [_parse(text, f"{origin} {k}") for k, text in enumerate(texts)]
    name = parsed[0][0][1]
    for k, (header, _planners) in enumerate(parsed):
        if header[1] != name:
            raise ValueError(f"merge_logs: {origin} {k} is {header[1]!r}, not {name!r}")
    groups: dict[str, list[_Planner]] = {}
    for _header, planners in parsed:
        for p in planners:
            groups.setdefault(p.name, []).append(p)
    merged = [_merge_planner(blocks) for blocks in groups.values()]
    runs = max(len(p.runs) for p in merged)
    header = _merged_header([h for h, _p in parsed], runs, seed)
    body = [line for p in merged for line in _planner_lines(p)]
    return "\n".join([*header, f"{len(merged)} planners", *body]) + "\n"


def _status_enum() -> str:
    from ompl import base as ob

    kind = type(ob.PlannerStatus.CRASH)
    count = ob.PlannerStatus.TYPE_COUNT.value
    return "|".join(["status", *(ob.PlannerStatus(kind(k)).asString() for k in range(count))])


def crash_log(
    experiment: str,
    properties: Mapping[str, str],
    planner: str,
    runs: int,
    *,
    time_limit: float,
    memory_mb: float,
    seed: int,
    reason: str,
) -> str:
    """A complete OMPL log of ``runs`` runs of ``planner`` (database name, e.g.
    ``geometric_RRT``) that all ended with status Crash; ``properties`` are the experiment's
    (``"name TYPE"`` -> value), ``reason`` goes into the setup text's planner section."""
    from importlib.metadata import version

    from ompl import base as ob

    crash = ob.PlannerStatus.CRASH.value
    now = datetime.datetime.now().strftime("%Y-%m-%d %H:%M:%S")
    lines = [
        f"OMPL version {version('ompl')}",
        f"Experiment {experiment}",
        f"{len(properties)} experiment properties",
        *(f"{name} = {value}" for name, value in sorted(properties.items())),
        f"Running on {socket.gethostname()}",
        f"Starting at {now}",
        "<<<|",
        _CRASHED,
        _SETUP_PLANNERS,
        f"Planner {planner} crashed: {reason}",
        "|>>>",
        "<<<|",
        "|>>>",
        f"{seed} is the random seed",
        f"{time_limit!r} seconds per run",
        f"{memory_mb!r} MB per run",
        f"{runs} runs per planner",
        "0.0 seconds spent to collect the data",
        "1 enum type",
        _status_enum(),
        "1 planners",
    ]
    entry = _Planner(
        planner,
        [],
        ["approximate solution BOOLEAN", "solved BOOLEAN", "status ENUM"],
        [["0", "0", str(crash)] for _ in range(runs)],
        [],
        [],
    )
    return "\n".join([*lines, *_planner_lines(entry)]) + "\n"
