"""Ablation of IMPSO: each module off in turn, on the four reconstructed terrains.

The variants (:data:`VARIANTS`; the report's first table lists them) are the full IMPSO, it
with one module off (VRS, the neighbourhood search, the hypocycloid smoother, each addition
beyond the paper of :data:`ADDITIONS`) or with the paper's coefficients, the paper-only IMPSO
and its variants, and standard PSO. Each runs ``--runs`` times per terrain with the same
per-run seeds (common random numbers, so runs pair up across variants).

Written to ``--out`` (:mod:`compare.study`): ``ablation.md`` (per terrain, median [IQR] tables;
one verdict per claim of the paper from a paired sign test over all terrains), ``ablation.db``,
``logs/``, ``runs.csv``. IMPSO's runs are seeded and iteration-bound, so everything but the
times is the same whatever ``--jobs`` or cluster, and on every machine.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from compare import study
from compare.options import at_least
from compare.sweep import Experiment
from impso_ompl.planner import label_value

FloatArray = NDArray[np.float64]
#: terrain -> variant key -> per-run arrays
Data = Mapping[int, Mapping[str, dict[str, FloatArray]]]

#: Significance level of the verdicts (one-sided sign test).
ALPHA = 0.05

#: The paper's coefficients (Table 1: eta = 3 <= 4, so RF = 1), against IMPSO's default
#: Clerc & Kennedy's 2.05 / 2.05 (phi = 4.1: RF = 0.7298).
PAPER_ETA: Mapping[str, float] = {"eta1": 1.5, "eta2": 1.5}
CLERC: Mapping[str, float] = {"eta1": 2.05, "eta2": 2.05}

#: The additions beyond the paper: (row label, parameter, the value that switches it off --
#: the paper's reading -- and what that means).
ADDITIONS: tuple[tuple[str, str, Any, str], ...] = (
    ("lbest", "topology", "gbest", "topology = gbest (the paper's P_g)"),
    ("init", "init", "uniform", "init = uniform (the paper's random start)"),
    ("roadmap", "init_roadmap", 0.0, "init_roadmap = 0 (no roadmap seeding)"),
    ("refine", "refine", False, "local refinement off"),
)
#: Every addition switched off (the "paper IMPSO").
ADDITIONS_OFF: Mapping[str, Any] = {name: off for _label, name, off, _what in ADDITIONS}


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
    from impso_ompl.swarm.params import IMPSOParams

    defaults = IMPSOParams()
    eta = f"eta {defaults.eta1:g}/{defaults.eta2:g}"
    paper = {**ADDITIONS_OFF, **PAPER_ETA}
    clerc = {**ADDITIONS_OFF, **CLERC}
    return (
        Variant("IMPSO", f"full IMPSO, every default ({eta}), smoothed", {}),
        Variant("IMPSO -VRS", "velocity regularized strategy off (eqs. 4-5)", {"vrs": False}),
        Variant("IMPSO -nbhd", "neighbourhood search off (eqs. 13-14)", {"neighbourhood": False}),
        Variant(
            "IMPSO -hypocycloid", "the full IMPSO's raw path (no smoothing)", {}, False, "IMPSO"
        ),
        *(
            Variant(f"IMPSO -{label}", f"addition off: {what}", {name: off})
            for label, name, off, what in ADDITIONS
        ),
        Variant("IMPSO eta 1.5", "eta1 = eta2 = 1.5 (the paper's Table 1; RF = 1)", PAPER_ETA),
        Variant("IMPSO eta 1.5 -VRS", "eta 1.5, VRS off", {**PAPER_ETA, "vrs": False}),
        Variant("paper IMPSO", "every addition off, eta 1.5 (Table 1)", paper),
        Variant("paper IMPSO -VRS", "paper IMPSO, VRS off", {**paper, "vrs": False}),
        Variant(
            "paper IMPSO -nbhd", "paper IMPSO, neighbourhood off", {**paper, "neighbourhood": False}
        ),
        Variant("paper IMPSO eta 2.05", "paper IMPSO with eta 2.05", clerc),
        Variant(
            "paper IMPSO eta 2.05 -VRS",
            "paper IMPSO with eta 2.05, VRS off",
            {**clerc, "vrs": False},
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

    Ties are left out by the caller. 1.0 when there are no untied pairs (C(0, 0) / 2^0).
    """
    n = wins + losses
    if wins < 0 or losses < 0:
        raise ValueError(f"sign_test: counts must be >= 0, got {wins}, {losses}")
    return math.fsum(math.comb(n, k) for k in range(wins, n + 1)) / 2.0**n


