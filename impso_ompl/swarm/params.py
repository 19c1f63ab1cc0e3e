"""IMPSO's parameters, each declared once: one field of :class:`IMPSOParams` with its default,
range, equation, source and meaning.

That one declaration drives everything else: validation (:meth:`Param.check`, from the range),
the :data:`PARAMS` table that the OMPL adapter turns into ``setX``/``getX`` pairs, the
``--param`` parsing of the command line (:meth:`Param.parse`) and the README's parameter
table (:func:`markdown_table`; ``python -m impso_ompl.swarm`` prints it).

Ranges are OMPL's ``lo:step:hi`` and they are limits, not hints: a value outside raises
``ValueError``; ``a,b`` lists the choices of a string and ``0,1`` marks a switch. Settings
that the ablation (``docs/ablation.md``) found not to matter are named constants beside the
code that uses them, each with the measurement that fixed it.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

#: Most waypoints of a swarm, ``swarm_size x waypoints`` (a documented ceiling): the
#: initialisation draws 4 N candidate paths of K waypoints at once and every iteration
#: moves N x K waypoints in single array operations, so N x K bounds both the memory and
#: the longest stretch of work between two stop checks. Measured (``impso-ompl plan
#: worlds/terrain1.toml --time 1``, load 7 on 2 cores): peak RSS 70 MB at the defaults,
#: 94, 89 and 154 MB at the ceiling's corners 10000 x 10, 1000 x 100 and 100 x 1000, plan
#: 1.007, 1.016 and 1.248 s; at 1000 x 1000 a 1 s solve took 16 s and 1.2 GB, and N = 10^6
#: with the default K was a 19.5 GiB MemoryError. The roadmap is bounded separately
#: (``roadmap.ROADMAP_MAX_SAMPLES`` draws).
MAX_SWARM_WAYPOINTS = 100_000

#: A rule on a whole tuple value: None when it holds, else why not.
Rule = Callable[[tuple[float, ...]], str | None]


@dataclass(frozen=True)
class Param:
    """One row of the parameter table.

    Attributes:
        name: field name in :class:`IMPSOParams` (``setX``/``getX`` in the planner).
        default: default value (its type is the parameter's type; ``None`` only for the seed).
        range: ``"lo:step:hi"`` (a tuple's range reads ``"4 x lo:step:hi"``), ``"a,b,c"``
            for choices, ``"0,1"`` for a switch.
        equation: the paper equation(s) the value enters, or ``"addition"``.
        source: where the default comes from (paper table, literature, measurement).
        doc: one-line meaning, with the unit.
        rule: a further rule on a tuple value (sums to 1, non-decreasing).
    """

    name: str
    default: Any
    range: str
    equation: str
    source: str
    doc: str
    rule: Rule | None = None

    def check(self, value: Any) -> Any:
        """``value`` normalised (tuples of floats, floats as float); ``ValueError`` naming the
        parameter and the value if it is of the wrong type or outside the range."""

        def fail(why: str) -> ValueError:
            return ValueError(f"IMPSOParams.{self.name}: {why}, got {value!r}")

        kind = int if self.default is None else type(self.default)  # the seed: None or an int
        if value is None and self.default is None:
            return None
        if kind is bool or kind is str:
            choices = (True, False) if kind is bool else tuple(self.range.split(","))
            if not isinstance(value, kind) or value not in choices:
                raise fail(f"must be one of {self.range}")
            return value
        if kind is tuple and not (isinstance(value, (tuple, list)) and len(value) == 4):
            raise fail("must be a tuple of 4 numbers")
        lo, _, hi = (float(x) for x in self.range.split(" x ")[-1].split(":"))
        for k, item in enumerate(value if kind is tuple else (value,)):
            where = f"element {k} " if kind is tuple else ""
            if isinstance(item, bool) or not isinstance(item, int if kind is int else (int, float)):
                raise fail(f"{where}must be {'an int' if kind is int else 'a number'}")
            if not (math.isfinite(item) and lo <= item <= hi):
                raise fail(f"{where}must be finite and lie in [{lo:g}, {hi:g}]")
        if kind is not tuple:
            return float(value) if kind is float else value
        normal = tuple(float(item) for item in value)
        why = self.rule(normal) if self.rule else None
        if why:
            raise fail(why)
        return normal

    def parse(self, text: str) -> Any:
        """``text`` (a command-line value) read as this parameter's type, then checked: a
        switch takes ``on/off``, ``true/false``, ``yes/no`` or ``1/0``, a tuple
        comma-separated numbers, the seed also ``none``."""
        value: Any = text.strip()
        low = value.lower()
        kind = int if self.default is None else type(self.default)
        try:
            if kind is bool:
                value = True if low in _TRUE else False if low in _FALSE else value
            elif self.default is None and low == "none":
                value = None
            elif kind in (int, float):
                value = kind(value)
            elif kind is tuple:
                value = tuple(float(part) for part in value.split(","))
        except ValueError:
            raise ValueError(f"IMPSOParams.{self.name}: cannot read {text!r}") from None
        return self.check(value)


_TRUE = ("true", "on", "yes", "1")
_FALSE = ("false", "off", "no", "0")


def _sums_to_one(value: tuple[float, ...]) -> str | None:
    return None if abs(sum(value) - 1.0) <= 1e-9 else f"must sum to 1 (sums to {sum(value)!r})"


def _increasing(value: tuple[float, ...]) -> str | None:
    if min(value) <= 0.0 or any(b < a for a, b in itertools.pairwise(value)):
        return "must be > 0 and non-decreasing (mu1 <= mu2 <= mu3 <= mu4)"
    return None


def param(default: Any, range: str, equation: str, source: str, doc: str, **kw: Any) -> Any:
    """A field of :class:`IMPSOParams` with its table row (the name is filled in below)."""
    row = Param("", default, range, equation, source, doc, **kw)
    return field(default=default, metadata={"param": row})


@dataclass(frozen=True)
class IMPSOParams:
    """Every IMPSO setting, validated on construction (``ValueError`` naming the field and the
    value). ``vrs=False, neighbourhood=False`` is standard PSO (eqs. 4-5); ``docs/algorithm.md``
    gives the reading of each equation and the measurement behind each addition."""

    swarm_size: int = param(
        40, "1:1:10000", "N in eqs. 13-14", "paper section 4 (N = 40, 80, 120, 160)",
        "number of particles N",
    )  # fmt: skip
    iterations: int = param(
        100, "0:1:1000000", "Algorithm 1, itr_max", "paper section 4 (100)",
        "the paper protocol's iterations (anytime off) per run (SwarmOptimizer.run) or solve "
        "(IMPSO.solve), 0 = no limit (until the stop condition); anytime: not used (rounds "
        "of 20 iterations between improvements until the stop condition)",
    )  # fmt: skip
    waypoints: int = param(
        10, "1:1:1000", "particle encoding (not in the paper)",
        "measured: 8 best on terrain 1, 12 on terrain 4", "K intermediate waypoints of a "
        "particle's path (raised to the corner count of the roadmap's paths when they need more)",
    )  # fmt: skip
    eta1: float = param(
        2.05, "0:0.05:4", "eqs. 4, 9, 12", "Clerc & Kennedy 2002 (phi = 4.1); Table 1 has 1.5, "
        "with which VRS is a no-op; measured", "personal learning coefficient",
    )  # fmt: skip
    eta2: float = param(
        2.05, "0:0.05:4", "eqs. 4, 10, 12", "Clerc & Kennedy 2002 (phi = 4.1); Table 1 has 1.5, "
        "with which VRS is a no-op; measured", "global learning coefficient",
    )  # fmt: skip
    inertia: float = param(
        0.7298, "0:0.01:2", "eqs. 4, 6-7 (w, w_RF = w RF)",
        "not in the paper; Clerc & Kennedy's constricted chi = 0.7298", "inertia weight w",
    )  # fmt: skip
    p_a: tuple[float, float, float, float] = param(
        (0.2, 0.2, 0.4, 0.2), "4 x 0:0.05:1", "Fig. 2 rings, Table 1 P_a", "paper Table 1",
        "probabilities of drawing a move radius from ring mu1..mu4 (sum 1)", rule=_sums_to_one,
    )  # fmt: skip
    rings: tuple[float, float, float, float] = param(
        (0.05, 0.1, 0.2, 0.35), "4 x 0:0.01:10", "Fig. 2 (mu1..mu4)",
        "not in the paper; mu4 = 0.35 after Table 1's sensor range 0.35; measured",
        "ring radii mu1..mu4 (> 0, non-decreasing), in mean segment lengths of the moved path",
        rule=_increasing,
    )  # fmt: skip
    vrs: bool = param(
        True, "0,1", "eqs. 6-12", "paper 3.2.1",
        "velocity regularized strategy (off: eq. 4 with w, eta1, eta2)",
    )  # fmt: skip
    neighbourhood: bool = param(
        True, "0,1", "eqs. 13-14", "paper 3.2.2",
        "reward and roulette neighbourhood search on the personal bests",
    )  # fmt: skip
    topology: str = param(
        "lbest", "gbest,lbest", "eqs. 4, 6-7 (P_g)",
        "paper: gbest; lbest after Kennedy & Mendes 2002; ablation: gbest +0.8 points on #1",
        "social attractor: the swarm's best (gbest) or the best personal best of the particles "
        "within 2 on a ring (lbest)",
    )  # fmt: skip
    init: str = param(
        "mixed", "uniform,line,mixed", "Step 1 of 3.1 (paper: random)",
        "ablation: uniform +3.6 points on terrain #2", "initial positions: uniform (the "
        "paper), straight line + noise, or mixed (line, noise at several scales, via-point paths)",
    )  # fmt: skip
    init_roadmap: float = param(
        0.5, "0:0.05:1", "addition", "ablation: 0 raises the median gap on #1, #3, #4 by "
        "2.6-15.7 points", "archive paths from a random roadmap, as a share of N (0 = off)",
    )  # fmt: skip
    refine: bool = param(
        True, "0,1", "addition", "ablation: off raises the median gap by 1.3-3.3 points",
        "final refinement of the best paths (shortcuts, chord pulls)",
    )  # fmt: skip
    anytime: bool = param(
        True, "0,1", "addition", "OMPL's optimizing planners (RRT*, BIT*, PRM*) use the whole "
        "time limit; off = the paper's protocol (section 4)", "keep improving after the first "
        "refined path until the stop condition (roadmap growth, new homotopy classes, swarm, "
        "refinement); off: iterations, the refinement, stop",
    )  # fmt: skip
    seed: int | None = param(
        None, "0:1:4294967295", "-", "unset: drawn per swarm from ompl.util.RNG, as OMPL's "
        "planners seed themselves", "seed of the swarm's random generator, every draw's "
        "source (the core without an rng and without a seed uses fresh OS entropy)",
    )  # fmt: skip

    def __post_init__(self) -> None:
        for row in PARAMS:
            object.__setattr__(self, row.name, row.check(getattr(self, row.name)))
        if self.swarm_size * self.waypoints > MAX_SWARM_WAYPOINTS:
            raise ValueError(
                f"IMPSOParams: swarm_size x waypoints must be at most {MAX_SWARM_WAYPOINTS:,} "
                f"(the swarm's memory and work ceiling), got {self.swarm_size} x "
                f"{self.waypoints} = {self.swarm_size * self.waypoints:,}"
            )

    def replace(self, **changes: Any) -> IMPSOParams:
        """A copy with ``changes`` applied (validated); unknown names raise ``ValueError``."""
        for name in changes:
            if name not in BY_NAME:
                raise ValueError(f"IMPSOParams: unknown parameter {name!r}")
        return dataclasses.replace(self, **changes)

    def non_default(self) -> dict[str, Any]:
        """The fields whose value differs from the default (for naming configurations)."""
        return {r.name: getattr(self, r.name) for r in PARAMS if getattr(self, r.name) != r.default}


#: The table: one row per :class:`IMPSOParams` field, in field order.
PARAMS: tuple[Param, ...] = tuple(
    dataclasses.replace(f.metadata["param"], name=f.name) for f in fields(IMPSOParams)
)
BY_NAME: dict[str, Param] = {row.name: row for row in PARAMS}


def markdown_table() -> str:
    """The README's parameter table, generated from :data:`PARAMS`."""

    def text(value: Any) -> str:
        if isinstance(value, bool):
            return "on" if value else "off"
        if isinstance(value, tuple):
            return ", ".join(f"{v:g}" for v in value)
        return "from RNG" if value is None else str(value)

    lines = ["| parameter | default | range | paper | source | meaning |", "|---" * 6 + "|"]
    for r in PARAMS:
        cells = (f"`{r.name}`", text(r.default), f"`{r.range}`", r.equation, r.source, r.doc)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
