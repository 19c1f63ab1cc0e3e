"""Homotopy-class signatures of 2-D paths (an addition: the anytime phase's new classes).

A collision-free path never enters an obstacle, so it never crosses a point inside one (a
*landmark*, e.g. a rectangle's centre). Two paths from ``s`` to ``g`` sweep angles around a
landmark ``c`` that differ by ``2 pi w``, where ``w`` is the winding number around ``c`` of
the loop "first path, then the second backwards". Paths that can be deformed into each other
without touching an obstacle (the same homotopy class) have ``w = 0`` around every
landmark, so the integer vector ``round((theta(P) - theta(ref)) / 2 pi)`` over the
landmarks, relative to one fixed reference path, is the same for them: it is a class
*signature* (a homology invariant: paths with different signatures are certainly in
different classes; two classes that differ only around a landmark-free obstacle share one).
Computed with numpy for batches of paths (:func:`path_angles`) and for all the paths of a
shortest-path tree at once (:func:`tree_angles`, pointer doubling: ``log2(depth)`` array
steps instead of a walk per node).

Only for 2-D problems; angles are in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from impso_ompl.swarm.work import Work

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Most landmarks used (evenly spaced over those given). Memory of a tree's angles is
#: nodes x landmarks x 8 bytes (20,000 nodes: 41 MB at 256); a map with thousands of
#: rectangles loses only distinctions around the obstacles left out.
MAX_LANDMARKS = 256
#: Angles computed per unit of work of :func:`tree_angles` (~1-2 ms each).
ANGLE_BLOCK = 1 << 18


def landmarks(points: FloatArray | None, dim: int) -> FloatArray | None:
    """At most :data:`MAX_LANDMARKS` of ``points`` (M, 2), evenly spaced; None unless 2-D."""
    if points is None or dim != 2 or points.shape[0] == 0 or MAX_LANDMARKS <= 0:
        return None
    if points.shape[0] > MAX_LANDMARKS:
        idx = np.linspace(0, points.shape[0] - 1, MAX_LANDMARKS).round().astype(np.int64)
        points = points[np.unique(idx)]
    return np.ascontiguousarray(points, dtype=np.float64)


def swept_angles(a: FloatArray, b: FloatArray, marks: FloatArray) -> FloatArray:
    """(S, M) signed angle (radians, in (-pi, pi]) that segment ``a[s] -> b[s]`` sweeps as
    seen from landmark ``marks[m]``; ``a``, ``b`` (S, 2), ``marks`` (M, 2)."""
    pa = a[:, None, :] - marks[None, :, :]
    pb = b[:, None, :] - marks[None, :, :]
    cross = pa[..., 0] * pb[..., 1] - pa[..., 1] * pb[..., 0]
    dot = pa[..., 0] * pb[..., 0] + pa[..., 1] * pb[..., 1]
    return np.arctan2(cross, dot)


def path_angles(paths: FloatArray, marks: FloatArray) -> FloatArray:
    """(B, M) angle swept around each landmark by (B, L, 2) polylines."""
    b, n_v, _ = paths.shape
    if n_v < 2:
        return np.zeros((b, marks.shape[0]))
    seg = swept_angles(paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2), marks)
    return seg.reshape(b, n_v - 1, -1).sum(axis=1)


def tree_angles(nodes: FloatArray, pred: IntArray, marks: FloatArray) -> Work[FloatArray]:
    """(V, M) angle swept around each landmark by the tree path root -> v, for every node
    (0 for the root and for unreachable nodes); a stage, one unit per block of
    :data:`ANGLE_BLOCK` angles of each doubling step.

    Args:
        nodes: (V, 2); pred: (V,) parent of each node in the tree, -1 at the root and at
            unreachable nodes.
    """
    v_n, m = nodes.shape[0], marks.shape[0]
    rows = max(1, ANGLE_BLOCK // max(m, 1))
    acc = np.zeros((v_n, m))
    for r0 in range(0, v_n, rows):
        yield
        blk = np.arange(r0, min(v_n, r0 + rows))
        has = blk[pred[blk] >= 0]
        acc[has] = swept_angles(nodes[pred[has]], nodes[has], marks)
    jump = pred.copy()
    while np.any(jump >= 0):
        old = acc.copy()  # each doubling step reads the previous step's sums
        for r0 in range(0, v_n, rows):
            yield
            blk = np.arange(r0, min(v_n, r0 + rows))
            up = blk[jump[blk] >= 0]
            acc[up] += old[jump[up]]
        jump = np.where(jump >= 0, jump[np.maximum(jump, 0)], -1)
    return acc


def class_keys(angles: FloatArray, reference: FloatArray) -> IntArray:
    """(B, M) integer winding numbers of (B, M) swept angles relative to ``reference`` (M,),
    the angles of one path with the same end points."""
    return np.rint((angles - reference[None, :]) / (2.0 * np.pi)).astype(np.int64)


def key_bytes(keys: IntArray) -> list[bytes]:
    """One hashable signature per row of (B, M) class keys."""
    keys = np.ascontiguousarray(keys, dtype=np.int64)
    return [row.tobytes() for row in keys]
