"""The numbers Kumar & Sikander (2022) print: ``paper_numbers.toml`` (beside this module) read once.

The data file holds every printed number with the table or section it is from (its comments
quote the paper). They are the paper's results on the paper's own maps, never comparable
like-for-like with a measurement on this project's reconstructed terrains; :mod:`compare.paper`
prints them next to its own numbers, labelled as printed.

:func:`printed` ``(terrain, method, quantity, n=None) -> Printed`` (value plus reference) looks
up any number; a number the paper does not print raises ``KeyError`` naming the cell. The
constants are the pieces :mod:`compare.paper` lays its tables out by; :data:`DATA` is the
whole file as read.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

PAPER = "Kumar & Sikander (2022)"
DATA: dict[str, Any] = tomllib.loads(
    Path(__file__).with_name("paper_numbers.toml").read_text(encoding="utf-8")
)


#: Runs per configuration and iteration budget of section 4.
RUNS: int = DATA["protocol"]["runs"]
ITERATIONS: int = DATA["protocol"]["iterations"]
#: terrain -> the N of section 4's text; terrain -> the N Tables 4 and 5 print.
POPULATION_TEXT = {int(t): tuple(ns) for t, ns in DATA["population"]["text"].items()}
POPULATION_TABLE = {int(t): n for t, n in DATA["population"]["table"].items()}
#: Table 2's methods, in the table's order (the same in every N block).
TABLE2_METHODS: tuple[str, ...] = tuple(DATA["table2"]["rows"][f"N{POPULATION_TEXT[1][0]}"])
#: The paper's planners that OMPL has (paper name -> ``ompl.geometric`` name).
OMPL_COUNTERPART: Mapping[str, str] = DATA["ompl"]["counterpart"]
INCONSISTENCIES: tuple[str, ...] = tuple(DATA["inconsistencies"]["items"])

_QUANTITIES = ("length", "time", "smoothness", "convergence", "population", "runs")


@dataclasses.dataclass(frozen=True)
class Printed:
    """One printed number and where it is printed."""

    value: float
    ref: str


def printed(terrain: int, method: str, quantity: str, n: int | None = None) -> Printed:
    """The number the paper prints for ``method``'s ``quantity`` on ``terrain``.

    Args:
        terrain: 1..4.
        method: the paper's method name (``"Proposed IMPSO"``, ``"PRM"``, ``"GA-PSO"``, ...).
        quantity: ``length`` (m), ``time`` (s), ``smoothness`` (rad), ``convergence``
            (iterations), ``population`` or ``runs``.
        n: terrain #1 only: the N of Table 2 (40, 80, 120, 160).

    Raises:
        KeyError: the paper prints no such number (the message names the cell).
        ValueError: unknown ``quantity`` or ``terrain``.
    """
    if quantity not in _QUANTITIES:
        raise ValueError(f"printed: quantity must be one of {_QUANTITIES}, got {quantity!r}")
    if terrain not in (1, 2, 3, 4):
        raise ValueError(f"printed: terrain must be 1..4, got {terrain!r}")
    for text in DATA["text"]:
        if (text["terrain"], text["method"], text["quantity"]) == (terrain, method, quantity):
            return Printed(float(text["value"]), text["ref"])
    table = DATA[f"table{terrain + 1}"]
    rows = table["rows"].get(f"N{n}", {}) if terrain == 1 else table["rows"]
    if method in rows and quantity in table["columns"]:
        value = rows[method][table["columns"].index(quantity)]
        return Printed(float(value), table["ref"] + (f", N = {n}" if terrain == 1 else ""))
    cell = f"terrain #{terrain}, {method!r}, {quantity}" + (f", N = {n}" if n else "")
    raise KeyError(f"{PAPER} prints no number for {cell}")
