"""Ablation of IMPSO: each module off in turn, on the four reconstructed terrains.

    python -m compare.ablation [--runs 50] [--iterations 100] [--swarm-size 40] [--out DIR]
                               [--seed 1] [--jobs 1] [--quick] [--terrains 1,2,3,4]
                               [--impso-time 10]

Variants (:data:`VARIANTS`), each run ``--runs`` times per terrain with the same per-run seeds
(common random numbers, so runs pair up across variants):

* the full IMPSO (every default of ``IMPSOParams``) and the full IMPSO with one module off:
  the velocity regularized strategy (VRS, eqs. 6-12), the neighbourhood search (eqs. 13-14),
  the hypocycloid smoother (section 3.2.3: the same runs, measured before smoothing), and
  each addition beyond the paper that has a switch (:data:`SWITCHES`: those of
  :data:`KNOWN_SWITCHES`, e.g. ``topology`` -> the paper's ``gbest``, ``init`` -> the
  paper's ``uniform``, ``init_roadmap`` -> 0, ``refine`` off, plus every other boolean
  addition of the parameter table, switched off);
* the full IMPSO with the other coefficient set (:data:`ALT_ETAS`: the paper's eta1 = eta2 =
  1.5 of Table 1, RF = 1, or Clerc's 2.05 / 2.05, RF = 0.7298, whichever is not the
  default), with and without VRS;
* the paper-only IMPSO (every switchable addition off, eta 1.5 / 1.5), it without VRS or
  without the neighbourhood search, it with eta 2.05 (with and without VRS); standard PSO
  (VRS, neighbourhood search, additions and smoothing all off: eqs. 4-5 only).

Written to ``--out`` (default ``results/ablation``): ``ablation.md`` (per terrain: success rate
and median [IQR] of the final and raw length, gap to the map's exact optimum, time,
convergence iteration, largest and summed turning angle; then one verdict line per claim of
the paper, from a paired sign test over all terrains), ``ablation.db`` (OMPL's benchmark
database), ``logs/`` and ``runs.csv``.

Every IMPSO run is seeded from ``--seed`` and the run index and stops after a fixed number of
iterations (more only while it has no feasible path, with ``persist``, up to
``--impso-time``), so everything but the times is the same whatever ``--jobs`` is and on
every machine; ``--jobs J`` runs the (terrain, variant) parts in J processes.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from compare.benchdb import build_database
from compare.paper import (
    DASH,
    IMPSO_CAP,
    PROTOCOL,
    QUICK_IMPSO_CAP,
    add_impso_time,
    csv_rows,
    impso_defaults_text,
    impso_name,
    load_average,
    machine_line,
    markdown_table,
    parse_terrains,
    read_groups,
    settings_or_error,
    terrain_infos,
    write_runs_csv,
)
from compare.parts import Part, run_parts

FloatArray = NDArray[np.float64]

__all__ = [
    "ADDITIONS_OFF",
    "ALT_ETAS",
    "CLAIMS",
    "KNOWN_SWITCHES",
    "SWITCHES",
    "VARIANTS",
    "Claim",
    "Comparison",
    "Variant",
    "compare_paired",
    "sign_test",
]

DEFAULTS = {"runs": 50, "iterations": 100, "swarm_size": 40}
QUICK = {"runs": 2, "iterations": 10, "swarm_size": 10}
#: Significance level of the verdicts (one-sided sign test).
ALPHA = 0.05

#: Clerc & Kennedy's coefficients (phi = 4.1: RF = 0.7298), against the paper's 1.5 / 1.5.
CLERC: Mapping[str, float] = {"eta1": 2.05, "eta2": 2.05}
#: The paper's coefficients (Table 1: eta = 3 <= 4, so RF = 1).
PAPER_ETA: Mapping[str, float] = {"eta1": 1.5, "eta2": 1.5}
#: (label, meaning, coefficients) of the two sets compared.
ETA_SETS: tuple[tuple[str, str, Mapping[str, float]], ...] = (
    ("eta 1.5", "eta1 = eta2 = 1.5 (the paper's Table 1; RF = 1)", PAPER_ETA),
    ("eta 2.05", "eta1 = eta2 = 2.05 (Clerc & Kennedy; RF = 0.7298)", CLERC),
)


def _default_eta() -> dict[str, float]:
    from impso_ompl.swarm.params import IMPSOParams

    defaults = IMPSOParams()
    return {"eta1": defaults.eta1, "eta2": defaults.eta2}


DEFAULT_ETA = _default_eta()
#: The coefficient sets other than IMPSO's default (run as variants of the full IMPSO).
ALT_ETAS = tuple(entry for entry in ETA_SETS if dict(entry[2]) != DEFAULT_ETA)

#: The additions beyond the paper with a switch, and the value that switches each off (the
#: paper's reading where it has one). Boolean additions of ``IMPSOParams.PARAMS`` (equation
#: "addition") not listed here are switched off with False automatically; entries whose
#: field no longer exists are left out (:data:`SKIPPED_SWITCHES`).
KNOWN_SWITCHES: Mapping[str, tuple[Any, str]] = {
    "topology": ("gbest", "topology = gbest (the paper's P_g)"),
    "init": ("uniform", "init = uniform (the paper's random start)"),
    "init_roadmap": (0.0, "init_roadmap = 0 (no roadmap seeding)"),
    "refine": (False, "local refinement off"),
}


def _addition_switches() -> tuple[dict[str, tuple[Any, str]], tuple[str, ...]]:
    from impso_ompl.swarm.params import PARAMS

    fields = {spec.name: spec for spec in PARAMS}
    switches = {k: v for k, v in KNOWN_SWITCHES.items() if k in fields}
    for spec in PARAMS:
        if (
            isinstance(spec.default, bool)
            and spec.default
            and spec.equation.startswith("addition")
            and spec.name not in switches
            and spec.name not in PROTOCOL  # the protocol, not a module
        ):
            switches[spec.name] = (False, f"{spec.name} off")
    return switches, tuple(k for k in KNOWN_SWITCHES if k not in fields)


SWITCHES, SKIPPED_SWITCHES = _addition_switches()

#: Every switchable addition switched off (the "paper IMPSO").
ADDITIONS_OFF: Mapping[str, Any] = {name: off for name, (off, _label) in SWITCHES.items()}


@dataclasses.dataclass(frozen=True)
class Variant:
    """One configuration of the ablation.

    Attributes:
        key: short name (row label).
        what: what is switched off or changed.
        params: IMPSO parameters differing from the defaults (N and iterations come from the
            command line).
        smoothed: whether the final path is the hypocycloid-smoothed one (else the raw one).
        runs_of: key of the variant whose runs are reused (no new runs), or None.
    """

    key: str
    what: str
    params: Mapping[str, Any]
    smoothed: bool = True
    runs_of: str | None = None


def _variants() -> tuple[Variant, ...]:
    def short(name: str) -> str:
        labels = {"topology": "lbest", "init_roadmap": "roadmap"}
        return labels.get(name, name)

    eta = f"eta {DEFAULT_ETA['eta1']:g}/{DEFAULT_ETA['eta2']:g}"
    paper = {**ADDITIONS_OFF, **PAPER_ETA}
    return (
        Variant("IMPSO", f"full IMPSO, every default ({eta}), smoothed", {}),
        Variant("IMPSO -VRS", "velocity regularized strategy off (eqs. 4-5)", {"vrs": False}),
        Variant("IMPSO -nbhd", "neighbourhood search off (eqs. 13-14)", {"neighbourhood": False}),
        Variant(
            "IMPSO -hypocycloid", "the full IMPSO's raw path (no smoothing)", {}, False, "IMPSO"
        ),
        *(
            Variant(f"IMPSO -{short(name)}", f"addition off: {label}", {name: off})
            for name, (off, label) in SWITCHES.items()
        ),
        *(
            variant
            for label, what, coefficients in ALT_ETAS
            for variant in (
                Variant(f"IMPSO {label}", what, dict(coefficients)),
                Variant(f"IMPSO {label} -VRS", f"{label}, VRS off", {**coefficients, "vrs": False}),
            )
        ),
        Variant("paper IMPSO", "every switchable addition off, eta 1.5 (Table 1)", paper),
        Variant("paper IMPSO -VRS", "paper IMPSO, VRS off", {**paper, "vrs": False}),
        Variant(
            "paper IMPSO -nbhd", "paper IMPSO, neighbourhood off", {**paper, "neighbourhood": False}
        ),
        Variant("paper IMPSO eta 2.05", "paper IMPSO with eta 2.05", {**ADDITIONS_OFF, **CLERC}),
        Variant(
            "paper IMPSO eta 2.05 -VRS",
            "paper IMPSO with eta 2.05, VRS off",
            {**ADDITIONS_OFF, **CLERC, "vrs": False},
        ),
        Variant(
            "standard PSO",
            "everything off: eqs. 4-5 (eta 1.5, w as IMPSO), additions off, raw path",
            {**paper, "vrs": False, "neighbourhood": False},
            False,
        ),
    )


VARIANTS: tuple[Variant, ...] = _variants()


# ---------------------------------------------------------------------------------------------
# Paired comparisons.


def sign_test(wins: int, losses: int) -> float:
    """One-sided exact sign test: P(X >= wins) for X ~ Binomial(wins + losses, 1/2).

    Ties are left out by the caller. 1.0 when there are no untied pairs.
    """
    n = wins + losses
    if wins < 0 or losses < 0:
        raise ValueError(f"sign_test: counts must be >= 0, got {wins}, {losses}")
    if n == 0:
        return 1.0
    return math.fsum(math.comb(n, k) for k in range(wins, n + 1)) / 2.0**n


@dataclasses.dataclass(frozen=True)
class Comparison:
    """A paired comparison of one metric between two variants (lower is better).

    Attributes:
        median_a, median_b: medians of the finite values of each variant.
        wins: pairs where A is lower; losses: where B is lower; ties are dropped.
        p_better: one-sided sign-test p-value that A is lower; p_worse: that B is lower.
    """

    median_a: float
    median_b: float
    wins: int
    losses: int
    p_better: float
    p_worse: float

    @property
    def pairs(self) -> int:
        return self.wins + self.losses


def _median(values: FloatArray) -> float:
    finite = values[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else math.nan


def compare_paired(a: FloatArray, b: FloatArray, tol: float = 0.0) -> Comparison:
    """Compare paired (n,) arrays where lower is better; NaN is a failure (worse than any
    number; two failures tie); differences within ``tol`` (absolute) tie."""
    if a.shape != b.shape:
        raise ValueError(f"compare_paired: shapes differ, {a.shape} vs {b.shape}")
    fa = np.where(np.isnan(a), np.inf, a)
    fb = np.where(np.isnan(b), np.inf, b)
    wins = int(np.sum(fa < fb - tol))  # inf - tol stays inf: two failures tie
    losses = int(np.sum(fb < fa - tol))
    return Comparison(
        _median(a), _median(b), wins, losses, sign_test(wins, losses), sign_test(losses, wins)
    )


@dataclasses.dataclass(frozen=True)
class Claim:
    """A claim of the paper and how it is measured.

    Attributes:
        name: the claim, as the paper states it.
        metric: field of the per-run arrays compared (lower is better).
        unit: for the verdict text.
        pairs: (with the module, without it) variant keys, per context.
        guard: a second metric that must not get significantly worse (or None).
    """

    name: str
    metric: str
    unit: str
    pairs: tuple[tuple[str, str], ...]
    guard: str | None = None


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "VRS balances exploration and exploitation -> faster convergence (Sect. 3.2.1)",
        "convergence_iteration",
        "it.",
        (
            ("IMPSO", "IMPSO -VRS"),
            *((f"IMPSO {label}", f"IMPSO {label} -VRS") for label, _w, _c in ALT_ETAS),
            ("paper IMPSO", "paper IMPSO -VRS"),
            ("paper IMPSO eta 2.05", "paper IMPSO eta 2.05 -VRS"),
        ),
        guard="final_gap_percent",
    ),
    Claim(
        "neighbourhood search avoids premature convergence -> shorter paths (Sect. 3.2.2)",
        "final_gap_percent",
        "% gap",
        (("IMPSO", "IMPSO -nbhd"), ("paper IMPSO", "paper IMPSO -nbhd")),
    ),
    Claim(
        "hypocycloid smoothing removes sharp turns -> smaller largest turning angle (Sect. 3.2.3)",
        "final_turning_angle_max",
        "rad",
        (("IMPSO", "IMPSO -hypocycloid"),),
        guard="final_length",
    ),
    Claim(
        "IMPSO outperforms standard PSO in path length (Sect. 3.2, 5)",
        "final_gap_percent",
        "% gap",
        (("IMPSO", "standard PSO"), ("paper IMPSO", "standard PSO")),
    ),
)

#: Comparisons without a claim of the paper (reported, no verdict).
EXTRA_COMPARISONS: tuple[tuple[str, str, str], ...] = (
    *(
        (f"IMPSO's default coefficients vs {label}, full IMPSO", "IMPSO", f"IMPSO {label}")
        for label, _what, _c in ALT_ETAS
    ),
    ("eta 1.5 (paper) vs 2.05 (Clerc), paper IMPSO", "paper IMPSO", "paper IMPSO eta 2.05"),
)


# ---------------------------------------------------------------------------------------------
# Per-variant arrays.


def variant_runs(v: Variant, runs: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    """The per-run arrays of ``compare.paper.planner_runs`` plus the ``final_*`` fields: the
    smoothed path's when ``v.smoothed``, else the raw path's."""
    out = dict(runs)
    prefix = "" if v.smoothed else "raw_"
    out["final_length"] = runs["smoothed_length" if v.smoothed else "raw_length"]
    out["final_gap_percent"] = runs[f"{prefix}gap_percent"]
    out["final_turning_angle_max"] = runs[f"{prefix}turning_angle_max"]
    out["final_turning_angle_sum"] = runs[f"{prefix}turning_angle_sum"]
    return out


def _iqr_cell(values: FloatArray, digits: int) -> str:
    finite = values[np.isfinite(values)]
    if not finite.size:
        return DASH
    q1, med, q3 = np.percentile(finite, [25, 50, 75])
    return f"{med:.{digits}f} [{q1:.{digits}f}, {q3:.{digits}f}]"


_HEADER = (
    "variant",
    "success",
    "final length",
    "raw length",
    "gap % to L* (final)",
    "time s",
    "conv. it.",
    "max turn rad (final)",
    "turn sum rad (final)",
)


def _terrain_table(per_variant: Mapping[str, dict[str, FloatArray]]) -> str:
    rows = []
    for v in VARIANTS:
        r = per_variant.get(v.key)
        if r is None:
            rows.append([v.key, *([DASH] * (len(_HEADER) - 1))])
            continue
        solved = r["solved"]
        rows.append(
            [
                v.key,
                f"{solved.mean():.2f} ({int(solved.sum())}/{solved.size})",
                _iqr_cell(r["final_length"], 2),
                _iqr_cell(r["raw_length"], 2),
                _iqr_cell(r["final_gap_percent"], 2),
                _iqr_cell(r["time"], 3),
                _iqr_cell(r["convergence_iteration"], 0),
                _iqr_cell(r["final_turning_angle_max"], 3),
                _iqr_cell(r["final_turning_angle_sum"], 3),
            ]
        )
    return markdown_table(_HEADER, rows)


def _pooled(
    data: Mapping[int, Mapping[str, dict[str, FloatArray]]], key: str, metric: str
) -> FloatArray | None:
    parts = []
    for per_variant in data.values():
        if key not in per_variant:
            return None
        parts.append(per_variant[key][metric])
    return np.concatenate(parts) if parts else None


def _fmt_p(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-4 else "<1e-4"


def _comparison_text(a: str, b: str, unit: str, c: Comparison, n: int) -> str:
    if c.pairs == 0:
        return (
            f"{a} and {b} are identical in all {n} paired runs (median {c.median_a:.3g} {unit}): "
            "the change has no effect here"
        )
    return (
        f"{a} {c.median_a:.3g} vs {b} {c.median_b:.3g} {unit} (medians; {a} lower in "
        f"{c.wins}, higher in {c.losses} of {c.pairs} untied pairs, sign test p = "
        f"{_fmt_p(c.p_better)})"
    )


def claim_verdicts(data: Mapping[int, Mapping[str, dict[str, FloatArray]]]) -> list[str]:
    """One verdict line per claim (pooled over the terrains in ``data``, pairs by run)."""
    lines = []
    for claim in CLAIMS:
        parts = []
        verdicts = []
        for with_key, without_key in claim.pairs:
            a = _pooled(data, with_key, claim.metric)
            b = _pooled(data, without_key, claim.metric)
            if a is None or b is None or a.shape != b.shape:
                continue
            c = compare_paired(a, b)
            supported = c.p_better < ALPHA and c.median_a <= c.median_b
            contradicted = c.p_worse < ALPHA
            guard_text = ""
            if claim.guard is not None:
                ga = _pooled(data, with_key, claim.guard)
                gb = _pooled(data, without_key, claim.guard)
                if ga is not None and gb is not None and ga.shape == gb.shape:
                    g = compare_paired(ga, gb)
                    if g.p_worse < ALPHA:
                        supported = False
                        how = f"significantly worse with the module, p = {_fmt_p(g.p_worse)}"
                    elif g.p_better < ALPHA:
                        how = f"significantly better with the module, p = {_fmt_p(g.p_better)}"
                    else:
                        how = "no significant difference"
                    guard_text = (
                        f"; {claim.guard} (medians) {g.median_a:.4g} vs {g.median_b:.4g}: {how}"
                    )
            word = (
                "SUPPORTED" if supported else ("CONTRADICTED" if contradicted else "NOT SUPPORTED")
            )
            verdicts.append(word)
            parts.append(
                f"{word} for {with_key} vs {without_key}: "
                + _comparison_text(with_key, without_key, claim.unit, c, a.size)
                + guard_text
            )
        if not parts:
            lines.append(f"- **{claim.name}**: not measured (variants missing).")
            continue
        overall = (
            "supported"
            if all(v == "SUPPORTED" for v in verdicts)
            else ("partly supported" if "SUPPORTED" in verdicts else "not supported")
        )
        lines.append(
            f"- **{claim.name}**: {overall} by this measurement ({claim.metric}). "
            + "; ".join(parts)
            + "."
        )
    for label, key_a, key_b in EXTRA_COMPARISONS:
        texts = []
        for metric, unit in (("final_gap_percent", "% gap"), ("convergence_iteration", "it.")):
            a = _pooled(data, key_a, metric)
            b = _pooled(data, key_b, metric)
            if a is None or b is None or a.shape != b.shape:
                continue
            texts.append(_comparison_text(key_a, key_b, unit, compare_paired(a, b), a.size))
        if texts:
            lines.append(f"- {label} (no claim in the paper): " + "; ".join(texts) + ".")
    return lines


# ---------------------------------------------------------------------------------------------
# Entry point.


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m compare.ablation",
        description="IMPSO with each module off in turn, standard PSO, and the paper's vs "
        "Clerc's coefficients, on the four reconstructed terrains; median [IQR] tables and "
        "one verdict per claim of the paper.",
    )
    parser.add_argument("--runs", type=int, help="runs per variant and terrain (default 50)")
    parser.add_argument("--iterations", type=int, help="IMPSO iterations (default 100)")
    parser.add_argument("--swarm-size", type=int, help="IMPSO's N (default 40)")
    parser.add_argument("--out", type=Path, default=Path("results/ablation"), metavar="DIR")
    parser.add_argument("--seed", type=int, default=1, help="seed (default 1)")
    parser.add_argument(
        "--jobs", type=int, default=1, metavar="J", help="worker processes (0 = this process)"
    )
    parser.add_argument("--quick", action="store_true", help="2 runs, 10 iterations, N = 10")
    parser.add_argument("--terrains", default="1,2,3,4", help="terrains (default 1,2,3,4)")
    add_impso_time(parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    base = QUICK if args.quick else DEFAULTS
    runs = args.runs if args.runs is not None else base["runs"]
    iterations = args.iterations if args.iterations is not None else base["iterations"]
    swarm = args.swarm_size if args.swarm_size is not None else base["swarm_size"]
    if iterations < 1:
        parser.error(f"--iterations: must be >= 1, got {iterations}")
    if swarm < 1:
        parser.error(f"--swarm-size: must be >= 1, got {swarm}")
    if args.jobs < 0:
        parser.error(f"--jobs: must be >= 0, got {args.jobs}")
    terrains = parse_terrains(parser, args.terrains)
    cap = (
        args.impso_time
        if args.impso_time is not None
        else (QUICK_IMPSO_CAP if args.quick else IMPSO_CAP)
    )
    if not (math.isfinite(cap) and cap > 0):
        parser.error(f"--impso-time: must be a positive number of seconds, got {cap}")
    settings = settings_or_error(parser, runs, cap, args.seed)
    if args.jobs == 0:
        from ompl import util as ou

        ou.RNG.setSeed(args.seed)
        ou.setLogLevel(ou.LOG_WARN)

    started = time.monotonic()
    load_before = load_average()
    out: Path = args.out
    logs_dir = out / "logs"
    logs_dir.mkdir(parents=True, exist_ok=True)
    infos = terrain_infos(terrains)

    names: dict[str, str] = {}
    texts: dict[str, str] = {}
    for v in VARIANTS:
        if v.runs_of is not None:
            continue
        params = {"swarm_size": swarm, "iterations": iterations, **PROTOCOL, **v.params}
        names[v.key] = impso_name(params)
        texts[v.key] = "IMPSO:" + ",".join(f"{k}={_param_text(val)}" for k, val in params.items())
    if len(set(names.values())) != len(names):
        raise RuntimeError(f"ablation: two variants have the same planner name: {names}")
    parts = [
        Part(
            infos[t][1],
            (texts[key],),
            settings,
            str(logs_dir / f"terrain{t}__{key.replace(' ', '_')}.log"),
        )
        for t in terrains
        for key in texts
    ]
    failures = run_parts(parts, args.jobs, out / "parts")
    logs = [Path(p.log) for p in parts if Path(p.log).is_file()]
    if not logs:
        print("error: no part produced results", file=sys.stderr)
        return 1
    db = build_database(out / "ablation.db", logs)
    by_name = read_groups(db, {info.name: info for _w, info in infos.values()})
    data: dict[int, dict[str, dict[str, FloatArray]]] = {}
    for t in terrains:
        planners = by_name.get(infos[t][1].name, {})
        data[t] = {}
        for v in VARIANTS:
            source = names.get(v.runs_of or v.key)
            if source not in planners:
                continue
            count = planners[source]["solved"].size
            if count != runs:  # e.g. the code changed the defaults (hence the names) mid-run
                if v.runs_of is None:
                    failures.append(
                        f"terrain{t}: {source}: expected {runs} runs, the database has {count}; "
                        f"variant {v.key!r} left out"
                    )
                continue
            data[t][v.key] = variant_runs(v, planners[source])
    write_runs_csv(out / "runs.csv", csv_rows(by_name, {}))

    command = "python -m compare.ablation " + " ".join(sys.argv[1:] if argv is None else argv)
    lines = [
        "# Ablation of IMPSO on the reconstructed terrains (`compare.ablation`)",
        "",
        f"Command: `{command.strip()}`  ",
        machine_line(load_before),
        f"Date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; wall time "
        f"{time.monotonic() - started:.0f} s.  ",
        f"Protocol: {runs} runs per variant and terrain, N = {swarm}, {iterations} iterations "
        f"(time limit {cap:g} s), "
        f"seed {args.seed}; run i of every variant uses the same seed (paired runs).  ",
        f"IMPSO's defaults (`IMPSOParams`; a variant changes only what its row says): "
        f"{impso_defaults_text()}.",
        "",
        "Cells: median [25th, 75th percentile] over runs; lengths, gaps and turns over runs with "
        "an exact solution; *final* = the hypocycloid-smoothed path, or the raw path for "
        "variants without smoothing (IMPSO -hypocycloid, standard PSO); gap = 100 (length - L* "
        "lower) / L* lower against the map's exact optimum; time = OMPL's solve time (seconds, "
        "smoothing excluded); conv. it. = `convergence_iteration()` (first iteration after which "
        "the best cost stays within 0.1 % of its final value).",
        "",
        "## Variants",
        "",
        markdown_table(
            ("variant", "what", "parameters (besides N, iterations)", "final path"),
            [
                [
                    v.key,
                    v.what,
                    ", ".join(f"{k}={_param_text(val)}" for k, val in v.params.items()) or DASH,
                    ("smoothed" if v.smoothed else "raw")
                    + (f" (runs of {v.runs_of})" if v.runs_of else ""),
                ]
                for v in VARIANTS
            ],
        ),
        "",
        _held_text(),
        "",
        "## Verdicts (pooled over the terrains, paired by terrain and run)",
        "",
        f"A claim is *supported* when the variant with the module is better in the claim's "
        f"metric (one-sided exact sign test over paired runs, p < {ALPHA}; a failed run counts "
        f"as worse than any success) and, where a guard metric is named, not significantly "
        f"worse in it; *contradicted* when it is significantly worse.",
        "",
        *claim_verdicts(data),
        "",
    ]
    for t in terrains:
        info = infos[t][1]
        lines += [
            f"## Terrain #{t} (`worlds/terrain{t}.toml`, reconstructed; "
            f"{info.optimal_lower:.4f} <= L* <= {info.optimal_upper:.4f})",
            "",
            _terrain_table(data[t]),
            "",
        ]
    lines += [
        "## Files",
        "",
        "- `ablation.db`: OMPL benchmark database (`compare.benchdb`); `logs/`: OMPL's logs; "
        "`runs.csv`: one row per run (planner = IMPSO configuration name).",
    ]
    if failures:
        lines += ["", "## Failed parts", "", *[f"- {text}" for text in failures]]
    text = "\n".join(lines) + "\n"
    (out / "ablation.md").write_text(text, encoding="utf-8")
    print(text)
    print(f"wrote {out / 'ablation.md'}, {db}, {out / 'runs.csv'}", file=sys.stderr)
    if failures:
        print(f"FAILED: {len(failures)} part(s)", file=sys.stderr)
        return 1
    return 0


def _held_text() -> str:
    """Which additions stay at their defaults in every variant (no off value), and which
    known switches the parameters no longer have."""
    from impso_ompl.swarm.params import PARAMS

    held = [
        f"{spec.name}={_param_text(spec.default)}"
        for spec in PARAMS
        if spec.equation.startswith("addition")
        and spec.name not in SWITCHES
        and spec.name not in PROTOCOL
    ]
    text = (
        "Additions without an off value, held at their defaults in every variant: "
        + (", ".join(held) if held else "none")
        + "."
    )
    if SKIPPED_SWITCHES:
        text += (
            f" Known switches missing from IMPSOParams (not run): {', '.join(SKIPPED_SWITCHES)}."
        )
    return text


def _param_text(value: Any) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


if __name__ == "__main__":
    sys.exit(main())
