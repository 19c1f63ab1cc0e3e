"""Merge the OMPL benchmark logs of one experiment's parts into one log.

The format is OMPL's (``Benchmark::saveResultsToStream``; the EBNF of OMPL's
``doc/markdown/benchmark.md``), read by ``ompl_benchmark_statistics`` and Planner Arena. The
blocks of runs of a planner become one planner entry (runs in part order, the union of their
run properties), the setup text lists every planner, and the totals are the sweep's.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence

_SETUP_PLANNERS = "Properties of benchmarked planners:"
_HEADER_LINES = {  # header line -> its new text, given (total seconds, runs, seed)
    re.compile(r"\S+ seconds spent to collect the data"): "{0!r} seconds spent to collect the data",
    re.compile(r"\d+ runs per planner"): "{1} runs per planner",
    re.compile(r"\d+ is the random seed"): "{2} is the random seed",
}


@dataclasses.dataclass
class _Planner:
    """One planner entry of a log."""

    name: str
    common: list[str]  # "name = value" lines
    properties: list[str]  # "words TYPE"
    runs: list[list[str]]  # one value list per run
    progress: list[str]  # progress property names, [] without progress
    series: list[str]  # one line per run ("v,v,...,;v,v,...,;")

    def lines(self) -> list[str]:
        out = [self.name, f"{len(self.common)} common properties", *self.common]
        out += [f"{len(self.properties)} properties for each run", *self.properties]
        out += [f"{len(self.runs)} runs", *("".join(v + "; " for v in row) for row in self.runs)]
        if self.progress:
            out += [f"{len(self.progress)} progress properties for each run", *self.progress]
            out += [f"{len(self.series)} runs", *self.series]
        return [*out, "."]


class _Reader:
    """Reads a log line by line; a missing or malformed line raises ``ValueError``."""

    def __init__(self, text: str, origin: str) -> None:
        self.lines, self.at, self.origin = text.splitlines(), 0, origin
        if len(self.lines) < 2 or not self.lines[0].startswith("OMPL version"):
            raise ValueError(f"{origin}: not an OMPL benchmark log ({self.lines[:1]!r})")

    def take(self, n: int = 1) -> list[str]:
        if self.at + n > len(self.lines):
            raise ValueError(f"{self.origin}: truncated OMPL benchmark log")
        self.at += n
        return self.lines[self.at - n : self.at]

    def count(self, what: str) -> int:
        (line,) = self.take()
        if not re.fullmatch(rf"\d+ {what}", line):
            raise ValueError(f"{self.origin}: expected '<n> {what}', got {line!r}")
        return int(line.split()[0])

    def planner(self) -> _Planner:
        (name,) = self.take()
        common = self.take(self.count("common properties"))
        properties = self.take(self.count("properties for each run"))
        runs = [line.split("; ")[:-1] for line in self.take(self.count("runs"))]
        progress: list[str] = []
        series: list[str] = []
        if self.take() != ["."]:
            self.at -= 1
            progress = self.take(self.count("progress properties for each run"))
            series = self.take(self.count("runs"))
            if self.take() != ["."]:
                raise ValueError(f"{self.origin}: planner {name!r} does not end with '.'")
        return _Planner(name, common, properties, runs, progress, series)


def _parse(text: str, origin: str) -> tuple[list[str], list[_Planner]]:
    """(header lines before '<k> planners', planners) of one log."""
    reader = _Reader(text, origin)
    at = next((i for i, line in enumerate(reader.lines) if re.fullmatch(r"\d+ planners", line)), 0)
    if not at:
        raise ValueError(f"{origin}: truncated OMPL benchmark log (no '<k> planners' line)")
    reader.at = at
    return reader.lines[:at], [reader.planner() for _ in range(reader.count("planners"))]


def _remap(rows: list[list[str]], names: list[str], target: list[str]) -> list[list[str]]:
    if names == target:
        return rows
    return [[dict(zip(names, row, strict=True)).get(t, "") for t in target] for row in rows]


def _series(p: _Planner, target: list[str]) -> list[str]:
    lines = p.series + [""] * (len(p.runs) - len(p.series))  # runs without progress
    if p.progress == target:
        return lines
    points = [[point.split(",")[:-1] for point in line.split(";")[:-1]] for line in lines]
    remapped = [_remap(run, p.progress, target) for run in points]
    return ["".join(",".join(values) + ",;" for values in run) for run in remapped]


def _merge(blocks: list[_Planner]) -> _Planner:
    """The blocks of one planner as one entry (the common properties of the fullest block)."""
    properties = sorted({name for p in blocks for name in p.properties})
    progress = next((p.progress for p in blocks if p.progress), [])
    runs = [row for p in blocks for row in _remap(p.runs, p.properties, properties)]
    series = [line for p in blocks for line in _series(p, progress)] if progress else []
    common = max((p.common for p in blocks), key=len)
    return _Planner(blocks[0].name, common, properties, runs, progress, series)


def _header(headers: list[list[str]], runs: int, seed: int | None) -> list[str]:
    """The first header with every part's planners in the setup text, the summed time,
    ``runs`` runs per planner and the sweep's ``seed``."""
    first = headers[0]
    start, end = first.index("<<<|") + 1, first.index("|>>>")
    setup = first[start:end]
    cut = setup.index(_SETUP_PLANNERS) + 1 if _SETUP_PLANNERS in setup else len(setup)
    planners = []
    for header in headers:
        section = header[header.index("<<<|") + 1 : header.index("|>>>")]
        if _SETUP_PLANNERS in section:
            section = section[section.index(_SETUP_PLANNERS) + 1 :]
            if "\n".join(section) not in "\n".join(planners):
                planners += section
    total = sum(float(line.split()[0]) for h in headers for line in h if "seconds spent" in line)
    out = [*first[:start], *setup[:cut], *planners, *first[end:]]
    for pattern, text in _HEADER_LINES.items():
        for k, line in enumerate(out):
            if pattern.fullmatch(line) and (seed is not None or "seed" not in text):
                out[k] = text.format(total, runs, seed)
    return out


def merge_logs(texts: Sequence[str], *, seed: int | None = None, origin: str = "log") -> str:
    """Merge the OMPL logs of one experiment's parts into one log (see the module docstring);
    planners keep the order in which they first appear; ``seed`` (the sweep's) replaces the
    random seed line.

    Raises:
        ValueError: no logs, a log that is not a complete OMPL log, or logs of different
            experiments (the message names them).
    """
    if not texts:
        raise ValueError("merge_logs: no logs given")
    parsed = [_parse(text, f"{origin} {k}") for k, text in enumerate(texts)]
    name = parsed[0][0][1]
    groups: dict[str, list[_Planner]] = {}
    for k, (header, planners) in enumerate(parsed):
        if header[1] != name:
            raise ValueError(f"merge_logs: {origin} {k} is {header[1]!r}, not {name!r}")
        for p in planners:
            groups.setdefault(p.name, []).append(p)
    merged = [_merge(blocks) for blocks in groups.values()]
    header = _header([h for h, _p in parsed], max(len(p.runs) for p in merged), seed)
    body = [line for p in merged for line in p.lines()]
    return "\n".join([*header, f"{len(merged)} planners", *body]) + "\n"
