"""SwarmOptimizer: the IMPSO loop composing the operators (pure numpy, no OMPL).

The first :meth:`SwarmOptimizer.step` initialises: the roadmap archive (``init_roadmap``),
then N particles (``init``, ``init_oversample``), evaluated. Each step is one iteration of
Algorithm 1:

1. velocity update: eq. (4) (standard PSO, ``vrs=False``) or the regularized velocity of
   eqs. (6)-(12) (``vrs=True``), with the global best or the ring's local best as the
   social attractor (``topology``); optional speed clamp; eq. (5); back into the bounds;
2. neighbourhood candidates (``neighbourhood=True``): rewards of eq. (13) from the
   personal bests' scalar fitness, utilisation probabilities of eq. (14), roulette draws;
   each drawn personal best gets one ring move of one waypoint;
3. one evaluation of positions and candidates together; personal bests replaced where the
   new position is better (feasibility first); greedy acceptance of the candidates; ring
   scale adapted;
4. global and reported best updated (the reported best also covers the archive and never
   gets worse); history recorded.

When the iteration count reaches ``params.iterations``, :meth:`finish` (the final
refinement, if ``params.refine``) runs automatically; call it yourself after stopping
early (it is idempotent). ``docs/algorithm.md`` states every reading and addition.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.swarm import operators as op
from impso_ompl.swarm.init import fit_waypoints, initial_positions, roadmap_polylines
from impso_ompl.swarm.objective import Objective, path_lengths
from impso_ompl.swarm.params import IMPSOParams
from impso_ompl.swarm.refine import pull, shortcut

FloatArray = NDArray[np.float64]

#: Ring adaptation (1/5 success rule): target acceptance band and factor.
RING_ACCEPT_LOW = 0.05
RING_ACCEPT_HIGH = 0.25
RING_FACTOR = 0.8
RING_SCALE_MIN = 1e-3

_HISTORY_KEYS = ("iteration", "time", "best_cost", "best_violation", "feasible", "mean_cost")


class SwarmOptimizer:
    """IMPSO over K-waypoint paths between fixed ``start`` and ``goal``.

    Args:
        objective: ``f(X (N, K, D)) -> (cost (N,), violation (N,))``; with a
            ``path_violation(paths (N, L, D))`` method the refinement is available.
        start, goal: (D,) end states (not optimised).
        lower, upper: (D,) position bounds of every waypoint.
        params: :class:`IMPSOParams`.
        rng: the only source of randomness.

    Attributes:
        iteration: completed iterations.
        k: waypoints per particle: ``params.waypoints``, raised at initialisation to fit the
            roadmap's paths when ``params.waypoints_auto``.
        best_cost, best_violation: of the global best (after refinement, once run).
        history: per-iteration arrays (see :attr:`history`).
        refine_time: seconds spent in refinement so far.
    """

    def __init__(
        self,
        objective: Objective,
        start: ArrayLike,
        goal: ArrayLike,
        lower: ArrayLike,
        upper: ArrayLike,
        params: IMPSOParams,
        rng: np.random.Generator,
    ) -> None:
        self.start = _vector("start", start)
        self.goal = _vector("goal", goal)
        self.lower = _vector("lower", lower)
        self.upper = _vector("upper", upper)
        d = self.start.shape[0]
        for name, arr in (("goal", self.goal), ("lower", self.lower), ("upper", self.upper)):
            if arr.shape != (d,):
                raise ValueError(f"SwarmOptimizer.{name}: expected shape ({d},), got {arr.shape}")
        if np.any(self.upper <= self.lower):
            raise ValueError(
                f"SwarmOptimizer: upper {self.upper.tolist()} must exceed "
                f"lower {self.lower.tolist()}"
            )
        if not isinstance(params, IMPSOParams):
            raise ValueError(f"SwarmOptimizer.params: expected IMPSOParams, got {params!r}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"SwarmOptimizer.rng: expected numpy.random.Generator, got {rng!r}")
        self.objective = objective
        self.params = params
        self.rng = rng
        self.dim = d
        self.iteration = 0
        self.k = params.waypoints
        self.refine_time = 0.0
        self.best_cost = float("inf")
        self.best_violation = float("inf")
        self._t0: float | None = None
        self._hist: dict[str, list[float]] = {k: [] for k in _HISTORY_KEYS}
        self._ring_scale = 1.0
        self._finished_at = -1
        self.w_rf, self.c1, self.c2 = op.vrs_coefficients(params.inertia, params.eta1, params.eta2)
        self.extent = self.upper - self.lower
        self.diagonal = float(np.linalg.norm(self.extent))

    # ------------------------------------------------------------------ public API

    def step(self) -> None:
        """One iteration (the first call initialises and evaluates the swarm first).

        The new positions and the neighbourhood candidates (drawn from the personal bests
        as they stand at the start of the iteration) are evaluated in one batch: one
        objective call per iteration, since a call's fixed cost dominates at this size.
        """
        if self._t0 is None:
            self._t0 = time.perf_counter()
            self._initialise()
        p = self.params
        x, v = self._move()
        owner, cand = self._neighbour_candidates()
        cost, viol = self._evaluate(np.concatenate((x, cand), axis=0))
        n = x.shape[0]
        self.x, self.v, self.cost, self.viol = x, v, cost[:n], viol[:n]
        win = op.better(self.cost, self.viol, self.pb_cost, self.pb_viol)
        self.pb_x[win] = x[win]
        self.pb_cost[win] = self.cost[win]
        self.pb_viol[win] = self.viol[win]
        if owner.shape[0]:
            self._accept_neighbours(owner, cand, cost[n:], viol[n:])
        self._update_gbest()
        self.iteration += 1
        self._record()
        if self.iteration == p.iterations:
            self.finish()

    def run(self) -> FloatArray:
        """Run the remaining iterations up to ``params.iterations``, finish, return the path."""
        if self.params.iterations == 0 and self._t0 is None:
            self._t0 = time.perf_counter()
            self._initialise()
        while self.iteration < self.params.iterations:
            self.step()
        self.finish()
        return self.best_path()

    def finish(self) -> None:
        """Refine the best personal bests (if ``params.refine``); idempotent per iteration."""
        if self._t0 is None or self._finished_at == self.iteration:
            return
        self._finished_at = self.iteration
        if self.params.refine:
            self._refine_final()

    def best_path(self) -> FloatArray:
        """(K + 2, D) global best path including start and goal (K = :attr:`k`)."""
        if self._t0 is None:
            raise RuntimeError("SwarmOptimizer.best_path: call step() first")
        return np.concatenate((self.start[None], self.best_x, self.goal[None]), axis=0)

    @property
    def history(self) -> dict[str, FloatArray]:
        """Per iteration: ``iteration`` (1-based), ``time`` (s since the first step began),
        ``best_cost`` and ``best_violation`` (global best after that iteration, before the
        final refinement), ``feasible`` (feasible current positions), ``mean_cost`` (mean
        path length of the current positions)."""
        return {k: np.asarray(v, dtype=np.float64) for k, v in self._hist.items()}

    def convergence_iteration(self, rel_tol: float = 1e-3) -> int:
        """First iteration after which the best cost stays within ``rel_tol`` of its final
        value (and the best stays feasible if it ends feasible); 0 if it never moved outside
        the band, ``iteration`` when the history is empty."""
        h = self.history
        cost, viol = h["best_cost"], h["best_violation"]
        if cost.size == 0:
            return self.iteration
        final_c, final_v = cost[-1], viol[-1]
        if final_v <= 0.0:
            inside = (viol <= 0.0) & (np.abs(cost - final_c) <= rel_tol * abs(final_c))
        else:
            inside = np.abs(viol - final_v) <= rel_tol * abs(final_v)
        outside = np.nonzero(~inside)[0]
        return 0 if outside.size == 0 else int(h["iteration"][outside[-1]])

    # ------------------------------------------------------------------ internals

    def _evaluate(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        cost, viol = self.objective(x)
        cost = np.asarray(cost, dtype=np.float64).reshape(x.shape[0])
        viol = np.asarray(viol, dtype=np.float64).reshape(x.shape[0])
        return cost, np.where(np.isfinite(viol), viol, np.finfo(np.float64).max)

    def _initialise(self) -> None:
        p = self.params
        n = p.swarm_size
        path_violation: Any = getattr(self.objective, "path_violation", None)
        n_rm = round(p.init_roadmap * n) if path_violation is not None else 0
        polys, corners = np.zeros((0, 2, self.dim)), np.ones((0, 2), dtype=bool)
        if n_rm > 0:
            polys, corners = roadmap_polylines(
                n_rm,
                self.start,
                self.goal,
                self.lower,
                self.upper,
                path_violation,
                self.rng,
                p.roadmap_samples,
            )
        k = p.waypoints
        if p.waypoints_auto and polys.shape[0]:
            # enough waypoints for the roadmap's paths (their interior corners)
            k = max(k, int(corners.sum(axis=1).max()) - 2)
        self.k = k
        m = n * p.init_oversample
        x = initial_positions(p.init, m, k, self.start, self.goal, self.lower, self.upper, self.rng)
        self._archive = (np.zeros((0, k, self.dim)), np.zeros(0), np.zeros(0))
        if polys.shape[0]:
            seeded = fit_waypoints(polys, corners, k)
            if p.roadmap_role == "archive":
                self._archive = (seeded, *self._evaluate(seeded))
            else:
                x = np.concatenate((seeded, x), axis=0)
                m = x.shape[0]
        cost, viol = self._evaluate(x)
        keep = np.lexsort(op.order_key(cost, viol))[:n] if m > n else np.arange(n)
        keep = self.rng.permutation(keep)  # mix seeds along the lbest ring
        x, cost, viol = x[keep], cost[keep], viol[keep]
        self.x = x
        self.v = self.rng.uniform(-1.0, 1.0, size=x.shape) * (p.v_init * self.extent)
        self.cost, self.viol = cost, viol
        self.pb_x, self.pb_cost, self.pb_viol = x.copy(), cost.copy(), viol.copy()
        self._update_gbest()

    def _move(self) -> tuple[FloatArray, FloatArray]:
        """New (positions, velocities) by eq. (4) or eqs. (6)-(12), then eq. (5) and bounds."""
        p = self.params
        shape = self.x.shape
        r1 = self.rng.random(shape)
        r2 = self.rng.random(shape)
        if p.topology == "lbest":
            social = self.pb_x[op.ring_best(self.pb_cost, self.pb_viol, p.lbest_radius)]
        else:
            social = self.gbest_x
        if p.vrs:
            v = op.vrs_velocity(
                self.v,
                self.x,
                self.pb_x,
                social,
                self.lower,
                self.upper,
                self.w_rf,
                self.c1,
                self.c2,
                r1,
                r2,
            )
        else:
            v = op.velocity(self.v, self.x, self.pb_x, social, p.inertia, p.eta1, p.eta2, r1, r2)
        if p.v_clamp > 0.0:
            v = op.clamp_speed(v, p.v_clamp * self.extent)
        return op.keep_in_bounds(self.x + v, v, self.lower, self.upper, p.boundary)

    def _neighbour_candidates(self) -> tuple[NDArray[np.int64], FloatArray]:
        """Eqs. (13)-(14): roulette draws by reward, one ring move of each drawn pbest."""
        p = self.params
        n_draws = round(p.neighbour_trials * p.swarm_size) if p.neighbourhood else 0
        if n_draws == 0:
            return np.zeros(0, dtype=np.int64), self.x[:0]
        fit = op.scalar_fitness(self.pb_cost, self.pb_viol)
        if p.reward_ref == "worst":
            ref = float(np.max(fit))
        else:
            ref = float(fit[op.best_index(self.pb_cost, self.pb_viol)])
        prob = op.utilisation_probability(op.reward(fit, ref))
        owner = op.roulette(prob, n_draws, self.rng)
        radius, _ = op.ring_radii(p.rings, p.p_a, n_draws, self.rng)
        radius = radius * self._ring_unit(owner) * self._ring_scale
        return owner, op.neighbour_moves(self.pb_x[owner], radius, self.lower, self.upper, self.rng)

    def _accept_neighbours(
        self, owner: NDArray[np.int64], cand: FloatArray, cost: FloatArray, viol: FloatArray
    ) -> None:
        """Greedy acceptance into the personal bests; ring adaptation by acceptance rate."""
        self.pb_x, self.pb_cost, self.pb_viol, acc = op.greedy_accept(
            owner, cand, cost, viol, self.pb_x, self.pb_cost, self.pb_viol
        )
        self.accept_rate = float(np.mean(acc))
        if self.params.ring_adapt:
            if self.accept_rate < RING_ACCEPT_LOW:
                self._ring_scale = max(self._ring_scale * RING_FACTOR, RING_SCALE_MIN)
            elif self.accept_rate > RING_ACCEPT_HIGH:
                self._ring_scale = min(self._ring_scale / RING_FACTOR, 1.0)

    def _ring_unit(self, owner: NDArray[np.int64]) -> FloatArray:
        unit = self.params.ring_unit
        if unit == "segment":
            return op.path_segment_scale(self.start, self.pb_x[owner], self.goal)
        if unit == "diagonal":
            return np.full(owner.shape[0], self.diagonal)
        return np.ones(owner.shape[0])

    def _update_gbest(self) -> None:
        """Social attractor ``gbest_x`` (best personal best) and the reported best (best of
        the personal bests and the archive; it never gets worse)."""
        g = op.best_index(self.pb_cost, self.pb_viol)
        self.gbest_index = g
        self.gbest_x = self.pb_x[g].copy()
        a_x, a_cost, a_viol = self._archive
        cost = np.concatenate(([self.pb_cost[g]], a_cost))
        viol = np.concatenate(([self.pb_viol[g]], a_viol))
        b = op.best_index(cost, viol)
        self.best_x = self.gbest_x if b == 0 else a_x[b - 1].copy()
        self.best_cost = float(cost[b])
        self.best_violation = float(viol[b])

    def _refine_final(self) -> None:
        """Two-stage refinement: screen many distinct candidates cheaply, finish the best."""
        path_violation: Any = getattr(self.objective, "path_violation", None)
        if path_violation is None:
            return
        p = self.params
        t = time.perf_counter()
        feasible = np.nonzero(self.pb_viol <= 0.0)[0]
        order = feasible[np.argsort(self.pb_cost[feasible], kind="stable")]
        _, first = np.unique(np.round(self.pb_cost[order], 9), return_index=True)
        pick = order[np.sort(first)][: p.refine_screen]  # distinct costs, best first
        a_x, a_cost, a_viol = self._archive
        a_ok = np.nonzero(a_viol <= 0.0)[0]
        cand = np.concatenate((self.pb_x[pick], a_x[a_ok]), axis=0)
        if cand.shape[0]:
            paths = op.with_endpoints(self.start, cand, self.goal)
            paths = shortcut(paths, path_violation)
            paths = pull(paths, path_violation, p.screen_sweeps)
            length = path_lengths(paths)
            n_pb = pick.shape[0]
            # finalists: the shortest refine_top of each source (swarm, archive), so that a
            # class the swarm found is not crowded out by roadmap paths, or vice versa
            top = np.concatenate(
                (
                    np.argsort(length[:n_pb], kind="stable")[: p.refine_top],
                    n_pb + np.argsort(length[n_pb:], kind="stable")[: p.refine_top],
                )
            )
            paths[top] = pull(paths[top], path_violation, p.refine_sweeps)
            refined = paths[:, 1:-1]
            cost, viol = self._evaluate(refined)
            win = op.better(cost[:n_pb], viol[:n_pb], self.pb_cost[pick], self.pb_viol[pick])
            idx = pick[win]
            self.pb_x[idx] = refined[:n_pb][win]
            self.pb_cost[idx] = cost[:n_pb][win]
            self.pb_viol[idx] = viol[:n_pb][win]
            a_win = op.better(cost[n_pb:], viol[n_pb:], a_cost[a_ok], a_viol[a_ok])
            a_idx = a_ok[a_win]
            a_x[a_idx] = refined[n_pb:][a_win]
            a_cost[a_idx] = cost[n_pb:][a_win]
            a_viol[a_idx] = viol[n_pb:][a_win]
            self._update_gbest()
        self.refine_time += time.perf_counter() - t

    def _record(self) -> None:
        assert self._t0 is not None
        h = self._hist
        h["iteration"].append(self.iteration)
        h["time"].append(time.perf_counter() - self._t0)
        h["best_cost"].append(self.best_cost)
        h["best_violation"].append(self.best_violation)
        h["feasible"].append(int(np.count_nonzero(self.viol <= 0.0)))
        h["mean_cost"].append(float(np.mean(self.cost)))


def _vector(name: str, value: ArrayLike) -> FloatArray:
    arr = np.array(value, dtype=np.float64).reshape(-1)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ValueError(f"SwarmOptimizer.{name}: must be a non-empty finite vector, got {value!r}")
    return arr
