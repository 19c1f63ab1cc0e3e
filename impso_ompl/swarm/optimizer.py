"""SwarmOptimizer: the IMPSO loop (Algorithm 1 of Kumar & Sikander 2022), pure numpy.

:meth:`SwarmOptimizer.run` is the one driver; :meth:`SwarmOptimizer._search` names the
stages in the order they run: **initialise** (the roadmap archive; anytime: its shortest
path polished at once; then the particles), **iterate** (:meth:`~SwarmOptimizer._iteration`:
velocity and position update by eq. 4 or VRS, eqs. 6-12; the neighbourhood search, eqs.
13-14; one lazy evaluation; personal, global and reported bests), **persist** while no path
is feasible, **refine**, and with ``anytime`` (the default) **improve** rounds until the stop
condition: polish the incumbent, grow the roadmap, seed the swarm from homotopy classes not
seen yet, iterate, refine the new candidates, keep the best. Every stage is a generator that
yields between units of work (:mod:`~impso_ompl.swarm.work`) and ``run`` alone asks
``should_stop`` there; a stop keeps the best state reached (each stage says how). Every
stage's size is a count, never a time, so a seed gives the same sequence of improvements on
any machine (only the stop point moves). ``docs/algorithm.md`` states every reading and
addition and what the ablation measured.
"""

from __future__ import annotations

import contextlib
import itertools
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.swarm import operators as op
from impso_ompl.swarm.classes import class_keys, key_bytes, landmarks, path_angles
from impso_ompl.swarm.init import fit_waypoints, initial_positions
from impso_ompl.swarm.objective import Objective, ViolationFn, path_lengths
from impso_ompl.swarm.params import IMPSOParams
from impso_ompl.swarm.refine import PULL_TOL, bends, pull, shortcut, split_bends
from impso_ompl.swarm.roadmap import (
    ROADMAP_ATTEMPTS,
    ROADMAP_MAX_SAMPLES,
    ROADMAP_SAMPLES,
    Roadmap,
)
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

#: Anytime: sample draws of the initial roadmap, twice the paper protocol's 600. Measured on
#: the tuning worlds (seeds 1000.., 3 swarm seeds, core at 0.1 / 0.3 / 1 s): worst terrain
#: gap 5.4 / 0.97 / 0.14 % with 600, 0.91 / 0.10 / 0.08 % with 1200; corridors solved by 1 s
#: in 6 of 6 runs (600: 5 of 6); medians within 0.005 points; maze worst 0.06 -> 0.35 % at
#: 0.1 s (all far below the other planners' 1-3 %).
ANYTIME_INIT_SAMPLES = 1200
#: Anytime with an expensive checker (a Python ``isValid``): the archive's share of
#: ``init_roadmap`` N (10 paths at N = 40, not 20). Measured on the generic 6-D setup (tuning
#: seeds 1000-1007, stopped by iteration count): the first swarm iteration after 8-16k
#: ``isValid`` calls instead of 11-19k, the best path then the same in 6 of 8 seeds (1
#: better, 1 0.09 % longer); after 41 iterations 2.2486-2.2494 against 2.2486-2.2505, with
#: fewer calls in 6 of 8; 5 paths was up to 0.8 % longer at the first iteration.
EXPENSIVE_ARCHIVE = 0.5
#: Anytime: improvement rounds without a gain after which a run without a stop condition
#: returns (with ``should_stop`` the rounds go on until it fires).
UNSTOPPED_IMPROVE = 3
#: Anytime: swarm iterations per improvement round, after its new seeds (as persistence's).
IMPROVE_ITERATIONS = 20
#: Anytime: paths of new homotopy classes per round, as a share of N (they replace the
#: worst personal bests, as persistence's seeds do).
IMPROVE_SEEDS = 0.25
#: Anytime: most sample draws of the roadmap (about as many nodes, PRM*'s ~40 edges each:
#: ~40 MB with the edge index); beyond, fresh roadmaps of this size (bounded memory, new
#: independent chances for a better class). Twice persistence's bound: a growth to 38,400
#: draws took over a second and rarely changed the best class on the tuning worlds.
ANYTIME_MAX_SAMPLES = 2 * ROADMAP_MAX_SAMPLES
#: Polish: pull sweeps after each split, and the relative gain of a sweep below which a path
#: counts as pulled tight (as ``refine.PULL_TOL``, finer: the splits make small steps).
POLISH_SWEEPS = 200
POLISH_TOL = 1e-7
#: Polish: a split-and-pull that shortens the incumbent by less than this (relative) ends
#: its polishing until the incumbent changes; and the most vertices a polished path gets.
POLISH_GAIN = 1e-6
POLISH_MAX_VERTICES = 4096
#: Violation of a candidate that was not checked (lazy evaluation, or cut by a stop): no
#: checked candidate is worse, so it can never win a comparison.
UNKNOWN = np.inf
#: Draws a warm start with a kept roadmap adds in the region where the world changed.
WARM_REGION_DRAWS = ROADMAP_SAMPLES // 8
#: The refinement of a warm start with a kept roadmap (``warm_start(added=...)``): the
#: WARM_REFINE_SCREEN best distinct personal bests with the archive's paths shortcut (no
#: screening pulls), the WARM_REFINE_TOP shortest of each source pulled until a sweep gains
#: less than WARM_PULL_TOL (relative). Its candidates are roadmap detours of a plan that was
#: refined already; measured on the terrains (docs/algorithm.md, section 13): with the
#: navigator's other warm-plan changes, the replan 31 -> 22 ms, travelled +0.1 % (median).
WARM_REFINE_SCREEN = 8
WARM_REFINE_TOP = 1
WARM_SCREEN_SWEEPS = 0
WARM_PULL_TOL = 1e-4
#: Initial paths drawn per particle by a warm start with a kept roadmap (INIT_OVERSAMPLE's).
WARM_INIT_OVERSAMPLE = 1

_HISTORY_KEYS = (
    "iteration", "time", "best_cost", "best_violation", "feasible", "mean_cost", "checks"
)  # fmt: skip
_IMPROVEMENT_KEYS = ("time", "iteration", "checks", "cost")


