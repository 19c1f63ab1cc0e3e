"""Exact collision checking of a disc robot among rectangles with FCL, and its OMPL adapters.

The 2-D problem is embedded in 3-D: each rectangle becomes an ``fcl.Box`` of height
``4 r`` centred on the plane z = 0 and rotated about z; the disc is an ``fcl.Sphere`` of
radius ``r`` at z = 0; the disc swept along a segment is an ``fcl.Capsule`` of radius ``r``
lying in the plane along the segment. The boxes reach beyond the robot's z-range
[-r, r], so every 3-D distance equals the 2-D one. A dynamic AABB tree (FCL's broadphase)
prunes rectangles far from the query.

Validity: the broadphase reports the rectangles whose bounding boxes overlap the query's,
and FCL's (unsigned) distance decides each of them, negative meaning a collision. FCL counts
touching shapes as colliding, whereas the project counts tangency as valid (like
``geometry.BatchChecker``); so the disc and capsule used for validity have radius
``r - TANGENCY_TOL`` and contacts shallower than ``TANGENCY_TOL`` (1e-9 world units) count as
tangency. The sphere-box distance is analytic; the capsule-box distance comes from GJK,
whose sign was found reliable to about 1e-9 world units near contact (see the tests), while
FCL's boolean ``collide`` missed penetrations up to 1e-7 deep and is therefore not used.

``DiscValidityChecker`` and ``CapsuleMotionValidator`` plug this into OMPL. The motion
validator checks a whole motion at once (no sampling resolution) and carries a
``geometry.BatchChecker`` of the same world in ``.batch`` so that IMPSO can evaluate whole
swarms vectorised.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import fcl
import numpy as np
from ompl import base as ob

from impso_ompl.geometry import BatchChecker
from impso_ompl.limits import rounding_tolerance, world_magnitude

if TYPE_CHECKING:
    from impso_ompl.world import World

__all__ = ["CapsuleMotionValidator", "DiscValidityChecker", "FCLWorld"]

TANGENCY_TOL = 1e-9
"""Contacts shallower than this (world units) count as tangency, i.e. valid. Worlds of
large magnitude or with a tiny robot use :func:`impso_ompl.limits.rounding_tolerance` of it
(half its relative part, so that the referee ``impso_ompl.verify`` allows more)."""

#: Range of the larger bounds side that FCL is handed unscaled. FCL's capsule-box test has
#: fixed internal tolerances: scaling terrain #2 (50 m) by 10^k, it agreed with the exact
#: distances (outside 1e-12 of the magnitude) from 0.02 x to 1e50 x, missed penetrations
#: as deep as the radius at 0.001 x and below and at 1e100 x. Other worlds are scaled by a
#: power of two (exact in floating point) into this range.
FCL_UNSCALED = (1.0, 1e6)


def fcl_scale(extent: float) -> float:
    """The power of two FCL's coordinates are divided by for a world whose larger bounds side
    is ``extent`` (1 within :data:`FCL_UNSCALED`)."""
    lo, hi = FCL_UNSCALED
    if extent < lo:
        return 2.0 ** math.floor(math.log2(extent))
    if extent > hi:
        return 2.0 ** math.ceil(math.log2(extent / hi))
    return 1.0


_DISTANCE_REQUEST = fcl.DistanceRequest()


def _overlap_callback(o1: fcl.CollisionObject, o2: fcl.CollisionObject, hit: list[bool]) -> bool:
    """Broadphase callback for a pair with overlapping bounding boxes: exact FCL distance.

    Sets ``hit[0]`` and stops the traversal (returns True) on the first collision.
    """
    if fcl.distance(o1, o2, _DISTANCE_REQUEST, fcl.DistanceResult()) < 0.0:
        hit[0] = True
        return True
    return False


_SIGNED_REQUEST = fcl.DistanceRequest(enable_signed_distance=True)


def _depth_callback(
    box: fcl.CollisionObject, disc: fcl.CollisionObject, depth: list[float]
) -> bool:
    """Broadphase callback (the manager passes its box first): lowers ``depth[0]`` to the
    pair's signed FCL distance, taken disc first (GJK/EPA's last digits depend on the order);
    never stops the traversal."""
    d = float(fcl.distance(disc, box, _SIGNED_REQUEST, fcl.DistanceResult()))
    if d < depth[0]:
        depth[0] = d
    return False


def _rotation_z(theta: float) -> np.ndarray:
    """(3, 3) rotation by ``theta`` radians about z."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _capsule_rotation(ux: float, uy: float) -> np.ndarray:
    """(3, 3) rotation taking the capsule's axis (local z) to the unit vector (ux, uy, 0).

    Columns are the images of local x, y, z: x -> world z, y -> u x z = (uy, -ux, 0), z -> u
    (right-handed, since z x (u x z) = u).
    """
    return np.array([[0.0, uy, ux], [0.0, -ux, uy], [1.0, 0.0, 0.0]])


