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
early (it is idempotent).

:meth:`run` / :meth:`advance` drive a whole search: the iterations, then (``params.persist``)
persistence rounds while no feasible path is known (:meth:`persist_round`: the roadmap
doubles, the worst particles are re-seeded from its paths, :data:`PERSIST_ITERATIONS` more
iterations), then the refinement. ``params.iterations = 0`` means no iteration limit: the
search runs until ``should_stop`` fires (a roadmap round every :data:`PERSIST_ITERATIONS`
iterations while nothing is feasible).

Stopping: :meth:`initialise`, :meth:`step`, :meth:`finish`, :meth:`persist_round`,
:meth:`advance` and :meth:`run` take ``should_stop: () -> bool`` (pure Python; the OMPL
adapter passes its ``ptc``). It is checked between the blocks of work (roadmap growth,
chunks of every batch evaluation, refinement sweeps: about every
``stopping.CHUNK_SECONDS``); once it fires the call returns, keeping the best state reached:
an interrupted initialisation still leaves a swarm (and the roadmap's shortest path, if it
had one); an interrupted iteration is discarded; an interrupted refinement keeps what it
improved. A run that is not stopped is identical with and without ``should_stop``.
``docs/algorithm.md`` states every reading and addition.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.swarm import operators as op
from impso_ompl.swarm.init import fit_waypoints, initial_positions
from impso_ompl.swarm.objective import Objective, path_lengths
from impso_ompl.swarm.params import IMPSOParams
from impso_ompl.swarm.refine import pull, shortcut
from impso_ompl.swarm.roadmap import ROADMAP_ATTEMPTS, ROADMAP_MAX_SAMPLES, Roadmap
from impso_ompl.swarm.stopping import BatchSites, Interrupted, StopFn, never

FloatArray = NDArray[np.float64]

#: Ring adaptation (1/5 success rule): target acceptance band and factor.
RING_ACCEPT_LOW = 0.05
RING_ACCEPT_HIGH = 0.25
RING_FACTOR = 0.8
RING_SCALE_MIN = 1e-3

