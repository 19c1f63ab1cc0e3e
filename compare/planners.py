"""Planners by name for the benchmark scripts: OMPL's geometric planners and IMPSO configurations.

A planner is named on the command line as

* an OMPL planner exposed by ``ompl.geometric`` (``PRM``, ``RRT``, ``RRTstar``, ``BITstar``, ...;
  case-insensitive), or
* ``IMPSO`` optionally followed by a configuration, ``IMPSO:N=80`` or
  ``IMPSO:N=40,vrs=off,eta1=2.05``. Keys are the names in ``IMPSO.PARAMS`` plus the short
  aliases of :data:`ALIASES`; values are read and checked by the parameter's row of
  ``IMPSOParams`` (``on``/``off`` for switches, ``a/b/c/d`` for 4-tuples).

A list of planners is comma separated; a ``key=value`` item belongs to the IMPSO
configuration before it, so ``IMPSO:N=40,vrs=off,RRT`` is two planners. Every problem raises
:class:`PlannerSpecError` naming the planner text, the key and the value.

Python planners (IMPSO and those of :data:`PLANNERS_ENV`) are wrapped so that an exception escaping
``solve`` becomes a ``CRASH`` status of that run instead of aborting the whole
``ompl.tools.Benchmark`` (a Python exception is no ``std::runtime_error``; see
``OMPL_NOTES.md``). The last such error is kept on the planner as ``last_error``.

More Python planners come from the modules named in :data:`PLANNERS_ENV` (the tests' crash
planners, ``tests/crash_planners.py``), wrapped like IMPSO.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import os
from collections.abc import Mapping, Sequence
from typing import Any

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

#: Short names accepted in IMPSO configurations.
ALIASES: Mapping[str, str] = {"N": "swarm_size", "K": "waypoints", "it": "iterations"}

#: Environment variable: comma-separated modules whose ``PLANNERS`` mapping (name ->
#: ``ob.Planner`` subclass) adds Python planners (read by every process, workers included).
PLANNERS_ENV = "IMPSO_COMPARE_PLANNERS"

#: Base name of :meth:`PlannerSpec.stand_in` planners (not a name users can give).
STAND_IN = "crashed stand-in"


class PlannerSpecError(ValueError):
    """A planner name or configuration that cannot be used; the message names it."""


@dataclasses.dataclass(frozen=True)
class PlannerSpec:
    """One planner to benchmark.

    Attributes:
        text: the planner as written (``"IMPSO:N=80"``).
        base: the canonical planner name (``"IMPSO"``, ``"RRTstar"``).
        params: parsed IMPSO parameters (full names), empty for other planners.
    """

    text: str
    base: str
    params: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def is_impso(self) -> bool:
        return self.base == "IMPSO"

    def create(self, si: ob.SpaceInformation) -> ob.Planner:
        """A new planner on ``si``. Python planners come wrapped (see the module docstring)."""
        if self.base == STAND_IN:
            return _StandIn(si, self.params["name"])
        cls = _classes()[self.base]
        return cls(si, **self.params) if self.is_impso else cls(si)

    @property
    def db_name(self) -> str:
        """The planner's name in a benchmark database (``geometric_IMPSO[N=80]``); it names the
        configuration (equal names are the same planner)."""
        planner = self.create(ob.SpaceInformation(ob.RealVectorStateSpace(2)))
        return f"geometric_{planner.getName()}"

    def stand_in(self) -> PlannerSpec:
        """A planner of the same name whose runs all end with status CRASH at once."""
        return PlannerSpec(self.text, STAND_IN, {"name": self.db_name.removeprefix("geometric_")})


# ---------------------------------------------------------------------------------------------
# Registry.


def _guarded(cls: type) -> type:
    """A subclass of the Python planner ``cls`` whose ``solve`` never raises."""

    def solve(self: Any, ptc: Any) -> ob.PlannerStatus:
        try:
            return cls.solve(self, ptc)
        except Exception as exc:  # any escaping exception would abort the Benchmark
            self.last_error = f"{type(exc).__name__}: {exc}"
            ou.OMPL_ERROR(f"{self.getName()}: solve raised {self.last_error}")
            return ob.PlannerStatus(ob.PlannerStatus.CRASH)

    return type(cls.__name__, (cls,), {"solve": solve, "last_error": None, "__doc__": cls.__doc__})


@functools.cache
def _guarded_impso() -> type:
    from impso_ompl.planner import IMPSO

    return _guarded(IMPSO)


class _StandIn(ob.Planner):
    """Stands in for a planner whose part crashed (its worker died): every run ends at once
    with status CRASH, so that the database records the part's runs as crashed."""

    def solve(self, ptc: ob.PlannerTerminationCondition) -> ob.PlannerStatus:
        return ob.PlannerStatus(ob.PlannerStatus.CRASH)

    def clear(self) -> None:
        ob.Planner.clear(self)


