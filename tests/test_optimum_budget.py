"""The bounded optimum: a result, or one line saying why not; never an exception."""

from __future__ import annotations

import math

from _worlds import walled_goal_world

from impso_ompl.optimal import shortest_path
from impso_ompl.optimum_budget import bounded_optimum, default_memory_limit
from impso_ompl.world import Rectangle, World


def lattice_world(rows: int = 15, cols: int = 20) -> World:
    """rows x cols boxes of 0.5 m on a 2 m lattice: many rectangles, a quick world to build."""
    boxes = tuple(
        Rectangle(center=(2.0 * i + 1.0, 2.0 * j + 1.0), size=(0.5, 0.5))
        for i in range(cols)
        for j in range(rows)
    )
    return World("lattice", "", (0.0, 0.0, 2.0 * cols, 2.0 * rows), 0.1, (0.2, 0.2),
                 (2.0 * cols - 0.2, 2.0 * rows - 0.2), boxes)  # fmt: skip


def test_ok_outcome_equals_the_direct_optimum() -> None:
    world = lattice_world(2, 3)
    outcome = bounded_optimum(world, seconds=60.0)
    direct = shortest_path(world)
    assert outcome.status == "ok" and outcome.reason == "" and outcome.budget == 60.0
    assert outcome.optimum.lower == direct.lower and outcome.optimum.upper == direct.upper
    assert outcome.seconds >= outcome.optimum.seconds > 0.0
    usage = outcome.usage  # what the child measured of its own solve
    assert outcome.seconds > usage["solve_seconds"] > 0.0 and usage["cpu_seconds"] > 0.0
    assert usage["peak_mb"] > 10.0  # numpy and shapely are loaded


def test_no_path_timeout_memory_and_failure_are_one_line() -> None:
    closed = bounded_optimum(walled_goal_world())
    assert closed.status == "no path" and "cannot be reached" in closed.reason
    late = bounded_optimum(lattice_world(), seconds=0.01)
    assert late.status == "timeout" and late.optimum is None
    assert late.reason == "not computed within the 0.01 s budget"
    # 300 rectangles need about 200 MiB of address space (measured: 250 MiB suffice), the
    # child's imports about 60-100 MiB: with 120 MiB the optimum's allocations fail (numpy's
    # MemoryError or OpenBLAS's own message), reported; the caller is untouched.
    big = bounded_optimum(lattice_world(), seconds=120.0, memory_bytes=120 << 20)
    assert big.status == "memory" and big.reason.startswith("needs more than the 0.117 GiB")
    broken = bounded_optimum("not a world", seconds=60.0)
    assert broken.status == "failed" and "AttributeError" in broken.reason
    for outcome in (closed, late, big, broken):
        assert "\n" not in outcome.reason and outcome.optimum is None
    assert default_memory_limit() >= 1 << 30
    assert math.isinf(bounded_optimum(lattice_world(1, 1)).budget)
    assert bounded_optimum(lattice_world(1, 1), seconds=0.0).status == "timeout"
