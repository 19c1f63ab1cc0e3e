"""SwarmOptimizer: the IMPSO loop (Algorithm 1 of Kumar & Sikander 2022), pure numpy.

:meth:`SwarmOptimizer.run` is the one driver; :meth:`SwarmOptimizer._search` names the
stages in the order they run: **initialise** (the roadmap archive, then the particles),
**iterate** (:meth:`~SwarmOptimizer._iteration`: velocity and position update by eq. 4 or
VRS, eqs. 6-12; the neighbourhood search, eqs. 13-14; one evaluation; personal, global and
reported bests), **persist** while no path is feasible, **refine**. Every stage is a
generator that yields between units of work (:mod:`~impso_ompl.swarm.work`) and ``run``
alone asks ``should_stop`` there; a stop keeps the best state reached (each stage says
how). ``docs/algorithm.md`` states every reading and addition and what the ablation measured.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.swarm import operators as op
from impso_ompl.swarm.init import fit_waypoints, initial_positions
from impso_ompl.swarm.objective import Objective, path_lengths
from impso_ompl.swarm.params import IMPSOParams
from impso_ompl.swarm.refine import pull, shortcut
from impso_ompl.swarm.roadmap import ROADMAP_ATTEMPTS, Roadmap, bends
from impso_ompl.swarm.work import Batch, Stop, StopFn, Work, complete, drive

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Ring neighbours on each side in the lbest topology (Kennedy & Mendes 2002); never varied
#: by the ablation (docs/ablation.md), which measured the topology itself.
LBEST_RADIUS = 2
#: Initial paths drawn per particle, the N best kept; ablation: 1 instead of 4 moved the
#: median gaps by at most 0.1 point.
INIT_OVERSAMPLE = 4
#: Roulette draws of the neighbourhood search per particle and iteration (eq. 14); never
#: varied by the ablation.
NEIGHBOUR_DRAWS = 1
#: Ring adaptation (Rechenberg's success rule): the move radii shrink by RING_FACTOR when
#: fewer than RING_ACCEPT_LOW of an iteration's moves are accepted, grow back (up to 1) above
#: RING_ACCEPT_HIGH; ablation: switching it off moved the median gaps by at most 0.1 point.
RING_ACCEPT_LOW = 0.05
RING_ACCEPT_HIGH = 0.25
RING_FACTOR = 0.8
RING_SCALE_MIN = 1e-3
#: Persistence: iterations after each round; 20 rather than refining the new seeds at once:
#: median gap 0.6 % against 5.3 % on the 6 tuning corridor runs that needed a round.
PERSIST_ITERATIONS = 20
#: Persistence: share of the swarm (the worst personal bests) re-seeded per round.
PERSIST_RESEED = 0.25
#: Persistence rounds of a run without a stop condition, so that a world without a path
#: still returns (with ``should_stop`` the rounds go on until it fires).
UNSTOPPED_ROUNDS = 4
#: Refinement: distinct best personal bests screened (shortcut and SCREEN_SWEEPS pulls)
#: with the archive's paths, then the REFINE_TOP shortest of each source pulled for up to
#: REFINE_SWEEPS sweeps; chosen on the tuning worlds, never varied by the ablation.
REFINE_SCREEN = 16
SCREEN_SWEEPS = 3
REFINE_TOP = 4
REFINE_SWEEPS = 40

_HISTORY_KEYS = ("iteration", "time", "best_cost", "best_violation", "feasible", "mean_cost")


class SwarmOptimizer:
    """IMPSO over K-waypoint paths between fixed ``start`` and ``goal``.

    Args:
        objective: ``f(X (N, K, D)) -> (cost (N,), violation (N,))``, row-independent; with
            a ``path_violation(paths (N, L, D))`` method the roadmap and the refinement are
            available.
        start, goal: (D,) end states (not optimised).
        lower, upper: (D,) position bounds of every waypoint.
        params: :class:`IMPSOParams`; ``params.iterations`` is read by each :meth:`run`, so
            a caller may set ``params`` to a copy that differs in ``iterations`` only (the
            budget of the next run); the other fields take effect in a new optimizer.
        rng: the only source of randomness (None: ``default_rng(params.seed)``).

    Attributes:
        iteration: completed iterations; ``rounds``: persistence rounds run.
        k: waypoints per particle: ``params.waypoints``, raised (at initialisation or by a
            persistence round) to the corner count of the roadmap's paths.
        best_cost, best_violation: of the reported best (:meth:`best_path`), which covers the
            personal bests and the archive and never gets worse.
        x, v, pb_x: (N, K, D) positions, velocities, personal bests (after initialisation).
        roadmap: the :class:`~impso_ompl.swarm.roadmap.Roadmap` (None before one is built).
        refine_time: seconds spent in the refinement so far.
    """

    def __init__(
        self,
        objective: Objective,
        start: ArrayLike,
        goal: ArrayLike,
        lower: ArrayLike,
        upper: ArrayLike,
        params: IMPSOParams,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.start, self.goal = _vector("start", start), _vector("goal", goal)
        self.lower, self.upper = _vector("lower", lower), _vector("upper", upper)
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
        if rng is None:
            rng = np.random.default_rng(params.seed)
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"SwarmOptimizer.rng: expected numpy.random.Generator, got {rng!r}")
        self.objective, self.params, self.rng, self.dim = objective, params, rng, d
        self.iteration = self.rounds = 0
        self.k = params.waypoints
        self.refine_time = 0.0
        self.best_cost = self.best_violation = float("inf")
        self.roadmap: Roadmap | None = None
        self._t0: float | None = None
        self._hist: dict[str, list[float]] = {key: [] for key in _HISTORY_KEYS}
        self._ring_scale = 1.0
        self._archive = (np.zeros((0, self.k, d)), np.zeros(0), np.zeros(0))
        self._pending: list[FloatArray] = []  # add_paths before the initialisation
        self._evaluate_rows = Batch(objective)
        self._path_violation = getattr(objective, "path_violation", None)
        pv = self._path_violation
        self._check = None if pv is None else {"shortcut": Batch(pv), "pull": Batch(pv)}
        self.w_rf, self.c1, self.c2 = op.vrs_coefficients(params.inertia, params.eta1, params.eta2)

    # ------------------------------------------------------------------ the driver

    def run(self, should_stop: StopFn | None = None) -> FloatArray:
        """Search: initialise (first call only), ``params.iterations`` more iterations (0: until
        ``should_stop``), persistence rounds while no path is feasible, the refinement.

        A second call continues the search (as OMPL's second ``solve``). ``should_stop`` is
        asked between units of work (every few milliseconds); once it fires the search
        returns, keeping the best state reached.

        Returns:
            :meth:`best_path`.
        """
        if self.params.iterations == 0 and should_stop is None:
            raise ValueError(
                "SwarmOptimizer.run: params.iterations = 0 means no iteration limit "
                "(until should_stop fires); pass should_stop or set iterations >= 1"
            )
        drive(self._search(None if should_stop is not None else UNSTOPPED_ROUNDS), should_stop)
        return self.best_path()

    def step(self) -> None:
        """One iteration (initialising first when needed), without stop condition or final
        refinement: for tests and for callers that drive the swarm themselves."""
        if not self.initialised:
            complete(self._initialise())
        complete(self._iteration())

    def add_paths(self, paths: ArrayLike) -> None:
        """Candidate paths for the archive, e.g. the rest of a previous plan when the start
        has moved (a new optimizer for the new start): (B, L, D) or (L, D) polylines from
        ``start`` to ``goal``, traced exactly with K waypoints (K rises to their corner
        count), evaluated. They count for the reported best and compete in the refinement;
        before the initialisation they wait for it."""
        polys = np.array(paths, dtype=np.float64)
        polys = polys[None] if polys.ndim == 2 else polys
        if polys.ndim != 3 or polys.shape[1] < 2 or polys.shape[2] != self.dim:
            raise ValueError(
                f"SwarmOptimizer.add_paths: expected (B, L >= 2, {self.dim}) paths, got shape "
                f"{np.shape(paths)}"
            )
        ends = np.concatenate((polys[:, 0] - self.start, polys[:, -1] - self.goal))
        if not (np.all(np.isfinite(polys)) and np.allclose(ends, 0.0)):
            raise ValueError("SwarmOptimizer.add_paths: paths must be finite, start to goal")
        polys[:, 0], polys[:, -1] = self.start, self.goal
        if self.initialised:
            self._adopt(polys)
        else:
            self._pending.append(polys)

    def _search(self, max_rounds: int | None) -> Work[None]:
        """Algorithm 1 with this project's additions, stage by stage."""
        if not self.initialised:
            yield from self._initialise()  # line 1: the archive and the particles
        if self.params.iterations == 0:  # no limit: iterate, persisting, until stopped
            while True:
                for _ in range(PERSIST_ITERATIONS):
                    yield from self._iteration()
                if not self.feasible:
                    yield from self._persist_round()
        for _ in range(self.params.iterations):  # lines 2-17: the paper's loop
            yield from self._iteration()
        rounds = 0
        while not self.feasible and (max_rounds is None or rounds < max_rounds):
            yield from self._persist_round()  # no path yet: more roadmap, new seeds
            for _ in range(PERSIST_ITERATIONS):
                yield from self._iteration()
            rounds += 1
        yield from self._refine()  # the best paths shortened

    # ------------------------------------------------------------------ results

    @property
    def initialised(self) -> bool:
        """Whether the swarm exists (the first stage has run)."""
        return self._t0 is not None

    @property
    def feasible(self) -> bool:
        """Whether the reported best path is collision-free (violation 0)."""
        return self.best_violation <= 0.0

    def best_path(self) -> FloatArray:
        """(K + 2, D) reported best path including start and goal (K = :attr:`k`)."""
        if self._t0 is None:
            raise RuntimeError("SwarmOptimizer.best_path: call run() or step() first")
        return np.concatenate((self.start[None], self.best_x, self.goal[None]), axis=0)

    @property
    def history(self) -> dict[str, FloatArray]:
        """Per iteration: ``iteration`` (1-based), ``time`` (s since the initialisation
        began), ``best_cost`` and ``best_violation`` (reported best after that iteration,
        before the final refinement), ``feasible`` (feasible current positions),
        ``mean_cost`` (mean path length of the current positions)."""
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

    # ------------------------------------------------------------------ the stages

    def _initialise(self) -> Work[None]:
        """Algorithm 1, line 1: the archive from the roadmap, then the particles. Under a
        stop: the roadmap's shortest path if it had one, N particles without oversampling."""
        self._t0 = time.perf_counter()
        p = self.params
        n = p.swarm_size
        n_roadmap = round(p.init_roadmap * n) if self._path_violation is not None else 0
        polys, corners = np.zeros((0, 2, self.dim)), np.ones((0, 2), dtype=bool)
        try:
            if n_roadmap > 0:
                polys, corners = yield from self._roadmap_paths(n_roadmap)
            yield
            m = n * INIT_OVERSAMPLE
        except Stop:
            m = n
        # K rises to the roadmap's corner count (formerly waypoints_auto: off moved the
        # ablation's medians by <= 0.1 point, but zig-zag worlds need it: golden corridor K = 21)
        if polys.shape[0]:
            self.k = max(self.k, int(corners.sum(axis=1).max()) - 2)
        x = initial_positions(
            p.init, m, self.k, self.start, self.goal, self.lower, self.upper, self.rng
        )
        self._archive = (np.zeros((0, self.k, self.dim)), np.zeros(0), np.zeros(0))
        if polys.shape[0]:
            seeded = fit_waypoints(polys, corners, self.k)
            self._archive = (seeded, *complete(self._evaluate(seeded)))
        try:
            cost, viol = yield from self._evaluate(x)
        except Stop:  # oversampling cut short, or no time at all: the first N are enough
            x = x[:n]
            cost, viol = complete(self._evaluate(x))
        keep = np.lexsort(op.order_key(cost, viol))[:n] if x.shape[0] > n else np.arange(n)
        keep = self.rng.permutation(keep)  # mix the seeds along the lbest ring
        self.x, self.cost, self.viol = x[keep], cost[keep], viol[keep]
        # The draws of the removed initial speeds (v_init = 0): kept so that the random
        # stream, and with it every golden path (tests/test_golden.py), stays the same.
        self.rng.uniform(-1.0, 1.0, size=self.x.shape)
        self.v = np.zeros_like(self.x)
        self.pb_x, self.pb_cost, self.pb_viol = self.x.copy(), self.cost.copy(), self.viol.copy()
        self._update_gbest()
        for polys in self._pending:
            self._adopt(polys)
        self._pending = []

    def _roadmap_paths(self, n: int) -> Work[tuple[FloatArray, BoolArray]]:
        """``n`` paths of a new roadmap (doubled once if disconnected); none if it stays so."""
        rm = self._new_roadmap()
        for _ in range(ROADMAP_ATTEMPTS):
            yield from rm.grow()
            if (yield from rm.connected()):
                return (yield from rm.paths(n))
        return np.zeros((0, 2, self.dim)), np.ones((0, 2), dtype=bool)

    def _iteration(self) -> Work[None]:
        """Algorithm 1, lines 4-17, for all particles at once: positions and neighbourhood
        candidates, evaluated in one batch (the candidates come from the personal bests as
        they stood at the start of the iteration: one objective call, whose fixed cost
        dominates at this size); a stop during the evaluation discards the iteration."""
        x, v = self._move()
        owner, cand = self._neighbour_candidates()
        cost, viol = yield from self._evaluate(np.concatenate((x, cand), axis=0))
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

    def _persist_round(self) -> Work[None]:
        """While no path is feasible: the roadmap grows (:meth:`Roadmap.expand`); if it now
        connects start and goal its paths join the archive and replace the worst
        :data:`PERSIST_RESEED` share of the personal bests, else its one-jump paths
        (:meth:`Roadmap.gap_paths`, next to the missing passage) do; K rises to their corner
        count. Without ``path_violation`` the worst particles are drawn anew. A stop before
        the seeds are made changes nothing."""
        p = self.params
        n_seed = max(1, round(PERSIST_RESEED * p.swarm_size))
        self.rounds += 1
        connected = False
        if self._path_violation is None:
            b = (self.start, self.goal, self.lower, self.upper, self.rng)
            seeds = initial_positions(p.init, n_seed, self.k, *b)
        else:
            rm = self.roadmap if self.roadmap is not None else self._new_roadmap()
            yield from rm.expand()
            connected = yield from rm.connected()
            polys, corners = yield from (rm.paths if connected else rm.gap_paths)(n_seed)
            need = int(corners.sum(axis=1).max()) - 2
            if need > self.k:
                self._raise_k(need)
            seeds = fit_waypoints(polys, corners, self.k)
        cost, viol = complete(self._evaluate(seeds))
        if connected:
            self._archive_add(seeds, cost, viol)
        worst = np.lexsort(op.order_key(self.pb_cost, self.pb_viol))[::-1][: seeds.shape[0]]
        self.x[worst], self.v[worst] = seeds, 0.0
        self.cost[worst], self.viol[worst] = cost, viol
        self.pb_x[worst] = seeds
        self.pb_cost[worst], self.pb_viol[worst] = cost, viol
        self._update_gbest()

    def _refine(self) -> Work[None]:
        """The final refinement (an addition): the :data:`REFINE_SCREEN` best distinct
        feasible personal bests and the feasible archive paths are shortcut and pulled
        :data:`SCREEN_SWEEPS` times, the :data:`REFINE_TOP` shortest of each source (so that
        a class the swarm found is not crowded out by roadmap paths, or the reverse) pulled
        for up to :data:`REFINE_SWEEPS` sweeps; each replaces its original where shorter.
        A stop keeps what was reached (every accepted move keeps a path feasible)."""
        if not self.params.refine or self._check is None:
            return
        t = time.perf_counter()
        feasible = np.nonzero(self.pb_viol <= 0.0)[0]
        order = feasible[np.argsort(self.pb_cost[feasible], kind="stable")]
        _, first = np.unique(np.round(self.pb_cost[order], 9), return_index=True)
        pick = order[np.sort(first)][:REFINE_SCREEN]  # distinct costs, best first
        a_ok = np.nonzero(self._archive[2] <= 0.0)[0]
        cand = np.concatenate((self.pb_x[pick], self._archive[0][a_ok]), axis=0)
        if cand.shape[0] == 0:
            return
        paths = op.with_endpoints(self.start, cand, self.goal)
        n_pb = pick.shape[0]
        try:
            paths, _ = yield from shortcut(paths, self._check["shortcut"])
            paths = yield from pull(paths, self._check["pull"], SCREEN_SWEEPS)
            length = path_lengths(paths)
            top = np.concatenate(
                (
                    np.argsort(length[:n_pb], kind="stable")[:REFINE_TOP],
                    n_pb + np.argsort(length[n_pb:], kind="stable")[:REFINE_TOP],
                )
            )
            paths[top] = yield from pull(paths[top], self._check["pull"], REFINE_SWEEPS)
        except Stop:
            pass  # keep what was reached
        refined = paths[:, 1:-1]
        cost, viol = complete(self._evaluate(refined))
        win = op.better(cost[:n_pb], viol[:n_pb], self.pb_cost[pick], self.pb_viol[pick])
        self.pb_x[pick[win]] = refined[:n_pb][win]
        self.pb_cost[pick[win]], self.pb_viol[pick[win]] = cost[:n_pb][win], viol[:n_pb][win]
        a_x, a_cost, a_viol = self._archive
        a_win = op.better(cost[n_pb:], viol[n_pb:], a_cost[a_ok], a_viol[a_ok])
        a_x[a_ok[a_win]] = refined[n_pb:][a_win]
        a_cost[a_ok[a_win]], a_viol[a_ok[a_win]] = cost[n_pb:][a_win], viol[n_pb:][a_win]
        self._update_gbest()
        self.refine_time += time.perf_counter() - t

    # ------------------------------------------------------------------ the operators' use

    def _move(self) -> tuple[FloatArray, FloatArray]:
        """New (positions, velocities) by eq. (4) or eqs. (6)-(12), then eq. (5) and bounds."""
        p = self.params
        r1 = self.rng.random(self.x.shape)
        r2 = self.rng.random(self.x.shape)
        if p.topology == "lbest":
            social = self.pb_x[op.ring_best(self.pb_cost, self.pb_viol, LBEST_RADIUS)]
        else:
            social = self.gbest_x
        args = (self.v, self.x, self.pb_x, social)
        if p.vrs:
            b = (self.lower, self.upper)
            v = op.vrs_velocity(*args, *b, self.w_rf, self.c1, self.c2, r1, r2)
        else:
            v = op.velocity(*args, p.inertia, p.eta1, p.eta2, r1, r2)
        return op.keep_in_bounds(self.x + v, v, self.lower, self.upper)

    def _neighbour_candidates(self) -> tuple[NDArray[np.int64], FloatArray]:
        """Eqs. (13)-(14): roulette draws by reward (relative to the global best's fitness),
        one ring move of one waypoint of each drawn personal best; radii in units of the
        mean segment length of the moved path, scaled by the ring adaptation."""
        p = self.params
        if not p.neighbourhood:
            return np.zeros(0, dtype=np.int64), self.x[:0]
        n_draws = NEIGHBOUR_DRAWS * p.swarm_size
        fit = op.scalar_fitness(self.pb_cost, self.pb_viol)
        ref = float(fit[op.best_index(self.pb_cost, self.pb_viol)])
        owner = op.roulette(op.utilisation_probability(op.reward(fit, ref)), n_draws, self.rng)
        radius, _ = op.ring_radii(p.rings, p.p_a, n_draws, self.rng)
        radius = radius * op.path_segment_scale(self.start, self.pb_x[owner], self.goal)
        radius = radius * self._ring_scale
        return owner, op.neighbour_moves(self.pb_x[owner], radius, self.lower, self.upper, self.rng)

    def _accept_neighbours(
        self, owner: NDArray[np.int64], cand: FloatArray, cost: FloatArray, viol: FloatArray
    ) -> None:
        """Greedy acceptance into the personal bests; ring adaptation by acceptance rate."""
        self.pb_x, self.pb_cost, self.pb_viol, acc = op.greedy_accept(
            owner, cand, cost, viol, self.pb_x, self.pb_cost, self.pb_viol
        )
        rate = float(np.mean(acc))
        if rate < RING_ACCEPT_LOW:
            self._ring_scale = max(self._ring_scale * RING_FACTOR, RING_SCALE_MIN)
        elif rate > RING_ACCEPT_HIGH:
            self._ring_scale = min(self._ring_scale / RING_FACTOR, 1.0)

    def _update_gbest(self) -> None:
        """Social attractor ``gbest_x`` (best personal best) and the reported best (best of
        the personal bests and the archive; it never gets worse)."""
        g = op.best_index(self.pb_cost, self.pb_viol)
        self.gbest_x = self.pb_x[g].copy()
        a_x, a_cost, a_viol = self._archive
        cost = np.concatenate(([self.pb_cost[g]], a_cost))
        viol = np.concatenate(([self.pb_viol[g]], a_viol))
        b = op.best_index(cost, viol)
        self.best_x = self.gbest_x if b == 0 else a_x[b - 1].copy()
        self.best_cost = float(cost[b])
        self.best_violation = float(viol[b])

    # ------------------------------------------------------------------ helpers

    def _evaluate(self, x: FloatArray) -> Work[tuple[FloatArray, FloatArray]]:
        """``(cost (B,), violation (B,))`` of (B, K, D) waypoints, in chunks (a stage)."""
        cost, viol = yield from self._evaluate_rows(x)
        cost = np.asarray(cost, dtype=np.float64).reshape(x.shape[0])
        viol = np.asarray(viol, dtype=np.float64).reshape(x.shape[0])
        return cost, np.where(np.isfinite(viol), viol, np.finfo(np.float64).max)

    def _new_roadmap(self) -> Roadmap:
        b = (self.start, self.goal, self.lower, self.upper)
        self.roadmap = Roadmap(*b, self._path_violation, self.rng)  # type: ignore[arg-type]
        return self.roadmap

    def _adopt(self, polys: FloatArray) -> None:
        """(B, L, D) start-to-goal polylines into the archive (K raised to their corners)."""
        corners = np.ones(polys.shape[:2], dtype=bool)
        corners[:, 1:-1] = bends(polys)
        if int(corners.sum(axis=1).max()) - 2 > self.k:
            self._raise_k(int(corners.sum(axis=1).max()) - 2)
        x = fit_waypoints(polys, corners, self.k)
        self._archive_add(x, *complete(self._evaluate(x)))
        self._update_gbest()

    def _archive_add(self, x: FloatArray, cost: FloatArray, viol: FloatArray) -> None:
        self._archive = tuple(  # type: ignore[assignment]
            np.concatenate((old, new))
            for old, new in zip(self._archive, (x, cost, viol), strict=True)
        )

    def _raise_k(self, k: int) -> None:
        """Give every particle, personal best and archive path k > K waypoints (the same
        polylines, re-traced exactly; re-evaluated); velocities are zeroed."""

        def retrace(x: FloatArray) -> FloatArray:
            paths = op.with_endpoints(self.start, x, self.goal)
            return fit_waypoints(paths, np.ones(paths.shape[:2], dtype=bool), k)

        self.k = k
        self.x, self.pb_x, a_x = retrace(self.x), retrace(self.pb_x), retrace(self._archive[0])
        self.v = np.zeros_like(self.x)
        cost, viol = complete(self._evaluate(np.concatenate((self.x, self.pb_x, a_x), axis=0)))
        n = self.x.shape[0]
        self.cost, self.viol = cost[:n], viol[:n]
        self.pb_cost, self.pb_viol = cost[n : 2 * n], viol[n : 2 * n]
        self._archive = (a_x, cost[2 * n :], viol[2 * n :])
        self._update_gbest()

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