@dataclasses.dataclass(frozen=True)
class Comparison:
    """A paired comparison of one metric between two variants (lower is better).

    Attributes:
        n: paired runs.
        median_a, median_b: medians of the finite values of each variant.
        wins: pairs where A is lower; losses: where B is lower; ties are dropped.
        p_better: one-sided sign-test p-value that A is lower; p_worse: that B is lower.
    """

    n: int
    median_a: float
    median_b: float
    wins: int
    losses: int
    p_better: float
    p_worse: float

    @property
    def pairs(self) -> int:
        return self.wins + self.losses


def compare_paired(a: FloatArray, b: FloatArray) -> Comparison:
    """Compare paired (n,) arrays where lower is better; NaN is a failure (worse than any
    number; two failures tie); equal values tie."""
    if a.shape != b.shape:
        raise ValueError(f"compare_paired: shapes differ, {a.shape} vs {b.shape}")
    fa = np.where(np.isnan(a), np.inf, a)
    fb = np.where(np.isnan(b), np.inf, b)
    wins = int(np.sum(fa < fb))  # inf < inf is false: two failures tie
    losses = int(np.sum(fb < fa))
    p_better, p_worse = sign_test(wins, losses), sign_test(losses, wins)
    return Comparison(a.size, study.median(a), study.median(b), wins, losses, p_better, p_worse)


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
            ("IMPSO eta 1.5", "IMPSO eta 1.5 -VRS"),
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
    ("IMPSO's default coefficients vs eta 1.5, full IMPSO", "IMPSO", "IMPSO eta 1.5"),
    ("eta 1.5 (paper) vs 2.05 (Clerc), paper IMPSO", "paper IMPSO", "paper IMPSO eta 2.05"),
)


# ---------------------------------------------------------------------------------------------
# Tables and verdicts.


