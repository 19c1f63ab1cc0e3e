"""Pure, vectorised IMPSO operators over swarm arrays.

Shapes: ``N`` particles, ``K`` waypoints, ``D`` state dimensions; positions and velocities
are ``(N, K, D)``; per-particle quantities ``(N,)``. Every random draw comes from a
``numpy.random.Generator`` passed in. Equation numbers refer to Kumar & Sikander (2022);
``docs/algorithm.md`` gives the reading of each.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


def clip(a: FloatArray, lo: ArrayLike, hi: ArrayLike) -> FloatArray:
    """``np.clip(a, lo, hi)`` (for ``lo <= hi``) without ``np.clip``'s per-call overhead."""
    return np.minimum(np.maximum(a, lo), hi)


def norms(a: FloatArray) -> FloatArray:
    """Euclidean norms over the last axis (``np.linalg.norm(a, axis=-1)``, with less overhead)."""
    return np.sqrt(np.einsum("...i,...i->...", a, a))


# ----------------------------------------------------------------------------------------
# Velocity regularized strategy (eqs. 4-12)
# ----------------------------------------------------------------------------------------


def constriction_factor(eta: float) -> float:
    """Regularized factor RF of eq. (11) by Clerc's constriction rule (kappa = 1).

    ``chi = 2 / |2 - phi - sqrt(phi^2 - 4 phi)|`` for ``phi > 4`` and 1 otherwise (where eq.
    (11)'s root is imaginary and the modulus of the complex value is 1).

    Args:
        eta: ``eta1 + eta2`` (eq. 12), >= 0.

    Returns:
        RF; 1 for the paper's eta = 3, 0.7298 for eta = 4.1.
    """
    if not (math.isfinite(eta) and eta >= 0.0):
        raise ValueError(f"constriction_factor: eta must be finite and >= 0, got {eta!r}")
    if eta <= 4.0:
        return 1.0
    return 2.0 / abs(2.0 - eta - math.sqrt(eta * eta - 4.0 * eta))


def vrs_coefficients(inertia: float, eta1: float, eta2: float) -> tuple[float, float, float]:
    """``(w_RF, C1, C2) = (w RF, RF eta1, RF eta2)`` (eqs. 6-7, 9-10) with RF of eq. (11)."""
    rf = constriction_factor(eta1 + eta2)
    return inertia * rf, rf * eta1, rf * eta2


def velocity(
    v: FloatArray,
    x: ArrayLike,
    pbest: FloatArray,
    gbest: FloatArray,
    w: float,
    c1: float,
    c2: float,
    r1: FloatArray,
    r2: FloatArray,
) -> FloatArray:
    """PSO velocity ``w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)`` (eq. 4; eqs. 6-7 with x
    replaced by x_max or x_min).

    Args:
        v, pbest, r1, r2: (N, K, D); ``r1``, ``r2`` uniform in [0, 1).
        x: (N, K, D) positions, or anything broadcasting to it (a bound of shape (D,)).
        gbest: (K, D) or (N, K, D).
        w, c1, c2: inertia and acceleration coefficients.

    Returns:
        (N, K, D) new velocity.
    """
    return w * v + c1 * r1 * (pbest - x) + c2 * r2 * (gbest - x)


def vrs_clamp(v: FloatArray, v_at_max: FloatArray, v_at_min: FloatArray) -> FloatArray:
    """Clamp of eq. (8): ``v`` into ``[min(v_at_max, v_at_min), max(v_at_max, v_at_min)]``.

    ``v_at_max``/``v_at_min`` are eqs. (6)/(7): the velocity the particle would get at the
    upper/lower position bound with the same random draws. All arrays broadcast together.
    """
    return clip(v, np.minimum(v_at_max, v_at_min), np.maximum(v_at_max, v_at_min))


def vrs_velocity(
    v: FloatArray,
    x: FloatArray,
    pbest: FloatArray,
    gbest: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    w_rf: float,
    c1: float,
    c2: float,
    r1: FloatArray,
    r2: FloatArray,
) -> FloatArray:
    """Regularized velocity: eq. (4) with (w_RF, C1, C2), clamped by eqs. (6)-(8).

    Note: the velocity is affine and non-increasing in the position, so for ``x`` inside
    ``[lower, upper]`` the clamp is inactive; it acts only on positions outside the bounds.
    """
    v_new = velocity(v, x, pbest, gbest, w_rf, c1, c2, r1, r2)
    v_at_max = velocity(v, upper, pbest, gbest, w_rf, c1, c2, r1, r2)
    v_at_min = velocity(v, lower, pbest, gbest, w_rf, c1, c2, r1, r2)
    return vrs_clamp(v_new, v_at_max, v_at_min)