def _classes() -> dict[str, type]:
    """Planner name -> class: OMPL's geometric planners (sorted), IMPSO and the planners of the
    :data:`PLANNERS_ENV` modules (guarded)."""
    table = {
        name: cls
        for name, cls in sorted(vars(og).items())
        if isinstance(cls, type) and issubclass(cls, ob.Planner) and cls is not ob.Planner
    }
    table["IMPSO"] = _guarded_impso()
    for module in filter(None, (m.strip() for m in os.environ.get(PLANNERS_ENV, "").split(","))):
        try:
            planners = importlib.import_module(module).PLANNERS
        except (ImportError, AttributeError) as exc:
            raise PlannerSpecError(f"${PLANNERS_ENV}: module {module!r}: {exc}") from None
        for name, cls in planners.items():
            table[name] = _guarded(cls)
    return table


def available_planners() -> tuple[str, ...]:
    """Names accepted by :func:`parse_planner` (IMPSO first, then OMPL's planners)."""
    return ("IMPSO", *(name for name in _classes() if name != "IMPSO"))


# ---------------------------------------------------------------------------------------------
# Parsing.


def _parse_impso(text: str, config: str) -> PlannerSpec:
    from impso_ompl.swarm.params import BY_NAME

    params: dict[str, Any] = {}
    for item in config.split(",") if config.strip() else ():
        key, eq, value = (part.strip() for part in item.partition("="))
        if not eq or not key or not value:
            raise PlannerSpecError(f"planner {text!r}: expected key=value, got {item!r}")
        name = ALIASES.get(key, key)
        if name == "seed":
            raise PlannerSpecError(
                f"planner {text!r}: parameter {key!r} is set per run from --seed"
            )
        if name not in BY_NAME:
            known = ", ".join([*ALIASES, *(n for n in BY_NAME if n != "seed")])
            raise PlannerSpecError(
                f"planner {text!r}: unknown IMPSO parameter {key!r} (known: {known})"
            )
        if name in params:
            raise PlannerSpecError(f"planner {text!r}: parameter {name!r} given twice")
        try:  # a tuple's numbers are separated by '/' here (',' separates the planners)
            params[name] = BY_NAME[name].parse(value.replace("/", ","))
        except ValueError as exc:
            raise PlannerSpecError(f"planner {text!r}: {exc}") from None
    return PlannerSpec(text=text, base="IMPSO", params=params)


def parse_planner(text: str) -> PlannerSpec:
    """Parse one planner (``"RRTstar"``, ``"IMPSO:N=80,vrs=off"``).

    Raises:
        PlannerSpecError: unknown planner, a configuration on a planner that takes none, an
            unknown IMPSO parameter or a bad value (the message names them).
    """
    text = text.strip()
    name, colon, config = text.partition(":")
    name = name.strip()
    by_lower = {n.lower(): n for n in available_planners()}
    base = by_lower.get(name.lower())
    if base is None:
        raise PlannerSpecError(
            f"unknown planner {name!r} (available: {', '.join(available_planners())})"
        )
    if base == "IMPSO":
        return _parse_impso(text, config)
    if colon:
        raise PlannerSpecError(f"planner {text!r}: only IMPSO takes a configuration")
    return PlannerSpec(text=text, base=base)


def parse_planner_list(texts: str | Sequence[str]) -> list[PlannerSpec]:
    """Parse comma-separated planner lists (one string or several); see the module docstring.

    Raises:
        PlannerSpecError: as :func:`parse_planner`, for an empty list, or for a planner
            configuration given twice.
    """
    items: list[str] = []
    for text in [texts] if isinstance(texts, str) else list(texts):
        for token in text.split(","):
            token = token.strip()
            if not token:
                continue
            if "=" in token and ":" not in token.split("=", 1)[0]:
                if not items or ":" not in items[-1]:
                    after = f" follows {items[-1]!r}, which" if items else ""
                    raise PlannerSpecError(
                        f"planner list item {token!r}{after} is not part of an IMPSO "
                        "configuration (write IMPSO:key=value,key=value)"
                    )
                items[-1] = f"{items[-1]},{token}"
            else:
                items.append(token)
    if not items:
        raise PlannerSpecError("no planner given")
    specs = [parse_planner(item) for item in items]
    seen: dict[str, str] = {}
    for spec in specs:
        if spec.db_name in seen:
            raise PlannerSpecError(f"planner {spec.text!r} repeats {seen[spec.db_name]!r}")
        seen[spec.db_name] = spec.text
    return specs
