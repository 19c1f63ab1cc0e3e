"""The robot's range sensor: which rectangles it discovers from a position (pure numpy).

Model (the paper's Assumption 3 and Fig. 2: a sensor range about the robot's centre ``c``,
drawn as the four circles mu_1..mu_4, the outermost being the range ``R``). Rectangles are
closed sets; distances are exact Euclidean distances to the filled, rotated rectangle.

* **No occlusion** (default): rectangle ``j`` is discovered iff some part of it lies within
  ``R`` of ``c``, i.e. ``dist(c, j) <= R`` (:func:`impso_ompl.geometry.point_distances`).
* **Occlusion**: rectangle ``j`` is discovered iff some ray from ``c`` *first* meets the
  rectangles at a point ``q`` of ``j`` with ``|q - c| <= R``. Equivalently: there is a
  ``q`` in ``j`` within range such that the half-open segment ``[c, q)`` meets no rectangle
  (``j`` included, so ``q`` is the first point of ``j`` on its ray). Consequences of the
  closed sets: a ray grazing an occluder's corner is blocked by that corner; a rectangle
  that reaches an occluder's shadow boundary at a single point is not seen through it; two
  rectangles sharing the first point of a ray (abutting faces) are both seen. A rectangle
  inside another one is never seen (the outer one hides it and covers it).

Exact computation of the occlusion model. Only rectangles within range (the first test) can
be seen or can block a ray of length ``R``; call them the K candidates. Along a ray of
direction ``phi``, which candidates the ray meets first, and whether that first meeting lies
within ``R``, can change only at *event* directions: the directions of the candidates'
corners, of the points where the range circle crosses a candidate's edge, of the points
where edges of two overlapping candidates cross, and of each candidate's nearest point to
``c`` (so a rectangle that touches the range circle at one point is tested on exactly that
ray). Between two consecutive events the answer is constant, so casting one ray in every
event direction and one in the middle of every gap between consecutive events decides the
definition exactly (up to rounding in the last bits; ties within ``1e-10 R`` count as
ties). Each ray is clipped against every candidate with the slab method in the
candidate's own frame: one numpy broadcast of shape (rays, K), about 13 K rays.

Cost: the range test is one (M,) vectorised distance; the occlusion test is O(K^2) for the K
rectangles within range (not M).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.geometry import Obstacles, point_distances

__all__ = ["RING_FRACTIONS", "Sensor", "sensor_rings"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Radii mu_1..mu_4 of Fig. 2's four sensor circles as fractions of the range: IMPSO's
#: default neighbourhood rings (0.05, 0.1, 0.2, 0.35) scaled so that mu_4 is the range.
RING_FRACTIONS = (0.05 / 0.35, 0.1 / 0.35, 0.2 / 0.35, 1.0)

#: Two first hits closer than this fraction of the range are the same point (a tie).
_TIE = 1e-10


def sensor_rings(sensor_range: float) -> FloatArray:
    """(4,) radii mu_1 <= mu_2 <= mu_3 <= mu_4 = ``sensor_range`` of the four sensor circles."""
    return float(sensor_range) * np.asarray(RING_FRACTIONS, dtype=np.float64)


class Sensor:
    """What a range sensor of radius ``sensor_range`` reports about a set of rectangles.

    Args:
        obstacles: the true rectangles (M of them).
        sensor_range: R > 0, world units.
        occlusion: False: a rectangle is seen when any part lies within R; True: only when
            that part is also in line of sight (module docstring).
    """

    def __init__(self, obstacles: Obstacles, sensor_range: float, *, occlusion: bool = False):
        r = float(sensor_range)
        if not (math.isfinite(r) and r > 0.0):
            raise ValueError(f"sensor_range: must be a finite number > 0, got {sensor_range!r}")
        self.obstacles = obstacles
        self.sensor_range = r
        self.occlusion = bool(occlusion)
        self._corners = obstacles.corners() if len(obstacles) else np.zeros((0, 4, 2))

    def in_range(self, position: ArrayLike) -> BoolArray:
        """(M,) True for the rectangles with a point within range of ``position`` (2,)."""
        c = np.asarray(position, dtype=np.float64).reshape(1, 2)
        if len(self.obstacles) == 0:
            return np.zeros(0, dtype=bool)
        return point_distances(c, self.obstacles)[0] <= self.sensor_range

    def visible(self, position: ArrayLike) -> BoolArray:
        """(M,) True for the rectangles the sensor discovers from ``position`` (2,)."""
        near = self.in_range(position)
        if not self.occlusion or not near.any():
            return near
        idx = np.flatnonzero(near)
        c = np.asarray(position, dtype=np.float64).reshape(2)
        seen = np.zeros_like(near)
        seen[idx] = self._first_hits(c, idx)
        return seen

    # -- occlusion --------------------------------------------------------------------------

    def _first_hits(self, c: FloatArray, idx: NDArray[np.intp]) -> BoolArray:
        """(K,) whether candidate ``idx[k]`` is the first hit within range of some ray."""
        obs = self.obstacles
        sub = Obstacles(obs.centers[idx], obs.half_sizes[idx], obs.rotations[idx])
        corners = self._corners[idx]  # (K, 4, 2)
        events = np.concatenate(
            [
                corners.reshape(-1, 2),
                _nearest_points(c, sub),
                _circle_edge_points(c, self.sensor_range, corners),
                _edge_crossings(corners),
            ]
        )
        phi = _ray_angles(np.arctan2(events[:, 1] - c[1], events[:, 0] - c[0]))
        dist = _ray_hits(c, phi, sub)  # (rays, K), inf where the ray misses
        first = dist.min(axis=1, keepdims=True)
        tie = _TIE * self.sensor_range
        hit = np.isfinite(dist) & (dist <= first + tie) & (dist <= self.sensor_range + tie)
        return hit.any(axis=0)


def _ray_angles(events: FloatArray) -> FloatArray:
    """The event directions (radians) plus the middle of every gap between consecutive ones
    (the gap across +-pi included)."""
    a = np.unique(events)
    if a.size == 1:
        return np.array([a[0], a[0] + math.pi])
    nxt = np.append(a[1:], a[0] + 2.0 * math.pi)
    return np.concatenate([a, 0.5 * (a + nxt)])


def _nearest_points(c: FloatArray, obs: Obstacles) -> FloatArray:
    """(K, 2) the point of each rectangle nearest to ``c`` (``c`` itself when inside)."""
    local = obs.to_local(c[None])[:, :, 0]  # (2, K)
    q = np.clip(local, -obs.half_sizes.T, obs.half_sizes.T)
    x = obs.cos * q[0] - obs.sin * q[1]
    y = obs.sin * q[0] + obs.cos * q[1]
    return np.stack([x, y], axis=1) + obs.centers


def _circle_edge_points(c: FloatArray, radius: float, corners: FloatArray) -> FloatArray:
    """(E, 2) the points where the circle about ``c`` crosses (or touches) the rectangles'
    edges; ``corners`` (K, 4, 2)."""
    a = corners.reshape(-1, 2) - c
    e = np.roll(corners, -1, axis=1).reshape(-1, 2) - corners.reshape(-1, 2)
    qa = np.einsum("ij,ij->i", e, e)
    qb = 2.0 * np.einsum("ij,ij->i", e, a)
    qc = np.einsum("ij,ij->i", a, a) - radius * radius
    disc = qb * qb - 4.0 * qa * qc
    ok = disc >= 0.0
    root = np.sqrt(np.where(ok, disc, 0.0))
    t = np.stack([(-qb - root), (-qb + root)]) / (2.0 * qa)  # (2, 4K); edges have qa > 0
    keep = ok & (t >= 0.0) & (t <= 1.0)
    pts = a[None] + t[..., None] * e[None] + c
    return pts[keep]


def _edge_crossings(corners: FloatArray) -> FloatArray:
    """(X, 2) proper crossing points between edges of different, overlapping rectangles
    (collinear overlaps end at corners, which are events already)."""
    lo, hi = corners.min(axis=1), corners.max(axis=1)  # (K, 2) bounding boxes
    overlap = np.all((lo[:, None] <= hi[None]) & (lo[None] <= hi[:, None]), axis=2)
    i, j = np.nonzero(np.triu(overlap, k=1))
    if i.size == 0:
        return np.zeros((0, 2))
    a1, a2 = corners[i][:, :, None, :], corners[j][:, None, :, :]  # (P, 4, 1, 2), (P, 1, 4, 2)
    r = np.roll(corners[i], -1, axis=1)[:, :, None, :] - a1
    s = np.roll(corners[j], -1, axis=1)[:, None, :, :] - a2
    w = a2 - a1
    den = r[..., 0] * s[..., 1] - r[..., 1] * s[..., 0]  # (P, 4, 4)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * s[..., 1] - w[..., 1] * s[..., 0]) / den
        u = (w[..., 0] * r[..., 1] - w[..., 1] * r[..., 0]) / den
    ok = (den != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    pts = np.broadcast_to(a1, r.shape) + np.where(ok, t, 0.0)[..., None] * r
    return pts[ok]


def _ray_hits(c: FloatArray, phi: FloatArray, obs: Obstacles) -> FloatArray:
    """(rays, K) distance from ``c`` along direction ``phi`` (rays,) to the first point of
    each closed rectangle (0 if ``c`` is inside), ``inf`` where the ray misses it."""
    o = obs.to_local(c[None])[:, :, 0]  # (2, K) ray origin in each rectangle's frame
    rel = phi[:, None] - obs.rotations[None, :]  # (rays, K)
    d = np.stack([np.cos(rel), np.sin(rel)])  # (2, rays, K) local direction
    h = obs.half_sizes.T[:, None, :]  # (2, 1, K)
    o = o[:, None, :]
    parallel = d == 0.0
    inside_slab = np.abs(o) <= h
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-h - o) / d
        t2 = (h - o) / d
    lo = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    t_in, t_out = lo.max(axis=0), hi.min(axis=0)
    hit = (t_in <= t_out) & (t_out >= 0.0)
    return np.where(hit, np.maximum(t_in, 0.0), np.inf)
