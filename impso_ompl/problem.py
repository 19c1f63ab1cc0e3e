"""An OMPL problem for a ``World``: state space, exact checkers, start, goal, objective.

``make_setup(world)`` returns an ``og.SimpleSetup`` that any OMPL geometric planner (and
``impso_ompl.planner.IMPSO``) can solve. ``path_to_array`` and ``array_to_path`` convert
between ``og.PathGeometric`` and ``(L, dim)`` numpy arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ompl import base as ob
from ompl import geometric as og

from impso_ompl.collision import CapsuleMotionValidator, DiscValidityChecker, FCLWorld

if TYPE_CHECKING:
    from impso_ompl.world import World

__all__ = ["array_to_path", "collision_checks", "make_setup", "path_to_array", "world_space"]


def world_space(world: World | Any) -> ob.RealVectorStateSpace:
    """``RealVectorStateSpace(2)`` bounded by ``world.bounds`` = (xmin, ymin, xmax, ymax)."""
    xmin, ymin, xmax, ymax = (float(v) for v in world.bounds)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, xmin)
    bounds.setHigh(0, xmax)
    bounds.setLow(1, ymin)
    bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    return space


def make_setup(world: World | Any) -> og.SimpleSetup:
    """A ready ``og.SimpleSetup`` for the disc robot of ``world``.

    Contents: ``RealVectorStateSpace(2)`` with the world's bounds (:func:`world_space`); a
    ``DiscValidityChecker`` and an exact ``CapsuleMotionValidator`` sharing one
    ``FCLWorld``; the world's start and goal; ``PathLengthOptimizationObjective``.

    The Python objects OMPL holds only through C++ pointers are kept alive as
    ``ss.impso_refs = (space, fcl_world, validity_checker, motion_validator, objective)``;
    keep ``ss`` referenced while planning. No planner is set.
    """
    space = world_space(world)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    fcl_world = FCLWorld(world)
    checker = DiscValidityChecker(si, fcl_world)
    ss.setStateValidityChecker(checker)
    motion = CapsuleMotionValidator(si, fcl_world)
    si.setMotionValidator(motion)
    start = si.allocState()
    goal = si.allocState()
    start[0], start[1] = (float(v) for v in world.start)
    goal[0], goal[1] = (float(v) for v in world.goal)
    ss.setStartAndGoalStates(start, goal)  # copies both states
    objective = ob.PathLengthOptimizationObjective(si)
    ss.setOptimizationObjective(objective)
    ss.impso_refs = (space, fcl_world, checker, motion, objective)
    return ss


def collision_checks(ss: og.SimpleSetup, reset: bool = False) -> int:
    """``isValid`` plus ``checkMotion`` calls made so far through the checkers of a
    :func:`make_setup` problem (one state or one motion each: the benchmark's collision
    checks of an OMPL planner; IMPSO's batched segments are ``IMPSO.batch_checks``).
    ``reset``: start counting afresh after reading."""
    refs = getattr(ss, "impso_refs", ())
    counters = [r for r in refs if isinstance(r, (DiscValidityChecker, CapsuleMotionValidator))]
    total = sum(c.checks for c in counters)
    if reset:
        for c in counters:
            c.checks = 0
    return total


def path_to_array(path: og.PathGeometric, dim: int = 2) -> NDArray[np.float64]:
    """(L, dim) array of the states of ``path`` (copied; real-vector states)."""
    if dim < 1:
        raise ValueError(f"path_to_array: dim must be >= 1, got {dim!r}")
    n = path.getStateCount()
    out = np.empty((n, dim))
    for i in range(n):
        out[i] = path.getState(i)[0:dim]
    return out


def array_to_path(si: ob.SpaceInformation, xy: ArrayLike) -> og.PathGeometric:
    """An ``og.PathGeometric`` through the rows of ``xy`` ((L, dim), dim = the space's)."""
    arr = np.asarray(xy, dtype=np.float64)
    dim = si.getStateDimension()
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ValueError(f"array_to_path: xy must have shape (L, {dim}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("array_to_path: xy must be finite")
    path = og.PathGeometric(si)
    scratch = si.allocState()
    for row in arr.tolist():
        scratch[0:dim] = row
        path.append(scratch)  # copies the state
    return path
