"""Navigation in partially known terrain: the sensor, the loop, the replanners, the pictures.

Hand-built worlds state their geometry in comments; the expected discoveries, replans and
lengths are computed by hand from it.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from impso_ompl.geometry import Obstacles
from impso_ompl.navigation import (
    DEFAULT_STEP_FRACTION,
    NO_PATH,
    PLANNER_FAILED,
    REACHED,
    STEP_LIMIT,
    WARM_START_AVAILABLE,
    PlanResult,
    Sensor,
    default_step,
    known_world,
    make_replanner,
    navigate,
    plan_seed,
    sensor_rings,
)
from impso_ompl.navigation.swarm_replanner import REGION_MARGIN, WARM_ITERATIONS, IMPSOReplanner
from impso_ompl.optimal import shortest_path
from impso_ompl.swarm.objective import path_lengths
from impso_ompl.verify import segment_rectangle_distances, verify_path
from impso_ompl.world import Rectangle, World
from impso_ompl.world_gen import random_world
from tests._worlds import walled_goal_world


def box(xmin: float, xmax: float, ymin: float, ymax: float, rot: float = 0.0) -> Rectangle:
    return Rectangle(((xmin + xmax) / 2, (ymin + ymax) / 2), (xmax - xmin, ymax - ymin), rot)


def obstacles(*rects: Rectangle) -> Obstacles:
    return Obstacles.from_rectangles(rects)


# A 30 x 10 room, radius 0.5, start (2, 5), goal (28, 5). rectangles[0]: a wall x in [14, 16],
# y in [0, 7] across the straight line (way round over its top, y in [7.5, 10]);
# rectangles[1]: a box x in [6, 7], y in [7, 8], 2 above the line (seen, never in the way);
# rectangles[2]: a box in the lower-left corner, more than 4 from anywhere the robot goes.
ROOM = World(
    name="room",
    description="one wall across the straight line",
    bounds=(0.0, 0.0, 30.0, 10.0),
    robot_radius=0.5,
    start=(2.0, 5.0),
    goal=(28.0, 5.0),
    rectangles=(box(14, 16, 0, 7), box(6, 7, 7, 8), box(0, 0.8, 0, 0.4)),
)
ROOM_RANGE = 4.0
ROOM_STEP = DEFAULT_STEP_FRACTION * (ROOM_RANGE - 0.5)  # 0.875


def tangent_arc(p: tuple[float, float], corner: tuple[float, float], r: float) -> float:
    """Length from p along the tangent to the circle of radius r about ``corner`` (the corner
    above-right or above-left of p) plus the arc that turns the path back to horizontal."""
    dx, dy = abs(corner[0] - p[0]), corner[1] - p[1]
    d = math.hypot(dx, dy)
    return math.sqrt(d * d - r * r) + r * (math.atan2(dy, dx) + math.asin(r / d))


# --------------------------------------------------------------------------- sensor


def test_sensor_range_is_the_exact_distance_with_tangency_included() -> None:
    rects = obstacles(box(5, 6, -1, 1), box(5.000001, 6, 2, 3), box(-3, -2, -3, -2, 45.0))
    sensor = Sensor(rects, 5.0)
    # box 0: nearest point (5, 0), distance exactly 5 (seen); box 1 just beyond 5 in x and
    # 2 in y (distance > 5); box 2: a 45-degree diamond about (-2.5, -2.5), nearest corner at
    # distance 2.5 sqrt(2) - 0.5 sqrt(2) = 2 sqrt(2).
    assert sensor.visible([0.0, 0.0]).tolist() == [True, False, True]
    assert Sensor(rects, 2 * math.sqrt(2) - 1e-9).visible([0, 0]).tolist() == [False] * 3
    assert Sensor(obstacles(), 5.0).visible([0, 0]).shape == (0,)


OCCLUDER = box(2, 3, -1, 1)  # seen from the origin between the directions +-atan(1/2)


@pytest.mark.parametrize(
    ("hidden", "seen"),
    [
        (box(5, 6, -0.5, 0.5), False),  # wholly in the occluder's shadow
        (box(4, 5, -2, 2), False),  # reaches the shadow line y = x / 2 at (4, 2) only: a point
        (box(4, 5, -2, 2.1), True),  # sticks out of the shadow
        (box(12, 13, -1, 1), False),  # out of range (and in the shadow)
        (box(2.5, 4, -0.5, 0.5), False),  # overlaps the occluder, hidden behind its face
        (box(2.5, 4, -1.5, 0.5), True),  # overlaps it and sticks out below
        (box(1, 2, -0.5, 0.5), True),  # abuts the occluder's face: first hit, occluder hidden
    ],
)
def test_occlusion_hand_cases(hidden: Rectangle, seen: bool) -> None:
    sensor = Sensor(obstacles(OCCLUDER, hidden), 10.0, occlusion=True)
    got = sensor.visible([0.0, 0.0])
    abuts = hidden.center[0] < 2.0
    assert got.tolist() == [not abuts, seen]
    assert Sensor(obstacles(OCCLUDER, hidden), 10.0).visible([0, 0])[1] == (hidden.center[0] < 12)


def test_occlusion_needs_the_visible_part_within_range() -> None:
    # Behind the occluder, box x in [4, 5], y in [-3, 3]: (4, 0) is 4 away but hidden; the part
    # above the shadow line y = x / 2 starts at (4, 2), sqrt(20) = 4.472 away.
    rects = obstacles(OCCLUDER, box(4, 5, -3, 3))
    assert Sensor(rects, 4.2).in_range([0, 0]).tolist() == [True, True]
    assert Sensor(rects, 4.2, occlusion=True).visible([0, 0]).tolist() == [True, False]
    assert Sensor(rects, 4.48, occlusion=True).visible([0, 0]).tolist() == [True, True]


def test_occlusion_by_a_corner_ray_and_a_tangent_range() -> None:
    # The ray through the occluder's corner (2, 1) to box B's corner (4, 2) grazes the occluder
    # first (closed sets): B = [4, 5] x [2, 3] is seen only above that ray, which it is.
    rects = obstacles(OCCLUDER, box(4, 5, 2, 3))
    assert Sensor(rects, 10.0, occlusion=True).visible([0, 0]).tolist() == [True, True]
    # A box touching the range circle at a single point (its nearest point (0, 5)) is seen.
    touch = obstacles(box(-1, 1, 5, 6))
    assert Sensor(touch, 5.0, occlusion=True).visible([0, 0]).tolist() == [True]


def _reference_visible(c: np.ndarray, rects: list[Rectangle], reach: float) -> np.ndarray:
    """Independent check (``impso_ompl.verify``): rectangle j is seen if one of 200 points
    per edge within range is reached by a segment from c that stops 1e-7 short of it and
    meets no rectangle."""
    centers = np.array([r.center for r in rects])
    sizes = np.array([r.size for r in rects])
    rots = np.radians([r.rotation_deg for r in rects])
    from impso_ompl.verify import rectangle_corners

    corners = rectangle_corners(centers, sizes, np.degrees(rots))
    t = np.linspace(0.0, 1.0, 200)
    seen = np.zeros(len(rects), dtype=bool)
    for j, k in enumerate(corners):
        edges = np.concatenate(
            [k[i] + t[:, None] * (k[(i + 1) % 4] - k[i]) for i in range(4)]
        )  # (800, 2)
        edges = edges[np.hypot(*(edges - c).T) <= reach]
        if edges.size == 0:
            continue
        short = c + (1.0 - 1e-7) * (edges - c)
        dist = segment_rectangle_distances(np.repeat(c[None], len(short), 0), short, corners)
        seen[j] = bool(np.any(np.all(dist > 0.0, axis=1)))
    return seen


@pytest.mark.parametrize("seed", range(6))
def test_occlusion_agrees_with_a_dense_independent_check(seed: int) -> None:
    rng = np.random.default_rng(seed)
    rects = []
    for _ in range(12):
        cx, cy = rng.uniform(-8, 8, size=2)
        w, h = rng.uniform(0.3, 3.0, size=2)
        rects.append(Rectangle((cx, cy), (w, h), float(rng.choice([0.0, rng.uniform(0, 90)]))))
    obs = Obstacles.from_rectangles(rects)
    from impso_ompl.geometry import point_distances

    c = rng.uniform(-2, 2, size=2)
    while point_distances(c[None], obs).min() <= 0.2:
        c = rng.uniform(-2, 2, size=2)
    reach = 7.0
    got = Sensor(obs, reach, occlusion=True).visible(c)
    want = _reference_visible(c, rects, reach)
    assert np.array_equal(got, want)
    assert np.all(~got | Sensor(obs, reach).visible(c))  # occlusion only hides


def test_sensor_rings_are_the_four_circles_ending_at_the_range() -> None:
    rings = sensor_rings(7.0)
    assert rings.shape == (4,)
    assert rings[-1] == 7.0 and np.all(np.diff(rings) > 0)
    assert rings[0] == pytest.approx(1.0)  # 0.05 / 0.35 of the range


# --------------------------------------------------------------------------- the loop by hand


def test_room_wall_seen_in_range_replan_once_and_the_optimal_length() -> None:
    nav = navigate(ROOM, sensor_range=ROOM_RANGE, planner="optimal")
    assert nav.step == ROOM_STEP == 0.875
    assert nav.status == REACHED and nav.reached
    # Freespace assumption: the first plan is the straight line (nothing known at the start).
    assert nav.plans[0].tolist() == [[2.0, 5.0], [28.0, 5.0]]
    # The box above the line is seen when (6 - x)^2 + 2^2 <= 4^2, x >= 2.536: after step 1
    # (x = 2.875); the wall when 14 - x <= 4: after step 10 (x = 10.75). The corner box never.
    assert nav.discovered_at.tolist() == [10, 1, -1]
    assert nav.known.tolist() == [0, 1]
    np.testing.assert_array_equal(nav.trajectory[:11, 1], 5.0)
    np.testing.assert_allclose(nav.trajectory[:11, 0], 2.0 + ROOM_STEP * np.arange(11))
    # Only the wall blocks the plan: one replan, at step 10.
    assert nav.replans == 1 and nav.plan_times.shape == (2,)
    assert nav.plan_started.tolist() == [0, 10]
    # Travelled: 8.75 straight, then the shortest way over the wall from (10.75, 5): tangent
    # and arc about the corner (14, 7), the top face (2), arc and tangent about (16, 7).
    r = ROOM.robot_radius
    over = tangent_arc((10.75, 5.0), (14.0, 7.0), r) + 2.0 + tangent_arc((28, 5), (16, 7), r)
    assert nav.travelled == pytest.approx(8.75 + over, rel=1e-5)
    assert nav.travelled >= 8.75 + over - 1e-9  # the plan is the upper-bound path
    assert verify_path(nav.trajectory, ROOM).valid
    assert nav.trajectory[-1].tolist() == [28.0, 5.0]


def test_empty_world_is_the_straight_line_in_whole_steps() -> None:
    world = World("empty", "", (0, 0, 10, 10), 0.5, (1.0, 1.0), (9.0, 7.0))
    nav = navigate(world, sensor_range=3.0, planner="optimal", step=2.0)
    assert nav.reached and nav.replans == 0
    assert nav.travelled == pytest.approx(10.0)
    assert nav.steps == 5  # 2, 2, 2, 2, 2 along the 10-long line
    np.testing.assert_allclose(nav.trajectory[2], [1.0 + 0.8 * 4, 1.0 + 0.6 * 4])


def test_full_view_gives_the_full_knowledge_optimum() -> None:
    world = random_world(3, size=40.0, n_obstacles=8, kind="clutter")
    nav = navigate(world, sensor_range=100.0, planner="optimal")
    opt = shortest_path(world)
    assert nav.replans == 0 and nav.known.size == len(world.rectangles)
    assert opt.lower - 1e-9 <= nav.travelled <= opt.upper + 1e-9


def test_start_is_goal() -> None:
    world = World("here", "", (0, 0, 10, 10), 0.5, (5.0, 5.0), (5.0, 5.0))
    nav = navigate(world, sensor_range=2.0, planner="optimal")
    assert nav.reached and nav.steps == 0 and nav.plan_times.size == 0


def test_unreachable_goal_stops_with_the_reason_within_the_step_limit() -> None:
    world = walled_goal_world()
    for planner in ("optimal", "RRTConnect"):
        nav = navigate(world, sensor_range=10.0, planner=planner, time_per_plan=0.2, seed=1)
        assert not nav.reached and nav.status == NO_PATH
        assert "cannot be reached" in nav.detail or "proved" in nav.detail
        assert nav.steps < 1000
        assert verify_path(nav.trajectory, world).valid
        assert set(nav.known.tolist()) == {0, 1, 2, 3}  # it walked round the whole ring


def test_step_limit() -> None:
    nav = navigate(ROOM, sensor_range=ROOM_RANGE, planner="optimal", max_steps=3)
    assert nav.status == STEP_LIMIT and not nav.reached and nav.steps == 3
    assert nav.travelled == pytest.approx(3 * ROOM_STEP)


def test_default_step_is_a_quarter_of_the_safe_step() -> None:
    assert default_step(10.0, 2.0) == pytest.approx(2.0)
    nav = navigate(ROOM, sensor_range=4.0, planner="optimal", step=3.5)  # the largest allowed
    assert nav.reached and verify_path(nav.trajectory, ROOM).valid


# --------------------------------------------------------------------------- invariants


@pytest.mark.parametrize("kind", ["clutter", "corridor", "maze-like"])
def test_never_enters_a_true_obstacle(kind: str) -> None:
    """Many runs at the largest safe step, with and without occlusion: every executed step
    passes the independent verifier, and everything known was sensed where it was found."""
    for seed in range(3):
        world = random_world(seed, size=50.0, n_obstacles=10, kind=kind)
        for fraction in (0.03, 0.1):
            for occlusion in (False, True):
                r = fraction * 50.0
                nav = navigate(
                    world,
                    sensor_range=r,
                    planner="optimal",
                    step=r - world.robot_radius,
                    occlusion=occlusion,
                )
                assert nav.reached, (kind, seed, fraction, occlusion, nav.detail)
                verdict = verify_path(nav.trajectory, world)
                assert verdict.valid and verdict.colliding_segments.size == 0
                sensor = Sensor(world.obstacles, r, occlusion=occlusion)
                for j in nav.known:
                    at = nav.trajectory[nav.discovered_at[j]]
                    assert sensor.visible(at)[j]
                steps = np.diff(nav.trajectory, axis=0)
                assert np.all(np.hypot(*steps.T) <= nav.step * (1 + 1e-12))


def test_ompl_and_impso_navigators_reach_and_stay_free() -> None:
    world = random_world(5, size=50.0, n_obstacles=10, kind="corridor")
    for planner in ("RRTConnect", "IMPSO-cold"):
        nav = navigate(world, sensor_range=5.0, planner=planner, seed=2, time_per_plan=0.5)
        assert nav.reached, nav.detail
        assert verify_path(nav.trajectory, world).valid


def test_known_world_rejects_a_robot_inside_a_known_obstacle() -> None:
    # Cannot happen in a navigation (every executed position passed the exact check of the
    # true world); the guard turns a bug into "planner failed" instead of a wrong plan.
    from impso_ompl.world import WorldError

    with pytest.raises(WorldError, match="start"):
        known_world(ROOM, np.array([True, False, False]), [14.2, 3.0])


def test_known_world_is_the_discovered_subset_with_the_robot_as_start() -> None:
    known = known_world(ROOM, np.array([True, False, True]), [3.0, 4.0])
    assert known.rectangles == (ROOM.rectangles[0], ROOM.rectangles[2])
    assert known.start == (3.0, 4.0) and known.goal == ROOM.goal
    assert known_world(ROOM, np.array([1]), ROOM.start).rectangles == (ROOM.rectangles[1],)


# --------------------------------------------------------------------------- replanners


#: IMPSO's paper protocol (a fixed amount of work per plan): the anytime default works until
#: its time limit, so its plans depend on the machine's speed.
PAPER = {"anytime": False}


def test_same_seed_same_run_and_seeds_per_plan() -> None:
    world = random_world(1, size=50.0, n_obstacles=10, kind="maze-like")
    for planner in ("IMPSO-cold", "RRTConnect"):  # IMPSO's paper protocol: no time in it
        params = PAPER if planner.startswith("IMPSO") else None
        a = navigate(world, sensor_range=5.0, planner=planner, seed=7, params=params)
        b = navigate(world, sensor_range=5.0, planner=planner, seed=7, params=params)
        assert np.array_equal(a.trajectory, b.trajectory), planner
        assert a.replans >= 1
    c = navigate(world, sensor_range=5.0, planner="RRTConnect", seed=8)
    assert not np.array_equal(a.trajectory, c.trajectory)
    assert plan_seed(7, 0) != plan_seed(7, 1) and 1 <= plan_seed(0, 0) <= 2**31 - 1


class _Recorder:
    """The ``"optimal"`` replanner, recording the known world of every plan."""

    name = "recorder"

    def __init__(self) -> None:
        from impso_ompl.navigation import OptimalReplanner

        self.inner = OptimalReplanner()
        self.knowns: list[World] = []

    def reset(self) -> None:
        self.knowns = []

    def plan(self, known: World, time_limit: float) -> PlanResult:
        self.knowns.append(known)
        return self.inner.plan(known, time_limit)


def _terrain(name: str = "terrain1") -> World:
    from impso_ompl.world import load_world

    return load_world(Path(__file__).resolve().parents[1] / "worlds" / f"{name}.toml")


def test_warm_navigator_reaches_the_goal_on_a_terrain_with_a_small_range() -> None:
    assert WARM_START_AVAILABLE
    world = _terrain()
    planner = IMPSOReplanner("IMPSO", seed=4)
    nav = navigate(world, sensor_range=5.0, planner=planner, seed=4, time_per_plan=2.0)
    assert nav.reached and nav.status == REACHED, nav.detail
    assert nav.replans >= 3 and planner.warm == [False] + [True] * nav.replans
    verdict = verify_path(nav.trajectory, world)  # every executed step, independently
    assert verdict.valid and verdict.colliding_segments.size == 0
    assert np.array_equal(nav.trajectory[0], world.start)
    assert np.array_equal(nav.trajectory[-1], world.goal)
    optimal = navigate(world, sensor_range=5.0, planner="optimal")
    assert nav.travelled <= 1.03 * optimal.travelled


def test_warm_replan_reuses_the_previous_plan() -> None:
    # The same replan, warm (from the previous plan) and cold: the warm one keeps the
    # previous roadmap (no new draws; its nodes are the old ones that clear the new
    # rectangles) and starts from the previous paths, so a short iteration budget gives a
    # path as short as the cold start's 100 iterations, for far fewer collision checks.
    world = _terrain()
    recorder = _Recorder()
    navigate(world, sensor_range=10.0, planner=recorder)
    first, second = recorder.knowns[0], recorder.knowns[1]
    assert set(first.rectangles) < set(second.rectangles)
    warm, cold = IMPSOReplanner("IMPSO", seed=1), IMPSOReplanner("IMPSO-cold", seed=1)
    for planner in (warm, cold):
        assert planner.plan(first, 5.0).path is not None
    assert warm.checks[0] == cold.checks[0]  # the same first plan
    before = warm.optimizer.roadmap
    w, c = warm.plan(second, 5.0), cold.plan(second, 5.0)
    assert warm.warm == [False, True] and cold.warm == [False, False]
    after = warm.optimizer.roadmap
    assert after.drawn == before.drawn  # kept, not redrawn: old nodes + a few near the news
    old = {tuple(p) for p in before.nodes[1:]}
    fresh = np.array([p for p in after.nodes[1:] if tuple(p) not in old])
    assert 0 < fresh.shape[0] < 0.5 * len(old)
    new_rects = [r for r in second.rectangles if r not in set(first.rectangles)]
    box = Obstacles.from_rectangles(new_rects).corners().reshape(-1, 2)
    grow = second.robot_radius + REGION_MARGIN * math.hypot(100.0, 100.0)
    assert np.all(fresh >= box.min(axis=0) - grow) and np.all(fresh <= box.max(axis=0) + grow)
    assert np.array_equal(after.nodes[0], second.start)
    assert warm.optimizer.iteration == WARM_ITERATIONS and cold.optimizer.iteration == 100
    assert warm.checks[1] < 0.3 * cold.checks[1]  # (the light warm plan: 17 %)
    assert w.path is not None and c.path is not None
    for path in (w.path, c.path):
        assert np.array_equal(path[0], second.start) and np.array_equal(path[-1], second.goal)
        assert verify_path(path, second).valid
    optimum = shortest_path(second).lower
    assert path_lengths(w.path[None])[0] <= 1.01 * optimum
    assert path_lengths(w.path[None])[0] <= 1.005 * path_lengths(c.path[None])[0]


def test_warm_navigator_repeats_with_its_seed() -> None:
    world = random_world(1, size=50.0, n_obstacles=10, kind="maze-like")
    runs = [
        navigate(world, sensor_range=5.0, planner="IMPSO", seed=s, time_per_plan=5.0)
        for s in (7, 7, 8)
    ]
    assert runs[0].reached and runs[0].replans >= 1
    assert np.array_equal(runs[0].trajectory, runs[1].trajectory)
    assert runs[0].planner == "IMPSO"
    assert not np.array_equal(runs[0].trajectory, runs[2].trajectory)


def test_warm_start_only_when_knowledge_grew() -> None:
    # A plan on a world that is not the previous one plus rectangles is a cold start.
    planner = IMPSOReplanner("IMPSO", seed=0)
    assert (
        planner.plan(known_world(ROOM, np.array([True, True, False]), ROOM.start), 5.0).path
        is not None
    )
    assert (
        planner.plan(known_world(ROOM, np.array([True, True, True]), [3.0, 5.0]), 5.0).path
        is not None
    )
    assert (
        planner.plan(known_world(ROOM, np.array([True, False, False]), [3.5, 5.0]), 5.0).path
        is not None
    )
    assert planner.warm == [False, True, False]
    planner.reset()
    assert (
        planner.plan(known_world(ROOM, np.array([True, True, True]), [3.0, 5.0]), 5.0).path
        is not None
    )
    assert planner.warm == [False]
    with pytest.raises(ValueError, match="warm_iterations"):
        IMPSOReplanner("IMPSO", warm_iterations=0)
    with pytest.raises(ValueError, match="name"):
        IMPSOReplanner("IMPSO-warm")


def test_planner_names_are_case_insensitive() -> None:
    assert make_replanner("rrtstar").name == "RRTstar"
    assert make_replanner("BITSTAR").name == "BITstar"
    assert make_replanner("Optimal").name == "optimal"
    assert make_replanner("impso-COLD", params={"swarm_size": 20}).params == {"swarm_size": 20}


class _Scripted:
    """A replanner that returns what it is told (to test what the navigator accepts)."""

    name = "scripted"

    def __init__(self, path: object = None, status: str = "Timeout", raises: bool = False):
        self.path, self.status, self.raises = path, status, raises

    def reset(self) -> None:
        pass

    def plan(self, known: World, time_limit: float) -> PlanResult:
        if self.raises:
            raise RuntimeError("boom")
        return PlanResult(self.path, self.status, 0.01)


@pytest.mark.parametrize(
    ("replanner", "words"),
    [
        (_Scripted([[2.0, 5.0], [28.0, 5.0]]), None),  # nothing known yet: straight is fine
        (_Scripted([[2.0, 5.0], [14.0, 0.2], [28.0, 5.0]]), None),
        (_Scripted([[2.5, 5.0], [28.0, 5.0]]), "from the robot"),
        (_Scripted([[2.0, 5.0], [27.0, 5.0]]), "from the goal"),
        (_Scripted(np.zeros((3, 3))), "shape"),
        (_Scripted(None, "Timeout"), "in 3 calls (last: Timeout); one exists"),
        (_Scripted(raises=True), "RuntimeError: boom"),
    ],
)
def test_every_plan_is_verified_and_failures_stop_cleanly(
    replanner: _Scripted, words: str | None
) -> None:
    nav = navigate(ROOM, sensor_range=ROOM_RANGE, planner=replanner)
    if words is None:
        # The straight line is followed until the wall appears; the same path is then returned
        # from the new position, so it no longer starts at the robot: the navigation stops.
        assert nav.status == PLANNER_FAILED and "robot" in nav.detail
        assert nav.steps > 0 and verify_path(nav.trajectory, ROOM).valid
    else:
        assert nav.status == PLANNER_FAILED and words in nav.detail
        assert nav.steps == 0


def test_a_failed_plan_is_retried_with_doubled_time() -> None:
    class FailsTwice(_Scripted):
        def __init__(self) -> None:
            super().__init__()
            self.limits: list[float] = []

        def plan(self, known: World, time_limit: float) -> PlanResult:
            self.limits.append(time_limit)
            if len(self.limits) < 3:
                return PlanResult(None, "Timeout", time_limit)
            return make_replanner("optimal").plan(known, time_limit)

    flaky = FailsTwice()
    nav = navigate(ROOM, sensor_range=ROOM_RANGE, planner=flaky, time_per_plan=0.25)
    assert nav.reached and nav.retries == 2 and nav.replans == 1
    assert flaky.limits[:3] == [0.25, 0.5, 1.0] and flaky.limits[3] == 0.25
    assert nav.plan_times.tolist()[:2] == [0.25, 0.5] and nav.plan_times.size == 4
    none = navigate(ROOM, sensor_range=ROOM_RANGE, planner=FailsTwice(), retries=0)
    assert none.status == PLANNER_FAILED and "in 1 call (last: Timeout)" in none.detail


def test_a_colliding_plan_is_never_followed() -> None:
    world = World("wall", "", (0, 0, 30, 10), 0.5, (2.0, 5.0), (28.0, 5.0), (box(4, 5, 0, 10),))
    nav = navigate(world, sensor_range=4.0, planner=_Scripted([[2.0, 5.0], [28.0, 5.0]]))
    assert nav.status == PLANNER_FAILED and "collides with the known map" in nav.detail
    assert nav.steps == 0


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"sensor_range": 0.0}, "sensor_range"),
        ({"sensor_range": -1.0}, "sensor_range"),
        ({"sensor_range": math.nan}, "sensor_range"),
        ({"sensor_range": True}, "sensor_range"),
        ({"sensor_range": "4"}, "sensor_range"),
        ({"sensor_range": 0.5}, "robot radius"),  # not above the radius
        ({"sensor_range": 4.0, "step": 3.6}, "step: must be <= sensor_range - robot_radius"),
        ({"sensor_range": 4.0, "step": 0.0}, "step"),
        ({"sensor_range": 4.0, "time_per_plan": 0}, "time_per_plan"),
        ({"sensor_range": 4.0, "max_steps": 0}, "max_steps"),
        ({"sensor_range": 4.0, "max_steps": 2.5}, "max_steps"),
        ({"sensor_range": 4.0, "seed": -1}, "seed"),
        ({"sensor_range": 4.0, "retries": -1}, "retries"),
        ({"sensor_range": 4.0, "planner": "AStar"}, "planner: unknown planner 'AStar'"),
        ({"sensor_range": 4.0, "planner": 3}, "planner"),
        ({"sensor_range": 4.0, "planner": "optimal", "params": {"a": 1}}, "params"),
        ({"sensor_range": 4.0, "planner": "IMPSO", "params": {"swarm_size": 0}}, "swarm_size"),
    ],
)
def test_bad_input_names_the_argument_and_value(kwargs: dict, words: str) -> None:
    with pytest.raises(ValueError) as info:
        navigate(ROOM, **kwargs)
    assert words in str(info.value)
    key = next(k for k in kwargs if k != "sensor_range" or len(kwargs) == 1)
    if key in ("sensor_range", "step", "time_per_plan", "max_steps", "seed", "retries"):
        assert repr(kwargs[key]) in str(info.value)


def test_world_must_be_a_world() -> None:
    with pytest.raises(TypeError, match="world"):
        navigate({"name": "x"}, sensor_range=4.0)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- pictures


def test_navigation_frames_and_pictures(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from PIL import Image

    from impso_ompl.plotting import (
        animate_navigation,
        animation_frames,
        navigation_frame,
        plot_navigation,
        remaining_plan,
    )

    nav = navigate(ROOM, sensor_range=ROOM_RANGE, planner="optimal")
    pos, known, plan = navigation_frame(nav, 10)
    assert pos.tolist() == [10.75, 5.0] and known.tolist() == [True, True, False]
    assert plan is nav.plans[1]
    _, known, plan = navigation_frame(nav, 9)
    assert known.tolist() == [False, True, False] and plan is nav.plans[0]
    with pytest.raises(ValueError, match="index"):
        navigation_frame(nav, nav.steps + 1)
    assert remaining_plan([[0, 0], [10, 0], [10, 10]], [10, 4]).tolist() == [[10, 4], [10, 10]]
    assert animation_frames(5, 10).tolist() == list(range(6))
    frames = animation_frames(500, 50)
    assert frames[0] == 0 and frames[-1] == 500 and frames.size == 50
    still = plot_navigation(ROOM, nav, tmp_path / "room.png", rings=sensor_rings(4.0), dpi=150)
    assert still.stat().st_size > 10_000
    gif = animate_navigation(ROOM, nav, tmp_path / "room.gif", max_frames=6, hold_s=0.5, dpi=40)
    with Image.open(gif) as image:
        assert image.n_frames == 6
        image.seek(5)
        assert image.info["duration"] == 100 + 500  # 10 fps, the last frame held 0.5 s
    # Plain data works too (the pictures read attributes only).
    data = SimpleNamespace(
        trajectory=[[2, 5], [3, 5]], discovered_at=[-1, 1, -1], plans=[[[2, 5], [28, 5]]],
        plan_started=[0], sensor_range=4.0,
    )  # fmt: skip
    assert plot_navigation(ROOM, data, tmp_path / "data.svg").stat().st_size > 1000
    bad = SimpleNamespace(**{**vars(data), "trajectory": [1, 2, 3]})
    with pytest.raises(ValueError, match="trajectory"):
        plot_navigation(ROOM, bad, tmp_path / "bad.png")


def test_mp4_needs_ffmpeg(tmp_path: Path) -> None:
    from matplotlib import animation

    from impso_ompl.plotting import animation_writer

    with pytest.raises(ValueError, match="extension"):
        animation_writer(tmp_path / "a.avi", 10)
    if animation.writers.is_available("ffmpeg"):
        assert animation_writer(tmp_path / "a.mp4", 10) is not None
    else:
        with pytest.raises(ValueError, match="ffmpeg"):
            animation_writer(tmp_path / "a.mp4", 10)


# --------------------------------------------------------------------------- command line

SCRIPT = Path(sys.executable).parent / "impso-ompl"


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(SCRIPT), "navigate", *args], capture_output=True, text=True, timeout=120
    )


@pytest.fixture(scope="module")
def room_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("nav") / "room.toml"
    ROOM.save(path)
    return path


def test_cli_navigate_json_and_pictures(room_file: Path, tmp_path: Path) -> None:
    png, gif = tmp_path / "room.png", tmp_path / "room.gif"
    pictures = ["--plot", str(png), "--animate", str(gif), "--fps", "20", "--frames", "8"]
    proc = _cli(str(room_file), "--sensor-range", "4", "--planner", "optimal", "--json", *pictures)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "leaked" not in proc.stderr
    report = json.loads(proc.stdout)
    assert report["status"] == "reached" and report["verified"] and report["replans"] == 1
    assert report["colliding_steps"] == 0 and report["known"] == 2
    assert report["travelled_over_optimum"] >= 1.0
    assert png.is_file() and gif.is_file()
    from PIL import Image

    with Image.open(gif) as image:  # Pillow merges the repeats of the held last frame
        assert image.n_frames == 8
        image.seek(7)
        assert image.info["duration"] >= 1500  # held 1.5 s
    text = _cli(str(room_file), "--sensor-range", "40%", "--planner", "optimal")
    assert text.returncode == 0 and "sensor range 12" in text.stdout  # 40 % of the side 30


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--sensor-range", "0.4"], "sensor_range"),
        (["--sensor-range", "4", "--step", "5"], "step"),
        (["--sensor-range", "4", "--planner", "nope"], "unknown planner 'nope'"),
        (["--sensor-range", "4", "--animate", "out.avi"], "--animate"),
    ],
)
def test_cli_navigate_bad_input_exits_2(room_file: Path, args: list[str], words: str) -> None:
    proc = _cli(str(room_file), *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in proc.stderr


def test_cli_navigate_unreachable_exits_1(tmp_path: Path) -> None:
    path = walled_goal_world().save(tmp_path / "walled.toml")
    proc = _cli(str(path), "--sensor-range", "10", "--planner", "optimal")
    assert proc.returncode == 1 and "no path on the known map" in proc.stdout


# --------------------------------------------------------------------------- benchmark script


def test_compare_navigate_small_sweep(tmp_path: Path) -> None:
    from compare import navigate as bench

    tasks = bench.make_tasks(["random:clutter:4"], ["optimal", "RRTConnect"], [8.0], 2, 0.3)
    assert [(t.planner, t.seed) for t in tasks] == [("optimal", 0), ("RRTConnect", 0),
                                                   ("RRTConnect", 1)]  # fmt: skip
    code = bench.main(
        ["--no-terrains", "--random-kinds", "clutter", "--world-seed", "4", "--ranges", "8",
         "--planners", "optimal,rrtconnect", "--seeds", "2", "--time-per-plan", "0.3",
         "--maps", "", "--jobs", "0", "--out", str(tmp_path), "--no-progress"]
    )  # fmt: skip
    assert code == 0
    doc = json.loads((tmp_path / "navigate.json").read_text())
    records = doc["records"]
    assert [r["planner"] for r in records] == ["optimal", "RRTConnect", "RRTConnect"]
    best = records[0]
    assert best["ratio_navigator"] == 1.0 and best["ratio_optimum"] >= 1.0 - 1e-9
    for r in records:
        assert r["reached"] and r["colliding_steps"] == 0
        assert r["ratio_navigator"] == pytest.approx(r["travelled"] / best["travelled"])
    text = (tmp_path / "navigate.md").read_text()
    assert "| 8 % | RRTConnect | 2/2 |" in text and "colliding steps 0" in text
    figures = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert figures == ["navigate_random_clutter_4.png", "navigate_ratio.png",
                       "navigate_replan_ms.png"]  # fmt: skip
    assert bench.main(["--planners", "nope", "--out", str(tmp_path)]) == 2
    warm = [{**r, "planner": "IMPSO", "world": "terrain1", "replan_times": [0.02]} for r in records]
    cold = [{**r, "planner": "IMPSO-cold", "world": "terrain1", "replan_times": [0.1]}
            for r in records]  # fmt: skip
    lines = bench.targets(warm + cold)
    assert lines[-1].startswith("IMPSO (warm) median replan on the terrains 20 ms")
    assert "20 % of the cold start's 100 ms" in lines[-1]


def test_compare_navigate_records_a_failed_part(tmp_path: Path) -> None:
    from compare import navigate as bench

    missing = str(tmp_path / "missing.toml")
    tasks = [
        bench.Task(missing, "optimal", 0, 10.0, 0.3),
        bench.Task("terrain1", "nope", 0, 10.0, 0.3),
    ]
    records = bench.run_tasks(tasks, jobs=0, progress=False)
    assert [r["status"] for r in records] == ["part failed", "part failed"]
    assert "missing.toml" in records[0]["detail"] and "nope" in records[1]["detail"]
    assert [r["world"] for r in records] == [missing, "terrain1"]
    bench.attach_navigator_ratio(records)
    rows = bench.summarise(records, key=lambda r: r["world"])
    assert sorted((r["reached"], r["runs"]) for r in rows) == [(0, 1), (0, 1)]
    assert bench.task_key(tasks[1]) == "terrain1/nope/10 %/seed 0"


def test_turning_points_keep_only_where_the_robot_turns() -> None:
    from compare.navigate import turning_points

    xy = [[0, 0], [1, 0], [2, 0], [2, 1], [2, 3], [1, 3]]
    assert turning_points(xy).tolist() == [[0, 0], [2, 0], [2, 3], [1, 3]]


def test_impso_falls_back_to_a_free_straight_line_when_the_clock_fires_first() -> None:
    from impso_ompl.navigation.swarm_replanner import STRAIGHT

    empty = known_world(ROOM, np.zeros(3, dtype=bool), ROOM.start)
    blocked = known_world(ROOM, np.array([True, False, False]), ROOM.start)
    for name in ("IMPSO", "IMPSO-cold"):
        planner = IMPSOReplanner(name, seed=0)
        result = planner.plan(empty, 1e-9)  # the clock fires at the first stop check
        assert result.message == STRAIGHT and result.path.tolist() == [[2.0, 5.0], [28.0, 5.0]]
        assert planner.optimizer is not None and not planner.optimizer.feasible
        result = planner.plan(blocked, 1e-9)
        assert result.path is None and planner.warm[-1] is False  # nothing was kept
