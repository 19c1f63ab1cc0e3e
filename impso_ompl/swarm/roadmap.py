"""A random roadmap of valid states and motions, grown on demand (an addition to the paper).

Used twice by :class:`~impso_ompl.swarm.optimizer.SwarmOptimizer`:

* at initialisation (``IMPSOParams.init_roadmap``): :data:`ROADMAP_SAMPLES` draws, doubled
  once if start and goal stay disconnected (:data:`ROADMAP_ATTEMPTS`); its feasible
  ``start -> via -> goal`` paths fill the archive (:meth:`Roadmap.paths`);
* by persistence: while no feasible path is known after the iteration budget, each round
  doubles the draws (:meth:`Roadmap.expand`) up to :data:`ROADMAP_MAX_SAMPLES` (memory
  bound); a roadmap at that size that is still disconnected is replaced by a fresh one of
  the same size. While disconnected, :meth:`Roadmap.gap_paths` gives the swarm seeds that
  are valid except for one jump between the start's and the goal's components.

Nodes are the start (index 0), the goal (1) and valid samples: uniform draws plus Gaussian
boundary and bridge samples (:func:`roadmap_samples`). Each node is joined to its
:data:`ROADMAP_NEIGHBOURS` nearest where the straight motion is valid; a pair's verdict is
computed once and kept when the roadmap grows (every pair ever among a node's nearest stays
an edge). Shortest paths are exact (label-correcting Bellman-Ford over the nodes whose
distance changed). Every draw comes from the ``numpy.random.Generator`` passed in.

Every method is a stage (:mod:`~impso_ompl.swarm.work`) that yields between blocks of
work (sample and edge checks in row chunks, nearest-neighbour blocks, shortest-path
sweeps); :meth:`grow` and :meth:`expand` commit only at their end, so a stop leaves the
roadmap as it was.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from impso_ompl.swarm.classes import class_keys, tree_angles
from impso_ompl.swarm.init import kept_first
from impso_ompl.swarm.operators import norms
from impso_ompl.swarm.refine import bends, shortcut
from impso_ompl.swarm.work import Batch, Stop, Work, complete

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]
ViolationFn = Callable[[FloatArray], FloatArray]

#: Sample draws of the initial roadmap (the parameter ``roadmap_samples`` until the ablation
#: of docs/ablation.md, where it was never varied; 600 was chosen on the tuning worlds).
ROADMAP_SAMPLES = 600
#: Nearest neighbours tried per roadmap node.
ROADMAP_NEIGHBOURS = 20
#: Via nodes are drawn among those whose detour (start -> via -> goal) is at most this
#: factor times the roadmap's shortest path.
ROADMAP_DETOUR = 1.5
#: Vertices ahead tried by the windowed shortcut of long roadmap paths.
SHORTCUT_WINDOW = 12
#: Paths with at most this many vertices get the all-pairs shortcut directly.
SHORTCUT_FULL = 40
#: Standard deviations of the Gaussian/bridge partner draws, fractions of the diagonal.
SAMPLE_SIGMAS = (0.01, 0.03)
#: Roadmap attempts at initialisation: ``samples`` states, then as many again (the roadmap
#: doubles once if start and goal are disconnected). Bounded, so that an unsolvable or very
#: narrow problem costs the initialisation at most about twice a normal roadmap; further
#: growth is the persistence rounds' job.
ROADMAP_ATTEMPTS = 2
#: Most sample draws one roadmap holds (about as many nodes and 20 edges per node): the
#: memory bound of the persistence rounds.
ROADMAP_MAX_SAMPLES = 9600
#: Distances computed per block of the nearest-neighbour search in 2-D (0.5 MB of float64; a
#: block takes about 1 ms, the stop latency there); D / 2 times fewer in D dimensions.
KNN_BLOCK_ENTRIES = 1 << 16
#: Pair code base: pair (i, j), i < j, is ``i * CODE_BASE + j``.
CODE_BASE = 1 << 32
#: Above this many nodes (2-D) the nearest neighbours are searched on a grid (linear time,
#: approximate); initial roadmaps (about 600-1300 nodes by default) keep the exact search.
GRID_MIN_NODES = 2048
#: From this many nodes (2-D) up to GRID_MIN_NODES, the exact search goes through the grid
#: with a certificate (the same pairs; measured 23 -> 7.6 ms at 1,100 uniform nodes, 10.7
#: -> 4.7 at 700: the initial anytime roadmap's search was half of its first answer's time).
EXACT_GRID_MIN_NODES = 256
#: Candidate pairs gathered per block of the grid search (stop latency about 2-5 ms).
GRID_BLOCK_PAIRS = 1 << 15
#: Most (start component x goal component) distances :meth:`Roadmap.gap_paths` computes;
#: larger components are subsampled (uniformly, from the roadmap's generator).
GAP_MAX_ENTRIES = 1 << 23
#: Arcs per unit of work of the graph build and of a shortest-path tree's predecessors
#: (~1-4 ms each).
ARC_BLOCK = 1 << 15
#: Lazy roadmap (an expensive checker): most shortest-path searches per connectivity query,
#: each checking the unchecked edges of the current shortest path (Bohlin & Kavraki 2000);
#: the next query goes on where this one stopped.
LAZY_ROUNDS = 64
#: Via nodes of :meth:`Roadmap.class_paths` have a roadmap detour of at most this factor
#: times the shortest roadmap path: a class whose roadmap path is 50 % longer rarely
#: refines below the incumbent (refinement shortens roadmap paths by 3-15 % on the terrains).
CLASS_DETOUR = 1.5


def prm_star_neighbours(nodes: int, dim: int) -> int:
    """PRM*'s neighbour count ``ceil(e (1 + 1/d) log n)`` (Karaman & Frazzoli 2011), with
    which the roadmap's shortest path converges to the optimum as n grows; never fewer than
    :data:`ROADMAP_NEIGHBOURS`."""
    k = math.ceil(math.e * (1.0 + 1.0 / dim) * math.log(max(nodes, 2)))
    return max(ROADMAP_NEIGHBOURS, k)


def _ranges(first: IntArray, count: IntArray) -> IntArray:
    """Concatenation of ``arange(first[i], first[i] + count[i])`` over i."""
    total = int(count.sum())
    return np.repeat(first - np.cumsum(count) + count, count) + np.arange(total)


@dataclass(frozen=True)
class Graph:
    """An undirected graph in both directions: ``u[e] -> v[e]`` with length ``ww[e]`` (2E,),
    and the same arcs grouped by source (CSR: ``nbr``, ``wt``, ``indptr`` (V + 1,))."""

    n_nodes: int
    u: IntArray
    v: IntArray
    ww: FloatArray
    indptr: IntArray
    nbr: IntArray
    wt: FloatArray

    @classmethod
    def build(cls, n_nodes: int, eu: IntArray, ev: IntArray, w: FloatArray) -> Work[Graph]:
        """From (E,) undirected edges ``eu[e] - ev[e]`` of length ``w[e] >= 0``, a stage:
        the arcs grouped by source (a stable counting sort) in blocks of :data:`ARC_BLOCK`
        arcs, one unit of work each (a 20,000-node PRM* roadmap has ~1.5 million arcs: one
        sort of them all took 0.1-0.2 s)."""
        u = np.concatenate((eu, ev))
        v = np.concatenate((ev, eu))
        yield
        ww = np.concatenate((w, w))
        indptr = np.concatenate(([0], np.cumsum(np.bincount(u, minlength=n_nodes))))
        fill = indptr[:-1].copy()  # next free slot of each source
        nbr, wt = np.empty_like(v), np.empty_like(ww)
        for b0 in range(0, u.shape[0], ARC_BLOCK):
            yield
            ub = u[b0 : b0 + ARC_BLOCK]
            order = np.argsort(ub, kind="stable")
            us = ub[order]
            run = np.concatenate(([True], us[1:] != us[:-1]))
            first = np.maximum.accumulate(np.where(run, np.arange(us.size), 0))
            pos = fill[us] + np.arange(us.size) - first  # equal sources keep their order
            nbr[pos], wt[pos] = v[b0 : b0 + ARC_BLOCK][order], ww[b0 : b0 + ARC_BLOCK][order]
            fill += np.bincount(ub, minlength=n_nodes)
        return cls(n_nodes, u, v, ww, indptr, nbr, wt)


def shortest_tree(graph: Graph, source: int) -> Work[tuple[FloatArray, IntArray]]:
    """Single-source shortest paths (a stage: one unit per sweep).

    Label-correcting Bellman-Ford: each sweep relaxes the arcs out of the nodes whose
    distance changed in the previous one (vectorised); exact, since the fixed point is
    unique.

    Returns:
        ``(dist (V,), pred (V,))``; unreachable nodes have ``inf`` and pred -1.
    """
    n_nodes, u, v, ww = graph.n_nodes, graph.u, graph.v, graph.ww
    indptr, nbr, wt = graph.indptr, graph.nbr, graph.wt
    dist = np.full(n_nodes, np.inf)
    dist[source] = 0.0
    active = np.array([source], dtype=np.int64)
    while active.size:
        yield
        lo = indptr[active]
        cnt = indptr[active + 1] - lo
        total = int(cnt.sum())
        if total == 0:
            break
        tgt_idx = _ranges(lo, cnt)
        tgt = nbr[tgt_idx]
        cand = np.repeat(dist[active], cnt) + wt[tgt_idx]
        better = cand < dist[tgt]
        if not better.any():
            break
        tgt, cand = tgt[better], cand[better]
        np.minimum.at(dist, tgt, cand)
        mark = np.zeros(n_nodes, dtype=bool)
        mark[tgt] = True
        active = np.flatnonzero(mark)
    pred = np.full(n_nodes, -1, dtype=np.int64)
    for b0 in range(0, u.shape[0], ARC_BLOCK):  # in order: the last tight arc wins
        yield
        ub, vb = u[b0 : b0 + ARC_BLOCK], v[b0 : b0 + ARC_BLOCK]
        cand = dist[ub] + ww[b0 : b0 + ARC_BLOCK]
        # dist[u] < dist[v] keeps the tree acyclic even with zero-length edges
        tight = np.isfinite(cand) & (cand == dist[vb]) & (dist[ub] < dist[vb])
        pred[vb[tight]] = ub[tight]
    return dist, pred


def tree_paths(pred: IntArray, leaves: IntArray, max_len: int) -> IntArray:
    """(B, W) node sequences leaf -> root by following ``pred`` (root repeated at the end),
    W <= ``max_len``: cut after the column where every sequence has reached its root."""
    out = np.empty((leaves.shape[0], max_len), dtype=np.int64)
    cur = leaves.copy()
    for j in range(max_len):
        out[:, j] = cur
        nxt = pred[cur]
        if np.all(nxt < 0):  # every sequence has reached the root
            return out[:, : j + 1]
        cur = np.where(nxt >= 0, nxt, cur)
    return out


def roadmap_samples(
    m: int, lower: FloatArray, upper: FloatArray, check: Batch, rng: np.random.Generator
) -> Work[FloatArray]:
    """Valid states: ``m`` uniform draws kept where valid, plus boundary and bridge samples.

    For each uniform ``q1`` a partner ``q2 = q1 + N(0, sigma^2 I)`` is drawn (sigma a
    fraction of the bounds' diagonal, half of the pairs at each of ``SAMPLE_SIGMAS``):

    - Gaussian sampling (Boor, Overmars & van der Stappen 1999): exactly one of the pair
      valid -> keep it; this puts nodes along obstacle boundaries, around wall ends;
    - bridge test (Hsu et al. 2003): both invalid and their midpoint valid -> keep the
      midpoint; this puts nodes inside narrow gaps between obstacles, where uniform
      sampling almost never lands and which short paths thread.

    Returns:
        (P, D) distinct valid states.
    """
    d = lower.shape[0]
    diag = float(np.linalg.norm(upper - lower))
    sigma = np.where(np.arange(m) % 2 == 0, SAMPLE_SIGMAS[0], SAMPLE_SIGMAS[1]) * diag
    q1 = rng.uniform(lower, upper, size=(m, d))
    q2 = np.clip(q1 + sigma[:, None] * rng.standard_normal((m, d)), lower, upper)
    mid = 0.5 * (q1 + q2)
    three = np.concatenate((q1, q2, mid), axis=0)
    ok = (yield from check(np.stack((three, three), axis=1))) <= 0.0
    ok1, ok2, ok3 = ok[:m], ok[m : 2 * m], ok[2 * m :]
    boundary = np.concatenate((q1[ok1 & ~ok2], q2[ok2 & ~ok1]), axis=0)
    bridge = mid[~ok1 & ~ok2 & ok3]
    pts = np.concatenate((q1[ok1], boundary, bridge), axis=0)
    return unique_rows(pts)  # clipping can repeat a point


def sorted_unique(a: IntArray, kind: str | None = None) -> IntArray:
    """``np.unique`` of a 1-D integer array (sorted), by one sort (faster than the hash
    table ``np.unique`` uses for large arrays; ``kind="stable"`` merges sorted runs fast)."""
    a = np.sort(a, kind=kind)  # type: ignore[arg-type]
    return a[np.concatenate(([True], a[1:] != a[:-1]))] if a.size else a


def unique_rows(pts: FloatArray) -> FloatArray:
    """``np.unique(pts, axis=0)`` (rows sorted lexicographically); for D = 2 through a
    complex view, which gives the same rows about 10 times faster."""
    if pts.shape[1] != 2:
        return np.unique(pts, axis=0)
    flat = np.ascontiguousarray(pts).view(np.complex128).ravel()
    return np.unique(flat).view(np.float64).reshape(-1, 2)


def nearest_pairs(nodes: FloatArray, k: int) -> Work[IntArray]:
    """Sorted distinct codes ``i * CODE_BASE + j`` (i < j) of every node's k nearest others.

    Exact for up to :data:`GRID_MIN_NODES` nodes or D != 2: in 2-D from
    :data:`EXACT_GRID_MIN_NODES` nodes on through the grid with a certificate
    (:func:`grid_nearest_pairs` ``exact=True``, the same pairs 3-5 times faster), else in row
    blocks of at most :data:`KNN_BLOCK_ENTRIES` distances (memory bound; one unit of work
    each). Beyond :data:`GRID_MIN_NODES` nodes in 2-D, the approximate grid search.
    """
    v_n = nodes.shape[0]
    nb = min(k, v_n - 1)
    if nb < 1:
        return np.zeros(0, dtype=np.int64)
    if nodes.shape[1] == 2 and v_n > EXACT_GRID_MIN_NODES:
        return (yield from grid_nearest_pairs(nodes, nb, exact=v_n <= GRID_MIN_NODES))
    return (yield from _brute_pairs(nodes, np.arange(v_n), nb))


def _brute_pairs(nodes: FloatArray, rows: IntArray, k: int) -> Work[IntArray]:
    """Sorted distinct codes of the k nearest others of the nodes ``rows`` (all distances,
    in blocks of at most :data:`KNN_BLOCK_ENTRIES`; one unit of work each)."""
    v_n = nodes.shape[0]
    step = max(1, 2 * KNN_BLOCK_ENTRIES // (v_n * nodes.shape[1]))  # (D / 2 times fewer rows)
    codes = _Codes()
    for b0 in range(0, rows.size, step):
        yield
        blk = rows[b0 : b0 + step]
        diff = nodes[blk, None, :] - nodes[None, :, :]
        dist2 = np.einsum("ijk,ijk->ij", diff, diff)
        dist2[np.arange(blk.size), blk] = np.inf
        near = np.argpartition(dist2, k - 1, axis=1)[:, :k]  # (B, k)
        eu = np.repeat(blk, k)
        ev = near.reshape(-1)
        lo, hi = np.minimum(eu, ev), np.maximum(eu, ev)
        codes.add((lo * CODE_BASE + hi)[lo != hi])
    return (yield from codes.result())


def grid_nearest_pairs(nodes: FloatArray, k: int, exact: bool = False) -> Work[IntArray]:
    """Approximate k nearest neighbours of (V, 2) nodes in linear time; codes as
    :func:`nearest_pairs`.

    The bounding box is cut into square cells holding about k nodes on average; each node's
    candidates are the nodes of the 3 x 3 cells around its own, and its k nearest
    candidates are kept (exact whenever its k-th nearest neighbour lies within one cell
    side; a node in a sparse region may get fewer). Blocks of nodes with about
    :data:`GRID_BLOCK_PAIRS` candidate pairs, one unit of work each.

    ``exact``: a node's k nearest candidates are its k nearest nodes when there are k of
    them and the k-th is nearer than any point outside its 3 x 3 cells (a side on the
    grid's border has nothing beyond); the other nodes (sparse regions, the corners of
    obstacles) are searched against all nodes. So the pairs are exactly those of the
    search over all distances (but for exact ties at a k-th distance, which either may
    break differently).
    """
    v_n = nodes.shape[0]
    lo = nodes.min(axis=0)
    span = nodes.max(axis=0) - lo
    least = 1e-12 * min(float(span.max()), 1.0) or 1e-12  # relative on tiny worlds
    span = np.maximum(span, least)
    side = max(float(np.sqrt(span[0] * span[1] * k / v_n)), least)
    g = np.maximum(np.ceil(span / side).astype(np.int64), 1)
    cell = np.minimum(((nodes - lo) / side).astype(np.int64), g - 1)  # (V, 2)
    cid = cell[:, 0] * g[1] + cell[:, 1]
    order = np.argsort(cid, kind="stable")
    sorted_cid = cid[order]
    all_cells = np.arange(int(g[0] * g[1]))
    first = np.searchsorted(sorted_cid, all_cells, side="left")
    count = np.searchsorted(sorted_cid, all_cells, side="right") - first
    offsets = np.array([(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)])  # (9, 2)
    xs, ys = nodes[:, 0], nodes[:, 1]
    per_node = max(1, GRID_BLOCK_PAIRS // (len(offsets) * max(k, 1)))
    codes = _Codes()
    unsure: list[IntArray] = []  # (exact) nodes whose candidates may miss a neighbour
    for b0 in range(0, v_n, per_node):
        yield
        blk = np.arange(b0, min(v_n, b0 + per_node))
        nc = cell[blk][None, :, :] + offsets[:, None, :]  # (9, B, 2) neighbour cells
        ok = np.all((nc >= 0) & (nc < g), axis=2)
        c = np.where(ok, nc[..., 0] * g[1] + nc[..., 1], 0)
        cnt = np.where(ok, count[c], 0).ravel()  # (9 B,) candidates per (offset, node)
        base = (np.cumsum(cnt.reshape(ok.shape), axis=0) - cnt.reshape(ok.shape)).ravel()
        node = np.tile(np.arange(blk.size), len(offsets))
        pos = _ranges(first[c].ravel(), cnt)  # into ``order``
        row = np.repeat(node, cnt)
        col = np.repeat(base, cnt) + _ranges(np.zeros_like(cnt), cnt)
        width = int(cnt.reshape(ok.shape).sum(axis=0).max())
        cand = np.full((blk.size, width), -1, dtype=np.int64)  # padded candidate table
        cand[row, col] = order[pos]
        valid = (cand >= 0) & (cand != blk[:, None])
        cj = np.where(valid, cand, 0)
        d2 = (xs[cj] - xs[blk, None]) ** 2 + (ys[cj] - ys[blk, None]) ** 2
        d2 = np.where(valid, d2, np.inf)
        if width > k:
            near = np.argpartition(d2, k - 1, axis=1)[:, :k]
            cj = np.take_along_axis(cj, near, axis=1)
            d2 = np.take_along_axis(d2, near, axis=1)
            valid = np.isfinite(d2)
        if exact:
            sure = _certified(nodes[blk], cell[blk], lo, side, g, d2, k)
            unsure.append(blk[~sure])
            cj, valid = cj[sure], valid[sure]
            blk = blk[sure]
        i = np.broadcast_to(blk[:, None], cj.shape)[valid]
        j = cj[valid]
        lo_, hi_ = np.minimum(i, j), np.maximum(i, j)
        codes.add(lo_ * CODE_BASE + hi_)
    if unsure:
        rest = np.concatenate(unsure)
        if rest.size:
            codes.add((yield from _brute_pairs(nodes, rest, k)))
    return (yield from codes.result())


def _certified(
    pts: FloatArray,
    cell: IntArray,
    lo: FloatArray,
    side: float,
    g: IntArray,
    d2: FloatArray,
    k: int,
) -> NDArray[np.bool_]:
    """(B,) whether each of the (B, 2) points ``pts`` (grid cells ``cell`` (B, 2)) has k
    finite candidate distances ``d2`` (B, >= k; its k nearest candidates' squared
    distances, inf for none) all shorter than its distance to the outside of its 3 x 3
    cells (less a relative margin of 1e-9 for the cells' rounding), so that no other node
    can be nearer."""
    if d2.shape[1] < k:
        return np.zeros(pts.shape[0], dtype=bool)
    low = np.where(cell > 0, pts - (lo + (cell - 1) * side), np.inf)  # (B, 2)
    high = np.where(cell < g - 1, lo + (cell + 2) * side - pts, np.inf)
    margin = np.minimum(low, high).min(axis=1) - 1e-9 * side
    kth = d2.max(axis=1)  # inf when fewer than k candidates
    return np.isfinite(kth) & (margin > 0) & (kth < margin * margin)


class Roadmap:
    """Valid states and valid straight motions between ``start`` and ``goal``, grown on demand.

    Args:
        start, goal: (D,) valid end states (nodes 0 and 1).
        lower, upper: (D,) sampling box.
        violation: ``(B, L, D) paths -> (B,)``, 0 iff valid (row-independent).
        rng: the only source of randomness.
        max_samples: most draws this roadmap holds (:meth:`expand` starts afresh beyond).

    Attributes:
        nodes: (V, D); ``drawn``: sample draws so far; ``eu``, ``ev``, ``w``: (E,) free edges;
        ``rebuilds``: times :meth:`expand` started afresh.
    """

    def __init__(
        self,
        start: FloatArray,
        goal: FloatArray,
        lower: FloatArray,
        upper: FloatArray,
        violation: ViolationFn,
        rng: np.random.Generator,
        max_samples: int = ROADMAP_MAX_SAMPLES,
    ) -> None:
        self.start, self.goal = start, goal
        self.lower, self.upper = lower, upper
        self.violation = violation
        self.rng = rng
        self.max_samples = max_samples
        self.rebuilds = 0
        #: Lazy (an expensive checker, e.g. a Python isValid through OMPL): new edges are
        #: candidates until a path uses them, then checked (LazyPRM); else all are checked.
        self.lazy = False
        self._pending = np.zeros(0, dtype=np.int64)  # sorted codes of unchecked candidates
        self._carried = np.zeros((0, start.shape[0]))  # nodes of a previous roadmap
        # one chunked checker per kind of row, each learning its own chunk size
        self._check = {site: Batch(violation) for site in ("samples", "edges", "simplify")}
        self.nodes = np.array((start, goal), dtype=np.float64)  # (V, D), samples from 2 on
        self.drawn = 0
        self._checked = np.zeros(0, dtype=np.int64)  # sorted pair codes already checked
        self.eu = np.zeros(0, dtype=np.int64)
        self.ev = np.zeros(0, dtype=np.int64)
        self.w = np.zeros(0)
        self._graph = complete(Graph.build(self.nodes.shape[0], self.eu, self.ev, self.w))
        self._trees: dict[int, tuple[FloatArray, IntArray]] = {}
        self._angles: dict[int, FloatArray] = {}  # per tree root, for the landmarks in use

    # ------------------------------------------------------------------ growth

    def grow(self, draws: int | None = None, neighbours: int = ROADMAP_NEIGHBOURS) -> Work[None]:
        """Add the valid states of ``draws`` sample draws (None: :data:`ROADMAP_SAMPLES`) and
        the new edges among every node's ``neighbours`` nearest. All or nothing: a stop adds
        nothing."""
        draws = ROADMAP_SAMPLES if draws is None else draws
        pts = yield from roadmap_samples(
            draws, self.lower, self.upper, self._check["samples"], self.rng
        )
        carried = self._carried
        if carried.shape[0]:  # a rebased roadmap's old nodes, valid under this checker
            ok = (yield from self._check["samples"](np.stack((carried, carried), axis=1))) <= 0
            pts = unique_rows(np.concatenate((carried[ok], pts), axis=0))
        nodes = np.concatenate((self.nodes, pts), axis=0)  # earlier samples are kept
        codes = yield from nearest_pairs(nodes, neighbours)
        yield
        new = codes[~_members(codes, self._checked)]  # both sorted: no sort needed
        pending = self._pending
        if self.lazy:  # candidates until a path uses them
            yield
            pending = _merged(pending, new[~_members(new, pending)])
            new = new[:0]
        eu, ev = new // CODE_BASE, new % CODE_BASE
        segment = lambda e: np.stack((nodes[eu[e]], nodes[ev[e]]), axis=1)  # noqa: E731
        free = (yield from self._check["edges"](np.arange(eu.size), segment)) <= 0
        eu, ev = eu[free], ev[free]
        yield
        checked = _merged(self._checked, new)
        yield
        w = np.concatenate((self.w, norms(nodes[eu] - nodes[ev])))
        eu = np.concatenate((self.eu, eu))
        ev = np.concatenate((self.ev, ev))
        graph = yield from _graph(nodes, eu, ev, w, pending)
        yield
        # commit (nothing above changed the roadmap)
        self.nodes = nodes
        self.drawn += draws
        self._carried = self._carried[:0]
        self._checked, self._pending = checked, pending
        self.eu, self.ev, self.w = eu, ev, w
        self._graph = graph
        self._trees = {}
        self._angles = {}

    def expand(self, prm_star: bool = False) -> Work[None]:
        """One growth: :data:`ROADMAP_SAMPLES` draws into an empty roadmap, else as many
        draws as it holds (doubling) up to ``max_samples``; a full roadmap is replaced by a
        fresh one with ``max_samples`` draws (bounded memory, a new chance). ``prm_star``:
        every node joined to its :func:`prm_star_neighbours` nearest (the anytime phase),
        else to :data:`ROADMAP_NEIGHBOURS` (persistence). All or nothing."""
        if self.drawn >= self.max_samples:
            fresh = Roadmap(
                self.start, self.goal, self.lower, self.upper, self.violation, self.rng,
                self.max_samples,
            )  # fmt: skip
            fresh._check = self._check  # keeps the chunk sizes learned
            fresh.lazy = self.lazy
            yield from fresh.grow(self.max_samples, self._neighbours(self.max_samples, prm_star))
            fresh.rebuilds = self.rebuilds + 1
            self.__dict__.update(fresh.__dict__)
            return
        draws = ROADMAP_SAMPLES if self.drawn == 0 else self.drawn
        draws = min(draws, self.max_samples - self.drawn)
        yield from self.grow(draws, self._neighbours(self.drawn + draws, prm_star))

    def _neighbours(self, draws: int, prm_star: bool) -> int:
        return prm_star_neighbours(draws, self.start.shape[0]) if prm_star else ROADMAP_NEIGHBOURS

    def rebased(
        self,
        start: FloatArray,
        goal: FloatArray,
        violation: ViolationFn,
        rng: np.random.Generator,
    ) -> Roadmap:
        """A new roadmap for a new start (and goal) under a possibly changed ``violation``
        (a robot that moved and sensed more obstacles): this one's sample nodes are re-checked
        with it and joined to the new roadmap's first samples at its first growth (edges are
        checked anew: a changed world changes their verdicts)."""
        out = Roadmap(start, goal, self.lower, self.upper, violation, rng, self.max_samples)
        out.lazy = self.lazy
        out._carried = self.nodes[2:].copy()
        return out

    def rerooted(
        self,
        start: FloatArray,
        violation: ViolationFn,
        added: ViolationFn,
        rng: np.random.Generator,
        region: tuple[FloatArray, FloatArray] | None = None,
        draws: int = 0,
    ) -> Roadmap:
        """This roadmap, built, for a new ``start`` (same goal) after constraints were only
        *added*: ``violation`` (the new one) accepts a path iff the old one and ``added`` both
        do (e.g. ``added`` checks only the obstacles sensed since; knowledge never removes
        one). So only ``added`` is asked about what the old roadmap accepted:

        * sample nodes ``added`` rejects are dropped (indices renumbered, order kept);
        * free edges between kept samples or a sample and the goal are kept where ``added``
          accepts the motion (one vectorised check of E segments against the added
          constraints only); blocked pairs stay blocked and stay known as checked;
        * the old start (node 0) and its edges are replaced by ``start`` joined to its
          :func:`prm_star_neighbours` nearest nodes, those motions checked with ``violation``;
        * with ``region`` (a ``(lower, upper)`` box, e.g. around the added obstacles) and
          ``draws`` > 0: :func:`roadmap_samples` of ``draws`` draws in that box (uniform,
          boundary and bridge samples, valid under ``violation``) join the roadmap, each
          joined to its nearest nodes as the start is: nodes where the world changed, which
          the old roadmap (drawn before those obstacles were known) lacks.

        The result needs no growth (``drawn`` is kept): its shortest paths are ready, with
        ``len(nodes)`` distance checks and ``E + k`` motion checks instead of a new roadmap's
        draws and edges. Not interruptible (called outside the search: a few ms at
        E = 20,000). Lazy candidates (``pending``) are renumbered and stay unchecked; ``rng``
        draws the later growths."""
        d = start.shape[0]
        out = Roadmap(start, self.goal, self.lower, self.upper, violation, rng, self.max_samples)
        out.lazy, out.drawn, out.rebuilds = self.lazy, self.drawn, self.rebuilds
        samples = self.nodes[2:]
        keep = np.ones(self.nodes.shape[0], dtype=bool)
        if samples.shape[0]:
            keep[2:] = added(np.stack((samples, samples), axis=1)) <= 0
        keep[0] = False  # the old start: replaced below
        index = np.cumsum(keep) - 1 + 1  # old index -> new index (node 0 is the new start)
        nodes = np.concatenate((start[None], self.nodes[keep]), axis=0)
        ok = keep[self.eu] & keep[self.ev]
        eu, ev, w = self.eu[ok], self.ev[ok], self.w[ok]
        if eu.size:
            free = added(np.stack((self.nodes[eu], self.nodes[ev]), axis=1)) <= 0
            eu, ev, w = eu[free], ev[free], w[free]
        eu, ev = index[eu], index[ev]

        def renumbered(codes: IntArray) -> IntArray:
            a, b = codes // CODE_BASE, codes % CODE_BASE
            kept = keep[a] & keep[b]
            return index[a[kept]] * CODE_BASE + index[b[kept]]  # order kept: index rises

        if region is not None and draws > 0:  # new samples where the constraints changed
            lo = np.maximum(region[0], self.lower)
            hi = np.minimum(region[1], self.upper)
            if np.all(hi > lo):
                extra = complete(roadmap_samples(draws, lo, hi, Batch(violation), rng))
                nodes = np.concatenate((nodes, extra), axis=0)
        first_new = 1 + int(keep.sum())  # the new start is 0; new samples from here on
        joins = np.concatenate(([0], np.arange(first_new, nodes.shape[0]))).astype(np.int64)
        k = min(prm_star_neighbours(nodes.shape[0], d), nodes.shape[0] - 1)
        new_codes = complete(_brute_pairs(nodes, joins, k))  # each join's k nearest
        cu, cv = new_codes // CODE_BASE, new_codes % CODE_BASE
        joined = violation(np.stack((nodes[cu], nodes[cv]), axis=1)) <= 0
        out.nodes = nodes
        out._checked = _merged(renumbered(self._checked), new_codes)
        out._pending = renumbered(self._pending)
        out.eu = np.concatenate((eu, cu[joined]))
        out.ev = np.concatenate((ev, cv[joined]))
        out.w = np.concatenate((w, norms(nodes[cu[joined]] - nodes[cv[joined]])))
        out._graph = complete(_graph(nodes, out.eu, out.ev, out.w, out._pending))
        return out

    # ------------------------------------------------------------------ queries

    def tree(self, root: int) -> Work[tuple[FloatArray, IntArray]]:
        """``(dist (V,), pred (V,))`` of the shortest-path tree from node ``root`` (cached)."""
        if root not in self._trees:
            self._trees[root] = yield from shortest_tree(self._graph, root)
        return self._trees[root]

    def connected(self) -> Work[bool]:
        """Whether the goal is reachable from the start on the roadmap. Lazy: through
        checked edges; the shortest path's unchecked edges are checked, the blocked ones
        dropped and the search repeated (up to :data:`LAZY_ROUNDS` times per call)."""
        for _ in range(LAZY_ROUNDS if self.lazy else 1):
            dist, pred = yield from self.tree(0)
            if not np.isfinite(dist[1]):
                return False
            if not self.lazy:
                return True
            seq = tree_paths(pred, np.array([1]), self.nodes.shape[0])[:, ::-1]
            if (yield from self.settle(seq))[0]:
                return True
        return False

    def settle(self, seq: IntArray) -> Work[BoolArray]:
        """Lazy roadmap: check the unchecked edges of (B, W) node sequences (consecutive
        repeated nodes are no edge), keep the free ones, drop the blocked ones; (B,) True
        where every edge of a sequence is free. A stop changes nothing (the verdicts stay in
        the checker's memo, if it has one)."""
        a, b = seq[:, :-1], seq[:, 1:]
        step = a != b
        codes = np.where(step, np.minimum(a, b) * CODE_BASE + np.maximum(a, b), -1)
        asked = sorted_unique(codes[step])
        todo = asked[_members(asked, self._pending)]  # (both sorted: no sort of the pending)
        if todo.size == 0:
            return np.ones(seq.shape[0], dtype=bool)
        eu, ev = todo // CODE_BASE, todo % CODE_BASE
        nodes = self.nodes
        free = (yield from self._check["edges"](np.stack((nodes[eu], nodes[ev]), axis=1))) <= 0
        blocked = todo[~free]
        pending = self._pending[~_members(self._pending, todo)]
        yield
        checked = _merged(self._checked, todo)  # (pending and checked codes are disjoint)
        e_u = np.concatenate((self.eu, eu[free]))
        e_v = np.concatenate((self.ev, ev[free]))
        w = np.concatenate((self.w, norms(nodes[eu[free]] - nodes[ev[free]])))
        graph = self._graph
        if blocked.size:  # the candidate graph lost edges: its trees are stale
            graph = yield from _graph(nodes, e_u, e_v, w, pending)
        # commit
        self._pending, self._checked, self.eu, self.ev, self.w = pending, checked, e_u, e_v, w
        if blocked.size:
            self._graph, self._trees, self._angles = graph, {}, {}
        return ~np.any(np.isin(codes, blocked), axis=1)

    def paths(self, n: int) -> Work[tuple[FloatArray, BoolArray]]:
        """``n`` feasible ``start -> via -> goal`` paths, shortcut; the roadmap must connect.

        The first is the roadmap's shortest path; the others go through via nodes whose
        detour is at most ``ROADMAP_DETOUR`` times the shortest, drawn with probability
        growing with their distance from the shortest path (squared), so that the paths
        spread over homotopy classes. If a stop comes while the paths are being shortcut,
        the shortest path alone is returned (it is shortcut first, on its own).

        Returns:
            ``(paths (m, L, D), corners (m, L) bool)`` for ``init.fit_waypoints``; m = n.
        """
        nodes = self.nodes
        v_n = nodes.shape[0]
        ds, ps = yield from self.tree(0)
        dg, pg = yield from self.tree(1)
        yield
        detour = ds + dg
        # Via nodes off the shortest path, drawn with probability growing with their distance
        # from it (squared), so that the paths spread over the map rather than repeat the
        # shortest one with small variations; without repetition while there are enough.
        eligible = np.nonzero(detour <= ROADMAP_DETOUR * ds[1])[0]
        on_path = tree_paths(ps, np.array([1]), v_n)[0]
        gap = np.min(norms(nodes[eligible, None, :] - nodes[None, on_path, :]), axis=1)
        weight = gap**2
        if n > 1 and weight.sum() > 0.0:
            take = min(n - 1, int(np.count_nonzero(weight)))
            extra = self.rng.choice(eligible, size=take, replace=False, p=weight / weight.sum())
            extra = np.resize(extra, n - 1)
        else:
            extra = np.full(max(n - 1, 0), 1)
        vias = np.concatenate(([1], extra))[:n]
        yield
        seq = _through(ps, pg, vias, vias)
        if self.lazy:  # the first (shortest) is checked; the others only now
            ok = yield from self.settle(seq)
            ok[0] = True
            seq = np.resize(seq[ok], (n, seq.shape[1]))
        return (yield from self._simplified(self._polylines(seq)))

    def class_paths(
        self, n: int, marks: FloatArray, reference: FloatArray, known: set[bytes]
    ) -> Work[tuple[FloatArray, BoolArray, IntArray]]:
        """Shortest roadmap paths of up to ``n`` homotopy classes not in ``known``.

        Every node ``v`` with a detour ``start -> v -> goal`` of at most
        :data:`CLASS_DETOUR` times the shortest is a candidate via; the class signature of
        its path (:mod:`~impso_ompl.swarm.classes`, relative to ``reference``, the angles
        (M,) of one path from start to goal) comes from the two shortest-path trees at once.
        Per class the via with the shortest detour is taken; classes in ``known`` (signature
        bytes) are skipped; the ``n`` shortest remain. The roadmap must connect.

        Returns:
            ``(paths (m, L, D), corners (m, L), keys (m, M))``, m <= n, shortest first,
            shortcut (as :meth:`paths`), with the signature keys of the roadmap paths.
        """
        ds, ps = yield from self.tree(0)
        dg, pg = yield from self.tree(1)
        th_s = yield from self._tree_angles(0, ps, marks)
        th_g = yield from self._tree_angles(1, pg, marks)
        yield
        detour = ds + dg
        eligible = np.flatnonzero(detour <= CLASS_DETOUR * ds[1])
        keys = class_keys(th_s[eligible] - th_g[eligible], reference)
        yield
        order = np.argsort(detour[eligible], kind="stable")
        _, first = np.unique(_row_hash(keys[order]), return_index=True)
        best = order[np.sort(first)]  # one via per class, shortest detour first
        new = np.array([i for i in best if keys[i].tobytes() not in known][:n], dtype=np.int64)
        seq, keys = _through(ps, pg, eligible[new], eligible[new]), keys[new]
        if self.lazy:  # (no sequence: nothing to settle)
            ok = yield from self.settle(seq)
            seq, keys = seq[ok], keys[ok]
        if seq.shape[0] == 0:
            d = self.nodes.shape[1]
            return np.zeros((0, 2, d)), np.ones((0, 2), dtype=bool), keys
        polys, corners = yield from self._simplified(self._polylines(seq))
        return polys, corners, keys[: polys.shape[0]]

    def _tree_angles(self, root: int, pred: IntArray, marks: FloatArray) -> Work[FloatArray]:
        if root not in self._angles or self._angles[root].shape[1] != marks.shape[0]:
            self._angles[root] = yield from tree_angles(self.nodes, pred, marks)
        return self._angles[root]

    def gap_paths(self, n: int) -> Work[tuple[FloatArray, BoolArray]]:
        """Seeds for a disconnected roadmap: ``start -> a``, one jump ``a -> b``, ``b -> goal``.

        ``a`` runs over the start's component and ``b`` is the node of the goal's component
        nearest to it; the ``n`` pairs with the shortest jumps are taken (repeated when there
        are fewer), so that only the jump is in collision: where the roadmap has not yet
        found the passage, the swarm is put next to it.

        Returns:
            ``(paths (n, L, D), corners (n, L) bool)``, shortcut (the jump is kept).
        """
        nodes = self.nodes
        ds, ps = yield from self.tree(0)
        dg, pg = yield from self.tree(1)
        s_nodes = np.flatnonzero(np.isfinite(ds))
        g_nodes = np.flatnonzero(np.isfinite(dg))
        if s_nodes.size * g_nodes.size > GAP_MAX_ENTRIES:  # memory and time bound
            m = int(np.sqrt(GAP_MAX_ENTRIES))
            if s_nodes.size > m:
                s_nodes = np.sort(self.rng.choice(s_nodes, size=m, replace=False))
            if g_nodes.size > m:
                g_nodes = np.sort(self.rng.choice(g_nodes, size=m, replace=False))
        rows = max(1, KNN_BLOCK_ENTRIES // g_nodes.size)
        jump = np.empty(s_nodes.size)
        partner = np.empty(s_nodes.size, dtype=np.int64)
        for r0 in range(0, s_nodes.size, rows):
            yield
            blk = s_nodes[r0 : r0 + rows]
            diff = nodes[blk, None, :] - nodes[None, g_nodes, :]
            dist2 = np.einsum("ijk,ijk->ij", diff, diff)
            j = np.argmin(dist2, axis=1)
            partner[r0 : r0 + rows] = g_nodes[j]
            jump[r0 : r0 + rows] = dist2[np.arange(blk.size), j]
        pick = np.resize(np.argsort(jump, kind="stable")[:n], n)
        yield
        seq = _through(ps, pg, s_nodes[pick], partner[pick])
        return (yield from self._simplified(self._polylines(seq)))

    # ------------------------------------------------------------------ internals

    def _polylines(self, seq: IntArray) -> FloatArray:
        """(B, W, D) vertices of node sequences (each ending at the goal), repeated padding
        dropped, goal-padded."""
        keep = np.ones_like(seq, dtype=bool)
        keep[:, 1:] = seq[:, 1:] != seq[:, :-1]
        return kept_first(self.nodes[seq], keep)[:, : int(keep.sum(axis=1).max())]

    def _simplified(self, polys: FloatArray) -> Work[tuple[FloatArray, BoolArray]]:
        """:func:`simplify`: the first polyline alone first (a stop there unwinds), then the
        batch; a stop in the batch returns the first polyline simplified."""
        yield
        check, lazy = self._check["simplify"], self.lazy
        first = yield from simplify(polys[:1], check, lazy)
        if polys.shape[0] == 1:
            return first
        try:
            return (yield from simplify(polys, check, lazy))
        except Stop:
            return first


def _through(ps: IntArray, pg: IntArray, a: IntArray, b: IntArray) -> IntArray:
    """(B, W) node sequences ``start ... a[i]`` then ``b[i] ... goal`` along the shortest-path
    trees of the start (predecessors ``ps``) and of the goal (``pg``), start-padded in front
    and goal-padded at the end (a via ``a == b`` appears twice in a row: no edge)."""
    return np.concatenate((tree_paths(ps, a, ps.size)[:, ::-1], tree_paths(pg, b, pg.size)), 1)


def _graph(
    nodes: FloatArray, eu: IntArray, ev: IntArray, w: FloatArray, pending: IntArray
) -> Work[Graph]:
    """The search graph (a stage): the free edges and (lazy) the unchecked candidates (their
    lengths in blocks of :data:`ARC_BLOCK`, one unit of work each)."""
    if pending.size:
        pu, pv = pending // CODE_BASE, pending % CODE_BASE
        lengths = [w]
        for b0 in range(0, pu.size, ARC_BLOCK):
            yield
            lengths.append(norms(nodes[pu[b0 : b0 + ARC_BLOCK]] - nodes[pv[b0 : b0 + ARC_BLOCK]]))
        eu, ev = np.concatenate((eu, pu)), np.concatenate((ev, pv))
        w = np.concatenate(lengths)
    return (yield from Graph.build(nodes.shape[0], eu, ev, w))


#: Unsorted pair codes :class:`_Codes` gathers before it sorts them into a run.
RUN_CODES = 1 << 16


class _Codes:
    """Pair codes gathered block by block, for :func:`sorted_unique` of them all: once the
    unsorted blocks hold :data:`RUN_CODES` codes they are sorted into a run (a short unit
    of work), and :meth:`result` merges the runs by stable sorts (each a merge of two
    sorted runs: the 288,000 codes of 9,600 6-D nodes took one 8 ms sort at the end
    before)."""

    def __init__(self) -> None:
        self.runs: list[IntArray] = [np.zeros(0, dtype=np.int64)]
        self.blocks: list[IntArray] = []
        self.held = 0

    def add(self, codes: IntArray) -> None:
        self.blocks.append(codes)
        self.held += codes.size
        if self.held >= RUN_CODES:
            self._run()

    def _run(self) -> None:
        if self.blocks:
            self.runs.append(sorted_unique(np.concatenate(self.blocks)))
            self.blocks, self.held = [], 0

    def result(self) -> Work[IntArray]:
        """The sorted distinct codes (a stage: the runs merged two at a time, a unit each)."""
        self._run()
        runs = self.runs
        while len(runs) > 1:
            yield
            runs[-2:] = [sorted_unique(np.concatenate((runs[-2], runs[-1])), kind="stable")]
            runs.sort(key=len, reverse=True)  # (the two shortest are merged next)
        return runs[0]


def _members(a: IntArray, b: IntArray) -> BoolArray:
    """(len(a),) whether each element of sorted ``a`` is in sorted ``b`` (no sort)."""
    if b.size == 0:
        return np.zeros(a.shape[0], dtype=bool)
    idx = np.minimum(np.searchsorted(b, a), b.size - 1)
    return b[idx] == a


def _merged(a: IntArray, b: IntArray) -> IntArray:
    """Sorted union of sorted, disjoint ``a`` and ``b`` (a stable sort merges the two runs:
    6 times faster than ``np.insert`` at 300,000 + 150,000 codes)."""
    return np.sort(np.concatenate((a, b)), kind="stable") if b.size else a


def _row_hash(keys: IntArray) -> NDArray[np.uint64]:
    """(B,) a 64-bit hash of each row of (B, M) integer class keys (a wrapping dot product
    with fixed odd multipliers): rows grouped by it without sorting rows (``np.unique`` with
    ``axis=0`` took 0.1 s on 30,000 x 60 keys); two classes sharing a hash (chance ~2^-64 per
    pair) would only merge, costing one refinement."""
    mult = np.random.default_rng(0x5EED).integers(1, 2**63, size=keys.shape[1], dtype=np.uint64)
    with np.errstate(over="ignore"):
        return (keys.astype(np.uint64) * (mult | np.uint64(1))).sum(axis=1, dtype=np.uint64)


def simplify(
    polys: FloatArray, check: Batch, lazy: bool = False
) -> Work[tuple[FloatArray, BoolArray]]:
    """Shortcut long polylines cheaply; returns (paths, corner mask) for
    ``init.fit_waypoints``. Windowed shortcuts (``SHORTCUT_WINDOW`` vertices ahead) with
    compaction repeat while they remove vertices; a final all-pairs shortcut follows once
    the paths are short (``SHORTCUT_FULL`` vertices). Only free segments are added, so a
    feasible path stays feasible and an infeasible one keeps its colliding segments."""
    for _ in range(polys.shape[1]):
        if polys.shape[1] <= SHORTCUT_FULL:
            break
        short, anchor = yield from shortcut(polys, check, SHORTCUT_WINDOW, lazy=lazy)
        anchor[:, 1:-1] &= bends(short)
        reduced = kept_first(short, anchor)[:, : int(anchor.sum(axis=1).max())]
        if reduced.shape[1] >= polys.shape[1]:
            break
        polys = reduced
    short, anchor = yield from shortcut(polys, check, lazy=lazy)
    anchor[:, 1:-1] &= bends(short)
    return short, anchor
