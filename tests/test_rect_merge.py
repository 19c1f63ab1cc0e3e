"""Exact merging of axis-aligned rectangles (``impso_ompl.rect_merge``) and the checker that
uses it: hand-computed unions, the same blocked set, the same validity as the unmerged
checker and as FCL, tangency kept."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impso_ompl.collision import FCLWorld
from impso_ompl.geometry import BatchChecker, Obstacles, point_distances, segment_distances
from impso_ompl.rect_merge import merge_aligned
from impso_ompl.world import Rectangle, World, load_world

ROOT = Path(__file__).resolve().parents[1]


def boxes(lo_hi: list[tuple[float, float, float, float]], rot: list[float] | None = None):
    """Obstacles from (xmin, ymin, xmax, ymax) boxes (dyadic numbers: exact centres)."""
    b = np.array(lo_hi, dtype=float).reshape(-1, 4)
    c = 0.5 * (b[:, :2] + b[:, 2:])
    h = 0.5 * (b[:, 2:] - b[:, :2])
    return Obstacles(c, h, np.zeros(len(b)) if rot is None else np.array(rot))


def as_boxes(obs: Obstacles) -> list[tuple[float, ...]]:
    lo, hi = obs.centers - obs.half_sizes, obs.centers + obs.half_sizes
    return [tuple(v) for v in np.concatenate([lo, hi], axis=1).tolist()]


def test_touching_overlapping_and_nested_pieces_merge() -> None:
    obs = boxes(
        [
            (0, 0, 1, 1),  # touches the next one along x
            (1, 0, 3, 1),
            (2, 0, 4, 1),  # overlaps it
            (2.5, 0, 3, 1),  # nested, same y extent
            (0, 1, 4, 2),  # then the union above touches along y
        ]
    )
    assert as_boxes(merge_aligned(obs)) == [(0.0, 0.0, 4.0, 2.0)]


def test_pieces_that_do_not_form_a_rectangle_stay() -> None:
    obs = boxes(
        [
            (0, 0, 1, 1),
            (1, 0, 2, 1.5),  # different y extent: an L, not a rectangle
            (3, 0, 4, 1),
            (4.25, 0, 5, 1),  # a gap of 0.25
        ]
    )
    assert merge_aligned(obs) is obs  # nothing merges: the very same object


def test_rotated_rectangles_are_left_alone_and_order_is_by_first_piece() -> None:
    obs = boxes(
        [(5, 5, 6, 6), (0, 0, 1, 1), (0, 0, 1, 1), (1, 0, 2, 1), (8, 8, 9, 9)],
        rot=[0.3, 0.0, 0.0, 0.0, 0.0],
    )
    out = merge_aligned(obs)
    assert len(out) == 3
    np.testing.assert_array_equal(out.rotations, [0.3, 0.0, 0.0])
    assert as_boxes(out)[1:] == [(0.0, 0.0, 2.0, 1.0), (8.0, 8.0, 9.0, 9.0)]
    np.testing.assert_array_equal(out.centers[0], obs.centers[0])  # bit for bit as given


def cut_grid(rng: np.random.Generator, n: int = 24, holes: float = 0.25) -> Obstacles:
    """Unit cells of an n x n grid (some missing), each sometimes split in two halves, in
    random order: exact dyadic coordinates."""
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    keep = rng.random(ii.shape) >= holes
    cells = [(i, j, i + 1, j + 1) for i, j in zip(ii[keep], jj[keep], strict=True)]
    out: list[tuple[float, float, float, float]] = []
    for x0, y0, x1, y1 in cells:
        if rng.random() < 0.3:
            out += [(x0, y0, x0 + 0.5, y1), (x0 + 0.5, y0, x1, y1)]
        else:
            out.append((x0, y0, x1, y1))
    order = rng.permutation(len(out))
    return boxes([out[k] for k in order])


def test_merged_set_covers_exactly_the_same_points() -> None:
    rng = np.random.default_rng(3)
    obs = cut_grid(rng)
    out = merge_aligned(obs)
    assert len(out) < len(obs) / 3
    # Area: the pieces are disjoint, and so are the unions (a cut grid's).
    area = lambda o: float(np.prod(2 * o.half_sizes, axis=1).sum())  # noqa: E731
    assert area(out) == area(obs)
    # Membership of lattice points (edges and corners of the cells included) and random ones.
    g = np.arange(-1, 26) / 4.0
    pts = np.vstack(
        [np.stack(np.meshgrid(g, g), -1).reshape(-1, 2), rng.uniform(-1, 25, (4000, 2))]
    )
    inside = lambda o: point_distances(pts, o).min(axis=1) == 0.0  # noqa: E731
    np.testing.assert_array_equal(inside(out), inside(obs))
    # Distances to the union are the least distances to the pieces: exactly at the lattice
    # points (dyadic: no rounding), to rounding elsewhere (other frames' subtractions).
    d_out, d_obs = point_distances(pts, out).min(axis=1), point_distances(pts, obs).min(axis=1)
    np.testing.assert_array_equal(d_out[: g.size**2], d_obs[: g.size**2])
    np.testing.assert_allclose(d_out, d_obs, rtol=0, atol=1e-13)


def test_checker_validity_equals_unmerged_and_fcl() -> None:
    rng = np.random.default_rng(4)
    obs = cut_grid(rng)
    r = 0.3
    pairs = zip(obs.centers.tolist(), (2 * obs.half_sizes).tolist(), strict=True)
    rects = tuple(Rectangle(center=tuple(c), size=tuple(s)) for c, s in pairs)
    world = World(
        name="cut-grid",
        description="",
        bounds=(-2.0, -2.0, 26.0, 26.0),
        robot_radius=r,
        start=(-1.0, -1.0),
        goal=(25.0, 25.0),
        rectangles=rects,
    )
    merged, plain = BatchChecker.from_world(world), BatchChecker.from_world(world, merge=False)
    assert len(merged.obstacles) < len(plain.obstacles) == len(merged.given) == len(obs)
    a = rng.uniform(-2, 26, (3000, 2))
    b = a + rng.normal(0, 1.5, (3000, 2)) * rng.choice([0.3, 3.0], (3000, 1))
    ok = merged.segments_valid(a, b)
    np.testing.assert_array_equal(ok, plain.segments_valid(a, b))
    assert 0.05 < ok.mean() < 0.95
    np.testing.assert_array_equal(merged.states_valid(a), plain.states_valid(a))
    gap = merged.nearest_segment_distances(a, b)
    np.testing.assert_allclose(gap, plain.nearest_segment_distances(a, b), rtol=0, atol=1e-13)
    # FCL (python-fcl, on the unmerged pieces) away from the tangency band of its GJK.
    fw = FCLWorld(world)
    fcl_ok = np.array([fw.segment_valid(p, q) for p, q in zip(a, b, strict=True)])
    clear = np.abs(gap - r) > 1e-6
    assert clear.mean() > 0.99
    np.testing.assert_array_equal(fcl_ok[clear], ok[clear])


def test_tangency_is_kept_across_a_merged_seam() -> None:
    # Two touching 1 x 1 squares; r = 0.5: a segment along y = 1.5 grazes their top edge.
    obs = boxes([(0, 0, 1, 1), (1, 0, 2, 1)])
    merged = BatchChecker(obs, 0.5, (-5.0, -5.0, 5.0, 5.0), spatial_index="grid")
    plain = BatchChecker(obs, 0.5, (-5.0, -5.0, 5.0, 5.0), spatial_index="grid", merge=False)
    assert len(merged.obstacles) == 1
    a = np.array([[-1.0, 1.5], [-1.0, 1.5 - 2.0**-40], [1.0, 3.0], [1.0, 1.5], [-0.5, -0.5]])
    b = np.array([[3.0, 1.5], [3.0, 1.5 - 2.0**-40], [1.0, 1.5], [1.0, 1.0], [2.5, -0.5]])
    expect = [True, False, True, False, True]
    assert merged.segments_valid(a, b).tolist() == expect
    assert plain.segments_valid(a, b).tolist() == expect
    np.testing.assert_array_equal(
        merged.nearest_segment_distances(a, b), segment_distances(a, b, obs).min(axis=1)
    )


@pytest.mark.parametrize(
    "name", ["terrain1", "terrain2", "terrain3", "terrain4", "office", "warehouse"]
)
def test_shipped_worlds_have_nothing_to_merge(name: str) -> None:
    # So their checkers, and IMPSO's golden paths on the terrains, are as before.
    world = load_world(ROOT / "worlds" / f"{name}.toml")
    assert BatchChecker.from_world(world).obstacles is world.obstacles


def test_a_large_cut_grid_merges_into_disjoint_unions() -> None:
    rng = np.random.default_rng(5)
    obs = cut_grid(rng, n=100, holes=0.1)
    out = merge_aligned(obs)
    assert len(out) < len(obs) / 5
    lo, hi = out.centers - out.half_sizes, out.centers + out.half_sizes
    # The unions are disjoint (a cut grid's): no two overlap with positive area.
    over = np.minimum(hi[:, None], hi[None]) - np.maximum(lo[:, None], lo[None])
    overlap = (over[..., 0] > 0) & (over[..., 1] > 0)
    np.fill_diagonal(overlap, False)
    assert not overlap.any()
