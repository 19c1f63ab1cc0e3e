"""Small hand-made worlds shared by several test modules (geometry stated in each docstring)."""

from __future__ import annotations

from impso_ompl.world import Rectangle, World


def serpentine_world() -> World:
    """20 x 20, four 0.6-wide walls at x = 4, 8, 12, 16 spanning y in [0, 18] and [2, 20]
    alternately (gaps at the top, then the bottom): a long zig-zag that a 40-draw roadmap
    does not connect. Robot radius 0.25, start (1, 10), goal (19, 10)."""
    walls = []
    for i, x in enumerate((4.0, 8.0, 12.0, 16.0)):
        lo, hi = (0.0, 18.0) if i % 2 == 0 else (2.0, 20.0)
        walls.append(Rectangle(center=(x, (lo + hi) / 2), size=(0.6, hi - lo)))
    return World(
        name="serpentine",
        description="zig-zag of four walls",
        bounds=(0.0, 0.0, 20.0, 20.0),
        robot_radius=0.25,
        start=(1.0, 10.0),
        goal=(19.0, 10.0),
        rectangles=tuple(walls),
    )


def walled_goal_world() -> World:
    """100 x 100, goal (80, 80) inside a closed square ring of four overlapping 2-thick walls
    (outer faces at 80 +- 7, inner faces 5 from the goal): unsolvable. Robot radius 0.5,
    start (10, 10)."""
    return World(
        name="walled-goal",
        description="goal enclosed by four overlapping walls",
        bounds=(0.0, 0.0, 100.0, 100.0),
        robot_radius=0.5,
        start=(10.0, 10.0),
        goal=(80.0, 80.0),
        rectangles=(
            Rectangle(center=(80.0, 86.0), size=(14.0, 2.0)),
            Rectangle(center=(80.0, 74.0), size=(14.0, 2.0)),
            Rectangle(center=(74.0, 80.0), size=(2.0, 14.0)),
            Rectangle(center=(86.0, 80.0), size=(2.0, 14.0)),
        ),
    )
