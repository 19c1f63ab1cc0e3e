"""The numeric limits of the package: what magnitudes its geometry, OMPL and memory can take.

Every limit here is checked where the input enters (a world's construction, the command
line, a planner's parameters) so that no consumer meets a value it cannot represent; each
error message quotes the limit and says why it exists. The limits, and why:

* :data:`MAX_COORDINATE` (1e100): every coordinate of a world (bounds, start, goal, a
  rectangle's centre and the farthest reach of its corners) and every length (robot
  radius, rectangle sizes). The exact segment tests multiply three coordinate differences
  (a cross product times a direction); with ``|x| <= 1e100`` those products stay below
  ``(2 sqrt(2) 1e100)**3 ~ 2e301``, finite with a margin (measured: at 1e140 they overflow,
  and FCL's capsule test fails from about 1e100 on unless the world is rescaled, as
  :class:`~impso_ompl.collision.FCLWorld` does).
* :data:`MIN_LENGTH` (1e-100): the robot radius and every rectangle side. Below it, the
  same products of three lengths underflow to zero (losing the sign the tests need) and
  squared distances to subnormal numbers.
* :data:`MIN_EXTENT` (1e-12): the larger side of the bounds. OMPL's state space refuses
  to set up (``The longest valid segment ... must be positive``) when 1 % of its diagonal
  (the default longest valid segment) is below machine epsilon, 2.2e-16: a diagonal below
  about 2.2e-14 (measured: extents of 1.6e-14 set up, 1.5e-14 do not). 1e-12 leaves a margin.
* :data:`RESOLUTION` (1e-9): the bounds' extents and the robot radius relative to the
  world's magnitude :func:`world_magnitude` (its largest coordinate or reach). Coordinates of
  magnitude ``S`` are resolved to about ``2.2e-16 S``; the checkers' rounding allowances
  are ``1e-12 S`` (:func:`rounding_tolerance`), so a radius or extent of ``1e-9 S`` is still
  a thousand allowances: geometry smaller than that relative to where it lies is noise.
* :data:`MAX_SECONDS` (1e9 s, about 31.7 years): a planning time limit. OMPL adds the
  limit, in nanoseconds, to the system clock's time since 1970 in a signed 64-bit count,
  which overflows beyond about 7.4e9 s and makes ``solve`` return at once (measured).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = [
    "MAX_COORDINATE",
    "MAX_SECONDS",
    "MIN_EXTENT",
    "MIN_LENGTH",
    "RELATIVE_TOLERANCE",
    "RESOLUTION",
    "rounding_tolerance",
    "world_magnitude",
]

#: Largest |coordinate| and length of a world (cubes of coordinate differences stay finite).
MAX_COORDINATE = 1e100
#: Smallest bounds extent, robot radius and rectangle side (cubes of lengths stay normal).
MIN_LENGTH = 1e-100
#: Smallest larger side of the bounds (OMPL's longest valid segment must exceed epsilon).
MIN_EXTENT = 1e-12
#: Smallest bounds extent and robot radius relative to the world's magnitude.
RESOLUTION = 1e-9
#: Rounding allowance of the exact checks relative to the world's magnitude.
RELATIVE_TOLERANCE = 1e-12
#: Largest planning time limit, seconds (OMPL's clock arithmetic overflows beyond ~7.4e9 s).
MAX_SECONDS = 1e9


def world_magnitude(
    bounds: Iterable[float],
    robot_radius: float,
    rectangles: Iterable[tuple[Iterable[float], Iterable[float]]] = (),
) -> float:
    """The largest magnitude a world's geometry computes with, world units.

    Args:
        bounds: (xmin, ymin, xmax, ymax).
        robot_radius: the disc radius.
        rectangles: (centre (x, y), size (w, h)) pairs; a rectangle counts with its
            farthest reach ``max(|x|, |y|) + hypot(w, h) / 2``.

    Returns:
        ``max(|bounds|, robot_radius, reaches)``; the start and goal lie inside the bounds.
    """
    mag = max([abs(float(v)) for v in bounds] + [abs(float(robot_radius))])
    for center, size in rectangles:
        cx, cy = (abs(float(v)) for v in center)
        w, h = (float(v) for v in size)
        mag = max(mag, max(cx, cy) + 0.5 * math.hypot(w, h))
    return mag


def rounding_tolerance(magnitude: float, robot_radius: float, floor: float) -> float:
    """How far a check may trust a near-tangent distance, world units.

    ``floor`` (a checker's fixed tolerance, e.g. 1e-9) where it is meaningful: it is raised
    to :data:`RELATIVE_TOLERANCE` times the world's ``magnitude`` for large coordinates
    (rounding grows with them), and lowered to a thousandth of the radius for a tiny robot
    (a fixed 1e-9 would be most of it). On worlds of magnitude up to 1000 with a radius of
    at least 1e-6 the result is ``floor`` itself.
    """
    return max(min(floor, 1e-3 * robot_radius), RELATIVE_TOLERANCE * magnitude)