class FCLWorld:
    """FCL queries for the disc robot of a ``World``.

    Args:
        world: anything with ``bounds`` (xmin, ymin, xmax, ymax), ``robot_radius`` (> 0) and
            ``rectangles`` (each with ``.center``, ``.size`` full width/height and
            ``.rotation_deg``), i.e. an ``impso_ompl.world.World``.

    Attributes:
        world: the world given.
        radius: the disc radius.
        bounds: (xmin, ymin, xmax, ymax) for the disc centre (closed).
        scale: the power of two FCL's coordinates are divided by (:func:`fcl_scale`); every
            query and result is in world units.
        tangency: contacts shallower than this count as tangency (world units).
    """

    def __init__(self, world: World | Any) -> None:
        radius = float(world.robot_radius)
        if not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(f"FCLWorld: world.robot_radius must be finite and > 0, got {radius!r}")
        bounds = tuple(float(v) for v in world.bounds)
        if len(bounds) != 4 or not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
            raise ValueError(
                f"FCLWorld: world.bounds must be (xmin, ymin, xmax, ymax) with xmin < xmax and "
                f"ymin < ymax, got {world.bounds!r}"
            )
        self.world = world
        self.radius = radius
        self.bounds = bounds
        rects = [(tuple(r.center), tuple(r.size)) for r in world.rectangles]
        magnitude = world_magnitude(bounds, radius, rects)
        self.scale = fcl_scale(max(bounds[2] - bounds[0], bounds[3] - bounds[1]))
        inv = self._inv = 1.0 / self.scale  # a power of two: scaling is exact
        tol = rounding_tolerance(0.5 * magnitude * inv, radius * inv, TANGENCY_TOL)
        self.tangency = tol * self.scale
        self._radius = radius * inv  # the radii FCL sees
        self._check_radius = self._radius - tol
        height = 4.0 * self._radius
        self._boxes: list[fcl.CollisionObject] = []
        for i, rect in enumerate(world.rectangles):
            w, h = (float(v) * inv for v in rect.size)
            if not (w > 0.0 and h > 0.0):
                raise ValueError(
                    f"FCLWorld: world.rectangles[{i}].size must be > 0, got {rect.size}"
                )
            cx, cy = (float(v) * inv for v in rect.center)
            tf = fcl.Transform(
                _rotation_z(math.radians(float(rect.rotation_deg))), np.array([cx, cy, 0.0])
            )
            self._boxes.append(fcl.CollisionObject(fcl.Box(w, h, height), tf))
        self._discs: dict[float, fcl.CollisionObject] = {}
        self._capsules: dict[float, tuple[fcl.Capsule, fcl.CollisionObject]] = {}
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        if self._boxes:
            self._manager.registerObjects(self._boxes)
            self._manager.setup()

    def __len__(self) -> int:
        return len(self._boxes)

    # -- primitives -----------------------------------------------------------------------

    def in_bounds(self, xy: Sequence[float]) -> bool:
        """True iff the point lies in the closed bounds."""
        x, y = float(xy[0]), float(xy[1])
        b = self.bounds
        return b[0] <= x <= b[2] and b[1] <= y <= b[3]

    def _disc(self, x: float, y: float, radius: float) -> fcl.CollisionObject:
        """The disc of ``radius`` (FCL's units) centred at world (x, y): one cached FCL object
        per radius, moved.

        python-fcl 0.7 leaks ~32 bytes per ``CollisionObject`` built, so queries reuse a few
        objects instead of building one per call (regression: tests/test_collision.py).
        """
        obj = self._discs.get(radius)
        if obj is None:
            obj = fcl.CollisionObject(fcl.Sphere(radius), fcl.Transform())
            self._discs[radius] = obj
        obj.setTranslation(np.array([float(x) * self._inv, float(y) * self._inv, 0.0]))
        return obj

    def _swept_disc(
        self, a: Sequence[float], b: Sequence[float], radius: float
    ) -> fcl.CollisionObject:
        """The disc swept from world a to b: a capsule, or the disc itself when a == b."""
        inv = self._inv
        ax, ay, bx, by = (float(v) * inv for v in (a[0], a[1], b[0], b[1]))
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        if length == 0.0:
            return self._disc(a[0], a[1], radius)
        tf = fcl.Transform(
            _capsule_rotation(dx / length, dy / length),
            np.array([0.5 * (ax + bx), 0.5 * (ay + by), 0.0]),
        )
        cached = self._capsules.get(radius)
        if cached is None:
            capsule = fcl.Capsule(radius, length)
            cached = (capsule, fcl.CollisionObject(capsule, tf))
            self._capsules[radius] = cached
        capsule, obj = cached
        capsule.lz = length
        capsule.computeLocalAABB()  # the object's AABB follows the new length
        obj.setTransform(tf)  # recomputes the world AABB
        return obj

    def _collides(self, obj: fcl.CollisionObject) -> bool:
        """True iff ``obj`` is at negative FCL distance from some box."""
        hit = [False]
        if self._boxes:
            self._manager.collide(obj, hit, _overlap_callback)
        return hit[0]

    def _min_distance(self, obj: fcl.CollisionObject) -> float:
        """Least FCL (unsigned) distance from ``obj`` to the boxes; negative when colliding."""
        if not self._boxes:
            return math.inf
        data = fcl.DistanceData(fcl.DistanceRequest(), fcl.DistanceResult())
        self._manager.distance(obj, data, fcl.defaultDistanceCallback)
        return float(data.result.min_distance)

    # -- queries ----------------------------------------------------------------------------

    def state_valid(self, xy: Sequence[float]) -> bool:
        """True iff the disc centred at ``xy`` is in bounds and touches no rectangle's inside."""
        return self.in_bounds(xy) and not self._collides(
            self._disc(xy[0], xy[1], self._check_radius)
        )

    def segment_valid(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """True iff the disc swept from ``a`` to ``b`` (a capsule) is valid (exact, no sampling).

        Both endpoints must be in bounds (the bounds are convex, so the whole segment is);
        a zero-length segment is the disc at ``a``.
        """
        if not (self.in_bounds(a) and self.in_bounds(b)):
            return False
        return not self._collides(self._swept_disc(a, b, self._check_radius))

    def clearance(self, xy: Sequence[float]) -> float:
        """Signed distance from the disc centred at ``xy`` to the nearest rectangle.

        Positive: the gap between the disc and the nearest rectangle (exact up to rounding);
        0: tangency; negative: minus the penetration depth of the deepest rectangle
        (FCL's signed distance, accurate to about 1e-8). The bounds are not considered.
        ``math.inf`` when there are no rectangles. World units.
        """
        disc = self._disc(xy[0], xy[1], self._radius)
        d = self._min_distance(disc)
        if d >= 0.0:
            return d * self.scale
        # The deepest penetration among the boxes whose bounding boxes overlap the disc's
        # (the broadphase's candidates; every other box is apart, at a positive distance).
        depth = [0.0]
        self._manager.collide(disc, depth, _depth_callback)
        return depth[0] * self.scale

    def segment_clearance(self, a: Sequence[float], b: Sequence[float]) -> float:
        """FCL's unsigned distance from the swept disc to the rectangles (< 0 if colliding).

        GJK-based: the sign is reliable, the magnitude of large gaps only to about 1e-5.
        """
        return self._min_distance(self._swept_disc(a, b, self._radius)) * self.scale


def _fcl_world_of(world: World | FCLWorld | Any) -> FCLWorld:
    return world if isinstance(world, FCLWorld) else FCLWorld(world)


class DiscValidityChecker(ob.StateValidityChecker):
    """OMPL state validity: the disc is in bounds and overlaps no rectangle (FCL).

    Args:
        si: the ``ob.SpaceInformation`` (2-D real vector space).
        world: a ``World`` or an ``FCLWorld`` to share.

    ``clearance`` is ``FCLWorld.clearance`` (signed; see there). States handed in by OMPL
    are borrowed: their numbers are copied out at once and the object is never kept.
    """

    def __init__(self, si: ob.SpaceInformation, world: World | FCLWorld) -> None:
        super().__init__(si)
        self.fcl_world = _fcl_world_of(world)
        self.world = self.fcl_world.world
        self.checks = 0  # isValid calls (the benchmark's collision-check count)

    def isValid(self, state: ob.State) -> bool:
        self.checks += 1
        return self.fcl_world.state_valid((state[0], state[1]))

    def clearance(self, state: ob.State) -> float:
        return self.fcl_world.clearance((state[0], state[1]))


class CapsuleMotionValidator(ob.MotionValidator):
    """OMPL motion validity, exact: the capsule swept by the disc between two states (FCL).

    Args:
        si: the ``ob.SpaceInformation`` (2-D real vector space).
        world: a ``World`` or an ``FCLWorld`` to share.

    Attributes:
        world: the ``World``.
        fcl_world: the ``FCLWorld`` used by ``checkMotion``.
        batch: a ``geometry.BatchChecker`` of the same world (vectorised checks for IMPSO).

    Only ``checkMotion(s1, s2)`` is overridden; the bindings route the ``lastValid``
    overload to it without filling the last valid state (see OMPL_NOTES.md).
    """

    def __init__(self, si: ob.SpaceInformation, world: World | FCLWorld) -> None:
        super().__init__(si)
        self.fcl_world = _fcl_world_of(world)
        self.world = self.fcl_world.world
        self.batch = BatchChecker.from_world(self.world)
        self.checks = 0  # checkMotion calls (the benchmark's collision-check count)

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:
        self.checks += 1
        return self.fcl_world.segment_valid((s1[0], s1[1]), (s2[0], s2[1]))
