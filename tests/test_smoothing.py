"""Smoothing OMPL paths: every method on RRT and IMPSO paths of every terrain, fallbacks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ompl import base as ob
from ompl import geometric as og
from test_hypocycloid import random_world_and_polyline
from test_plotting import PNG_SIGNATURE, png_size

from impso_ompl.geometry import BatchChecker
from impso_ompl.hypocycloid import polyline_length, turning_angles
from impso_ompl.plotting import plot_world_paths
from impso_ompl.problem import array_to_path, make_setup, path_to_array, world_space
from impso_ompl.smoothing import (
    METHODS,
    hypocycloid_smooth,
    ompl_simplify,
    shortcut_polyline,
    smooth,
)
from impso_ompl.verify import verify_path
from impso_ompl.world import Rectangle, World, load_world

ROOT = Path(__file__).resolve().parents[1]
TERRAINS = sorted((ROOT / "worlds").glob("terrain*.toml"))
SECONDS = 0.1  # OMPL shortcut budget per call: the paths here are short


def assert_good(result: og.PathGeometric, source: og.PathGeometric, world: World) -> None:
    """Same ends, never longer, valid under the referee, the batch and the FCL checkers."""
    xy, src = path_to_array(result), path_to_array(source)
    np.testing.assert_array_equal(xy[0], src[0])
    np.testing.assert_array_equal(xy[-1], src[-1])
    assert polyline_length(xy) <= polyline_length(src) * (1 + 1e-9)
    assert verify_path(xy, world).valid
    assert BatchChecker.from_world(world).paths_valid(xy[None])[0]
    assert result.check()  # the SimpleSetup's FCL validators


def solve(ss: og.SimpleSetup, planner: ob.Planner, seconds: float) -> og.PathGeometric | None:
    ss.clear()
    ss.setPlanner(planner)
    status = ss.solve(seconds)
    if not status or not ss.haveExactSolutionPath():
        return None
    return og.PathGeometric(ss.getSolutionPath())


@pytest.fixture(scope="module", params=TERRAINS, ids=lambda p: p.stem)
def terrain(request: pytest.FixtureRequest) -> tuple[World, og.SimpleSetup, og.PathGeometric]:
    """A terrain, its SimpleSetup and one RRT path on it (solved once per module)."""
    world = load_world(request.param)
    ss = make_setup(world)
    raw = solve(ss, og.RRT(ss.getSpaceInformation()), 10.0)
    assert raw is not None, f"RRT found no path on {world.name}"
    return world, ss, raw


def test_there_are_terrains() -> None:
    assert len(TERRAINS) >= 4, TERRAINS


@pytest.mark.parametrize("method", METHODS)
def test_rrt_path_smoothed_by_each_method_is_valid(
    terrain: tuple[World, og.SimpleSetup, og.PathGeometric], method: str
) -> None:
    world, ss, raw = terrain
    si = ss.getSpaceInformation()
    assert verify_path(path_to_array(raw), world).valid
    out = smooth(raw, method, si=si, world=world, seconds=SECONDS)
    assert out is not raw
    assert_good(out, raw, world)
    if method == "hypocycloid":
        # the project's si carries the same exact checker as the world: identical result
        np.testing.assert_array_equal(
            path_to_array(hypocycloid_smooth(raw, si)), path_to_array(out)
        )
        assert (
            turning_angles(path_to_array(out)).max()
            <= turning_angles(path_to_array(raw)).max() + 1e-9
        )


def test_impso_path_smoothed_by_each_method_is_valid(
    terrain: tuple[World, og.SimpleSetup, og.PathGeometric],
) -> None:
    planner_mod = pytest.importorskip("impso_ompl.planner")
    world, ss, _ = terrain
    si = ss.getSpaceInformation()
    raw = solve(ss, planner_mod.IMPSO(si), 2.0)
    if raw is None:
        pytest.skip(f"IMPSO found no exact path on {world.name} within 2 s")
    for method in METHODS:
        assert_good(smooth(raw, method, si=si, world=world, seconds=SECONDS), raw, world)


def test_a_figure_per_method(tmp_path: Path) -> None:
    world = load_world(TERRAINS[0])
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    raw = solve(ss, og.RRT(si), 10.0)
    assert raw is not None
    for method in METHODS:
        out = smooth(raw, method, si=si, world=world, seconds=SECONDS)
        png = plot_world_paths(
            world,
            {"RRT": path_to_array(raw), f"RRT + {method}": path_to_array(out)},
            tmp_path / f"{method}.png",
            title=f"{world.name}: {method}",
        )
        data = png.read_bytes()
        assert data[:8] == PNG_SIGNATURE and len(data) > 10_000
        assert min(png_size(data)) > 300


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**32 - 1), method=st.sampled_from(METHODS))
def test_random_polylines_through_the_ompl_wrapper(seed: int, method: str) -> None:
    world, xy = random_world_and_polyline(seed)
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    raw = array_to_path(si, xy)
    out = smooth(raw, method, si=si, world=world, seconds=SECONDS)
    assert_good(out, raw, world)
    if method == "hypocycloid" and xy.shape[0] > 2:
        turn_in = turning_angles(xy)
        assert turning_angles(path_to_array(out)).max(initial=0.0) <= turn_in.max() + 1e-9


# -- hand-made cases -----------------------------------------------------------------------

BOX_WORLD = World(
    "box",
    "an L-shaped path hugging a box corner",
    (-1.0, -1.0, 7.0, 7.0),
    0.5,
    (0.0, 0.0),
    (5.0, 5.0),
    (Rectangle((3.2, 1.8), (2.4, 2.4)),),  # [2, 4.4] x [0.6, 3]: 0.6 from both legs
)
L_PATH = np.array([[0.0, 0.0], [2.5, 0.0], [5.0, 0.0], [5.0, 2.5], [5.0, 5.0]])


def _lenient_si(world: World) -> ob.SpaceInformation:
    """OMPL SpaceInformation that accepts everything: a foreign checker."""
    si = ob.SpaceInformation(world_space(world))
    si.setStateValidityChecker(ob.AllValidStateValidityChecker(si))
    si.setup()
    return si


def test_ompl_simplify_never_returns_a_colliding_path() -> None:
    """With a lenient SpaceInformation OMPL shortcuts straight through the box and its
    B-spline cuts the corner into it; the exact check against the world rejects both."""
    assert verify_path(L_PATH, BOX_WORLD).valid
    si = _lenient_si(BOX_WORLD)
    raw = array_to_path(si, L_PATH)
    blind = ompl_simplify(raw, si, SECONDS)
    assert not verify_path(path_to_array(blind), BOX_WORLD).valid  # what the check prevents
    checked = ompl_simplify(raw, si, SECONDS, world=BOX_WORLD)
    xy = path_to_array(checked)
    assert verify_path(xy, BOX_WORLD).valid
    assert polyline_length(xy) <= polyline_length(L_PATH) + 1e-12
    np.testing.assert_array_equal(xy[[0, -1]], L_PATH[[0, -1]])


def test_ompl_simplify_shortens_on_the_project_setup() -> None:
    world = BOX_WORLD
    ss = make_setup(world)
    si = ss.getSpaceInformation()
    zigzag = np.array([[0.0, 0.0], [1.0, -0.8], [2.0, 0.0], [5.0, 0.0], [5.6, 2.5], [5.0, 5.0]])
    raw = array_to_path(si, zigzag)
    assert verify_path(zigzag, world).valid
    for bspline in (False, True):
        out = ompl_simplify(raw, si, SECONDS, bspline=bspline)
        assert_good(out, raw, world)
        assert out.length() < raw.length() - 0.1


def test_foreign_space_information_falls_back_to_check_motion() -> None:
    """A checker without ``.batch``: the chords are checked with si.checkMotion."""
    world = BOX_WORLD
    checker = BatchChecker.from_world(world)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-1.0)
    bounds.setHigh(7.0)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: bool(checker.states_valid(np.array([[s[0], s[1]]]))[0]))
    si.setStateValidityCheckingResolution(0.001)
    si.setup()
    raw = array_to_path(si, L_PATH)
    before = si.getCheckedMotionCount()
    out = hypocycloid_smooth(raw, si, samples_per_corner=8)
    assert si.getCheckedMotionCount() > before
    xy = path_to_array(out)
    np.testing.assert_array_equal(xy[[0, -1]], L_PATH[[0, -1]])
    assert polyline_length(xy) < polyline_length(L_PATH)
    assert out.check()
    # the tight corner at (5, 0) was shrunk or kept, the others rounded: still no collision
    # at the checker's resolution, and here also exactly
    assert verify_path(xy, world).valid


def test_shortcut_polyline_is_greedy_and_exact() -> None:
    checker = BatchChecker.from_world(BOX_WORLD)
    out = shortcut_polyline(L_PATH, checker)
    np.testing.assert_array_equal(out, L_PATH[[0, 2, 4]])  # the box blocks (0,0)-(5,5)
    empty = World("empty", "t", (-1.0, -1.0, 7.0, 7.0), 0.5, (0.0, 0.0), (5.0, 5.0))
    np.testing.assert_array_equal(
        shortcut_polyline(L_PATH, BatchChecker.from_world(empty)), L_PATH[[0, 4]]
    )


def test_smooth_rejects_unknown_methods_and_missing_checkers() -> None:
    si = _lenient_si(BOX_WORLD)
    raw = array_to_path(si, L_PATH)
    with pytest.raises(ValueError, match=r"'spline'.*hypocycloid.*pathsimplifier.*both.*none"):
        smooth(raw, "spline", si=si)
    with pytest.raises(ValueError, match="needs si"):
        smooth(raw, "pathsimplifier", world=BOX_WORLD)
    with pytest.raises(ValueError, match="needs world or si"):
        smooth(raw, "hypocycloid")
    with pytest.raises(TypeError, match=r"og\.PathGeometric"):
        smooth(L_PATH, "none", world=BOX_WORLD)  # type: ignore[arg-type]
    copy = smooth(raw, "none")
    assert copy is not raw
    np.testing.assert_array_equal(path_to_array(copy), L_PATH)
