"""Hypocycloid (astroid) corner rounding of 2-D polylines: pure numpy geometry.

The paper's path smoothness principle (Kumar & Sikander 2022, section 3.2.3, eqs. 15-20)
rounds every turning point C of a polyline by a hypocycloid arc between the midpoints G and
H of the two segments meeting at C. Read correctly (see ``docs`` / ``shared/ALGORITHM.md``):

* Eq. (20) has a sign misprint. The hypocycloid traced by a circle of radius ``r`` rolling
  inside a circle of radius ``R`` is (:func:`hypocycloid`)

      x(a) = (R - r) cos a + r cos(((R - r) / r) a)
      y(a) = (R - r) sin a - r sin(((R - r) / r) a).

  With the paper's ``R_L = 4 r_s`` it is the astroid x = R cos^3 a, y = R sin^3 a
  (:func:`astroid`; the identity is cos 3a = 4 cos^3 a - 3 cos a, sin 3a = 3 sin a - 4 sin^3 a).
* The astroid's quarter arc a in [0, pi/2] is mapped affinely onto the corner
  (:func:`corner_arc`):

      p(a) = C + cos^3(a) (G - C) + sin^3(a) (H - C).

  So p(0) = G, p(pi/2) = H, the tangent at G is along the incoming segment and at H along the
  outgoing one, and, because cos^3 a + sin^3 a <= 1 with both terms >= 0, every p(a) is a
  convex combination of G, C, H: the arc (and every chord between its samples) lies in the
  triangle G-C-H. One exact check of that triangle swept by the robot disc therefore proves
  the arc collision-free (:func:`round_corners`).
* If the triangle is blocked, G and H are moved toward C (their distances to C multiplied by
  ``shrink_factor``, a few times) and the check repeated; the sharp corner is kept only as
  the last resort.

Consecutive corners share a segment: H of corner i and G of corner i + 1 both lie on it, H
between C_i and the midpoint, G between the midpoint and C_{i+1}. Corners therefore never
interfere, all corners are checked together in one batch per shrink level, and when both
corners use their full size the arcs join at the shared midpoint with a common tangent.

The output is never longer than the input: in the oblique frame (C - G, H - C) the sampled
arc is monotone in both coordinates, so by the triangle inequality its length is at most
|CG| + |CH|, the length of the corner it replaces; and at least |GH|.

Arc sampling. The astroid parameter a is a poor sampling variable: for an oblique corner or
unequal |CG|, |CH| the tangent heading is not linear in a, so uniform a crowds samples where
little turning happens. Samples are instead placed at equal steps of tangent heading, in
closed form (:func:`equal_turn_parameters`): the tangent is p'(a) ~ |CG| cos a e1 + |CH| sin a
e2 (e1, e2 the unit directions of travel into and out of C) and the direction that has turned
by t * gamma from e1 is ~ sin((1 - t) gamma) e1 + sin(t gamma) e2, so
a(t) = atan2(|CG| sin(t gamma), |CH| sin((1 - t) gamma)). Each chord then turns by about
gamma / (n - 1), and gentler corners get proportionally fewer samples (see
:func:`samples_for_turn`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: ``corner_free(triangles (T, 3, 2), arcs (T, n, 2)) -> (T,) bool``: may the corner be
#: replaced by the arc? ``triangles[:, 0]`` is G, ``[:, 1]`` C, ``[:, 2]`` H; ``arcs`` are the
#: sampled arcs (padded by repeating H), G first and H last.
CornerTest = Callable[[FloatArray, FloatArray], BoolArray]

#: Corners turning by less than this (radians) are left as they are by default.
DEFAULT_MIN_TURN = 1e-3

#: Default number of halvings of a blocked arc (down to 1/1024 of the midpoint distance):
#: paths that hug obstacles (IMPSO's) need small arcs at their tight corners, and each
#: level costs one batch check of the still-blocked corners only.
DEFAULT_SHRINK_STEPS = 10


class TriangleChecker(Protocol):
    """What :func:`triangle_corner_test` needs (e.g. ``geometry.BatchChecker``)."""

    def triangles_valid(self, tri: FloatArray) -> BoolArray:
        """(T, 3, 2) filled triangles -> (T,) True where the disc swept over it is free."""
        ...


def checked_polyline(name: str, xy: ArrayLike, min_vertices: int = 2) -> FloatArray:
    """(L, 2) float64 vertices of ``xy``; ValueError naming ``name`` unless L >= ``min_vertices``
    and every coordinate is finite."""
    arr = np.asarray(xy, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < min_vertices:
        raise ValueError(
            f"{name}: expected an (L, 2) array with L >= {min_vertices}, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        row = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ValueError(f"{name}[{row}]: coordinates must be finite, got {arr[row].tolist()}")
    return arr


def _turn_angles(a: FloatArray, b: FloatArray) -> FloatArray:
    """(T,) angle in [0, pi] radians from direction ``a`` to direction ``b`` ((T, 2) each),
    ``atan2(|a x b|, a . b)``: arccos of the unit directions' dot product, accurate near 0
    and pi."""
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = np.einsum("ij,ij->i", a, b)
    return np.arctan2(np.abs(cross), dot)


def hypocycloid(alpha: ArrayLike, big_radius: float, small_radius: float) -> FloatArray:
    """Points of the hypocycloid (eqs. 19-20 with eq. 20's sign corrected).

    A circle of radius ``small_radius`` (r) rolls inside a fixed circle of radius
    ``big_radius`` (R); the traced point starts at (R, 0).

    Args:
        alpha: (n,) angle of the rolling circle's centre about the origin, radians.
        big_radius: R > r, world units.
        small_radius: r > 0, world units.

    Returns:
        (n, 2) points ``x = (R-r) cos a + r cos((R-r)/r a)``,
        ``y = (R-r) sin a - r sin((R-r)/r a)``.
    """
    big, small = float(big_radius), float(small_radius)
    if not (np.isfinite(small) and small > 0.0):
        raise ValueError(f"hypocycloid: small_radius must be finite and > 0, got {small_radius}")
    if not (np.isfinite(big) and big > small):
        raise ValueError(
            f"hypocycloid: big_radius must be finite and > small_radius={small}, got {big_radius}"
        )
    a = np.asarray(alpha, dtype=np.float64)
    k = (big - small) / small
    x = (big - small) * np.cos(a) + small * np.cos(k * a)
    y = (big - small) * np.sin(a) - small * np.sin(k * a)
    return np.stack([x, y], axis=-1)


def astroid(alpha: ArrayLike, radius: float = 1.0) -> FloatArray:
    """The astroid, the hypocycloid with R = 4 r: ``(R cos^3 a, R sin^3 a)``.

    Args:
        alpha: (...,) parameter, radians.
        radius: R, world units.

    Returns:
        (..., 2) points.
    """
    a = np.asarray(alpha, dtype=np.float64)
    return float(radius) * np.stack([np.cos(a) ** 3, np.sin(a) ** 3], axis=-1)


def corner_arc(g: ArrayLike, c: ArrayLike, h: ArrayLike, alpha: ArrayLike) -> FloatArray:
    """Astroid quarter arc mapped onto the corner G-C-H.

    Args:
        g: (2,) arc start on the incoming segment.
        c: (2,) the corner.
        h: (2,) arc end on the outgoing segment.
        alpha: (n,) parameters in [0, pi/2].

    Returns:
        (n, 2) points ``C + cos^3(a) (G - C) + sin^3(a) (H - C)``.
    """
    g, c, h = (np.asarray(v, dtype=np.float64) for v in (g, c, h))
    w = astroid(alpha)  # (n, 2): weights of (G - C) and (H - C)
    return c + w[:, :1] * (g - c) + w[:, 1:] * (h - c)


def equal_turn_parameters(
    g_len: ArrayLike, h_len: ArrayLike, turn: ArrayLike, t: ArrayLike
) -> FloatArray:
    """Astroid parameters at which the arc's tangent has turned by ``t * turn``.

    Args:
        g_len: (...,) |CG| > 0.
        h_len: (...,) |CH| > 0.
        turn: (...,) turning angle gamma of the corner in (0, pi), radians.
        t: (...,) fractions in [0, 1] (broadcast with the others).

    Returns:
        (...,) ``a = atan2(|CG| sin(t gamma), |CH| sin((1 - t) gamma))`` in [0, pi/2].
    """
    g_len, h_len, turn, t = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (g_len, h_len, turn, t))
    )
    return np.arctan2(g_len * np.sin(t * turn), h_len * np.sin((1.0 - t) * turn))


def samples_for_turn(turn: ArrayLike, samples_per_corner: int) -> NDArray[np.intp]:
    """Number of arc points (G and H included) for corners turning by ``turn`` radians.

    A right-angle turn gets ``samples_per_corner`` points; other turns proportionally many
    (at least 3), so that every chord turns by at most about (pi/2) / (samples_per_corner - 1).
    """
    if int(samples_per_corner) != samples_per_corner or samples_per_corner < 3:
        raise ValueError(f"samples_per_corner: must be an integer >= 3, got {samples_per_corner}")
    steps = np.ceil((samples_per_corner - 1) * np.asarray(turn, dtype=np.float64) / (np.pi / 2))
    return np.maximum(steps.astype(np.intp) + 1, 3)


def corner_arcs(
    g: ArrayLike, c: ArrayLike, h: ArrayLike, n_points: ArrayLike, n_max: int | None = None
) -> FloatArray:
    """Sampled arcs for T corners at once, at equal steps of tangent heading.

    Args:
        g: (T, 2) arc starts; c: (T, 2) corners; h: (T, 2) arc ends.
        n_points: (T,) points per arc (>= 2), G and H included.
        n_max: padded length (default ``max(n_points)``).

    Returns:
        (T, n_max, 2) arcs; arc i is ``[:n_points[i]]``, G exactly first and H exactly at
        ``n_points[i] - 1`` and repeated as padding after it.
    """
    g, c, h = (np.asarray(v, dtype=np.float64).reshape(-1, 2) for v in (g, c, h))
    n = np.asarray(n_points, dtype=np.intp).reshape(-1)
    count = int(n.max(initial=2)) if n_max is None else int(n_max)
    e1, e2 = c - g, h - c
    g_len = np.hypot(e1[:, 0], e1[:, 1])
    h_len = np.hypot(e2[:, 0], e2[:, 1])
    turn = _turn_angles(e1, e2)  # (T,) in [0, pi]
    t = np.minimum(np.arange(count)[None, :] / np.maximum(n - 1, 1)[:, None], 1.0)  # (T, n)
    alpha = equal_turn_parameters(g_len[:, None], h_len[:, None], turn[:, None], t)
    w = astroid(alpha)  # (T, n, 2)
    arcs = c[:, None, :] + w[..., :1] * (g - c)[:, None, :] + w[..., 1:] * (h - c)[:, None, :]
    arcs[:, 0] = g
    tail = t >= 1.0
    arcs[tail] = np.broadcast_to(h[:, None, :], arcs.shape)[tail]
    return arcs


def turning_angles(xy: ArrayLike) -> FloatArray:
    """Turning angle at every interior vertex of a polyline (paper eq. 2, read correctly).

    gamma_i is the angle between consecutive unit directions, arccos(u_i . u_{i+1}), computed
    as ``atan2(|u_i x u_{i+1}|, u_i . u_{i+1})`` (the same angle, accurate near 0 and pi).
    Zero-length segments are skipped (their vertex is merged with its neighbour).

    Args:
        xy: (L, 2) vertices.

    Returns:
        (K,) angles in [0, pi], radians, K = (number of non-zero segments) - 1 (>= 0).
    """
    pts = checked_polyline("xy", xy)
    d = np.diff(pts, axis=0)
    d = d[np.any(d != 0.0, axis=1)]
    if d.shape[0] < 2:
        return np.zeros(0)
    return _turn_angles(d[:-1], d[1:])


def polyline_length(xy: ArrayLike) -> float:
    """Sum of segment lengths of an (L, 2) polyline (paper eq. 1), world units."""
    pts = checked_polyline("xy", xy)
    d = np.diff(pts, axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def drop_repeated(xy: ArrayLike) -> FloatArray:
    """(L, 2) -> (L', 2) without exactly repeated consecutive vertices (geometry unchanged)."""
    pts = checked_polyline("xy", xy)
    keep = np.ones(pts.shape[0], dtype=bool)
    keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
    out = pts[keep]
    if out.shape[0] == 1:  # every vertex equal: keep start and goal
        out = pts[[0, -1]]
    return out


def triangle_corner_test(checker: TriangleChecker) -> CornerTest:
    """Corner test from an exact triangle checker: the filled triangle G-C-H swept by the disc.

    Exact and sufficient: the arc and all its chords lie in the triangle.
    """

    def corner_free(triangles: FloatArray, arcs: FloatArray) -> BoolArray:
        del arcs  # the triangle contains them
        return np.asarray(checker.triangles_valid(triangles), dtype=bool)

    return corner_free


@dataclass(frozen=True, eq=False)
class Rounding:
    """Result of :func:`round_corners`.

    Attributes:
        points: (L', 2) the smoothed polyline, same first and last point as the input.
        corners: (K, 2) the input's corners C (interior vertices after dropping repeats).
        scale: (K,) per corner: 1.0 full arc between the midpoints, s in (0, 1) arc shrunk
            toward C (|CG| and |CH| multiplied by s), 0.0 blocked at every size (sharp corner
            kept), NaN skipped as near-collinear (turn < ``min_turn``).
        turn: (K,) turning angle of each input corner, radians.
    """

    points: FloatArray
    corners: FloatArray
    scale: FloatArray
    turn: FloatArray


def round_corners(
    xy: ArrayLike,
    corner_free: CornerTest,
    *,
    samples_per_corner: int = 16,
    shrink_steps: int = DEFAULT_SHRINK_STEPS,
    shrink_factor: float = 0.5,
    min_turn: float = DEFAULT_MIN_TURN,
) -> Rounding:
    """Round every corner of a polyline with an astroid arc between segment midpoints.

    Args:
        xy: (L, 2) polyline (e.g. a planner's path), L >= 2.
        corner_free: test accepting a corner's arc (see :data:`CornerTest`); with
            :func:`triangle_corner_test` on an exact checker, the result is collision-free
            whenever the input is.
        samples_per_corner: arc points for a right-angle turn (see :func:`samples_for_turn`).
        shrink_steps: how many times a blocked arc is shrunk toward its corner before the
            sharp corner is kept (scales 1, f, f^2, ..., f^shrink_steps).
        shrink_factor: f in (0, 1).
        min_turn: corners turning by less than this (radians) are kept as they are.

    Returns:
        :class:`Rounding`. The points start and end where ``xy`` does and are never longer.
    """
    if int(shrink_steps) != shrink_steps or shrink_steps < 0:
        raise ValueError(f"shrink_steps: must be an integer >= 0, got {shrink_steps}")
    if not 0.0 < shrink_factor < 1.0:
        raise ValueError(f"shrink_factor: must be in (0, 1), got {shrink_factor}")
    if not (np.isfinite(min_turn) and min_turn >= 0.0):
        raise ValueError(f"min_turn: must be finite and >= 0, got {min_turn}")
    pts = drop_repeated(xy)
    corners = pts[1:-1]
    k = corners.shape[0]
    turn = turning_angles(pts) if k else np.zeros(0)
    n_points = samples_for_turn(turn, samples_per_corner)
    scale = np.full(k, np.nan)
    if k == 0:
        return Rounding(pts.copy(), corners, scale, turn)

    mid = 0.5 * (pts[:-1] + pts[1:])  # (L-1, 2) segment midpoints
    m_in, m_out = mid[:-1], mid[1:]  # (K, 2): full-size G and H of each corner
    n_max = int(n_points.max())
    arcs = np.repeat(corners[:, None, :], n_max, axis=1)  # (K, n_max, 2); sharp by default
    pending = turn >= min_turn
    s = 1.0
    for _ in range(int(shrink_steps) + 1):
        idx = np.flatnonzero(pending)
        if idx.size == 0:
            break
        c = corners[idx]
        # G = M + (1 - s) (C - M): exactly the midpoint at s = 1, so neighbouring arcs join.
        g = m_in[idx] + (1.0 - s) * (c - m_in[idx])
        h = m_out[idx] + (1.0 - s) * (c - m_out[idx])
        cand = corner_arcs(g, c, h, n_points[idx], n_max)
        ok = np.asarray(corner_free(np.stack([g, c, h], axis=1), cand), dtype=bool)
        if ok.shape != idx.shape:
            raise ValueError(f"corner_free: returned shape {ok.shape}, expected {idx.shape}")
        arcs[idx[ok]] = cand[ok]
        scale[idx[ok]] = s
        pending[idx[ok]] = False
        s *= shrink_factor
    scale[pending] = 0.0
    out = np.concatenate([pts[:1], arcs.reshape(-1, 2), pts[-1:]])
    return Rounding(drop_repeated(out), corners, scale, turn)