class SwarmOptimizer:
    """IMPSO over K-waypoint paths between fixed ``start`` and ``goal``.

    Args:
        objective: ``f(X (N, K, D)) -> (cost (N,), violation (N,))``, row-independent; with
            a ``path_violation(paths (N, L, D))`` method the roadmap and the refinement are
            available, with ``lengths(X)`` and ``paths(X)`` (a
            :class:`~impso_ompl.swarm.objective.PathObjective`) the evaluation is lazy.
        start, goal: (D,) end states (not optimised).
        lower, upper: (D,) position bounds of every waypoint.
        params: :class:`IMPSOParams`; ``params.iterations`` is read by each :meth:`run`, so
            a caller may set ``params`` to a copy that differs in ``iterations`` only (the
            budget of the next run); the other fields take effect in a new optimizer.
        rng: the only source of randomness (None: ``default_rng(params.seed)``).

    Attributes:
        initialised: whether the swarm exists (the first stage has run).
        iteration: completed iterations; ``rounds``: persistence rounds run;
            ``improve_rounds``: anytime rounds run.
        k: waypoints per particle: ``params.waypoints``, raised (at initialisation, by a
            persistence or improvement round) to the corner count of the roadmap's paths.
        best_cost, best_violation: of the reported best (:meth:`best_path`), which covers the
            personal bests, the archive and the polished incumbent, and never gets worse.
        x, v, pb_x: (N, K, D) positions, velocities, personal bests (after initialisation).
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
        rng = np.random.default_rng(params.seed) if rng is None else rng
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"SwarmOptimizer.rng: expected numpy.random.Generator, got {rng!r}")
        self.objective, self.params, self.rng, self.dim = objective, params, rng, d
        self.iteration = self.rounds = self.improve_rounds = 0
        self.k = params.waypoints
        self.best_cost = self.best_violation = float("inf")
        self.roadmap: Roadmap | None = None
        self._carried_roadmap: Roadmap | None = None  # warm_start's, used by the first growth
        self._light = False  # warm_start(added=...): the WARM_* initialisation and refinement
        self._t0: float | None = None
        self.initialised = False
        self._hist: dict[str, list[float]] = {key: [] for key in _HISTORY_KEYS}
        self._improved: dict[str, list[float]] = {key: [] for key in _IMPROVEMENT_KEYS}
        self._ring_scale = 1.0
        self._archive = (np.zeros((0, self.k, d)), np.zeros(0), np.zeros(0))
        self._a_fresh = np.zeros(0, dtype=bool)  # archive entries not refined yet
        self._pending: list[FloatArray] = []  # add_paths before the initialisation
        # the polished incumbent: a verified feasible polyline of any length (anytime)
        self._line: FloatArray | None = None
        self._line_cost = float("inf")
        self._polish_floor = float("inf")  # an incumbent this long is polished out
        self._best_is_line = False
        self._evaluate_rows = Batch(objective)
        self._path_violation = pv = getattr(objective, "path_violation", None)
        # the refinement's and the roadmap's checks need a verdict, not a grade
        self._verdict = ok = getattr(objective, "path_verdict", pv)
        self._check = (
            None if pv is None else {site: Batch(ok) for site in ("shortcut", "pull", "split")}
        )
        self._violation_rows = None if pv is None else Batch(pv)
        self._verdict_rows = None if pv is None else Batch(ok)
        self._expensive = bool(getattr(objective, "expensive", False))
        # an additive, expensive violation is checked in chunks of segments
        segments = getattr(objective, "segment_violation", None)
        additive = bool(getattr(objective, "additive", False)) and hasattr(objective, "lengths")
        self._segment_rows = Batch(segments) if additive and segments and self._expensive else None
        # lazy: lengths first, violations only where they can matter
        self._lazy = all(hasattr(objective, m) for m in ("lengths", "paths")) and pv is not None
        self._marks = landmarks(getattr(objective, "landmarks", None), d)
        self._reference: FloatArray | None = None  # class signatures are relative to it
        self._classes: set[bytes] = set()  # homotopy classes seeded or refined
        self.w_rf, self.c1, self.c2 = op.vrs_coefficients(params.inertia, params.eta1, params.eta2)

    # ------------------------------------------------------------------ the driver

    def run(self, should_stop: StopFn | None = None) -> FloatArray:
        """Search: initialise (first call only), then with ``params.anytime`` rounds until
        ``should_stop`` fires: a persistence round while no path is feasible, else the
        improvement (polish, roadmap growth, new classes; from the second round on),
        :data:`IMPROVE_ITERATIONS` iterations, the refinement of the new candidates (without
        ``should_stop``: until :data:`UNSTOPPED_IMPROVE` rounds in a row gained nothing, or
        :data:`UNSTOPPED_ROUNDS` persistence rounds found nothing); ``params.iterations`` is
        not used. Without ``anytime`` (the paper's protocol) every call runs
        ``params.iterations`` more iterations (0: until ``should_stop``), persistence, the
        refinement, and returns.

        A second call continues the search (as OMPL's second ``solve``): anytime, with more
        improvement rounds. ``should_stop`` is asked between units of work (every few
        milliseconds); once it fires the search returns, keeping the best state reached.

        Returns:
            :meth:`best_path`.
        """
        if not self.params.anytime and self.params.iterations == 0 and should_stop is None:
            raise ValueError(
                "SwarmOptimizer.run: params.iterations = 0 means no iteration limit "
                "(until should_stop fires); pass should_stop or set iterations >= 1"
            )
        if self.trivial:
            self._stay()
        else:
            drive(self._search(unstopped=should_stop is None), should_stop)
        return self.best_path()

    @property
    def trivial(self) -> bool:
        """Whether ``start == goal`` under a path-length objective (one with ``lengths``):
        the shortest path stays where it is (length 0), and :meth:`run` and :meth:`step`
        only evaluate it (a swarm of paths between two equal points has nothing to search:
        no segment to place waypoints on). Equal means at distance 0 as the objective
        measures it (the squared distance may underflow: 5e-324 apart is 0 apart). Any
        other objective is searched as usual."""
        gap = self.goal - self.start
        return hasattr(self.objective, "lengths") and float(np.sqrt(gap @ gap)) == 0.0

    def _stay(self) -> None:
        """``start == goal``: the path of K waypoints at the start (cost 0), evaluated once,
        is the archive and the reported best; its violation is the start's."""
        if hasattr(self, "best_x"):
            return
        self._t0 = time.perf_counter()
        x = np.repeat(self.start[None, None], self.k, axis=1)  # (1, K, D)
        self._archive = (x, *complete(self._evaluate(x)))
        self._a_fresh = np.zeros(1, dtype=bool)
        self._update_gbest()

    def step(self) -> None:
        """One iteration (initialising first when needed), without stop condition or final
        refinement: for tests and for callers that drive the swarm themselves."""
        if self.trivial:
            self._stay()
            return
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

    def warm_start(
        self,
        objective: Objective,
        start: ArrayLike,
        goal: ArrayLike | None = None,
        params: IMPSOParams | None = None,
        rng: np.random.Generator | None = None,
        added: ViolationFn | None = None,
        region: tuple[ArrayLike, ArrayLike] | None = None,
    ) -> SwarmOptimizer:
        """A new optimizer for a new ``start`` (and ``goal``, default this one's) under a
        possibly changed ``objective`` (e.g. a robot that moved and sensed new obstacles),
        carrying over what this one found: its best path and its feasible archive paths,
        each re-rooted at the point nearest to the new start (:meth:`add_paths`; they are
        evaluated under the new objective), and its roadmap's nodes (re-checked,
        :meth:`Roadmap.rebased`). Same bounds and parameters unless ``params`` is given; the
        random stream continues this one's (``rng`` None: spawned from it). Nothing is done
        until the new optimizer runs.

        ``added`` (optional; same goal only): a ``(B, L, D) -> (B,)`` violation of what the
        new objective *adds* to this one's, such that a path is valid under the new
        objective iff it is valid under this one and under ``added`` (obstacles sensed since:
        knowledge only adds). The roadmap is then kept whole (:meth:`Roadmap.rerooted`:
        nodes and free edges re-checked against ``added`` only, the new start joined to its
        nearest nodes) and the initialisation takes its paths without growing it; of the
        archive only the best path is carried (the kept roadmap gives the others again); the
        particles start from :data:`WARM_INIT_OVERSAMPLE` paths each and the refinement is
        the lighter ``WARM_REFINE_*`` one (its candidates: detours of a refined plan).
        ``region`` (``(lower, upper)``, with ``added``): where the constraints were added
        (e.g. the new obstacles' box, with a margin); :data:`WARM_REGION_DRAWS` draws there
        join the kept roadmap (its samples predate those obstacles)."""
        goal_v = self.goal if goal is None else _vector("goal", goal)
        rng = self.rng.spawn(1)[0] if rng is None else rng
        new = SwarmOptimizer(
            objective, start, goal_v, self.lower, self.upper, params or self.params, rng
        )
        same_goal = np.array_equal(goal_v, self.goal)
        pv = new._path_violation
        if self.roadmap is not None and pv is not None and added is not None and same_goal:
            box = None if region is None else (_vector("region", region[0]),
                                               _vector("region", region[1]))  # fmt: skip
            new._carried_roadmap = self.roadmap.rerooted(
                new.start, pv, added, new.rng, box, WARM_REGION_DRAWS if box else 0
            )
            new._light = True
        elif self.roadmap is not None and pv is not None:
            new._carried_roadmap = self.roadmap.rebased(new.start, new.goal, pv, new.rng)
        if self._t0 is not None and np.array_equal(goal_v, self.goal):
            a_x, _, a_viol = self._archive
            old = [self.best_path()] if self.feasible else []
            kept = new._carried_roadmap is not None and new._carried_roadmap.drawn > 0
            if not kept:  # (a kept roadmap gives its paths again: the best path suffices)
                old += list(self._paths(a_x[a_viol <= 0.0])) if a_x.shape[0] else []
            rerooted = [_rerooted(p, new.start) for p in old]
            if rerooted:  # padded to one width by repeating their last vertex
                width = max(p.shape[0] for p in rerooted)
                padded = [np.pad(p, ((0, width - len(p)), (0, 0)), "edge") for p in rerooted]
                new.add_paths(np.stack(padded))
        return new

    def _search(self, unstopped: bool) -> Work[None]:
        """Algorithm 1 with this project's additions, stage by stage."""
        p = self.params
        if not self.initialised:
            yield from self._initialise()  # line 1: the archive and the particles
        yield from self._settle()  # personal bests a stopped initialisation left unchecked
        if not p.anytime:  # the paper's protocol
            yield from self._paper_protocol(unstopped)
            return
        stale = rounds = 0  # anytime: rounds until the stop condition
        for turn in itertools.count():
            if unstopped and (stale >= UNSTOPPED_IMPROVE or rounds >= UNSTOPPED_ROUNDS):
                return
            yield  # (a stopped initialisation ends here, before any of a round's set-up)
            before = (self.best_violation, self.best_cost)
            if not self.feasible:
                yield from self._persist_round()  # no path yet: more roadmap, new seeds
                rounds += 1
            elif self.iteration > 0 or self.improve_rounds > 0 or turn > 0:
                # (not right after the initialisation, which has just polished and refined)
                self.improve_rounds += 1
                yield from self._polish()  # the incumbent's class optimum, finer
                if self._path_violation is not None:
                    yield from self._new_classes()  # grow the roadmap, seed new classes
            for _ in range(IMPROVE_ITERATIONS):
                yield from self._iteration()  # lines 2-17: the paper's loop, in blocks
            yield from self._refine(fresh_only=True)  # the new candidates shortened
            stale = 0 if (self.best_violation, self.best_cost) < before else stale + 1
            yield  # a stop check every round, even one that found nothing to do

    def _paper_protocol(self, unstopped: bool) -> Work[None]:
        """``params.iterations`` iterations (0: until stopped, persisting), persistence
        while nothing is feasible, the refinement."""
        p = self.params
        if p.iterations == 0:  # no limit: iterate, persisting, until stopped
            while True:
                for _ in range(PERSIST_ITERATIONS):
                    yield from self._iteration()
                if not self.feasible:
                    yield from self._persist_round()
        for _ in range(p.iterations):  # lines 2-17: the paper's loop
            yield from self._iteration()
        rounds = 0
        while not self.feasible and not (unstopped and rounds >= UNSTOPPED_ROUNDS):
            yield from self._persist_round()  # no path yet: more roadmap, new seeds
            for _ in range(PERSIST_ITERATIONS):
                yield from self._iteration()
            rounds += 1
        yield from self._refine()  # the best paths shortened

    # ------------------------------------------------------------------ results

    @property
    def feasible(self) -> bool:
        """Whether the reported best path is collision-free (violation 0)."""
        return self.best_violation <= 0.0

    def best_path(self) -> FloatArray:
        """(L, D) reported best path including start and goal: ``L = K + 2`` (K =
        :attr:`k`) for a particle's or the archive's path; a polished incumbent (anytime)
        has as many vertices as its polishing gave it."""
        if not (self.initialised or self._best_is_line or hasattr(self, "best_x")):
            raise RuntimeError("SwarmOptimizer.best_path: call run() or step() first")
        if self._best_is_line and self._line is not None:
            return self._line.copy()
        return self._paths(self.best_x[None])[0]

    @property
    def checks(self) -> int:
        """Segments checked so far by the objective (``PathObjective.segments``; a zero-length
        segment is a state check): the collision checks of the fair clock; 0 if unknown."""
        return int(getattr(self.objective, "segments", 0))

    @property
    def improvements(self) -> dict[str, FloatArray]:
        """Each improvement of the best feasible cost, in order: ``time`` (s since the
        initialisation began), ``iteration`` (iterations completed then), ``checks``
        (:attr:`checks` then) and ``cost``. The same seed gives the same sequence on any
        machine (the schedule is in counts, not seconds); only the times differ."""
        return {k: np.asarray(v, dtype=np.float64) for k, v in self._improved.items()}

    @property
    def history(self) -> dict[str, FloatArray]:
        """Per iteration: ``iteration`` (1-based), ``time`` (s since the initialisation
        began), ``best_cost`` and ``best_violation`` (reported best after that iteration,
        before the final refinement; anytime, every improvement made since the iteration
        before), ``feasible`` (current positions known to be feasible: the lazy evaluation
        checks only those that could improve a personal best), ``mean_cost`` (mean path
        length of the current positions), ``checks`` (:attr:`checks` then)."""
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
        """Algorithm 1, line 1: the archive from the roadmap (anytime: its shortest path
        polished at once, the first refined answer), then the particles. A stop abandons
        the roadmap (keeping its shortest path if it connected), and evaluates only the
        particles and archive paths it has reached (the rest count as unchecked); the swarm
        exists afterwards in any case."""
        self._t0 = time.perf_counter()
        yield from self._start_archive()
        if self.params.anytime:  # a refined answer before the swarm's first iteration
            yield from self._polish()  # the roadmap's shortest path
            yield from self._refine(fresh_only=True)  # and one path of each archive class
        yield from self._start_swarm()

    def _start_archive(self) -> Work[None]:
        """The archive: ``init_roadmap`` N paths of a new roadmap (K raised to their corner
        count), evaluated; anytime, the roadmap's shortest path is also the first
        incumbent (a verified polyline: roadmap edges and checked shortcuts)."""
        p = self.params
        n_roadmap = round(p.init_roadmap * p.swarm_size) if self._path_violation is not None else 0
        if self._expensive and p.anytime:
            n_roadmap = round(n_roadmap * EXPENSIVE_ARCHIVE)
        polys, corners = np.zeros((0, 2, self.dim)), np.ones((0, 2), dtype=bool)
        with contextlib.suppress(Stop):
            if n_roadmap > 0:
                polys, corners = yield from self._roadmap_paths(n_roadmap)
            yield
        # K rises to the roadmap's corner count (formerly waypoints_auto: off moved the
        # ablation's medians by <= 0.1 point, but zig-zag worlds need it: golden corridor K = 21)
        if polys.shape[0]:
            self.k = max(self.k, int(corners.sum(axis=1).max()) - 2)
        self._archive = (np.zeros((0, self.k, self.dim)), np.zeros(0), np.zeros(0))
        self._a_fresh = np.zeros(0, dtype=bool)
        if polys.shape[0]:
            seeded = fit_waypoints(polys, corners, self.k)
            if p.anytime:  # (the shortest path is already the incumbent: _roadmap_paths)
                cost, viol = yield from self._evaluate(seeded, partial=True)
            else:  # the paper's protocol as recorded (tests/test_golden.py)
                cost, viol = complete(self._evaluate(seeded))
            self._archive_add(seeded, cost, viol)
        self._update_gbest()

    def _start_swarm(self) -> Work[None]:
        """The particles: ``INIT_OVERSAMPLE`` N initial paths (N with an expensive
        objective), the N best kept (feasibility first), shuffled along the lbest ring;
        velocities 0; paths added before the initialisation join the archive."""
        p = self.params
        n = p.swarm_size
        a_x, a_cost, a_viol = self._archive
        if self._expensive and p.anytime and np.any(a_viol <= 0.0):
            # a slow checker: the archive's feasible (refined) paths in turn, no new checks
            src = np.resize(np.flatnonzero(a_viol <= 0.0), n)
            x, cost, viol, fresh = a_x[src], a_cost[src], a_viol[src], self._a_fresh[src]
        else:
            over = (
                1 if self._expensive else WARM_INIT_OVERSAMPLE if self._light else INIT_OVERSAMPLE
            )
            x = initial_positions(
                p.init, n * over, self.k, self.start, self.goal, self.lower, self.upper, self.rng
            )
            cost, viol = yield from self._evaluate(x, partial=True)  # a stop: unchecked last
            fresh = np.ones(x.shape[0], dtype=bool)
        keep = np.lexsort(op.order_key(cost, viol))[:n] if x.shape[0] > n else np.arange(n)
        keep = self.rng.permutation(keep)  # mix the seeds along the lbest ring
        self.x, self.cost, self.viol = x[keep], cost[keep], viol[keep]
        # The draws of the removed initial speeds (v_init = 0): kept so that the random
        # stream, and with it every golden path (tests/test_golden.py), stays the same.
        self.rng.uniform(-1.0, 1.0, size=self.x.shape)
        self.v = np.zeros_like(self.x)
        self.pb_x, self.pb_cost, self.pb_viol = self.x.copy(), self.cost.copy(), self.viol.copy()
        self._pb_fresh = fresh[keep].copy()  # personal bests not refined yet
        self.initialised = True
        self._update_gbest()
        for polys in self._pending:
            self._adopt(polys)
        self._pending = []

    def _settle(self) -> Work[None]:
        """Check the personal bests (and archive paths) that a stop during the
        initialisation left unchecked (violation :data:`UNKNOWN`); nothing to do otherwise.
        A stop keeps the rows checked so far."""
        todo = np.flatnonzero(self.pb_viol == UNKNOWN)
        if todo.size:
            cost, viol = yield from self._evaluate(self.pb_x[todo], partial=True)
            self.pb_cost[todo], self.pb_viol[todo] = cost, viol
            at_x = np.all(self.x[todo] == self.pb_x[todo], axis=(1, 2))
            self.cost[todo[at_x]], self.viol[todo[at_x]] = cost[at_x], viol[at_x]
        a_todo = np.flatnonzero(self._archive[2] == UNKNOWN)
        if a_todo.size:
            cost, viol = yield from self._evaluate(self._archive[0][a_todo], partial=True)
            self._archive[1][a_todo], self._archive[2][a_todo] = cost, viol
        if todo.size or a_todo.size:
            self._update_gbest()

    def _roadmap_paths(self, n: int) -> Work[tuple[FloatArray, BoolArray]]:
        """``n`` paths of a new roadmap (doubled once if disconnected); none if it stays so.
        Anytime with class signatures: the shortest path of each of the ``n`` shortest
        classes (fewer if the roadmap has fewer), instead of vias spread at random; the
        shortest path is the incumbent before the classes are searched (the first answer
        comes ~10 ms sooner, and a stop during the search keeps it)."""
        rm = self._new_roadmap()
        for attempt in range(ROADMAP_ATTEMPTS):
            more = self.params.anytime and not self._expensive  # (a slow checker: 600)
            if attempt or rm.drawn == 0:  # (a warm start's rerooted roadmap is built)
                yield from rm.grow(ANYTIME_INIT_SAMPLES if more else None)
            if (yield from rm.connected()):
                if not self.params.anytime:
                    return (yield from rm.paths(n))
                polys, corners = yield from rm.paths(1)  # the shortest: the reference class
                # the first answer now, not after the vias' or classes' paths (a stop there
                # keeps it)
                self._set_line(polys[0][corners[0]])
                self._update_gbest()
                yield  # (a stop check: the answer can be published)
                if self._marks is None:
                    return (yield from rm.paths(n))  # (paths(1) drew nothing: the same)
                self._know(polys)
                more, more_c, keys = yield from rm.class_paths(
                    n - 1, self._marks, self._reference, self._classes
                )
                self._classes.update(key_bytes(keys))
                return _stacked(polys, corners, more, more_c)
        return np.zeros((0, 2, self.dim)), np.ones((0, 2), dtype=bool)

    def _iteration(self) -> Work[None]:
        """Algorithm 1, lines 4-17, for all particles at once: positions and neighbourhood
        candidates, evaluated in one batch (the candidates come from the personal bests as
        they stood at the start of the iteration: one objective call, whose fixed cost
        dominates at this size), lazily: a candidate is checked only if it is shorter than
        the personal best it competes with, or that one is infeasible (else it cannot win;
        every personal best comes out as an eager evaluation would leave it). A stop during
        the evaluation discards the iteration."""
        x, v = self._move()
        owner, cand = self._neighbour_candidates()
        n = x.shape[0]
        bar = (
            np.concatenate((self.pb_cost, self.pb_cost[owner])),
            np.concatenate((self.pb_viol, self.pb_viol[owner])),
        )
        cost, viol = yield from self._evaluate(np.concatenate((x, cand), axis=0), bar=bar)
        self.x, self.v, self.cost, self.viol = x, v, cost[:n], viol[:n]
        win = op.better(self.cost, self.viol, self.pb_cost, self.pb_viol)
        self.pb_x[win] = x[win]
        self.pb_cost[win] = self.cost[win]
        self.pb_viol[win] = self.viol[win]
        self._pb_fresh |= win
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
        the seeds are evaluated changes nothing but K."""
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
            self._raise_k(int(corners.sum(axis=1).max()) - 2)
            seeds = fit_waypoints(polys, corners, self.k)
        yield from self._reseed(seeds, archive=connected)

    def _refine(self, fresh_only: bool = False) -> Work[None]:
        """The refinement (an addition): the :data:`REFINE_SCREEN` best distinct feasible
        personal bests and the feasible archive paths are shortcut and pulled
        :data:`SCREEN_SWEEPS` times, the :data:`REFINE_TOP` shortest of each source (so that
        a class the swarm found is not crowded out by roadmap paths, or the reverse) pulled
        for up to :data:`REFINE_SWEEPS` sweeps; each replaces its original where shorter.
        ``fresh_only`` (anytime): only the paths not refined before. Every segment of a
        result has been checked as it is (``shortcut(exact=True)``, pull moves), so it needs
        no evaluation. A stop keeps what was reached (every accepted move keeps a path
        feasible and never longer)."""
        if not self.params.refine or self._check is None:
            return
        n_screen, n_top, screen_sweeps, tol = (
            (WARM_REFINE_SCREEN, WARM_REFINE_TOP, WARM_SCREEN_SWEEPS, WARM_PULL_TOL)
            if self._light
            else (REFINE_SCREEN, REFINE_TOP, SCREEN_SWEEPS, PULL_TOL)
        )
        pick = np.zeros(0, dtype=np.int64)  # before the swarm exists: the archive alone
        if self.initialised:
            feasible = np.nonzero((self.pb_viol <= 0.0) & (self._pb_fresh | (not fresh_only)))[0]
            order = feasible[np.argsort(self.pb_cost[feasible], kind="stable")]
            _, first = np.unique(np.round(self.pb_cost[order], 9), return_index=True)
            pick = order[np.sort(first)][:n_screen]  # distinct costs, best first
        a_ok = np.nonzero((self._archive[2] <= 0.0) & (self._a_fresh | (not fresh_only)))[0]
        pb_x = self.pb_x[pick] if pick.size else self._archive[0][:0]
        cand = np.concatenate((pb_x, self._archive[0][a_ok]), axis=0)
        if cand.shape[0] == 0:
            return
        paths = self._paths(cand)
        n_pb = pick.shape[0]
        stopped = False
        try:
            lazy = self._expensive
            paths, _ = yield from shortcut(paths, self._check["shortcut"], exact=True, lazy=lazy)
            if screen_sweeps:
                paths = yield from pull(paths, self._check["pull"], screen_sweeps, tol, lazy)
            length = path_lengths(paths)
            top = np.concatenate(
                (
                    np.argsort(length[:n_pb], kind="stable")[:n_top],
                    n_pb + np.argsort(length[n_pb:], kind="stable")[:n_top],
                )
            )
            paths[top] = yield from pull(paths[top], self._check["pull"], REFINE_SWEEPS, tol, lazy)
        except Stop:
            stopped = True  # keep what was reached
        refined = paths[:, 1:-1]
        cost, viol = path_lengths(paths), np.zeros(paths.shape[0])  # feasible as checked
        # each result replaces its original where better: the personal bests, the archive
        stores = [(self._archive, a_ok, slice(n_pb, None))]
        if pick.size:
            stores.append(((self.pb_x, self.pb_cost, self.pb_viol), pick, slice(0, n_pb)))
        for (s_x, s_cost, s_viol), rows, part in stores:
            win = op.better(cost[part], viol[part], s_cost[rows], s_viol[rows])
            s_x[rows[win]] = refined[part][win]
            s_cost[rows[win]], s_viol[rows[win]] = cost[part][win], viol[part][win]
        if not stopped:
            if pick.size:
                self._pb_fresh[pick] = False
            self._a_fresh[a_ok] = False
            self._know(paths)
        self._update_gbest()

    # ------------------------------------------------------------------ anytime stages

    def _new_classes(self) -> Work[None]:
        """The roadmap grows (PRM*'s neighbour count, up to :data:`ANYTIME_MAX_SAMPLES`
        draws, then fresh roadmaps); its shortest paths of up to :data:`IMPROVE_SEEDS` N
        homotopy classes not seeded or refined before (2-D with landmarks; else of via
        nodes spread over the map) join the archive and replace the worst personal bests.
        All or nothing: a stop before the seeds are evaluated changes nothing but K."""
        rm = self.roadmap if self.roadmap is not None else self._new_roadmap()
        if ANYTIME_MAX_SAMPLES > 0:  # 0: no growth in the anytime phase (an ablation)
            rm.max_samples = max(rm.max_samples, ANYTIME_MAX_SAMPLES)
            yield from rm.expand(prm_star=True)
        if not (yield from rm.connected()):
            return  # still no path: persistence's business
        n_seed = max(1, round(IMPROVE_SEEDS * self.params.swarm_size))
        if self._marks is not None:
            if self._reference is None:
                self._know(self.best_path()[None])  # the incumbent's class is known
            ref = self._reference
            assert ref is not None
            found = yield from rm.class_paths(n_seed, self._marks, ref, self._classes)
            polys, corners, keys = found
        else:
            polys, corners = yield from rm.paths(n_seed)
            keys = None
        if polys.shape[0] == 0:
            return
        self._raise_k(int(corners.sum(axis=1).max()) - 2)
        seeds = fit_waypoints(polys, corners, self.k)
        yield from self._reseed(seeds, archive=True)
        if keys is not None:
            self._classes.update(key_bytes(keys))

    def _polish(self) -> Work[None]:
        """The incumbent's class optimum, more finely: its bends split in two
        (:func:`~impso_ompl.swarm.refine.split_bends`) and pulled tight (up to
        :data:`POLISH_SWEEPS` sweeps); the result (any vertex count, at most
        :data:`POLISH_MAX_VERTICES`) becomes the incumbent where shorter. A polish that
        gains less than :data:`POLISH_GAIN` leaves this incumbent alone from then on. A stop
        keeps what was reached (splits and pulls never lengthen, never collide)."""
        if not (self.params.refine and self._check is not None and self.feasible):
            return
        path = self.best_path()
        if self.best_cost >= self._polish_floor or path.shape[0] >= POLISH_MAX_VERTICES:
            return
        keep = np.ones(path.shape[0], dtype=bool)  # repeated vertices dropped (exact)
        keep[1:] = np.any(path[1:] != path[:-1], axis=1)
        path = path[keep]
        before = self.best_cost
        try:
            path = yield from self._reenter(path)
            path = yield from split_bends(path, self._check["split"], self._expensive)
        except Stop:
            return
        pulled = pull(path[None], self._check["pull"], POLISH_SWEEPS, POLISH_TOL, self._expensive)
        out = (yield from pulled)[0]
        try:
            yield  # pull keeps its progress under a stop: was it cut short?
            pulled_tight = True
        except Stop:
            pulled_tight = False
        length = float(path_lengths(out[None])[0])
        if length < before:
            self._set_line(out)
            self._update_gbest()
        if pulled_tight and length > before * (1.0 - POLISH_GAIN):
            self._polish_floor = min(before, length)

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
        unknown = ~np.isfinite(fit)  # unchecked personal bests (a stopped initialisation)
        if unknown.any():
            fit = np.where(unknown, np.max(fit[~unknown], initial=0.0), fit)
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
        the personal bests, the archive and the polished incumbent; it never gets worse);
        a better feasible cost is logged in :attr:`improvements`."""
        a_x, a_cost, a_viol = self._archive
        if self.initialised:
            g = op.best_index(self.pb_cost, self.pb_viol)
            self.gbest_x = self.pb_x[g].copy()
            cost = np.concatenate(([self.pb_cost[g]], a_cost))
            viol = np.concatenate(([self.pb_viol[g]], a_viol))
            xs = [self.gbest_x]
        else:  # the archive alone (the particles come next)
            cost, viol, xs = a_cost, a_viol, []
        if cost.shape[0]:
            b = op.best_index(cost, viol)
            self.best_x = xs[0] if b < len(xs) else a_x[b - len(xs)].copy()
            self.best_cost, self.best_violation = float(cost[b]), float(viol[b])
        # the incumbent (feasible) beats an infeasible best, or a feasible one that is longer
        line_wins = self._line is not None and (
            not self.feasible or self._line_cost < self.best_cost
        )
        self._best_is_line = line_wins or (self._line is not None and cost.shape[0] == 0)
        if self._best_is_line:
            self.best_cost, self.best_violation = self._line_cost, 0.0
        log = self._improved
        if self.feasible and (not log["cost"] or self.best_cost < log["cost"][-1]):
            assert self._t0 is not None
            log["time"].append(time.perf_counter() - self._t0)
            log["iteration"].append(self.iteration)
            log["checks"].append(self.checks)
            log["cost"].append(self.best_cost)

    def _reenter(self, path: FloatArray) -> Work[FloatArray]:
        """With a goal region: the (L, D) path's last segment aimed at ``goal`` again and cut
        where it enters the region (where that is shorter and free), so that the end slides
        along the region's boundary as the path tightens; unchanged without a region."""
        collapse = getattr(self.objective, "collapse", None)
        if getattr(self.objective, "goal_region", None) is None or path.shape[0] < 2:
            return path
        aimed = collapse(np.concatenate((path[:-1], self.goal[None]))[None])[0]
        keep = np.ones(aimed.shape[0], dtype=bool)
        keep[1:] = np.any(aimed[1:] != aimed[:-1], axis=1)
        aimed = aimed[keep]
        if path_lengths(aimed[None])[0] >= path_lengths(path[None])[0]:
            return path
        k = path.shape[0] - 2  # the new segments start at the old last vertex but one
        assert self._check is not None
        tail = aimed[k:]
        free = (yield from self._check["split"](tail[None])) <= 0.0
        return aimed if bool(free[0]) else path

    def _paths(self, x: FloatArray) -> FloatArray:
        """(B, K + 2, D) paths of (B, K, D) waypoints, as the objective evaluates them."""
        obj: Any = self.objective
        return obj.paths(x) if self._lazy else op.with_endpoints(self.start, x, self.goal)

    def _set_line(self, poly: FloatArray) -> None:
        """A verified feasible (L, D) start-to-goal polyline as a candidate incumbent (cut at
        its entry into the goal region, if the objective has one)."""
        collapse = getattr(self.objective, "collapse", None)
        poly = poly if collapse is None else collapse(poly[None])[0]
        length = float(path_lengths(poly[None])[0])
        if length < self._line_cost:
            self._line, self._line_cost = poly.copy(), length

    def _reseed(self, seeds: FloatArray, archive: bool) -> Work[None]:
        """(B, K, D) seeds, evaluated (``archive``: and added to the archive), in place of the
        B worst personal bests (positions and personal bests; velocities zeroed). A stop
        during the evaluation changes nothing."""
        cost, viol = yield from self._evaluate(seeds)
        if archive:
            self._archive_add(seeds, cost, viol)
        worst = np.lexsort(op.order_key(self.pb_cost, self.pb_viol))[::-1][: seeds.shape[0]]
        self.x[worst], self.v[worst] = seeds, 0.0
        self.cost[worst], self.viol[worst] = cost, viol
        self.pb_x[worst] = seeds
        self.pb_cost[worst], self.pb_viol[worst] = cost, viol
        self._pb_fresh[worst] = True
        self._update_gbest()

    def _know(self, paths: FloatArray) -> None:
        """Mark the classes of (B, L, D) feasible paths as known (2-D with landmarks); the
        first path known is the reference of every signature."""
        if self._marks is None or paths.shape[0] == 0:
            return
        angles = path_angles(paths, self._marks)
        if self._reference is None:
            self._reference = angles[0].copy()
        self._classes.update(key_bytes(class_keys(angles, self._reference)))

    # ------------------------------------------------------------------ helpers

    def _evaluate(
        self,
        x: FloatArray,
        bar: tuple[FloatArray, FloatArray] | None = None,
        partial: bool = False,
    ) -> Work[tuple[FloatArray, FloatArray]]:
        """``(cost (B,), violation (B,))`` of (B, K, D) waypoints, in chunks (a stage).

        Lazy when the objective has ``lengths``: all costs first; with ``bar = (cost (B,),
        violation (B,))`` of what each row competes with, only the rows that could beat it
        (shorter, or it is infeasible) are checked, the others get :data:`UNKNOWN`.
        ``partial``: a stop ends the checks with the rows done (the rest UNKNOWN) instead of
        unwinding the caller.
        """
        b = x.shape[0]
        checked = np.zeros(b, dtype=bool)
        if not self._lazy:  # an objective without lengths: the whole objective, row chunks
            out, m = yield from self._evaluate_rows.prefix(x, partial)
            cost, viol = np.full(b, np.inf), np.full(b, UNKNOWN)
            if m:
                cost[:m] = np.asarray(out[0], dtype=np.float64).reshape(m)
                viol[:m] = np.asarray(out[1], dtype=np.float64).reshape(m)
                checked[:m] = True
        else:
            obj: Any = self.objective
            cost = np.asarray(obj.lengths(x), dtype=np.float64).reshape(b)
            viol = np.full(b, UNKNOWN)
            rows = np.arange(b)
            if bar is not None:
                rows = np.flatnonzero((bar[1] > 0.0) | (cost < bar[0]))
            paths = obj.paths(x[rows])
            if self._segment_rows is not None and bar is not None and not partial:
                # against a feasible rival a verdict decides (no grade: fewer checks)
                sure = bar[1][rows] <= 0.0
                free = (yield from self._verdict_rows(paths[sure])) <= 0.0
                viol[rows[sure][free]], checked[rows[sure][free]] = 0.0, True
                rows, paths = rows[~sure], paths[~sure]  # (a blocked one stays UNKNOWN)
            if self._segment_rows is not None:  # additive and expensive: segment chunks
                done, values = yield from self._segment_check(paths, partial)
                viol[rows[done]], checked[rows[done]] = values[done], True
            else:
                assert self._violation_rows is not None
                out, m = yield from self._violation_rows.prefix(paths, partial)
                if m:
                    viol[rows[:m]] = np.asarray(out, dtype=np.float64).reshape(m)
                    checked[rows[:m]] = True
        viol[checked & ~np.isfinite(viol)] = np.finfo(np.float64).max
        return cost, viol

    def _segment_check(
        self, paths: FloatArray, partial: bool
    ) -> Work[tuple[BoolArray, FloatArray]]:
        """``(done (B,), violation (B,))`` of (B, L, D) paths through an additive violation:
        the distinct segments checked in chunks (of segments: a slow checker's stop latency
        is a few segments, not a path), summed per path. ``partial``: a stop keeps the paths
        whose segments were all checked."""
        b, n_v, d = paths.shape
        if b == 0:  # (every candidate was decided without a check)
            return np.zeros(0, dtype=bool), np.zeros(0)
        flat = np.concatenate((paths[:, :-1], paths[:, 1:]), axis=2).reshape(-1, 2 * d)
        unique, inverse = np.unique(flat, axis=0, return_inverse=True)  # (S, 2 D) segments
        assert self._segment_rows is not None
        out, m = yield from self._segment_rows.prefix(unique.reshape(-1, 2, d), partial)
        values = np.full(unique.shape[0], np.nan)
        if m:
            values[:m] = np.asarray(out, dtype=np.float64).reshape(m)
        per_seg = values[inverse.reshape(-1)].reshape(b, n_v - 1)
        done = ~np.isnan(per_seg).any(axis=1)
        return done, np.where(done, np.nan_to_num(per_seg).sum(axis=1), UNKNOWN)

    def _new_roadmap(self) -> Roadmap:
        rm = self._carried_roadmap  # warm start: the previous roadmap's nodes
        if rm is None:
            b = (self.start, self.goal, self.lower, self.upper)
            rm = Roadmap(*b, self._verdict, self.rng)  # type: ignore[arg-type]
        self._carried_roadmap = None
        rm.lazy = self._expensive  # LazyPRM for a slow checker
        self.roadmap = rm
        return rm

    def _adopt(self, polys: FloatArray) -> None:
        """(B, L, D) start-to-goal polylines into the archive (K raised to their corners);
        the feasible ones also count as they are (a candidate incumbent of any vertex count:
        tracing with K waypoints may round a nearly straight stretch)."""
        corners = np.ones(polys.shape[:2], dtype=bool)
        corners[:, 1:-1] = bends(polys)
        self._raise_k(int(corners.sum(axis=1).max()) - 2)
        x = fit_waypoints(polys, corners, self.k)
        self._archive_add(x, *complete(self._evaluate(x)))
        if self._path_violation is not None:
            whole = getattr(self.objective, "collapse", lambda p: p)(polys)
            viol = complete(Batch(self._path_violation)(whole))
            for poly in whole[viol <= 0.0]:
                self._set_line(poly)
        self._update_gbest()

    def _archive_add(self, x: FloatArray, cost: FloatArray, viol: FloatArray) -> None:
        self._archive = tuple(  # type: ignore[assignment]
            np.concatenate((old, new))
            for old, new in zip(self._archive, (x, cost, viol), strict=True)
        )
        self._a_fresh = np.concatenate((self._a_fresh, np.ones(x.shape[0], dtype=bool)))

    def _raise_k(self, k: int) -> None:
        """Give every particle, personal best and archive path k waypoints if k > K (the
        same polylines, re-traced exactly; re-evaluated; velocities zeroed)."""
        if k <= self.k:
            return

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
        h["feasible"].append(int(np.count_nonzero(self.viol <= 0.0)))  # known to be
        h["mean_cost"].append(float(np.mean(self.cost)))
        h["checks"].append(self.checks)


def _stacked(
    polys: FloatArray, corners: BoolArray, more: FloatArray, more_c: BoolArray
) -> tuple[FloatArray, BoolArray]:
    """(B1 + B2, L, D) polylines and corner masks of two batches, the shorter padded at its
    end (the last vertex repeated, not a corner)."""
    width = max(polys.shape[1], more.shape[1])

    def pad(p: FloatArray, c: BoolArray) -> tuple[FloatArray, BoolArray]:
        extra = width - p.shape[1]
        c = np.pad(c, ((0, 0), (0, extra)))  # (a copy)
        c[:, width - extra - 1], c[:, -1] = False, True  # the goal's last copy is the corner
        return np.pad(p, ((0, 0), (0, extra), (0, 0)), mode="edge"), c

    (a, ac), (b, bc) = pad(polys, corners), pad(more, more_c)
    return np.concatenate((a, b)), np.concatenate((ac, bc))


def _rerooted(path: FloatArray, start: FloatArray) -> FloatArray:
    """(L', D) ``path`` from its point nearest to ``start`` on, with ``start`` put first."""
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(
        np.einsum("sd,sd->s", start - a, ab) / np.maximum(np.einsum("sd,sd->s", ab, ab), 1e-300),
        0,
        1,
    )
    foot = a + t[:, None] * ab
    k = int(np.argmin(np.linalg.norm(foot - start, axis=1)))
    return np.concatenate((start[None], foot[k][None], path[k + 1 :]), axis=0)


def _vector(name: str, value: ArrayLike) -> FloatArray:
    arr = np.array(value, dtype=np.float64).reshape(-1)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ValueError(f"SwarmOptimizer.{name}: must be a non-empty finite vector, got {value!r}")
    return arr
