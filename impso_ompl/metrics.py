"""Path quality metrics of the paper (section 2.1) and OMPL's, on polylines or OMPL paths.

Three different "smoothness" numbers are reported, because they answer different questions:

* ``turning_angle_sum`` -- the paper's eq. (2) read correctly: S = sum_i gamma_i, the turning
  angle gamma_i = arccos(u_i . u_{i+1}) of consecutive unit segment directions, radians (the
  "x 180" inside the arccos is a misprint). It is the total heading change. A path that must
  go from heading theta_0 to theta_1 around the same obstacles keeps (at least) the same total
  heading change however it is rounded: a finely sampled arc that replaces a corner of angle
  gamma turns by gamma in total, spread over many small steps. So the sum does *not* fall
  when a corner is rounded (it falls only when corners are removed, e.g. by shortcutting).
* ``turning_angle_max`` -- the largest single turning angle, radians. This is what rounding
  buys: a 90 degree corner replaced by a 16-point arc has a maximum turn of about 6 degrees.
* ``ompl_smoothness`` -- OMPL's ``PathGeometric::smoothness()`` (src/ompl/geometric/src/
  PathGeometric.cpp, identical in 2.0.1 and later). For each consecutive triple of states
  (s0, s1, s2) with a = |s0 s1|, b = |s1 s2|, c = |s0 s2| it forms
  cos(theta) = (a^2 + b^2 - c^2) / (2 a b); when -1 < cos(theta) < 1 (strictly) it adds
  k^2 with k = 2 (pi - theta) / (a + b), i.e. (turning angle / mean adjacent segment
  length)^2, a squared discrete curvature in 1 / length^2; triples with cos(theta) = +-1
  (straight on, or an exact reversal) and zero-length segments add nothing. Lower is smoother,
  but the value grows with vertex density (N samples of an arc of radius rho add about
  N / rho^2), so it is comparable only between paths sampled alike.

Other metrics: ``length`` (eq. 1), ``n_vertices``, and, given a world, ``clearance_min``
(exact least distance of the path's segments to the rectangles minus the robot radius),
``clearance_mean`` (mean over points sampled uniformly by arc length, same distance) and
``collision_free`` (exact capsule check of every segment, every vertex inside the bounds).
:func:`improvement` is eq. (3).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from impso_ompl.hypocycloid import checked_polyline, polyline_length, turning_angles

if TYPE_CHECKING:
    from impso_ompl.geometry import BatchChecker
    from impso_ompl.world import World

FloatArray = NDArray[np.float64]

__all__ = [
    "as_polyline",
    "clearances",
    "improvement",
    "ompl_smoothness",
    "path_metrics",
    "polyline_length",
    "turning_angles",
]

#: Points sampled along the path (uniformly by arc length) for ``clearance_mean``.
DEFAULT_CLEARANCE_SAMPLES = 256


def as_polyline(path: Any) -> FloatArray:
    """(L, 2) float64 vertices of an ``og.PathGeometric`` or of an (L, 2) array-like."""
    if hasattr(path, "getStateCount") and hasattr(path, "getState"):
        from impso_ompl.problem import path_to_array  # lazy: OMPL only when given an OMPL path

        path = path_to_array(path)
    return checked_polyline("path", path, min_vertices=1)


def ompl_smoothness(xy: ArrayLike) -> float:
    """OMPL's ``PathGeometric::smoothness()`` computed in numpy (same formula, same quirks).

    Args:
        xy: (L, 2) vertices.

    Returns:
        sum over interior vertices of (2 (pi - theta) / (a + b))^2, 1 / length^2; see the
        module docstring. 0 for L < 3.
    """
    pts = as_polyline(xy)
    if pts.shape[0] < 3:
        return 0.0
    seg = np.hypot(*np.diff(pts, axis=0).T)  # (L-1,)
    a, b = seg[:-1], seg[1:]
    c = np.hypot(*(pts[2:] - pts[:-2]).T)
    with np.errstate(divide="ignore", invalid="ignore"):
        cos_theta = (a * a + b * b - c * c) / (2.0 * a * b)
        use = (cos_theta > -1.0) & (cos_theta < 1.0)
        k = 2.0 * (np.pi - np.arccos(np.where(use, cos_theta, 0.0))) / (a + b)
    return float(np.sum(np.where(use, k * k, 0.0)))


def _resample(xy: FloatArray, n: int) -> FloatArray:
    """(n, 2) points spaced uniformly by arc length along the polyline (ends included)."""
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0.0:
        return np.repeat(xy[:1], n, axis=0)
    q = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(q, s, xy[:, 0]), np.interp(q, s, xy[:, 1])], axis=-1)


def clearances(
    xy: ArrayLike,
    world: World,
    samples: int = DEFAULT_CLEARANCE_SAMPLES,
    *,
    checker: BatchChecker | None = None,
) -> tuple[float, float]:
    """Least and mean clearance of a path: distance to the nearest rectangle minus the radius.

    Args:
        xy: (L, 2) vertices.
        world: obstacles and robot radius.
        samples: points (uniform by arc length, ends included) averaged for the mean.
        checker: the world's ``geometry.BatchChecker`` if one exists already (its spatial
            index finds the nearest rectangles without a (queries x rectangles) array).

    Returns:
        ``(minimum, mean)`` in world units. The minimum is exact (segment-to-rectangle
        distances); negative or ``-radius`` means collision; both ``inf`` with no rectangles.
        The bounds are not obstacles here.
    """
    pts = as_polyline(xy)
    if int(samples) != samples or samples < 2:
        raise ValueError(f"samples: must be an integer >= 2, got {samples}")
    if len(world.obstacles) == 0:
        return float("inf"), float("inf")
    if checker is None:
        checker = _checker(world)
    radius = float(world.robot_radius)
    if pts.shape[0] == 1:
        d_min = float(checker.nearest_point_distances(pts).min())
    else:
        d_min = float(checker.nearest_segment_distances(pts[:-1], pts[1:]).min())
    d_mean = float(checker.nearest_point_distances(_resample(pts, int(samples))).mean())
    return d_min - radius, d_mean - radius


def _checker(world: World) -> BatchChecker:
    from impso_ompl.geometry import BatchChecker  # lazy, like the other geometry imports

    return BatchChecker(world.obstacles, world.robot_radius, world.bounds)


def _collision_free(xy: FloatArray, checker: BatchChecker) -> bool:
    if not bool(np.all(checker.states_valid(xy))):
        return False
    if xy.shape[0] < 2:
        return True
    return bool(np.all(checker.segments_valid(xy[:-1], xy[1:])))


def path_metrics(
    path: Any, world: World | None = None, *, clearance_samples: int = DEFAULT_CLEARANCE_SAMPLES
) -> dict[str, Any]:
    """Length, turning angles, OMPL smoothness, clearance and validity of one path.

    Args:
        path: ``og.PathGeometric`` (2-D states) or (L, 2) array of vertices.
        world: enables the clearance and collision entries.
        clearance_samples: points sampled for ``clearance_mean``.

    Returns:
        dict with keys (always all present):

        * ``length`` -- eq. (1), world units;
        * ``n_vertices`` -- number of states / rows;
        * ``turning_angle_sum`` -- eq. (2), radians (zero-length segments skipped);
        * ``turning_angle_max`` -- largest turning angle, radians (0 for a straight path);
        * ``ompl_smoothness`` -- ``PathGeometric.smoothness()`` for an OMPL path, the same
          formula (:func:`ompl_smoothness`) for an array; 1 / length^2;
        * ``clearance_min``, ``clearance_mean`` -- world units, NaN without a world;
        * ``collision_free`` -- bool, None without a world.

        See the module docstring for which smoothness is which.
    """
    xy = as_polyline(path)
    if hasattr(path, "smoothness"):
        smooth = float(path.smoothness())
    else:
        smooth = ompl_smoothness(xy)
    gamma = turning_angles(xy) if xy.shape[0] >= 2 else np.zeros(0)
    out: dict[str, Any] = {
        "length": polyline_length(xy) if xy.shape[0] >= 2 else 0.0,
        "n_vertices": int(xy.shape[0]),
        "turning_angle_sum": float(gamma.sum()),
        "turning_angle_max": float(gamma.max(initial=0.0)),
        "ompl_smoothness": smooth,
        "clearance_min": float("nan"),
        "clearance_mean": float("nan"),
        "collision_free": None,
    }
    if world is not None:
        checker = _checker(world)
        out["clearance_min"], out["clearance_mean"] = clearances(
            xy, world, clearance_samples, checker=checker
        )
        out["collision_free"] = _collision_free(xy, checker)
    return out


def improvement(conventional: ArrayLike, proposed: ArrayLike) -> Any:
    """Improvement in percent, eq. (3): (X_conventional - X_proposed) / X_conventional * 100.

    Positive when ``proposed`` is smaller (better for length, time, turning). Broadcasts over
    arrays; returns a float for scalars.

    Raises:
        ValueError: if ``conventional`` is 0 (the ratio is undefined).
    """
    conv = np.asarray(conventional, dtype=np.float64)
    prop = np.asarray(proposed, dtype=np.float64)
    if np.any(conv == 0.0):
        raise ValueError(f"improvement: conventional must be non-zero, got {conventional!r}")
    result = (conv - prop) / conv * 100.0
    return float(result) if result.ndim == 0 else result
