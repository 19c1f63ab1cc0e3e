"""Path metrics on hand-computed paths, and agreement with OMPL's PathGeometric."""

from __future__ import annotations

import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og

from impso_ompl.hypocycloid import round_corners
from impso_ompl.metrics import improvement, ompl_smoothness, path_metrics, turning_angles
from impso_ompl.world import Rectangle, World


def _bare_si() -> ob.SpaceInformation:
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-100.0)
    bounds.setHigh(100.0)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(ob.AllValidStateValidityChecker(si))
    si.setup()
    return si


def _path(si: ob.SpaceInformation, xy: np.ndarray) -> og.PathGeometric:
    path = og.PathGeometric(si)
    state = si.allocState()
    for x, y in xy:
        state[0], state[1] = float(x), float(y)
        path.append(state)
    return path


def test_straight_line_has_no_turning() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 1.0], [2.5, 2.5], [4.0, 4.0]])
    m = path_metrics(xy)
    assert m["length"] == pytest.approx(4.0 * np.sqrt(2.0))
    assert m["turning_angle_sum"] == 0.0 and m["turning_angle_max"] == 0.0
    assert m["ompl_smoothness"] == 0.0  # collinear triples add nothing in OMPL's formula
    assert m["n_vertices"] == 4
    assert m["collision_free"] is None and np.isnan(m["clearance_min"])


def test_l_shape_turns_by_a_right_angle() -> None:
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 2.0]])
    m = path_metrics(xy)
    assert m["length"] == pytest.approx(5.0)
    assert m["turning_angle_sum"] == pytest.approx(np.pi / 2)
    assert m["turning_angle_max"] == pytest.approx(np.pi / 2)
    # OMPL: k = 2 (pi - pi/2) / (3 + 2), smoothness = k^2
    assert m["ompl_smoothness"] == pytest.approx((np.pi / 5.0) ** 2)


def test_square_wave_and_reversal() -> None:
    # 0,0 -> 1,0 -> 1,1 -> 2,1 -> 2,0 -> 3,0 -> 3,1: five right-angle turns
    xy = np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 0], [3, 0], [3, 1]], dtype=float)
    gamma = turning_angles(xy)
    np.testing.assert_allclose(gamma, np.pi / 2)
    m = path_metrics(xy)
    assert m["turning_angle_sum"] == pytest.approx(5 * np.pi / 2)
    assert m["turning_angle_max"] == pytest.approx(np.pi / 2)
    assert m["length"] == pytest.approx(6.0)
    back = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]])
    assert turning_angles(back)[0] == pytest.approx(np.pi)
    assert ompl_smoothness(back) == 0.0  # OMPL skips an exact reversal (cos = 1)


def test_zero_length_segments_are_skipped() -> None:
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 0.0], [3.0, 2.0], [3.0, 2.0]])
    m = path_metrics(xy)
    assert m["turning_angle_sum"] == pytest.approx(np.pi / 2)
    assert m["length"] == pytest.approx(5.0)
    assert np.isfinite(m["ompl_smoothness"])


def test_rounding_keeps_the_turning_sum_and_cuts_the_maximum() -> None:
    """Why both are reported: a rounded corner turns by the same total, in small steps."""
    xy = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]])
    out = round_corners(xy, lambda t, a: np.ones(t.shape[0], dtype=bool)).points
    before, after = path_metrics(xy), path_metrics(out)
    assert after["turning_angle_sum"] == pytest.approx(before["turning_angle_sum"], rel=1e-9)
    assert after["turning_angle_max"] < before["turning_angle_max"] / 10


def test_metrics_agree_with_path_geometric() -> None:
    si = _bare_si()
    rng = np.random.default_rng(7)
    for n in (2, 3, 5, 12, 40):
        xy = rng.uniform(-10, 10, (n, 2))
        path = _path(si, xy)
        m_path, m_xy = path_metrics(path), path_metrics(xy)
        assert m_path["length"] == pytest.approx(path.length(), rel=1e-12)
        assert m_xy["length"] == pytest.approx(path.length(), rel=1e-12)
        assert m_path["ompl_smoothness"] == path.smoothness()
        assert m_xy["ompl_smoothness"] == pytest.approx(path.smoothness(), rel=1e-9, abs=1e-15)
        assert m_path["turning_angle_sum"] == pytest.approx(m_xy["turning_angle_sum"])
        assert m_path["n_vertices"] == n


def test_clearance_and_collision_against_a_box() -> None:
    # path along y = 0; box [4, 6] x [2, 4]; radius 0.5: least distance 2 over x in [4, 6]
    world = World("box", "test", (0.0, -5.0, 10.0, 10.0), 0.5, (0.0, 0.0), (10.0, 0.0),
                  (Rectangle((5.0, 3.0), (2.0, 2.0)),))  # fmt: skip
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [10.0, 0.0]])
    m = path_metrics(xy, world, clearance_samples=101)
    assert m["clearance_min"] == pytest.approx(1.5)
    x = np.linspace(0.0, 10.0, 101)
    d = np.hypot(np.maximum(np.abs(x - 5.0) - 1.0, 0.0), 2.0)
    assert m["clearance_mean"] == pytest.approx(d.mean() - 0.5)
    assert m["collision_free"] is True
    through = np.array([[0.0, 0.0], [5.0, 3.0], [10.0, 0.0]])
    m2 = path_metrics(through, world)
    assert m2["collision_free"] is False and m2["clearance_min"] == pytest.approx(-0.5)
    empty = World("empty", "test", (0.0, 0.0, 10.0, 10.0), 0.5, (1.0, 1.0), (9.0, 9.0))
    m3 = path_metrics(np.array([[1.0, 1.0], [9.0, 9.0]]), empty)
    assert m3["clearance_min"] == np.inf and m3["collision_free"] is True


def test_improvement_is_eq_3() -> None:
    assert improvement(100.0, 80.0) == pytest.approx(20.0)
    assert improvement(50.0, 60.0) == pytest.approx(-20.0)
    np.testing.assert_allclose(improvement([10.0, 4.0], [5.0, 1.0]), [50.0, 75.0])
    with pytest.raises(ValueError, match="conventional"):
        improvement(0.0, 1.0)


def test_bad_paths_are_named() -> None:
    with pytest.raises(ValueError, match="shape"):
        path_metrics(np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"path\[1\]"):
        path_metrics(np.array([[0.0, 0.0], [np.inf, 0.0]]))
