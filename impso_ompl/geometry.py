"""Exact, vectorised 2-D geometry of a disc robot among rotated rectangles (pure numpy).

Rectangles are filled, possibly rotated (counter-clockwise about their centre, radians) and
possibly overlapping. Every query works in each rectangle's local frame, where the
rectangle is the axis-aligned box ``[-hx, hx] x [-hy, hy]``, and broadcasts over
(queries x rectangles), so that no Python loop runs over obstacles or queries.

No OMPL and no FCL are imported here; ``impso_ompl.collision`` checks the same geometry with
FCL and the tests compare the two.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class RectangleLike(Protocol):
    """Anything with a centre, a full size and a rotation in degrees (e.g. ``world.Rectangle``)."""

    center: Any
    size: Any
    rotation_deg: float


def _as_points(name: str, value: ArrayLike, ndim_tail: tuple[int, ...]) -> FloatArray:
    """Return ``value`` as a float64 array of shape ``(n, *ndim_tail)`` or raise ``ValueError``."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 1 + len(ndim_tail) or arr.shape[1:] != ndim_tail:
        shape = "(n, " + ", ".join(str(k) for k in ndim_tail) + ")"
        raise ValueError(f"{name}: expected an array of shape {shape}, got shape {arr.shape}")
    return arr


@dataclass(frozen=True, eq=False)
class Obstacles:
    """Arrays describing M filled rectangles (M may be 0).

    Attributes:
        centers: (M, 2) rectangle centres, world units.
        half_sizes: (M, 2) half width and half height (> 0), world units.
        rotations: (M,) counter-clockwise rotation about the centre, radians.
        cos, sin: (M,) cosine and sine of ``rotations`` (derived, cached).
    """

    centers: FloatArray
    half_sizes: FloatArray
    rotations: FloatArray
    cos: FloatArray = field(init=False, repr=False)
    sin: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        centers = _as_points("Obstacles.centers", self.centers, (2,))
        half_sizes = _as_points("Obstacles.half_sizes", self.half_sizes, (2,))
        rotations = np.asarray(self.rotations, dtype=np.float64)
        m = centers.shape[0]
        if half_sizes.shape[0] != m or rotations.shape != (m,):
            raise ValueError(
                f"Obstacles: centers {centers.shape}, half_sizes {half_sizes.shape} and "
                f"rotations {rotations.shape} must describe the same number of rectangles"
            )
        for name, arr in (
            ("centers", centers),
            ("half_sizes", half_sizes),
            ("rotations", rotations),
        ):
            if not np.all(np.isfinite(arr)):
                bad = tuple(int(k) for k in np.argwhere(~np.isfinite(arr))[0])
                where = "".join(f"[{k}]" for k in bad)
                raise ValueError(f"Obstacles.{name}{where}: must be finite, got {arr[bad]}")
        if np.any(half_sizes <= 0.0):
            i, j = np.argwhere(half_sizes <= 0.0)[0]
            raise ValueError(f"Obstacles.half_sizes[{i}][{j}]: must be > 0, got {half_sizes[i, j]}")
        for name, arr in (
            ("centers", centers),
            ("half_sizes", half_sizes),
            ("rotations", rotations),
            ("cos", np.cos(rotations)),
            ("sin", np.sin(rotations)),
        ):
            arr = np.array(arr, dtype=np.float64)  # private copy, made read-only
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @classmethod
    def from_rectangles(cls, rects: Iterable[RectangleLike]) -> Obstacles:
        """Build from objects with ``.center`` (x, y), ``.size`` (full w, h), ``.rotation_deg``."""
        rects = list(rects)
        centers = np.array([tuple(r.center) for r in rects], dtype=np.float64).reshape(-1, 2)
        half = 0.5 * np.array([tuple(r.size) for r in rects], dtype=np.float64).reshape(-1, 2)
        rot = np.radians(np.array([float(r.rotation_deg) for r in rects], dtype=np.float64))
        return cls(centers, half, rot)

    @classmethod
    def empty(cls) -> Obstacles:
        """No rectangles."""
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))

    def __len__(self) -> int:
        return int(self.centers.shape[0])

    def corners(self) -> FloatArray:
        """(M, 4, 2) world corners, counter-clockwise from local (-hx, -hy)."""
        signs = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        local = signs[None, :, :] * self.half_sizes[:, None, :]  # (M, 4, 2)
        c, s = self.cos[:, None], self.sin[:, None]
        x = c * local[..., 0] - s * local[..., 1]
        y = s * local[..., 0] + c * local[..., 1]
        return np.stack([x, y], axis=-1) + self.centers[:, None, :]

    def to_local(self, points: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Local coordinates of world points in every rectangle's frame.

        Args:
            points: (..., 2) world points.

        Returns:
            ``(x, y)``, each of shape (..., M): ``R(-theta_m) (p - c_m)``.
        """
        dx = points[..., 0, None] - self.centers[:, 0]
        dy = points[..., 1, None] - self.centers[:, 1]
        return self.cos * dx + self.sin * dy, self.cos * dy - self.sin * dx

    def vectors_to_local(self, vectors: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Local components of world vectors (rotation only): ``(x, y)`` each (..., M)."""
        vx = vectors[..., 0, None]
        vy = vectors[..., 1, None]
        return self.cos * vx + self.sin * vy, self.cos * vy - self.sin * vx


def _box_distance(x: FloatArray, y: FloatArray, hx: FloatArray, hy: FloatArray) -> FloatArray:
    """Distance from local points (x, y) to the box [-hx, hx] x [-hy, hy]; 0 inside."""
    qx = np.abs(x)
    qx -= hx
    np.maximum(qx, 0.0, out=qx)
    qy = np.abs(y)
    qy -= hy
    np.maximum(qy, 0.0, out=qy)
    return np.hypot(qx, qy, out=qx)


def point_distances(points: ArrayLike, obs: Obstacles) -> FloatArray:
    """Euclidean distance from each point to each filled rectangle.

    Args:
        points: (P, 2) world points.
        obs: M rectangles.

    Returns:
        (P, M) distances, world units; 0 for a point inside or on a rectangle.
    """
    pts = _as_points("points", points, (2,))
    x, y = obs.to_local(pts)
    return _box_distance(x, y, obs.half_sizes[:, 0], obs.half_sizes[:, 1])