def keep_in_bounds(
    x: FloatArray, v: FloatArray, lower: FloatArray, upper: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Bring positions back into ``[lower, upper]`` after eq. (5): a component outside is set
    on the bound it crossed and its velocity zeroed (an absorbing wall).

    Args:
        x, v: (N, K, D) positions and velocities.
        lower, upper: (D,) bounds.

    Returns:
        ``(x, v)`` new arrays, ``lower <= x <= upper``.
    """
    out = (x < lower) | (x > upper)
    return clip(x, lower, upper), np.where(out, 0.0, v)


# ----------------------------------------------------------------------------------------
# Feasibility-first order
# ----------------------------------------------------------------------------------------


def better(
    cost_a: FloatArray, viol_a: FloatArray, cost_b: FloatArray, viol_b: FloatArray
) -> BoolArray:
    """Feasibility-first "a strictly better than b", elementwise.

    Feasible (violation 0) beats infeasible; two infeasible compare by violation; two
    feasible by cost.
    """
    fa = viol_a <= 0.0
    fb = viol_b <= 0.0
    return (fa & ~fb) | (fa & fb & (cost_a < cost_b)) | (~fa & ~fb & (viol_a < viol_b))


def order_key(cost: FloatArray, viol: FloatArray) -> tuple[FloatArray, BoolArray]:
    """Keys for ``np.lexsort`` (last key primary): infeasible flag, then cost or violation."""
    infeasible = viol > 0.0
    return np.where(infeasible, viol, cost), infeasible


def best_index(cost: FloatArray, viol: FloatArray) -> int:
    """Index of the best entry in feasibility-first order (first one on ties)."""
    return int(np.lexsort(order_key(cost, viol))[0])


def ring_best(cost: FloatArray, viol: FloatArray, radius: int) -> IntArray:
    """(N,) index of the best (feasibility first) among particles ``i - radius .. i + radius``
    (indices mod N): the lbest ring topology. Ties go to the lowest offset."""
    n = cost.shape[0]
    fit = scalar_fitness(cost, viol)
    offsets = np.arange(-radius, radius + 1)
    idx = (np.arange(n)[:, None] + offsets[None, :]) % n  # (N, 2r+1)
    return idx[np.arange(n), np.argmin(fit[idx], axis=1)]


def scalar_fitness(cost: FloatArray, viol: FloatArray) -> FloatArray:
    """One number per particle that orders exactly as :func:`better` does.

    ``F = cost`` when feasible, ``F = c_max + violation`` when not, with ``c_max`` the
    largest feasible cost present (0 when there is none): every infeasible value exceeds
    every feasible one, and infeasible values order by violation. Used for the reward of
    eq. (13), which needs a magnitude, not only an order.
    """
    feasible = viol <= 0.0
    c_max = float(np.max(cost[feasible])) if feasible.any() else 0.0
    return np.where(feasible, cost, c_max + viol)


# ----------------------------------------------------------------------------------------
# Neighbourhood search (eqs. 13-14, Fig. 2 rings, Table 1 P_a)
# ----------------------------------------------------------------------------------------


def reward(fitness: FloatArray, f_ref: float) -> FloatArray:
    """Eq. (13): ``beta_i = |f_i - f_ref| / (N (N - 1))`` (``N (N - 1)`` read as 1 for N = 1)."""
    n = fitness.shape[0]
    return np.abs(fitness - f_ref) / max(n * (n - 1), 1)


def utilisation_probability(beta: FloatArray) -> FloatArray:
    """Eq. (14): ``Prob_i = beta_i / sum(beta)``; uniform when every reward is 0."""
    total = float(np.sum(beta))
    if not total > 0.0 or not math.isfinite(total):
        return np.full(beta.shape[0], 1.0 / beta.shape[0])
    return beta / total


def roulette(prob: FloatArray, n_draws: int, rng: np.random.Generator) -> IntArray:
    """Roulette-wheel selection with replacement: ``n_draws`` indices with probability ``prob``."""
    cdf = np.cumsum(prob)
    u = rng.random(n_draws) * cdf[-1]
    return np.minimum(np.searchsorted(cdf, u, side="right"), prob.shape[0] - 1).astype(np.int64)


def ring_radii(
    rings: ArrayLike, p_a: ArrayLike, n: int, rng: np.random.Generator
) -> tuple[FloatArray, IntArray]:
    """Radii drawn from the four sensor rings of Fig. 2.

    Ring ``j`` is chosen with probability ``p_a[j]``; the radius is uniform in the annulus
    ``[mu_{j-1}, mu_j]`` (``mu_0 = 0``), in the rings' unit.

    Returns:
        ``(radius (n,), ring index (n,))``.
    """
    mu = np.asarray(rings, dtype=np.float64)
    inner = np.concatenate(([0.0], mu[:-1]))
    j = roulette(np.asarray(p_a, dtype=np.float64), n, rng)
    return inner[j] + rng.random(n) * (mu[j] - inner[j]), j


def random_directions(n: int, d: int, rng: np.random.Generator) -> FloatArray:
    """(n, d) unit vectors uniform on the sphere (normalised Gaussian draws)."""
    u = rng.standard_normal((n, d))
    norm = np.linalg.norm(u, axis=1, keepdims=True)
    degenerate = norm[:, 0] == 0.0  # probability 0; guarded so the result is always unit
    u[degenerate] = np.eye(1, d)
    norm[degenerate] = 1.0
    return u / norm


def path_segment_scale(start: FloatArray, x: FloatArray, goal: FloatArray) -> FloatArray:
    """(N,) mean segment length of the paths ``start, x[i], goal``; ``x`` (N, K, D)."""
    paths = with_endpoints(start, x, goal)
    return norms(np.diff(paths, axis=1)).mean(axis=1)


def neighbour_moves(
    base: FloatArray,
    radius: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    rng: np.random.Generator,
) -> FloatArray:
    """Candidates: one random waypoint of each base path moved by ``radius`` in a random
    direction, clipped into the bounds.

    Args:
        base: (S, K, D) selected personal bests.
        radius: (S,) move lengths, state units.
        lower, upper: (D,) bounds.

    Returns:
        (S, K, D) candidate positions (a copy).
    """
    s, k, d = base.shape
    cand = base.copy()
    which = rng.integers(0, k, size=s)
    rows = np.arange(s)
    step = random_directions(s, d, rng) * radius[:, None]
    cand[rows, which] = clip(cand[rows, which] + step, lower, upper)
    return cand


def greedy_accept(
    owner: IntArray,
    cand_x: FloatArray,
    cand_cost: FloatArray,
    cand_viol: FloatArray,
    pb_x: FloatArray,
    pb_cost: FloatArray,
    pb_viol: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
    """Greedy (ABC-onlooker) acceptance into the personal bests.

    Several candidates may belong to one particle: the best of them (feasibility-first)
    replaces that particle's personal best only if strictly better.

    Args:
        owner: (S,) particle index of each candidate.
        cand_x, cand_cost, cand_viol: (S, K, D), (S,), (S,) candidates.
        pb_x, pb_cost, pb_viol: (N, K, D), (N,), (N,) personal bests (not modified).

    Returns:
        ``(pb_x, pb_cost, pb_viol, accepted (S,))`` new arrays.
    """
    pb_x, pb_cost, pb_viol = pb_x.copy(), pb_cost.copy(), pb_viol.copy()
    accepted = np.zeros(owner.shape[0], dtype=bool)
    if owner.shape[0] == 0:
        return pb_x, pb_cost, pb_viol, accepted
    value, infeasible = order_key(cand_cost, cand_viol)
    order = np.lexsort((value, infeasible, owner))
    _, first = np.unique(owner[order], return_index=True)
    pick = order[first]  # best candidate of each particle that has one
    own = owner[pick]
    win = better(cand_cost[pick], cand_viol[pick], pb_cost[own], pb_viol[own])
    pick, own = pick[win], own[win]
    pb_x[own] = cand_x[pick]
    pb_cost[own] = cand_cost[pick]
    pb_viol[own] = cand_viol[pick]
    accepted[pick] = True
    return pb_x, pb_cost, pb_viol, accepted


def with_endpoints(start: FloatArray, x: FloatArray, goal: FloatArray) -> FloatArray:
    """(N, K + 2, D) paths ``start, x[i, 0..K-1], goal`` from (N, K, D) waypoints."""
    n, _, d = x.shape
    s = np.broadcast_to(start, (n, 1, d))
    g = np.broadcast_to(goal, (n, 1, d))
    return np.concatenate((s, x, g), axis=1)
