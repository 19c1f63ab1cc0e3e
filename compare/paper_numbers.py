"""The numbers Kumar & Sikander (2022) print, as data, each with the table or section it is from.

Transcribed from ``seed/impso_paper.txt`` (section 4 text and Tables 2-5). These are the
paper's own results on the paper's own maps (MATLAB 2020a, Intel Core i5 4.2 GHz): the
project's terrains are reconstructions (``worlds/README.md``), so nothing here is comparable
like-for-like with a measurement of this project; :mod:`compare.paper` prints them next to its
own numbers, labelled as printed.

Access: :func:`printed` ``(terrain, method, quantity, n=None) -> Printed`` (value plus
reference) for every number; the tables below are the raw data. A number the paper does not
print for that cell raises ``KeyError`` naming the cell. Table 2 prints ``NaN`` for RRT's
smoothness: that is stored as ``math.nan`` (printed, but not a number).

The paper's inconsistencies that matter to a reproduction are listed in
:data:`INCONSISTENCIES` (each with both references).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

__all__ = [
    "CLAIMED_IMPROVEMENTS",
    "COMPARATOR_PARAMETERS",
    "INCONSISTENCIES",
    "ITERATIONS",
    "NOT_IN_OMPL",
    "OMPL_COUNTERPART",
    "POPULATION_TABLE",
    "POPULATION_TEXT",
    "RUNS",
    "TABLE2",
    "TABLE2_METHODS",
    "TABLE3",
    "TABLE4",
    "TABLE5",
    "TEXT_CONVERGENCE",
    "Printed",
    "printed",
]

PAPER = "Kumar & Sikander (2022)"


@dataclass(frozen=True)
class Printed:
    """One printed number and where it is printed."""

    value: float
    ref: str


# ---------------------------------------------------------------------------------------------
# Section 4 (protocol).

#: Runs per configuration, "the simulation tests were run 50 times" (section 4, before 4.1).
RUNS = 50
#: "with a maximum of 100 iterations" (section 4, before 4.1).
ITERATIONS = 100
#: Population / number of samples N per terrain as printed in section 4's text (before 4.1):
#: "[N = 40, 80, 120, 160] for terrain #1, [N = 50] for terrain #2 and [N = 15] for
#: terrain #3, and [N = 15] for terrain #4". Also Table 1 for terrain #1.
POPULATION_TEXT: Mapping[int, tuple[int, ...]] = {
    1: (40, 80, 120, 160),
    2: (50,),
    3: (15,),
    4: (15,),
}
#: The population the comparison tables print for the proposed IMPSO: Table 4 (terrain #3)
#: "Population size 80", Table 5 (terrain #4) "Population size 50". Table 3 prints none.
POPULATION_TABLE: Mapping[int, int] = {3: 80, 4: 50}

# ---------------------------------------------------------------------------------------------
# Table 2 (terrain #1).

#: Row order of Table 2 within each N.
TABLE2_METHODS: tuple[str, ...] = (
    "RRT",
    "Dynamic programming",
    "A-star",
    "Dijkstra",
    "PRM",
    "PSO",
    "ABC",
    "ABC-EP",
    "Proposed IMPSO",
)

#: Table 2, "Performance analysis in terms of different performance indices":
#: N -> method -> (path length mean m, processing time mean s, smoothness mean rad).
TABLE2: Mapping[int, Mapping[str, tuple[float, float, float]]] = {
    40: {
        "RRT": (237.52, 59.44, math.nan),
        "Dynamic programming": (197.09, 124.73, 2.7949),
        "A-star": (193.74, 98.65, 2.3746),
        "Dijkstra": (193.74, 104.30, 2.3746),
        "PRM": (174.12, 2.20, 1.6244),
        "PSO": (168.82, 38.41, 1.2027),
        "ABC": (128.81, 34.11, 1.3182),
        "ABC-EP": (124.05, 29.07, 1.1031),
        "Proposed IMPSO": (112.59, 14.07, 0.8391),
    },
    80: {
        "RRT": (255.17, 67.31, math.nan),
        "Dynamic programming": (166.96, 143.81, 2.6718),
        "A-star": (156.63, 110.11, 2.2743),
        "Dijkstra": (156.63, 115.02, 2.2743),
        "PRM": (146.07, 3.53, 1.5702),
        "PSO": (143.48, 41.97, 1.1232),
        "ABC": (130.18, 35.19, 1.3702),
        "ABC-EP": (125.82, 30.20, 1.1488),
        "Proposed IMPSO": (111.14, 17.82, 0.8835),
    },
    120: {
        "RRT": (264.34, 71.85, math.nan),
        "Dynamic programming": (148.04, 160.90, 2.6182),
        "A-star": (139.19, 122.59, 2.1963),
        "Dijkstra": (139.19, 128.67, 2.1963),
        "PRM": (132.38, 5.75, 1.5562),
        "PSO": (128.64, 43.66, 1.1022),
        "ABC": (132.91, 37.90, 1.4290),
        "ABC-EP": (125.99, 31.78, 1.1921),
        "Proposed IMPSO": (107.50, 22.68, 0.8527),
    },
    160: {
        "RRT": (285.10, 80.21, math.nan),
        "Dynamic programming": (139.19, 193.36, 2.5790),
        "A-star": (131.23, 133.61, 2.1005),
        "Dijkstra": (131.23, 141.25, 2.1005),
        "PRM": (121.07, 6.01, 1.5151),
        "PSO": (117.73, 48.98, 1.0918),
        "ABC": (132.91, 41.52, 1.4521),
        "ABC-EP": (127.09, 34.16, 1.2305),
        "Proposed IMPSO": (106.74, 23.97, 0.7739),
    },
}

# ---------------------------------------------------------------------------------------------
# Tables 3-5 (terrains #2-#4). Stop criterion "Target reached" in every row.

#: Table 3 (terrain #2): method -> (path length, convergence iterations).
TABLE3: Mapping[str, tuple[float, float]] = {
    "GA-PSO": (76.94, 90.0),
    "Proposed IMPSO": (72.18, 21.0),
}
#: Table 4 (terrain #3): method -> (population size, path length, runs).
TABLE4: Mapping[str, tuple[float, float, float]] = {
    "Advance PSO": (80.0, 659.8, 20.0),
    "Proposed IMPSO": (80.0, 543.71, 20.0),
}
#: Table 5 (terrain #4): method -> (population size, path length, convergence iterations).
TABLE5: Mapping[str, tuple[float, float, float]] = {
    "FACO": (50.0, 29.3848, 23.0),
    "Proposed IMPSO": (50.0, 27.9647, 19.0),
}
#: Convergence iterations printed only in the text: section 4.3, "the proposed IMPSO takes
#: 17 iterations" on terrain #3 (Fig. 13b); Advance PSO's is not computed there.
TEXT_CONVERGENCE: Mapping[tuple[int, str], Printed] = {
    (3, "Proposed IMPSO"): Printed(17.0, "Sect. 4.3 text (Fig. 13b)"),
}

#: The comparators' parameters as printed (sections 4.2-4.4); none of them is in OMPL.
COMPARATOR_PARAMETERS: Mapping[str, Mapping[str, float]] = {
    "GA-PSO": {
        "eta1": 1.5,
        "eta2": 1.5,
        "w": 0.8,
        "crossover": 0.7,
        "mutation": 0.1,
        "iterations": 100,
    },
    "Advance PSO": {"eta1": 2.0, "eta2": 2.0, "w": 1.3, "population": 80, "iterations": 100},
    "FACO": {"alpha": 1.0, "beta": 18.0, "rho": 0.4, "Q": 1.0, "population": 50, "iterations": 100},
}

#: Improvements (%) the paper claims (abstract, sections 4.3-4.4 and 5), eq. (3), with the two
#: printed numbers they are computed from: name -> (claimed %, conventional, proposed, ref).
#: The paper truncates (not rounds) to two decimals: 6.1866 -> 6.18, 76.667 -> 76.66.
CLAIMED_IMPROVEMENTS: Mapping[str, tuple[float, float, float, str]] = {
    "length vs GA-PSO": (6.18, 76.94, 72.18, "Sect. 5; Table 3"),
    "length vs Advance PSO": (17.59, 659.8, 543.71, "Abstract, Sect. 4.3, 5; Table 4"),
    "length vs FACO": (4.83, 29.3848, 27.9647, "Sect. 4.4, 5; Table 5"),
    "convergence vs GA-PSO": (76.66, 90.0, 21.0, "Abstract, Sect. 5; Table 3"),
    "convergence vs FACO": (17.39, 23.0, 19.0, "Sect. 4.4, 5; Table 5"),
}

#: Planners of the paper that OMPL has (paper name -> ``ompl.geometric`` name).
OMPL_COUNTERPART: Mapping[str, str] = {"PRM": "PRM", "RRT": "RRT"}
#: The paper's comparators OMPL lacks: shown as printed numbers only.
NOT_IN_OMPL: tuple[str, ...] = (
    "Dynamic programming",
    "A-star",
    "Dijkstra",
    "PSO",
    "ABC",
    "ABC-EP",
    "GA-PSO",
    "Advance PSO",
    "FACO",
)

#: Where the paper contradicts itself on something a reproduction needs.
INCONSISTENCIES: tuple[str, ...] = (
    "Terrain #3 population: section 4's text says N = 15; Table 4 prints population 80 for "
    "the proposed IMPSO (80 is also Advance PSO's population, Sect. 4.3). compare.paper runs "
    "both.",
    "Terrain #4 population: section 4's text says N = 15; Table 5 prints population 50 for "
    "the proposed IMPSO (50 is also FACO's population, Sect. 4.4). compare.paper runs both.",
    "Terrain #4 start/goal: Sect. 4.4 repeats terrain #3's (340, 380) -> (10, 10), outside a "
    "20 x 20 map; the reconstruction uses (1, 1) -> (19, 19) (worlds/terrain4.toml).",
    "Terrain #1, N = 160, IMPSO processing time: Sect. 4.1's text says 23.07 s, Table 2 "
    "prints 23.97 s (the data here use Table 2).",
    "Smoothness, eq. (2): the '× 180' inside the arccos is a misprint; the values are read as "
    "the sum of turning angles in radians (Sect. 2.1 says radians, 0 to pi).",
    "Table 2 prints RRT's smoothness as NaN for every N.",
)


# ---------------------------------------------------------------------------------------------
# Access.

_QUANTITIES = ("length", "time", "smoothness", "convergence", "population", "runs")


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
    cell = f"terrain #{terrain}, {method!r}, {quantity}" + (f", N = {n}" if n else "")
    if terrain == 1:
        columns = {"length": 0, "time": 1, "smoothness": 2}
        if n not in TABLE2 or method not in TABLE2[n] or quantity not in columns:
            raise KeyError(f"{PAPER} prints no number for {cell}")
        return Printed(TABLE2[n][method][columns[quantity]], f"Table 2, N = {n}")
    if (terrain, method) in TEXT_CONVERGENCE and quantity == "convergence":
        return TEXT_CONVERGENCE[(terrain, method)]
    table, ref, columns = {
        2: (TABLE3, "Table 3", {"length": 0, "convergence": 1}),
        3: (TABLE4, "Table 4", {"population": 0, "length": 1, "runs": 2}),
        4: (TABLE5, "Table 5", {"population": 0, "length": 1, "convergence": 2}),
    }[terrain]
    if method not in table or quantity not in columns:
        raise KeyError(f"{PAPER} prints no number for {cell}")
    return Printed(table[method][columns[quantity]], ref)