#: Persistence (``IMPSOParams.persist``): iterations per round, after the roadmap has grown
#: and the worst particles have been re-seeded.
PERSIST_ITERATIONS = 20
#: Persistence: share of the swarm (the worst personal bests) re-seeded per round.
PERSIST_RESEED = 0.25
#: Persistence rounds of :meth:`SwarmOptimizer.advance` without a stop condition, so that a
#: world with no path still returns (with ``should_stop`` the rounds go on until it fires).
UNSTOPPED_ROUNDS = 4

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
        k: waypoints per particle: ``params.waypoints``, raised (at initialisation or by a
            persistence round) to fit the roadmap's paths when ``params.waypoints_auto``.
        best_cost, best_violation: of the global best (after refinement, once run).
        history: per-iteration arrays (see :attr:`history`).
        refine_time: seconds spent in refinement so far.
        rounds: persistence rounds run so far (:meth:`persist_round`).
        roadmap: the :class:`~impso_ompl.swarm.roadmap.Roadmap` (None before one is built).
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
        self.rounds = 0
        self.roadmap: Roadmap | None = None
        # chunked evaluation under a stop condition, one wrapper per call site
        self._objective_sites = BatchSites(objective)
        pv = getattr(objective, "path_violation", None)
        self._violation_sites = None if pv is None else BatchSites(pv)
        self._archive = (np.zeros((0, self.k, d)), np.zeros(0), np.zeros(0))
        self.w_rf, self.c1, self.c2 = op.vrs_coefficients(params.inertia, params.eta1, params.eta2)
        self.extent = self.upper - self.lower
        self.diagonal = float(np.linalg.norm(self.extent))

    # ------------------------------------------------------------------ public API

    @property
    def initialised(self) -> bool:
        """Whether the swarm exists (:meth:`initialise` has run)."""
        return self._t0 is not None

    @property
    def feasible(self) -> bool:
        """Whether the reported best path is collision-free (violation 0)."""
        return self.best_violation <= 0.0

    def initialise(self, should_stop: StopFn | None = None) -> None:
        """Build the roadmap archive and the N particles, evaluated (idempotent).

        When ``should_stop`` fires during the roadmap, the roadmap's shortest path is kept
        if it had one, and the particles are drawn without oversampling.
        """
        if self._t0 is not None:
            return
        self._t0 = time.perf_counter()
        p = self.params
        n = p.swarm_size
        path_violation: Any = getattr(self.objective, "path_violation", None)
        n_rm = round(p.init_roadmap * n) if path_violation is not None else 0
        polys, corners = np.zeros((0, 2, self.dim)), np.ones((0, 2), dtype=bool)
        stopped = False
        if n_rm > 0:
            rm = self._new_roadmap(path_violation)
            try:
                for _ in range(ROADMAP_ATTEMPTS):
                    rm.grow(p.roadmap_samples, should_stop)
                    if rm.connected(should_stop):
                        polys, corners = rm.paths(n_rm, should_stop)
                        break
            except Interrupted:
                stopped = True
        stopped = stopped or (should_stop is not None and should_stop())
        k = p.waypoints
        if p.waypoints_auto and polys.shape[0]:
            # enough waypoints for the roadmap's paths (their interior corners)
            k = max(k, int(corners.sum(axis=1).max()) - 2)
        self.k = k
        m = n if stopped else n * p.init_oversample
        x = initial_positions(p.init, m, k, self.start, self.goal, self.lower, self.upper, self.rng)
        self._archive = (np.zeros((0, k, self.dim)), np.zeros(0), np.zeros(0))
        if polys.shape[0]:
            seeded = fit_waypoints(polys, corners, k)
            if p.roadmap_role == "archive":
                self._archive = (seeded, *self._evaluate(seeded))
            else:
                x = np.concatenate((seeded, x), axis=0)
                m = x.shape[0]
        try:
            cost, viol = self._evaluate(x, None if stopped else should_stop)
        except Interrupted:  # oversampling cut short: the first N are enough
            x = x[:n]
            m = n
            cost, viol = self._evaluate(x)
        keep = np.lexsort(op.order_key(cost, viol))[:n] if m > n else np.arange(n)
        keep = self.rng.permutation(keep)  # mix seeds along the lbest ring
        x, cost, viol = x[keep], cost[keep], viol[keep]
        self.x = x
        self.v = self.rng.uniform(-1.0, 1.0, size=x.shape) * (p.v_init * self.extent)
        self.cost, self.viol = cost, viol
        self.pb_x, self.pb_cost, self.pb_viol = x.copy(), cost.copy(), viol.copy()
        self._update_gbest()

    def step(self, should_stop: StopFn | None = None) -> None:
        """One iteration (the first call initialises and evaluates the swarm first).

        The new positions and the neighbourhood candidates (drawn from the personal bests
        as they stand at the start of the iteration) are evaluated in one batch: one
        objective call per iteration, since a call's fixed cost dominates at this size.
        If ``should_stop`` fires during the initialisation or the evaluation, the call
        returns without an iteration (:attr:`iteration` unchanged, state as before).
        """
        if self._t0 is None:
            self.initialise(should_stop)
            if should_stop is not None and should_stop():
                return
        p = self.params
        x, v = self._move()
        owner, cand = self._neighbour_candidates()
        try:
            cost, viol = self._evaluate(np.concatenate((x, cand), axis=0), should_stop)
        except Interrupted:
            return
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
            self.finish(should_stop)

    def run(self, should_stop: StopFn | None = None) -> FloatArray:
        """Run the remaining iterations up to ``params.iterations`` (0: until ``should_stop``),
        persistence rounds while nothing is feasible (``params.persist``), the refinement;
        return :meth:`best_path`. See :meth:`advance`."""
        p = self.params
        if p.iterations == 0:
            if should_stop is None:
                raise ValueError(
                    "SwarmOptimizer.run: params.iterations = 0 means no iteration limit "
                    "(until should_stop fires); pass should_stop or set iterations >= 1"
                )
            self.advance(None, should_stop)
        else:
            self.advance(max(p.iterations - self.iteration, 0), should_stop)
        return self.best_path()

    def advance(self, iterations: int | None, should_stop: StopFn | None = None) -> int:
        """Continue the search: initialise if needed, run ``iterations`` more iterations
        (None: no limit), persist while nothing is feasible, refine.

        * ``iterations`` given: that many iterations (fewer if ``should_stop`` fires); then,
          with ``params.persist`` and no feasible path, :meth:`persist_round` followed by
          :data:`PERSIST_ITERATIONS` iterations (also after the round that found a path:
          the swarm then improves on the new seeds), repeated until a path is feasible or
          ``should_stop`` fires (without ``should_stop``: at most :data:`UNSTOPPED_ROUNDS`
          rounds, so that a world with no path returns);
        * ``iterations`` None: iterations until ``should_stop`` fires (required), with a
          persistence round after every :data:`PERSIST_ITERATIONS` while nothing is feasible;
        * then :meth:`finish` (interruptible; a refinement already done at this iteration
          count is not repeated).

        Returns:
            The number of iterations completed.
        """
        if iterations is None:
            if should_stop is None:
                raise ValueError("SwarmOptimizer.advance: iterations=None needs should_stop")
        elif isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 0:
            raise ValueError(
                f"SwarmOptimizer.advance.iterations: must be None or an int >= 0, "
                f"got {iterations!r}"
            )
        stop = should_stop if should_stop is not None else never
        start = self.iteration
        persist = self.params.persist
        self.initialise(should_stop)  # always leaves a swarm, even when stopped at once

        def iterate(count: int) -> None:
            for _ in range(count):
                if stop():
                    return
                self.step(should_stop)

        if iterations is None:
            while not stop():
                iterate(PERSIST_ITERATIONS)
                if persist and not self.feasible and not stop():
                    self.persist_round(should_stop)
        else:
            iterate(iterations)
            rounds = 0
            while persist and not self.feasible and not stop():
                if should_stop is None and rounds >= UNSTOPPED_ROUNDS:
                    break
                self.persist_round(should_stop)
                rounds += 1
                iterate(PERSIST_ITERATIONS)
        self.finish(should_stop)
        return self.iteration - start

    def persist_round(self, should_stop: StopFn | None = None) -> None:
        """One persistence round (``IMPSOParams.persist``; :meth:`advance` calls it).

        The roadmap grows (:meth:`Roadmap.expand`: doubling, bounded memory); if it connects
        start and goal, its paths join the archive (so the reported best is feasible) and
        re-seed the worst ``PERSIST_RESEED`` share of the particles (positions and personal
        bests, velocities zeroed); if not, the worst particles are re-seeded with its
        one-jump paths (:meth:`Roadmap.gap_paths`), which lie next to the missing passage.
        K is raised to the seeds' corner count when ``params.waypoints_auto`` (every path is
        re-traced exactly). Without a ``path_violation`` objective there is no roadmap and
        the worst particles are re-drawn as at initialisation. An interrupted round changes
        nothing.
        """
        if self._t0 is None:
            self.initialise(should_stop)
        p = self.params
        n_seed = max(1, round(PERSIST_RESEED * p.swarm_size))
        path_violation: Any = getattr(self.objective, "path_violation", None)
        self.rounds += 1
        joins_archive = False
        try:
            if path_violation is None:
                seeds = initial_positions(
                    p.init, n_seed, self.k, self.start, self.goal, self.lower, self.upper, self.rng
                )
            else:
                rm = self.roadmap if self.roadmap is not None else self._new_roadmap(path_violation)
                rm.expand(p.roadmap_samples, should_stop)
                if rm.connected(should_stop):
                    polys, corners = rm.paths(n_seed, should_stop)
                    joins_archive = True
                else:
                    polys, corners = rm.gap_paths(n_seed, should_stop)
                need = int(corners.sum(axis=1).max()) - 2
                if p.waypoints_auto and need > self.k:
                    self._raise_k(need)
                seeds = fit_waypoints(polys, corners, self.k)
        except Interrupted:
            return
        cost, viol = self._evaluate(seeds)
        if joins_archive:
            a_x, a_cost, a_viol = self._archive
            self._archive = (
                np.concatenate((a_x, seeds)),
                np.concatenate((a_cost, cost)),
                np.concatenate((a_viol, viol)),
            )
        worst = np.lexsort(op.order_key(self.pb_cost, self.pb_viol))[::-1][: seeds.shape[0]]
        self.x[worst] = seeds
        self.v[worst] = 0.0
        self.cost[worst], self.viol[worst] = cost, viol
        self.pb_x[worst] = seeds
        self.pb_cost[worst], self.pb_viol[worst] = cost, viol
        self._update_gbest()

    def finish(self, should_stop: StopFn | None = None) -> None:
        """Refine the best personal bests (if ``params.refine``); idempotent per iteration.

        If ``should_stop`` fires, the refinement keeps what it has improved so far and a later
        call at the same iteration count tries again.
        """
        if self._t0 is None or self._finished_at == self.iteration:
            return
        complete = True
        if self.params.refine:
            complete = self._refine_final(should_stop)
        if complete:
            self._finished_at = self.iteration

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

    def _evaluate(
        self, x: FloatArray, should_stop: StopFn | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """``(cost (B,), violation (B,))`` of (B, K, D) waypoints; row chunks with a stop
        condition (raises ``Interrupted``)."""
        cost, viol = self._objective_sites.get("evaluate", should_stop)(x)
        cost = np.asarray(cost, dtype=np.float64).reshape(x.shape[0])
        viol = np.asarray(viol, dtype=np.float64).reshape(x.shape[0])
        return cost, np.where(np.isfinite(viol), viol, np.finfo(np.float64).max)

    def _new_roadmap(self, path_violation: Any) -> Roadmap:
        cap = max(ROADMAP_MAX_SAMPLES, 2 * self.params.roadmap_samples)
        self.roadmap = Roadmap(
            self.start, self.goal, self.lower, self.upper, path_violation, self.rng, cap
        )
        return self.roadmap

    def _retrace(self, x: FloatArray, k: int) -> FloatArray:
        """(B, k, D): the same polylines ``start, x[b], goal`` traced with k >= K waypoints."""
        paths = op.with_endpoints(self.start, x, self.goal)
        return fit_waypoints(paths, np.ones(paths.shape[:2], dtype=bool), k)

    def _raise_k(self, k: int) -> None:
        """Give every particle, personal best and archive path k > K waypoints (the same
        polylines, re-traced; re-evaluated); velocities are zeroed."""
        self.k = k
        self.x = self._retrace(self.x, k)
        self.v = np.zeros_like(self.x)
        self.pb_x = self._retrace(self.pb_x, k)
        a_x = self._retrace(self._archive[0], k)
        both = np.concatenate((self.x, self.pb_x, a_x), axis=0)
        cost, viol = self._evaluate(both)
        n = self.x.shape[0]
        self.cost, self.viol = cost[:n], viol[:n]
        self.pb_cost, self.pb_viol = cost[n : 2 * n], viol[n : 2 * n]
        self._archive = (a_x, cost[2 * n :], viol[2 * n :])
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

    def _refine_final(self, should_stop: StopFn | None = None) -> bool:
        """Two-stage refinement: screen many distinct candidates cheaply, finish the best.

        Returns False when ``should_stop`` cut it short (what was improved is kept: every
        shortcut and pull step keeps a path feasible and never longer).
        """
        sites = self._violation_sites
        if sites is None:
            return True
        p = self.params
        t = time.perf_counter()
        short_fn = sites.get("shortcut", should_stop)
        pull_fn = sites.get("pull", should_stop)

        def interrupted() -> bool:
            return should_stop is not None and sites.stopped()

        feasible = np.nonzero(self.pb_viol <= 0.0)[0]
        order = feasible[np.argsort(self.pb_cost[feasible], kind="stable")]
        _, first = np.unique(np.round(self.pb_cost[order], 9), return_index=True)
        pick = order[np.sort(first)][: p.refine_screen]  # distinct costs, best first
        a_x, a_cost, a_viol = self._archive
        a_ok = np.nonzero(a_viol <= 0.0)[0]
        cand = np.concatenate((self.pb_x[pick], a_x[a_ok]), axis=0)
        complete = True
        if cand.shape[0]:
            paths = op.with_endpoints(self.start, cand, self.goal)
            try:
                paths = shortcut(paths, short_fn)
                paths = pull(paths, pull_fn, p.screen_sweeps)  # stops between half sweeps
                if interrupted():
                    raise Interrupted
                length = path_lengths(paths)
                n_pb = pick.shape[0]
                # finalists: the shortest refine_top of each source (swarm, archive), so that
                # a class the swarm found is not crowded out by roadmap paths, or vice versa
                top = np.concatenate(
                    (
                        np.argsort(length[:n_pb], kind="stable")[: p.refine_top],
                        n_pb + np.argsort(length[n_pb:], kind="stable")[: p.refine_top],
                    )
                )
                paths[top] = pull(paths[top], pull_fn, p.refine_sweeps)
                complete = not interrupted()
            except Interrupted:
                complete = False
            n_pb = pick.shape[0]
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
        return complete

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
