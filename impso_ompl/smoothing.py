"""Smoothing of OMPL paths: the paper's hypocycloid corners, OMPL's PathSimplifier, or both.

* :func:`hypocycloid_smooth` -- every corner rounded by an astroid arc between the adjacent
  segment midpoints, proved collision-free by one exact check of the triangle G-C-H swept by
  the disc, shrunk toward the corner when blocked (:mod:`impso_ompl.hypocycloid`).
* :func:`ompl_simplify` -- OMPL's ``og.PathSimplifier``: shortcutting, then ``smoothBSpline``;
  each stage's result is checked and the B-spline dropped if it collides.
* :func:`shortcut_polyline` -- deterministic greedy vertex removal with the exact batch check.
* :func:`smooth` -- one selector over the above.

Every function returns a new path (OMPL's simplifier edits in place, so it works on a copy),
keeps the start and goal, is never longer than its input, and never returns a colliding path
when its input is collision-free.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ompl import base as ob
from ompl import geometric as og

from impso_ompl.geometry import BatchChecker
from impso_ompl.hypocycloid import (
    DEFAULT_MIN_TURN,
    DEFAULT_SHRINK_STEPS,
    CornerTest,
    drop_repeated,
    round_corners,
    triangle_corner_test,
)
from impso_ompl.problem import path_to_array

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Choices of :func:`smooth`.
METHODS = ("hypocycloid", "pathsimplifier", "both", "none")

#: Default arc points per right-angle corner.
DEFAULT_SAMPLES_PER_CORNER = 16

#: Default time budget (seconds) of OMPL's shortcutting in :func:`ompl_simplify`.
DEFAULT_SECONDS = 0.5

_LENGTH_SLACK = 1e-9  # relative: a result longer than input * (1 + slack) is rejected


def batch_checker_of(si_or_world: Any) -> BatchChecker | None:
    """The exact batch checker behind a World, a project ``SpaceInformation`` or a checker.

    Returns:
        ``BatchChecker`` for a World (anything with ``.obstacles``, ``.robot_radius`` and
        ``.bounds``), for an ``ob.SpaceInformation`` whose motion validator carries ``.batch``
        (the project's ``CapsuleMotionValidator``), or the argument itself if it already has
        ``triangles_valid`` and ``segments_valid``; None for any other SpaceInformation.
    """
    if hasattr(si_or_world, "triangles_valid") and hasattr(si_or_world, "segments_valid"):
        return si_or_world
    if isinstance(si_or_world, ob.SpaceInformation):
        batch = getattr(si_or_world.getMotionValidator(), "batch", None)
        return batch if batch is not None and hasattr(batch, "triangles_valid") else None
    if all(hasattr(si_or_world, k) for k in ("obstacles", "robot_radius", "bounds")):
        return BatchChecker.from_world(si_or_world)
    raise TypeError(
        "si_or_world: expected a World, an ob.SpaceInformation or a BatchChecker, "
        f"got {type(si_or_world).__name__}"
    )


def check_motion_corner_test(si: ob.SpaceInformation) -> CornerTest:
    """Corner test for a foreign SpaceInformation: ``si.checkMotion`` on every chord.

    Not a proof: it checks the sampled chords with whatever motion validator ``si`` has (OMPL's
    default one samples at its resolution), not the triangle, so it is only as good as that
    validator. The returned polyline is exactly the chords checked.
    """
    s1, s2 = si.allocState(), si.allocState()

    def motion_ok(a: FloatArray, b: FloatArray) -> bool:
        s1[0], s1[1] = float(a[0]), float(a[1])
        s2[0], s2[1] = float(b[0]), float(b[1])
        return bool(si.checkMotion(s1, s2))

    def corner_free(triangles: FloatArray, arcs: FloatArray) -> BoolArray:
        del triangles
        ok = np.ones(arcs.shape[0], dtype=bool)
        for i, arc in enumerate(arcs):
            arc = drop_repeated(arc)
            ok[i] = all(motion_ok(arc[j], arc[j + 1]) for j in range(arc.shape[0] - 1))
        return ok

    return corner_free


def _path_like(template: og.PathGeometric, xy: ArrayLike) -> og.PathGeometric:
    """A new PathGeometric on ``template``'s SpaceInformation with vertices ``xy`` (L, 2).

    ``PathGeometric`` does not expose its SpaceInformation to Python, so the new path is a
    copy of ``template`` refilled through a scratch state owned by a second copy.
    """
    pts = np.asarray(xy, dtype=np.float64)
    out = og.PathGeometric(template)
    holder = og.PathGeometric(template)
    scratch = holder.getState(0)
    out.clear()
    for x, y in pts:
        scratch[0], scratch[1] = float(x), float(y)
        out.append(scratch)
    del scratch, holder
    return out


def _valid(path: og.PathGeometric, checker: BatchChecker | None) -> bool:
    """Every vertex and segment valid: exactly with ``checker``, else by ``path.check()``."""
    if checker is not None:
        return bool(checker.paths_valid(path_to_array(path)[None])[0])
    return bool(path.check())


def _not_longer(candidate: og.PathGeometric, reference: og.PathGeometric) -> bool:
    return candidate.length() <= reference.length() * (1.0 + _LENGTH_SLACK)


def _endpoints_kept(candidate: og.PathGeometric, reference: og.PathGeometric) -> bool:
    a, b = path_to_array(candidate), path_to_array(reference)
    return bool(np.array_equal(a[0], b[0]) and np.array_equal(a[-1], b[-1]))


def _check_path(path: Any) -> None:
    if not isinstance(path, og.PathGeometric):
        raise TypeError(f"path: expected og.PathGeometric, got {type(path).__name__}")
    if path.getStateCount() < 1:
        raise ValueError("path: has no states")


def hypocycloid_smooth(
    path: og.PathGeometric,
    si_or_world: Any,
    samples_per_corner: int = DEFAULT_SAMPLES_PER_CORNER,
    *,
    shrink_steps: int = DEFAULT_SHRINK_STEPS,
    shrink_factor: float = 0.5,
    min_turn: float = DEFAULT_MIN_TURN,
) -> og.PathGeometric:
    """Round every corner of ``path`` with a collision-free astroid arc (paper sec. 3.2.3).

    Args:
        path: any planner's path (2-D states); not modified.
        si_or_world: what decides whether an arc is free: a World or a project
            SpaceInformation (exact: the triangle G-C-H swept by the disc is checked, which
            proves the arc and its chords free), or any other ``ob.SpaceInformation``
            (fallback: ``si.checkMotion`` on the arc's chords -- not a proof, see
            :func:`check_motion_corner_test`).
        samples_per_corner: arc points (G and H included) for a right-angle corner; gentler
            corners get proportionally fewer (>= 3).
        shrink_steps, shrink_factor: a blocked arc is retried with |CG|, |CH| scaled by
            ``shrink_factor`` up to ``shrink_steps`` times before the corner stays sharp.
        min_turn: corners turning by less than this (radians) are kept as they are.

    Returns:
        A new path with the same start and goal, never longer than ``path``; collision-free
        under the exact checker whenever ``path`` is.
    """
    _check_path(path)
    xy = path_to_array(path)
    if xy.shape[0] < 3:
        return og.PathGeometric(path)
    checker = batch_checker_of(si_or_world)
    test = (
        triangle_corner_test(checker)
        if checker is not None
        else check_motion_corner_test(si_or_world)
    )
    rounded = round_corners(
        xy,
        test,
        samples_per_corner=samples_per_corner,
        shrink_steps=shrink_steps,
        shrink_factor=shrink_factor,
        min_turn=min_turn,
    )
    return _path_like(path, rounded.points)


def shortcut_polyline(xy: ArrayLike, checker: BatchChecker) -> FloatArray:
    """Greedy vertex removal: from each kept vertex jump to the farthest one in free sight.

    Deterministic. One exact batch check per kept vertex (all later vertices at once).

    Args:
        xy: (L, 2) polyline.
        checker: exact segment checker (``segments_valid``).

    Returns:
        (L', 2) a subsequence of the vertices with the same ends; never longer (triangle
        inequality); collision-free whenever the input is (a segment of the input is always
        an allowed jump).
    """
    pts = drop_repeated(xy)
    n = pts.shape[0]
    keep = [0]
    i = 0
    while i < n - 1:
        later = np.arange(i + 1, n)
        ok = np.asarray(
            checker.segments_valid(np.repeat(pts[i : i + 1], later.size, 0), pts[later])
        )
        ok[0] = True  # the input's own segment (kept even if it is not valid)
        i = int(later[np.flatnonzero(ok)[-1]])
        keep.append(i)
    return pts[keep]


def _ompl_shortcut(
    path: og.PathGeometric, simplifier: og.PathSimplifier, seconds: float
) -> og.PathGeometric:
    """OMPL's shortcutting, the loop of ``PathSimplifier::simplify`` without its B-spline.

    Per round: ``partialShortcutPath`` up to 5 times while it changes the path, then
    ``reduceVertices``, ``collapseCloseVertices`` and ``reduceVertices`` up to 5 more times;
    rounds repeat while ``reduceVertices`` still helps and ``seconds`` are left (at least one
    round). ``ropeShortcutPath`` is not used: it subdivides the path at unit steps and costs
    seconds with a Python motion validator, and ``simplify`` does not use it either.
    """
    out = og.PathGeometric(path)
    deadline = time.perf_counter() + float(seconds)
    while True:
        for _ in range(5):
            if not simplifier.partialShortcutPath(out) or time.perf_counter() >= deadline:
                break
        more = bool(simplifier.reduceVertices(out))
        simplifier.collapseCloseVertices(out)
        for _ in range(5):
            if not more or time.perf_counter() >= deadline:
                break
            more = bool(simplifier.reduceVertices(out))
        if not more or time.perf_counter() >= deadline:
            return out


def _accept(
    candidate: og.PathGeometric, reference: og.PathGeometric, checker: BatchChecker | None
) -> bool:
    return (
        _not_longer(candidate, reference)
        and _endpoints_kept(candidate, reference)
        and _valid(candidate, checker)
    )


def ompl_simplify(
    path: og.PathGeometric,
    si: ob.SpaceInformation,
    seconds: float = DEFAULT_SECONDS,
    *,
    bspline: bool = True,
    bspline_steps: int = 3,
    world: Any = None,
) -> og.PathGeometric:
    """OMPL's PathSimplifier on a copy: shortcutting, then ``smoothBSpline``, each checked.

    The shortcut stage is ``PathSimplifier::simplify``'s loop of ``partialShortcutPath``,
    ``reduceVertices`` and ``collapseCloseVertices`` (see :func:`_ompl_shortcut`), for at
    most ``seconds`` (at least one round). Then ``smoothBSpline(path, bspline_steps,
    length / 100)`` as ``PathSimplifier::simplify`` does. Each stage's result is kept only if
    it is valid (exact batch check against ``world`` if given, else against ``si``'s when it
    is the project's, else ``PathGeometric.check()``), not longer and has the same ends;
    otherwise the previous stage's result (at worst a copy of ``path``) is returned.

    Args:
        path: the path to simplify; not modified.
        si: the SpaceInformation the path lives on (its motion validator is what OMPL uses).
        seconds: time budget of the shortcut stage.
        bspline: run the B-spline stage.
        bspline_steps: B-spline rounds (``maxSteps``).
        world: a World (or BatchChecker) to accept the stages by, when ``si``'s own motion
            validator is not the exact one.

    Returns:
        A new path.
    """
    _check_path(path)
    if not (np.isfinite(seconds) and seconds >= 0.0):
        raise ValueError(f"seconds: must be finite and >= 0, got {seconds}")
    if not isinstance(si, ob.SpaceInformation):
        raise TypeError(f"si: expected ob.SpaceInformation, got {type(si).__name__}")
    checker = batch_checker_of(world if world is not None else si)
    best = og.PathGeometric(path)
    if path.getStateCount() < 3:
        return best
    simplifier = og.PathSimplifier(si)
    short = _ompl_shortcut(path, simplifier, seconds)
    if _accept(short, best, checker):
        best = short
    if bspline and best.getStateCount() >= 3:
        spline = og.PathGeometric(best)
        simplifier.smoothBSpline(spline, int(bspline_steps), spline.length() / 100.0)
        if _accept(spline, best, checker):
            best = spline
    return best


def _shortcut_then_round(
    path: og.PathGeometric,
    si: ob.SpaceInformation | None,
    checker: BatchChecker | None,
    seconds: float,
    rounder: Callable[[og.PathGeometric], og.PathGeometric],
) -> og.PathGeometric:
    current = og.PathGeometric(path)
    if si is not None and path.getStateCount() >= 3:
        short = _ompl_shortcut(current, og.PathSimplifier(si), seconds)
        if _accept(short, current, checker):
            current = short
    if checker is not None and current.getStateCount() >= 3:
        greedy = _path_like(current, shortcut_polyline(path_to_array(current), checker))
        if _accept(greedy, current, checker):
            current = greedy
    return rounder(current)


def smooth(
    path: og.PathGeometric,
    method: str = "hypocycloid",
    *,
    si: ob.SpaceInformation | None = None,
    world: Any = None,
    seconds: float = DEFAULT_SECONDS,
    samples_per_corner: int = DEFAULT_SAMPLES_PER_CORNER,
) -> og.PathGeometric:
    """Smooth ``path`` by one of :data:`METHODS`; always returns a new path.

    * ``"hypocycloid"`` -- :func:`hypocycloid_smooth` (needs ``world`` or ``si``; ``world``
      is preferred: its check is exact);
    * ``"pathsimplifier"`` -- :func:`ompl_simplify` (needs ``si``);
    * ``"both"`` -- shortcut first (OMPL's shortcutting when ``si`` is given, then the exact
      greedy :func:`shortcut_polyline` when an exact checker is available), then hypocycloid
      corners;
    * ``"none"`` -- a copy.

    Raises:
        ValueError: unknown ``method``, or the checker it needs is missing.
    """
    if method not in METHODS:
        raise ValueError(f"method: unknown smoothing method {method!r}; choose one of {METHODS}")
    _check_path(path)
    if method == "none":
        return og.PathGeometric(path)
    if method == "pathsimplifier":
        if si is None:
            raise ValueError("method='pathsimplifier': needs si (the path's SpaceInformation)")
        return ompl_simplify(path, si, seconds, world=world)
    source = world if world is not None else si
    if source is None:
        raise ValueError(f"method={method!r}: needs world or si to check the arcs")

    def rounder(p: og.PathGeometric) -> og.PathGeometric:
        return hypocycloid_smooth(p, source, samples_per_corner)

    if method == "hypocycloid":
        return rounder(path)
    return _shortcut_then_round(path, si, batch_checker_of(source), seconds, rounder)


__all__ = [
    "DEFAULT_SAMPLES_PER_CORNER",
    "DEFAULT_SECONDS",
    "METHODS",
    "batch_checker_of",
    "check_motion_corner_test",
    "hypocycloid_smooth",
    "ompl_simplify",
    "shortcut_polyline",
    "smooth",
]
