"""IMPSO parameters: one validated, frozen dataclass and one table describing every field.

Paper values (Kumar & Sikander 2022, Table 1 and section 4) are cited with the equation they
enter; every default the paper does not give is stated with the reason for the choice (see
``docs/algorithm.md``). The :data:`PARAMS` table (name, default, OMPL-style range, equation,
source, doc) is what the OMPL adapter and the scripts read; the dataclass validates values.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, fields
from typing import Any

#: Choices of the string-valued parameters.
INIT_CHOICES = ("uniform", "line", "mixed")
BOUNDARY_CHOICES = ("clip", "reflect")
RING_UNIT_CHOICES = ("segment", "diagonal", "absolute")
VIOLATION_CHOICES = ("inside", "penetration")
TOPOLOGY_CHOICES = ("gbest", "lbest")


@dataclass(frozen=True)
class ParamSpec:
    """One row of the parameter table.

    Attributes:
        name: field name in :class:`IMPSOParams` (and ``setX``/``getX`` in the planner).
        default: default value.
        range: OMPL-style ``"lo:step:hi"`` for numbers, ``"a,b,c"`` for choices, ``"0,1"``
            for switches; tuples say their length.
        equation: the paper equation(s) the value enters, or ``"addition"``.
        source: where the default comes from (paper table, literature, measurement).
        doc: one-line meaning, with the unit.
    """

    name: str
    default: object
    range: str
    equation: str
    source: str
    doc: str


@dataclass(frozen=True)
class IMPSOParams:
    """Every IMPSO setting. Validated on construction: a bad value raises ``ValueError``
    naming the field and the value. ``vrs=False, neighbourhood=False`` is standard PSO
    (eqs. 4-5); the additions beyond the paper each have their own switch.
    """

    # --- the contract / the paper (section 3, Table 1) ---
    swarm_size: int = 40
    iterations: int = 100
    waypoints: int = 10
    eta1: float = 2.05
    eta2: float = 2.05
    inertia: float = 0.7298
    p_a: tuple[float, float, float, float] = (0.2, 0.2, 0.4, 0.2)
    rings: tuple[float, float, float, float] = (0.05, 0.1, 0.2, 0.35)
    vrs: bool = True
    neighbourhood: bool = True
    # --- readings and additions (each switchable; docs/algorithm.md says why) ---
    waypoints_auto: bool = True
    topology: str = "lbest"
    lbest_radius: int = 2
    violation: str = "penetration"
    reward_ref: str = "gbest"
    ring_unit: str = "segment"
    ring_adapt: bool = True
    neighbour_trials: float = 1.0
    init: str = "mixed"
    init_oversample: int = 4
    init_roadmap: float = 0.5
    roadmap_samples: int = 600
    roadmap_role: str = "archive"
    v_init: float = 0.0
    v_clamp: float = 0.0
    boundary: str = "clip"
    refine: bool = True
    refine_screen: int = 16
    screen_sweeps: int = 3
    refine_top: int = 4
    refine_sweeps: int = 40
    persist: bool = True

    def __post_init__(self) -> None:
        _validate(self)

    def replace(self, **changes: Any) -> IMPSOParams:
        """A copy with ``changes`` applied (validated); unknown names raise ``ValueError``."""
        known = {f.name for f in fields(self)}
        for name in changes:
            if name not in known:
                raise ValueError(f"IMPSOParams: unknown parameter {name!r}")
        return dataclasses.replace(self, **changes)

    def non_default(self) -> dict[str, object]:
        """The fields whose value differs from the default (for naming configurations)."""
        base = IMPSOParams()
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if getattr(self, f.name) != getattr(base, f.name)
        }


def _fail(name: str, value: object, why: str) -> ValueError:
    return ValueError(f"IMPSOParams.{name}: {why}, got {value!r}")


def _check_int(name: str, value: object, lo: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(name, value, "must be an int")
    if value < lo:
        raise _fail(name, value, f"must be >= {lo}")


def _check_float(
    name: str, value: object, lo: float, hi: float = math.inf, *, open_lo: bool = False
) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(name, value, "must be a number")
    if not math.isfinite(value):
        raise _fail(name, value, "must be finite")
    if value < lo or (open_lo and value == lo) or value > hi:
        bracket = "(" if open_lo else "["
        raise _fail(name, value, f"must lie in {bracket}{lo}, {hi}]")


def _check_tuple4(name: str, value: object) -> tuple[float, ...]:
    if not isinstance(value, (tuple, list)) or len(value) != 4:
        raise _fail(name, value, "must be a tuple of 4 numbers")
    for k, item in enumerate(value):
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise _fail(f"{name}[{k}]", item, "must be a number")
        if not math.isfinite(item):
            raise _fail(f"{name}[{k}]", item, "must be finite")
    return tuple(float(v) for v in value)


def _validate(p: IMPSOParams) -> None:
    _check_int("swarm_size", p.swarm_size, 1)
    _check_int("iterations", p.iterations, 0)
    _check_int("waypoints", p.waypoints, 1)
    _check_float("eta1", p.eta1, 0.0)
    _check_float("eta2", p.eta2, 0.0)
    _check_float("inertia", p.inertia, 0.0, 2.0)
    p_a = _check_tuple4("p_a", p.p_a)
    for k, v in enumerate(p_a):
        if v < 0.0:
            raise _fail(f"p_a[{k}]", v, "must be >= 0")
    if abs(sum(p_a) - 1.0) > 1e-9:
        raise _fail("p_a", p.p_a, f"must sum to 1 (sums to {sum(p_a)!r})")
    rings = _check_tuple4("rings", p.rings)
    for k, v in enumerate(rings):
        if v <= 0.0:
            raise _fail(f"rings[{k}]", v, "must be > 0")
    if any(b < a for a, b in itertools.pairwise(rings)):
        raise _fail("rings", p.rings, "must be non-decreasing (mu1 <= mu2 <= mu3 <= mu4)")
    if p.reward_ref not in ("gbest", "worst"):
        raise _fail("reward_ref", p.reward_ref, "must be one of gbest, worst")
    if p.roadmap_role not in ("particles", "archive"):
        raise _fail("roadmap_role", p.roadmap_role, "must be one of particles, archive")
    for name in ("vrs", "neighbourhood", "ring_adapt", "refine", "waypoints_auto", "persist"):
        if not isinstance(getattr(p, name), bool):
            raise _fail(name, getattr(p, name), "must be a bool")
    for name, choices in (
        ("ring_unit", RING_UNIT_CHOICES),
        ("init", INIT_CHOICES),
        ("boundary", BOUNDARY_CHOICES),
        ("violation", VIOLATION_CHOICES),
        ("topology", TOPOLOGY_CHOICES),
    ):
        if getattr(p, name) not in choices:
            raise _fail(name, getattr(p, name), f"must be one of {', '.join(choices)}")
    _check_int("lbest_radius", p.lbest_radius, 1)
    _check_float("neighbour_trials", p.neighbour_trials, 0.0, 10.0)
    _check_int("init_oversample", p.init_oversample, 1)
    _check_float("init_roadmap", p.init_roadmap, 0.0, 1.0)
    _check_int("roadmap_samples", p.roadmap_samples, 1)
    _check_float("v_init", p.v_init, 0.0, 1.0)
    _check_float("v_clamp", p.v_clamp, 0.0, 1.0)
    _check_int("refine_screen", p.refine_screen, 0)
    _check_int("screen_sweeps", p.screen_sweeps, 0)
    _check_int("refine_top", p.refine_top, 1)
    _check_int("refine_sweeps", p.refine_sweeps, 0)


_D = IMPSOParams()

#: One row per :class:`IMPSOParams` field, in field order.
PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "swarm_size",
        _D.swarm_size,
        "1:1:1000",
        "N in eqs. 13-14",
        "paper section 4 (N = 40, 80, 120, 160)",
        "number of particles N",
    ),
    ParamSpec(
        "iterations",
        _D.iterations,
        "0:1:10000",
        "Algorithm 1, itr_max",
        "paper section 4 (100 iterations)",
        "swarm iterations per solve (SwarmOptimizer.run / one IMPSO.solve call); 0 = no "
        "limit: iterate until the stop condition fires (OMPL: the ptc), the same in the core "
        "(run(should_stop), which refuses 0 without one) and the adapter",
    ),
    ParamSpec(
        "waypoints",
        _D.waypoints,
        "1:1:100",
        "particle encoding (not in paper)",
        "measured (compare/tune_swarm.py)",
        "K intermediate waypoints per particle path",
    ),
    ParamSpec(
        "waypoints_auto",
        _D.waypoints_auto,
        "0,1",
        "addition",
        "measured",
        "raise K at initialisation to the corner count of the roadmap's paths",
    ),
    ParamSpec(
        "eta1",
        _D.eta1,
        "0.:0.05:4.",
        "eqs. 4, 9, 12",
        "Clerc & Kennedy 2002 (phi = 4.1); paper Table 1 has 1.5, with which VRS is a no-op; "
        "measured",
        "personal learning coefficient",
    ),
    ParamSpec(
        "eta2",
        _D.eta2,
        "0.:0.05:4.",
        "eqs. 4, 10, 12",
        "Clerc & Kennedy 2002 (phi = 4.1); paper Table 1 has 1.5, with which VRS is a no-op; "
        "measured",
        "global learning coefficient",
    ),
    ParamSpec(
        "inertia",
        _D.inertia,
        "0.:0.01:2.",
        "eqs. 4, 6-7 (w, w_RF = w RF)",
        "not in paper; Clerc & Kennedy 2002 constricted value chi = 0.7298 (w_RF = w RF)",
        "inertia weight w",
    ),
    ParamSpec(
        "p_a",
        _D.p_a,
        "4 x 0.:0.05:1., sum 1",
        "Fig. 2 rings, Table 1 P_a",
        "paper Table 1",
        "probability of drawing a radius from ring mu1..mu4",
    ),
    ParamSpec(
        "rings",
        _D.rings,
        "4 x 0.:0.01:10., non-decreasing",
        "Fig. 2 (mu1..mu4)",
        "not in paper; mu4 = 0.35 after Table 1 'sensor range 0.35'; measured",
        "ring radii mu1..mu4 in units of ring_unit",
    ),
    ParamSpec(
        "vrs",
        _D.vrs,
        "0,1",
        "eqs. 6-12",
        "paper 3.2.1",
        "velocity regularized strategy (off: eqs. 4-5 with w, eta1, eta2)",
    ),
    ParamSpec(
        "neighbourhood",
        _D.neighbourhood,
        "0,1",
        "eqs. 13-14",
        "paper 3.2.2",
        "reward/roulette neighbourhood search on personal bests",
    ),
    ParamSpec(
        "topology",
        _D.topology,
        ",".join(TOPOLOGY_CHOICES),
        "eqs. 4, 6-7 (P_g)",
        "paper: gbest; lbest ring after Kennedy & Mendes 2002; measured",
        "social attractor: the swarm's best (gbest) or the best personal best among "
        "the particles within lbest_radius on a ring (lbest)",
    ),
    ParamSpec(
        "lbest_radius",
        _D.lbest_radius,
        "1:1:100",
        "addition",
        "measured",
        "ring neighbours on each side in the lbest topology",
    ),
    ParamSpec(
        "violation",
        _D.violation,
        ",".join(VIOLATION_CHOICES),
        "addition (fitness)",
        "measured",
        "graded violation of a colliding segment: length inside the grown "
        "rectangle, or its penetration depth (shortest separating translation); read by "
        "PathObjective.from_checker, not by the optimizer",
    ),
    ParamSpec(
        "reward_ref",
        _D.reward_ref,
        "gbest,worst",
        "eq. 13 (cf)",
        "lead's reading: gbest; alternative measured",
        "reference fitness cf of the "
        "reward: gbest's (far = worse particles searched more) or the worst's (better "
        "particles searched more, as ABC onlookers)",
    ),
    ParamSpec(
        "ring_unit",
        _D.ring_unit,
        ",".join(RING_UNIT_CHOICES),
        "addition",
        "measured",
        "rings scale: mean segment length of the path, workspace diagonal, or absolute state units",
    ),
    ParamSpec(
        "ring_adapt",
        _D.ring_adapt,
        "0,1",
        "addition",
        "1/5-success rule (Rechenberg)",
        "shrink the rings when neighbour moves stop being accepted, grow when they are",
    ),
    ParamSpec(
        "neighbour_trials",
        _D.neighbour_trials,
        "0.:0.05:10.",
        "eq. 14 (roulette draws)",
        "measured",
        "roulette draws per iteration as a multiple of N",
    ),
    ParamSpec(
        "init",
        _D.init,
        ",".join(INIT_CHOICES),
        "Step 1 of 3.1 (paper: random)",
        "measured",
        "initial positions: uniform random (paper), straight line + noise, "
        "or mixed (line, noise at several scales, random via-point paths)",
    ),
    ParamSpec(
        "init_oversample",
        _D.init_oversample,
        "1:1:64",
        "addition",
        "measured",
        "draw this many times N initial paths and keep the N best (1 = off)",
    ),
    ParamSpec(
        "init_roadmap",
        _D.init_roadmap,
        "0.:0.05:1.",
        "addition",
        "measured",
        "share of particles seeded from random feasible roadmap paths (0 = off)",
    ),
    ParamSpec(
        "roadmap_samples",
        _D.roadmap_samples,
        "1:1:10000",
        "addition",
        "measured",
        "random states drawn for the seeding roadmap (doubled once if disconnected; "
        "persistence rounds double it further)",
    ),
    ParamSpec(
        "roadmap_role",
        _D.roadmap_role,
        "particles,archive",
        "addition",
        "measured",
        "roadmap paths join the swarm, or wait in an archive for the final refinement",
    ),
    ParamSpec(
        "v_init",
        _D.v_init,
        "0.:0.01:1.",
        "Step 1 of 3.1",
        "measured",
        "initial speed bound, fraction of the bounds' extent per axis",
    ),
    ParamSpec(
        "v_clamp",
        _D.v_clamp,
        "0.:0.01:1.",
        "3.1 ([-v_max, v_max] clamp)",
        "measured",
        "velocity clamp, fraction of the bounds' extent per axis (0 = off)",
    ),
    ParamSpec(
        "boundary",
        _D.boundary,
        ",".join(BOUNDARY_CHOICES),
        "3.2.1 (keep inside bounds)",
        "stated choice",
        "clip (velocity component zeroed) or reflect (component negated)",
    ),
    ParamSpec(
        "refine",
        _D.refine,
        "0,1",
        "addition",
        "measured",
        "local refinement of the best personal bests (shortcuts, chord pulls)",
    ),
    ParamSpec(
        "refine_screen",
        _D.refine_screen,
        "0:1:1000",
        "addition",
        "measured",
        "distinct best personal bests screened by the final refinement (with the "
        "archive's paths): shortcut and screen_sweeps pull sweeps each",
    ),
    ParamSpec(
        "screen_sweeps",
        _D.screen_sweeps,
        "0:1:100",
        "addition",
        "measured",
        "pull sweeps of the screening stage",
    ),
    ParamSpec(
        "refine_top",
        _D.refine_top,
        "1:1:64",
        "addition",
        "measured",
        "screened paths (shortest first) refined to convergence",
    ),
    ParamSpec(
        "refine_sweeps",
        _D.refine_sweeps,
        "0:1:1000",
        "addition",
        "measured",
        "maximum sweeps of the refinement",
    ),
    ParamSpec(
        "persist",
        _D.persist,
        "0,1",
        "addition",
        "OMPL planners search until solved or ptc; measured on hold-out worlds",
        "when the iterations end without a feasible path: grow the roadmap (doubling, "
        "bounded), re-seed the worst particles from its paths and iterate more, until a "
        "path is feasible or the stop condition fires",
    ),
)

_BY_NAME = {spec.name: spec for spec in PARAMS}
if set(_BY_NAME) != {f.name for f in fields(IMPSOParams)}:  # pragma: no cover - a coding slip
    raise RuntimeError("params.PARAMS and IMPSOParams disagree on the field names")
PARAMS = tuple(_BY_NAME[f.name] for f in fields(IMPSOParams))