def variant_runs(v: Variant, runs: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    """The per-run arrays of :func:`compare.study.planner_runs` plus the ``final_*`` fields:
    the smoothed path's when ``v.smoothed``, else the raw path's."""
    prefix = "" if v.smoothed else "raw_"
    return {
        **runs,
        "final_length": runs["smoothed_length" if v.smoothed else "raw_length"],
        "final_gap_percent": runs[f"{prefix}gap_percent"],
        "final_turning_angle_max": runs[f"{prefix}turning_angle_max"],
        "final_turning_angle_sum": runs[f"{prefix}turning_angle_sum"],
    }


#: Columns of a terrain table after variant and success: (header, field, decimals).
_COLUMNS = (
    ("final length", "final_length", 2),
    ("raw length", "raw_length", 2),
    ("gap % to L* (final)", "final_gap_percent", 2),
    ("time s", "time", 3),
    ("conv. it.", "convergence_iteration", 0),
    ("max turn rad (final)", "final_turning_angle_max", 3),
    ("turn sum rad (final)", "final_turning_angle_sum", 3),
)


def _terrain_table(per_variant: Mapping[str, dict[str, FloatArray]]) -> str:
    rows = []
    for v in VARIANTS:
        r = per_variant.get(v.key)
        if r is None:
            rows.append([v.key, *([study.DASH] * (len(_COLUMNS) + 1))])
            continue
        cells = [study.iqr_cell(r[field], d) for _h, field, d in _COLUMNS]
        rows.append([v.key, study.success_cell(r["solved"]), *cells])
    return study.markdown_table(("variant", "success", *(h for h, _f, _d in _COLUMNS)), rows)


def _paired(data: Data, a: str, b: str, metric: str) -> Comparison | None:
    """Variants ``a`` and ``b`` compared in ``metric``, pooled over the terrains (None when a
    terrain lacks either)."""
    if not data or any(a not in runs or b not in runs for runs in data.values()):
        return None
    pooled = [np.concatenate([runs[key][metric] for runs in data.values()]) for key in (a, b)]
    return compare_paired(*pooled)


def _fmt_p(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-4 else "<1e-4"


def _comparison_text(a: str, b: str, unit: str, c: Comparison) -> str:
    if c.pairs == 0:
        return (
            f"{a} and {b} are identical in all {c.n} paired runs (median {c.median_a:.3g} {unit}): "
            "the change has no effect here"
        )
    return (
        f"{a} {c.median_a:.3g} vs {b} {c.median_b:.3g} {unit} (medians; {a} lower in "
        f"{c.wins}, higher in {c.losses} of {c.pairs} untied pairs, sign test p = "
        f"{_fmt_p(c.p_better)})"
    )


def _guard_text(data: Data, claim: Claim, a_key: str, b_key: str) -> tuple[bool, str]:
    """(the guard metric got significantly worse with the module, its text)."""
    g = _paired(data, a_key, b_key, claim.guard) if claim.guard else None
    if g is None:
        return False, ""
    if g.p_worse < ALPHA:
        how = f"significantly worse with the module, p = {_fmt_p(g.p_worse)}"
    elif g.p_better < ALPHA:
        how = f"significantly better with the module, p = {_fmt_p(g.p_better)}"
    else:
        how = "no significant difference"
    text = f"; {claim.guard} (medians) {g.median_a:.4g} vs {g.median_b:.4g}: {how}"
    return g.p_worse < ALPHA, text


def _claim_line(data: Data, claim: Claim) -> str:
    parts, verdicts = [], []
    for a_key, b_key in claim.pairs:
        c = _paired(data, a_key, b_key, claim.metric)
        if c is None:
            continue
        worse_guard, guard_text = _guard_text(data, claim, a_key, b_key)
        if c.p_better < ALPHA and c.median_a <= c.median_b and not worse_guard:
            word = "SUPPORTED"
        else:
            word = "CONTRADICTED" if c.p_worse < ALPHA else "NOT SUPPORTED"
        verdicts.append(word)
        comparison = _comparison_text(a_key, b_key, claim.unit, c)
        parts.append(f"{word} for {a_key} vs {b_key}: {comparison}{guard_text}")
    if not parts:
        return f"- **{claim.name}**: not measured (variants missing)."
    if all(v == "SUPPORTED" for v in verdicts):
        overall = "supported"
    else:
        overall = "partly supported" if "SUPPORTED" in verdicts else "not supported"
    joined = "; ".join(parts)
    return f"- **{claim.name}**: {overall} by this measurement ({claim.metric}). {joined}."


def claim_verdicts(data: Data) -> list[str]:
    """One verdict line per claim (pooled over the terrains in ``data``, pairs by run), then
    the comparisons without a claim."""
    lines = [_claim_line(data, claim) for claim in CLAIMS]
    for label, key_a, key_b in EXTRA_COMPARISONS:
        texts = [
            _comparison_text(key_a, key_b, unit, c)
            for metric, unit in (("final_gap_percent", "% gap"), ("convergence_iteration", "it."))
            if (c := _paired(data, key_a, key_b, metric)) is not None
        ]
        if texts:
            lines.append(f"- {label} (no claim in the paper): " + "; ".join(texts) + ".")
    return lines


# ---------------------------------------------------------------------------------------------
# The report.

_CELLS_TEXT = (
    "Cells: median [25th, 75th percentile] over runs; lengths, gaps and turns over runs with "
    "an exact solution; *final* = the hypocycloid-smoothed path, or the raw path for "
    "variants without smoothing (IMPSO -hypocycloid, standard PSO); gap = 100 (length - L* "
    "lower) / L* lower against the map's exact optimum; time = OMPL's solve time (seconds, "
    "smoothing excluded); conv. it. = `convergence_iteration()` (first iteration after which "
    "the best cost stays within 0.1 % of its final value)."
)
_VERDICT_TEXT = (
    f"A claim is *supported* when the variant with the module is better in the claim's "
    f"metric (one-sided exact sign test over paired runs, p < {ALPHA}; a failed run counts "
    f"as worse than any success) and, where a guard metric is named, not significantly "
    f"worse in it; *contradicted* when it is significantly worse."
)


def _variants_table() -> str:
    rows = []
    for v in VARIANTS:
        params = ", ".join(f"{k}={label_value(val)}" for k, val in v.params.items()) or study.DASH
        final = ("smoothed" if v.smoothed else "raw") + (
            f" (runs of {v.runs_of})" if v.runs_of else ""
        )
        rows.append([v.key, v.what, params, final])
    return study.markdown_table(
        ("variant", "what", "parameters (besides N, iterations)", "final path"), rows
    )


def report(s: study.Study, data: Data) -> str:
    """The markdown report of one ablation run."""
    a = s.args
    lines = [
        *s.header(),
        f"Protocol: {a.runs} runs per variant and terrain, N = {a.swarm_size}, {a.iterations} "
        f"iterations (time limit {a.impso_time:g} s), seed {a.seed}; run i of every variant "
        "uses the same seed (paired runs).  ",
        "IMPSO's defaults (`IMPSOParams`; a variant changes only what its row says): "
        f"{study.impso_defaults_text()}.",
        "",
        _CELLS_TEXT,
        "",
        "## Variants",
        "",
        _variants_table(),
        "",
        "## Verdicts (pooled over the terrains, paired by terrain and run)",
        "",
        _VERDICT_TEXT,
        "",
        *claim_verdicts(data),
        "",
    ]
    for t in s.args.terrains:
        info = s.infos[t][1]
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
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# Entry point.


def _options(parser: Any) -> None:
    parser.add_argument("--swarm-size", type=at_least(1), help="IMPSO's N (default 40; quick 10)")


SPEC = study.Spec(
    name="ablation",
    title="Ablation of IMPSO on the reconstructed terrains",
    description="IMPSO with each module off in turn, standard PSO, and the paper's vs "
    "Clerc's coefficients, on the four reconstructed terrains; median [IQR] tables and "
    "one verdict per claim of the paper.",
    defaults={"runs": 50, "iterations": 100, "swarm_size": 40},
    quick={"runs": 2, "iterations": 10, "swarm_size": 10},
    options=_options,
)


def run(s: study.Study) -> str:
    """Every variant on every terrain; the report."""
    base = {"swarm_size": s.args.swarm_size, "iterations": s.args.iterations, **study.PROTOCOL}
    texts = {
        v.key: "IMPSO:" + ",".join(f"{k}={label_value(x)}" for k, x in {**base, **v.params}.items())
        for v in VARIANTS
        if v.runs_of is None
    }
    names = {v.key: study.impso_name({**base, **v.params}) for v in VARIANTS if v.key in texts}
    if len(set(names.values())) != len(names):
        raise RuntimeError(f"ablation: two variants have the same planner name: {names}")
    settings = s.settings(s.args.impso_time)
    s.sweep([Experiment(*s.infos[t], tuple(texts.values()), settings) for t in s.args.terrains])
    by_name = s.database()
    data: dict[int, dict[str, dict[str, FloatArray]]] = {}
    for t in s.args.terrains:
        planners = by_name.get(s.infos[t][1].name, {})
        s.complete(planners, names.values(), f"terrain{t}")
        data[t] = {
            v.key: variant_runs(v, planners[source])
            for v in VARIANTS
            if (source := names[v.runs_of or v.key]) in planners
        }
    s.write_csv(by_name, {})
    return report(s, data)


def main(argv: Sequence[str] | None = None) -> int:
    return study.main(SPEC, run, argv)


if __name__ == "__main__":
    sys.exit(main())
