"""ROS maps: map_server semantics per convention (hand-computed tiny images), the exact cover
by rectangles, map geometry and yaw, the TOML map form, the shipped maps, and bad input."""

from __future__ import annotations

import importlib.util
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from impso_ompl import load_map
from impso_ompl.grid_cover import crossing_measure
from impso_ompl.maps import (
    MapInfo,
    blocked_cells,
    decompose,
    occupancy_values,
    rasterise,
    read_map,
    read_map_yaml,
)
from impso_ompl.optimal import shortest_path
from impso_ompl.world import World, WorldError, load_world

ROOT = Path(__file__).resolve().parents[1]
WORLDS = ROOT / "worlds"


def info(mode: str = "trinary", negate: bool = False, occ: float = 0.65, free: float = 0.196):
    return MapInfo(Path("m.yaml"), Path("m.pgm"), 0.1, (0.0, 0.0, 0.0), negate, occ, free, mode)


# ---------------------------------------------------------------------------------------------
# Pixel -> occupancy value. Thresholds 0.8 / 0.2 put two pixels exactly on a boundary:
# 51 (occ = 1 - 51/255 = 0.8) and 204 (occ = 0.2); negated, 204 gives 0.8 and 51 gives 0.2.
# nav2 works in float32 and tests >= / <=: 1 - 51/255 rounds to float32(0.8), which equals the
# threshold cast to float32, so 51 is occupied; 1 - 204/255 = 0.19999999 <= 0.2f: free.
# humble works in double with strict tests: 51 gives exactly double(0.8) (not > 0.8:
# unknown), but 1 - double(0.8) = 0.19999999999999996 < 0.2, so 204 is free.
# ros1 computes occ = (255 - 204) / 255 = double(0.2), not < 0.2: unknown.
# Other pixels (occ = 1 - p / 255): 0 -> 1, 52 -> 0.796, 100 -> 0.608, 127 -> 0.502,
# 203 -> 0.204, 205 -> 0.196, 230 -> 0.098, 254 -> 0.004, 255 -> 0, 50 -> 0.804.

GREY = np.array([[0, 51, 52, 100], [127, 203, 204, 205], [230, 254, 255, 50]], dtype=np.uint8)

# Scale mode, in-between cells: ratio = (occ - 0.2) / 0.6; nav2 rounds 100 ratio half away
# from 0, humble rint()s it, ros1 truncates 1 + 98 ratio. Ratios: 52 -> 0.9935, 100 ->
# 0.6797, 127 -> 0.5033, 203 -> 0.0065; negated: 52 -> 0.0065, 100 -> 0.3203, 127 -> 0.4967,
# 203 -> 0.9935. On a boundary: humble's 51 (occ == 0.8) is in between with ratio exactly 1
# (value 100); ros1's 51 gives 99 and its 204 (occ == 0.2) gives 1.
# Raw: nav2 and humble keep 0..100 and ignore negate; ros1 stores uint8(avg) as int8 (203
# -> -53) and negates first (255 - p).
GREY_EXPECTED: dict[tuple[str, bool, str], list[list[int]]] = {
    ("trinary", False, "nav2"): [[100, 100, -1, -1], [-1, -1, 0, 0], [0, 0, 0, 100]],
    ("trinary", False, "humble"): [[100, -1, -1, -1], [-1, -1, 0, 0], [0, 0, 0, 100]],
    ("trinary", False, "ros1"): [[100, -1, -1, -1], [-1, -1, -1, 0], [0, 0, 0, 100]],
    ("trinary", True, "nav2"): [[0, 0, -1, -1], [-1, -1, 100, 100], [100, 100, 100, 0]],
    ("trinary", True, "humble"): [[0, -1, -1, -1], [-1, -1, -1, 100], [100, 100, 100, 0]],
    ("trinary", True, "ros1"): [[0, -1, -1, -1], [-1, -1, -1, 100], [100, 100, 100, 0]],
    ("scale", False, "nav2"): [[100, 100, 99, 68], [50, 1, 0, 0], [0, 0, 0, 100]],
    ("scale", False, "humble"): [[100, 100, 99, 68], [50, 1, 0, 0], [0, 0, 0, 100]],
    ("scale", False, "ros1"): [[100, 99, 98, 67], [50, 1, 1, 0], [0, 0, 0, 100]],
    ("scale", True, "nav2"): [[0, 0, 1, 32], [50, 99, 100, 100], [100, 100, 100, 0]],
    ("scale", True, "humble"): [[0, 0, 1, 32], [50, 99, 100, 100], [100, 100, 100, 0]],
    ("scale", True, "ros1"): [[0, 1, 1, 32], [49, 98, 99, 100], [100, 100, 100, 0]],
    ("raw", False, "nav2"): [[0, 51, 52, 100], [-1, -1, -1, -1], [-1, -1, -1, 50]],
    ("raw", False, "humble"): [[0, 51, 52, 100], [-1, -1, -1, -1], [-1, -1, -1, 50]],
    ("raw", False, "ros1"): [[0, 51, 52, 100], [127, -53, -52, -51], [-26, -2, -1, 50]],
    ("raw", True, "nav2"): [[0, 51, 52, 100], [-1, -1, -1, -1], [-1, -1, -1, 50]],
    ("raw", True, "humble"): [[0, 51, 52, 100], [-1, -1, -1, -1], [-1, -1, -1, 50]],
    ("raw", True, "ros1"): [[-1, -52, -53, -101], [-128, 52, 51, 50], [25, 1, 0, -51]],
}


@pytest.mark.parametrize(("mode", "negate", "convention"), sorted(GREY_EXPECTED))
def test_grey_pixels_per_mode_negate_and_convention(
    mode: str, negate: bool, convention: str
) -> None:
    got = occupancy_values(
        GREY, info(mode, negate, occ=0.8, free=0.2), alpha=False, convention=convention
    )
    assert got.dtype == np.int8
    np.testing.assert_array_equal(got, GREY_EXPECTED[mode, negate, convention])


# Colour, default thresholds 0.65 / 0.196. nav2 greys with GraphicsMagick's Rec. 601 luma
# (306 R + 601 G + 117 B) >> 10: red 76 (occ 0.70), green 149 (0.42), blue 29 (0.89), yellow
# 225 (0.12); humble and ros1 average the channels: 85 (occ 0.67) for the primaries, 170
# (0.33) for yellow.
RGB = np.array([[[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 0]]], dtype=np.uint8)
RGB_EXPECTED = {"nav2": [[100, -1, 100, 0]], "humble": [[100, 100, 100, -1]],
                "ros1": [[100, 100, 100, -1]]}  # fmt: skip

# RGBA: transparent white, opaque black, transparent black, half-transparent 254, opaque 128.
# nav2: any alpha < 255 is unknown. trinary, humble and ros1 average alpha in: (765 + 0) / 4
# -> occ 0.25 (unknown), 255 / 4 -> occ 0.75 (occupied), 0 -> 1, (762 + 128) / 4 -> occ 0.127
# (free), (384 + 255) / 4 -> occ 0.37 (unknown). scale, humble: alpha != 255 is unknown,
# mid grey occ 0.498 -> rint(66.53) = 67 (nav2 likewise); ros1 averages R, G, B only, tests
# the thresholds first and the alpha only in between: white and black transparent pixels
# stay free / occupied, mid grey 1 + 98 * 0.6653 -> 66.
RGBA = np.array(
    [
        [
            [255, 255, 255, 0],
            [0, 0, 0, 255],
            [0, 0, 0, 0],
            [254, 254, 254, 128],
            [128, 128, 128, 255],
        ]
    ],
    dtype=np.uint8,
)
RGBA_EXPECTED = {
    ("trinary", "nav2"): [[-1, 100, -1, -1, -1]],
    ("trinary", "humble"): [[-1, 100, 100, 0, -1]],
    ("trinary", "ros1"): [[-1, 100, 100, 0, -1]],
    ("scale", "nav2"): [[-1, 100, -1, -1, 67]],
    ("scale", "humble"): [[-1, 100, -1, -1, 67]],
    ("scale", "ros1"): [[0, 100, 100, 0, 66]],
}


@pytest.mark.parametrize("convention", ["nav2", "humble", "ros1"])
def test_colour_and_alpha_pixels(convention: str) -> None:
    got = occupancy_values(RGB, info(), alpha=False, convention=convention)
    np.testing.assert_array_equal(got, RGB_EXPECTED[convention])
    for mode in ("trinary", "scale"):
        got = occupancy_values(RGBA, info(mode), alpha=True, convention=convention)
        np.testing.assert_array_equal(got, RGBA_EXPECTED[mode, convention], err_msg=mode)


@pytest.mark.parametrize("convention", ["nav2", "humble", "ros1"])
def test_the_same_values_through_image_files(tmp_path: Path, convention: str) -> None:
    # The tables above, read back from PGM and PNG files by read_map (Pillow, YAML, modes).
    for suffix in (".pgm", ".png"):
        for mode, negate in (("trinary", False), ("scale", True), ("raw", True)):
            name = f"g{suffix[1:]}{mode}{int(negate)}"
            keys = {"mode": mode, "negate": str(int(negate)), "occupied_thresh": "0.8",
                    "free_thresh": "0.2"}  # fmt: skip
            yaml = write_map(tmp_path, GREY, name=name, suffix=suffix, yaml_lines=keys)
            got = read_map(yaml, convention=convention).values
            np.testing.assert_array_equal(got, GREY_EXPECTED[mode, negate, convention])
    for mode in ("trinary", "scale"):
        yaml = write_map(tmp_path, RGBA, name=f"rgba{mode}", suffix=".png",
                         yaml_lines={"mode": mode})  # fmt: skip
        got = read_map(yaml, convention=convention).values
        np.testing.assert_array_equal(got, RGBA_EXPECTED[mode, convention])


def test_map_saver_trinary_values_and_the_free_threshold() -> None:
    # map_saver writes 254 free, 0 occupied, 205 unknown with free_thresh 0.196: 205 gives
    # occ 0.19608 > 0.196, unknown. Nav2's depot.yaml says free_thresh 0.25: 205 is free.
    saved = np.array([[254, 0, 205]], dtype=np.uint8)
    for convention in ("nav2", "humble", "ros1"):
        for free, expected in ((0.196, [[0, 100, -1]]), (0.25, [[0, 100, 0]])):
            got = occupancy_values(saved, info(free=free), alpha=False, convention=convention)
            np.testing.assert_array_equal(got, expected, err_msg=f"{convention} {free}")


def test_blocked_cells_follow_the_static_layer() -> None:
    # -1 unknown; unsigned byte >= 100 lethal (so ros1 raw's -2 = 254 is lethal); 0..99 free.
    values = np.array([[-1, 0, 99, 100, 101, -2, -128, 50]], dtype=np.int8)
    np.testing.assert_array_equal(blocked_cells(values, "occupied"), [[1, 0, 0, 1, 1, 1, 1, 0]])
    np.testing.assert_array_equal(blocked_cells(values, "free"), [[0, 0, 0, 1, 1, 1, 1, 0]])
    with pytest.raises(ValueError, match="unknown: must be"):
        blocked_cells(values, "maybe")
    with pytest.raises(ValueError, match="convention"):
        occupancy_values(GREY, info(), alpha=False, convention="ros3")
    with pytest.raises(ValueError, match="alpha"):
        occupancy_values(GREY, info(), alpha=True)


# ---------------------------------------------------------------------------------------------
# Blocked cells -> rectangles.


def assert_exact_cover(boxes: np.ndarray, mask: np.ndarray) -> None:
    assert boxes.ndim == 2 and boxes.shape[1] == 4
    r0, c0, r1, c1 = boxes.T
    assert (r0 < r1).all() and (c0 < c1).all() and (r0 >= 0).all() and (c0 >= 0).all()
    assert (r1 <= mask.shape[0]).all() and (c1 <= mask.shape[1]).all()
    np.testing.assert_array_equal(rasterise(boxes, mask.shape) > 0, mask)


@pytest.mark.parametrize("density", [0.05, 0.3, 0.6, 0.95])
@pytest.mark.parametrize("shape", [(1, 1), (1, 37), (23, 1), (40, 61), (97, 53)])
def test_decompose_covers_random_masks_exactly(shape: tuple[int, int], density: float) -> None:
    rng = np.random.default_rng(hash((shape, density)) % 2**32)
    mask = rng.random(shape) < density
    runs = int((np.diff(np.pad(mask, ((0, 0), (1, 0))).astype(np.int8), axis=1) == 1).sum())
    cells = np.argwhere(mask)  # one box per cell: a cover the choice must not lose to
    cells = np.concatenate([cells, cells + 1], axis=1)
    for radius in (0.0, 2.5, 1e3):
        boxes = decompose(mask, radius)
        assert_exact_cover(boxes, mask)
        assert crossing_measure(boxes, radius) <= crossing_measure(cells, radius)
    assert len(boxes) <= runs  # a large radius: never worse than one rectangle per row run


def test_decompose_small_shapes_by_hand() -> None:
    assert decompose(np.zeros((3, 4), bool)).shape == (0, 4)
    full = np.ones((5, 7), bool)
    np.testing.assert_array_equal(decompose(full), [[0, 0, 5, 7]])
    ell = np.array([[1, 0, 0], [1, 0, 0], [1, 1, 1]], bool)  # an L: two rectangles
    assert len(decompose(ell)) == 2 and assert_exact_cover(decompose(ell), ell) is None
    plus = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], bool)  # row runs: 3; overlapping: 2
    boxes = decompose(plus)
    assert_exact_cover(boxes, plus)
    assert sorted(boxes.tolist()) == [[0, 1, 3, 2], [1, 0, 2, 3]]
    checker = (np.add.outer(np.arange(6), np.arange(6)) % 2).astype(bool)
    assert len(decompose(checker)) == 18  # no two blocked cells share an edge
    two_rooms = np.zeros((20, 30), bool)
    two_rooms[[0, -1], :] = two_rooms[:, [0, 14, -1]] = True
    two_rooms[8:12, 14] = False  # a door
    boxes = decompose(two_rooms)
    assert_exact_cover(boxes, two_rooms)
    assert len(boxes) == 6  # 2 horizontal walls, 2 side walls, the middle wall in two parts
    with pytest.raises(ValueError, match="2-D"):
        decompose(np.zeros(5, bool))


# ---------------------------------------------------------------------------------------------
# Map geometry: files written in a temporary directory.


def write_map(
    folder: Path,
    pixels: np.ndarray,
    *,
    name: str = "m",
    suffix: str = ".pgm",
    yaml_lines: dict[str, str] | None = None,
) -> Path:
    image = folder / f"{name}{suffix}"
    Image.fromarray(pixels).save(image)
    keys = {
        "image": image.name,
        "mode": "trinary",
        "resolution": "0.5",
        "origin": "[1.0, 2.0, 0.0]",
        "negate": "0",
        "occupied_thresh": "0.65",
        "free_thresh": "0.196",
    }
    keys.update(yaml_lines or {})
    text = "".join(f"{k}: {v}\n" for k, v in keys.items() if v is not None)
    path = folder / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_cell_geometry_row_zero_is_the_top(tmp_path: Path) -> None:
    # 2 x 3 image, 0.5 m cells, origin (1, 2): cell (row 0, col 2) is the top-right cell,
    # x in [2, 2.5], y in [2.5, 3]; cell (row 1, col 0) the bottom-left, [1, 1.5] x [2, 2.5].
    pixels = np.array([[254, 254, 0], [0, 254, 254]], dtype=np.uint8)
    yaml = write_map(tmp_path, pixels)
    world = load_map(yaml, robot_radius=0.1, start=(1.75, 2.75), goal=(2.25, 2.25))
    assert world.bounds == (1.0, 2.0, 2.5, 3.0)
    got = sorted((r.center, r.size, r.rotation_deg) for r in world.rectangles)
    assert got == [((1.25, 2.25), (0.5, 0.5), 0.0), ((2.25, 2.75), (0.5, 0.5), 0.0)]
    assert world.name == "m" and str(yaml) in world.source and "2 rectangles" in world.source
    assert "m.pgm: 3 x 2 cells of 0.5 m" in world.source
    # (1.2, 2.2) lies inside cell (row 1, col 0).
    with pytest.raises(WorldError, match=r"start: lies in blocked cell \(row 1, col 0"):
        load_map(yaml, robot_radius=0.1, start=(1.2, 2.2), goal=(2.25, 2.25))
    # (1.75, 2.75) is 0.25 from cell (row 0, col 2) and 0.354 from cell (row 1, col 0).
    with pytest.raises(WorldError, match=r"start: disc of robot_radius 0.3 overlaps blocked cell "
                       r"\(row 0, col 2; occupancy 100\) of m.pgm \(distance 0.25\)"):  # fmt: skip
        load_map(yaml, robot_radius=0.3, start=(1.75, 2.75), goal=(2.25, 2.25))
    with pytest.raises(WorldError, match=r"start: lies outside the map \(extent \[1, 2, 2.5, 3\]"):
        load_map(yaml, robot_radius=0.1, start=(0.9, 2.5), goal=(2.25, 2.25))


def test_exact_tangency_is_decided_like_the_world_decides_it() -> None:
    # (11.65, 7.65) is 0.25 from the wall cells x >= 11.9 in exact arithmetic; the wall's
    # rectangle puts it 0.24999999999999964 away. The World's verdict (its rectangles) holds,
    # and the message names the cell and the distance that decided.
    with pytest.raises(WorldError) as caught:
        load_map(WORLDS / "warehouse.yaml", robot_radius=0.25, start=(11.65, 7.65),
                 goal=(16.0, 13.5))  # fmt: skip
    message = str(caught.value)
    assert "start: disc of robot_radius 0.25 overlaps blocked cell (row 73, col 119; " in message
    assert "(distance 0.24999999999999964)" in message


def test_saved_map_world_writes_rectangles_and_reads_back_equal(tmp_path: Path) -> None:
    world = load_world(WORLDS / "warehouse.toml")
    again = load_world(world.save(tmp_path / "copy.toml"))
    assert again == world and World.from_dict(world.to_dict()) == world
    text = (tmp_path / "copy.toml").read_text(encoding="utf-8")
    assert "[[rectangles]]" in text and "map =" not in text and "warehouse.yaml" in text


def rotated_copy(tmp_path: Path, yaw: float, origin: tuple[float, float]) -> Path:
    folder = tmp_path / f"yaw{yaw}"
    folder.mkdir()
    (folder / "warehouse.pgm").write_bytes((WORLDS / "warehouse.pgm").read_bytes())
    text = (WORLDS / "warehouse.yaml").read_text(encoding="utf-8")
    text = text.replace("origin: [0.0, 0.0, 0.0]", f"origin: [{origin[0]}, {origin[1]}, {yaw}]")
    (folder / "warehouse.yaml").write_text(text, encoding="utf-8")
    return folder / "warehouse.yaml"


def test_a_yaw_rotates_the_map_and_keeps_its_optimum(tmp_path: Path) -> None:
    flat = load_world(WORLDS / "warehouse.toml")
    yaw, origin = 0.5, (1.0, -2.0)
    yaml = rotated_copy(tmp_path, yaw, origin)
    omap = read_map(yaml)
    start, goal = (tuple(omap.to_world([p])[0]) for p in (flat.start, flat.goal))
    turned = load_map(yaml, robot_radius=flat.robot_radius, start=start, goal=goal)
    # Map rectangles plus four frame rectangles, all rotated by the yaw.
    assert len(turned.rectangles) == len(flat.rectangles) + 4
    assert {r.rotation_deg for r in turned.rectangles} == {math.degrees(yaw)}
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(origin[0] + c * x - s * y, origin[1] + s * x + c * y)
               for x, y in ((0, 0), (20, 0), (20, 15), (0, 15))]  # fmt: skip
    xs, ys = zip(*corners, strict=True)
    np.testing.assert_allclose(turned.bounds, (min(xs), min(ys), max(xs), max(ys)))
    # The rotation is rigid: the same optimum, and the disc centre still stays on the map.
    a, b = shortest_path(flat), shortest_path(turned)
    assert b.lower == pytest.approx(a.lower, rel=1e-7) and b.upper == pytest.approx(
        a.upper, rel=1e-7
    )
    corner_of_bounds = (min(xs) + 0.5, max(ys) - 0.5)  # inside the bounds, outside the map
    with pytest.raises(WorldError, match="start: lies outside the map"):
        load_map(yaml, robot_radius=0.25, start=corner_of_bounds, goal=goal)


# ---------------------------------------------------------------------------------------------
# The TOML map form and the shipped maps.


def test_toml_map_form_resolves_relative_to_the_file(tmp_path: Path) -> None:
    here = os.getcwd()
    try:
        os.chdir(tmp_path)  # the map path is relative to the TOML file, not the cwd
        world = load_world(WORLDS / "warehouse.toml")
    finally:
        os.chdir(here)
    direct = load_map(WORLDS / "warehouse.yaml", robot_radius=0.25, start=(3.5, 13.5),
                      goal=(16.0, 13.5), name="warehouse",
                      description=world.description)  # fmt: skip
    assert world.rectangles == direct.rectangles and world.bounds == (0.0, 0.0, 20.0, 15.0)
    assert world.name == "warehouse" and "warehouse.yaml" in world.source
    free = load_map(WORLDS / "warehouse.yaml", robot_radius=0.25, start=(3.5, 13.5),
                    goal=(16.0, 13.5), unknown="free")  # fmt: skip
    assert "unknown cells free" in free.source
    # With unknown cells free, the unseen glass door (y 12.4 - 13.6 m) is a shortcut.
    assert shortest_path(free).upper < shortest_path(world).lower - 3.0


def test_shipped_maps_decompose_exactly_and_read_alike_in_every_convention() -> None:
    counts = {}
    for name in ("warehouse", "office"):
        masks = {}
        for convention in ("nav2", "humble", "ros1"):
            omap = read_map(WORLDS / f"{name}.yaml", convention=convention)
            masks[convention] = omap.blocked("occupied")
            boxes = decompose(masks[convention])
            assert_exact_cover(boxes, masks[convention])
        np.testing.assert_array_equal(masks["nav2"], masks["humble"])
        np.testing.assert_array_equal(masks["nav2"], masks["ros1"])
        counts[name] = len(load_world(WORLDS / f"{name}.toml").rectangles)
    assert counts == {"warehouse": 23, "office": 31}  # regression: worlds/README.md quotes them
    # The office's transparent storeroom holds a desk: transparent black. nav2 calls it
    # unknown (free with unknown="free"); humble and ros1 average alpha in and see it occupied.
    nav2 = read_map(WORLDS / "office.yaml").blocked("free")
    humble = read_map(WORLDS / "office.yaml", convention="humble").blocked("free")
    assert (humble & ~nav2).sum() > 0 and not (nav2 & ~humble).any()


def test_shipped_map_files_are_what_draw_maps_draws(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("draw_maps", WORLDS / "draw_maps.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main([str(tmp_path)]) == 0
    for image in ("warehouse.pgm", "office.png"):
        with Image.open(tmp_path / image) as new, Image.open(WORLDS / image) as old:
            assert new.mode == old.mode and new.size == old.size
            np.testing.assert_array_equal(np.asarray(new), np.asarray(old))
    for yaml in ("warehouse.yaml", "office.yaml"):
        assert (tmp_path / yaml).read_text() == (WORLDS / yaml).read_text()
    with Image.open(WORLDS / "warehouse.pgm") as img:  # map_saver's three values
        assert set(np.unique(np.asarray(img)).tolist()) == {0, 205, 254}


# ---------------------------------------------------------------------------------------------
# Bad input: every case names the file, the field and the value.

GOOD = np.array([[254] * 6] * 4, dtype=np.uint8)

# (case, YAML key overrides (None deletes the key), field named, value named or None)
BAD_YAML: list[tuple[str, dict[str, Any], str, str | None]] = [
    ("missing image", {"image": None}, "image", None),
    ("missing resolution", {"resolution": None}, "resolution", None),
    ("missing origin", {"origin": None}, "origin", None),
    ("missing negate", {"negate": None}, "negate", None),
    ("missing occupied_thresh", {"occupied_thresh": None}, "occupied_thresh", None),
    ("missing free_thresh", {"free_thresh": None}, "free_thresh", None),
    ("empty image name", {"image": "''"}, "image", "''"),
    ("no such image", {"image": "nope.pgm"}, "image", "nope.pgm"),
    ("zero resolution", {"resolution": "0"}, "resolution", "0"),
    ("negative resolution", {"resolution": "-0.05"}, "resolution", "-0.05"),
    ("text resolution", {"resolution": "fine"}, "resolution", "'fine'"),
    ("nan resolution", {"resolution": ".nan"}, "resolution", "nan"),
    ("short origin", {"origin": "[0.0, 0.0]"}, "origin", "[0.0, 0.0]"),
    ("text in origin", {"origin": "[0.0, x, 0.0]"}, "origin[1]", "'x'"),
    ("negate 2", {"negate": "2"}, "negate", "2"),
    ("occupied above 1", {"occupied_thresh": "1.5"}, "occupied_thresh", "1.5"),
    ("free below 0", {"free_thresh": "-0.1"}, "free_thresh", "-0.1"),
    ("inverted thresholds", {"occupied_thresh": "0.2", "free_thresh": "0.65"}, "free_thresh",
     "0.65"),
    ("equal thresholds", {"occupied_thresh": "0.5", "free_thresh": "0.5"}, "free_thresh", "0.5"),
    ("unknown mode", {"mode": "fancy"}, "mode", "'fancy'"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("overrides", "field", "value"),
    [case[1:] for case in BAD_YAML],
    ids=[case[0] for case in BAD_YAML],
)
def test_bad_map_yaml_names_file_field_and_value(
    tmp_path: Path, overrides: dict[str, Any], field: str, value: str | None
) -> None:
    yaml = write_map(tmp_path, GOOD, yaml_lines=overrides)
    with pytest.raises(WorldError) as caught:
        load_map(yaml, robot_radius=0.1, start=(1.5, 2.5), goal=(3.5, 3.5))
    message = str(caught.value)
    assert message.startswith(f"{yaml}: {field}: "), message
    assert caught.value.origin == str(yaml) and caught.value.field == field
    if value is not None:
        assert value in message, message


@pytest.mark.parametrize(
    ("content", "field", "problem"),
    [
        ("image: [a\n", "", "invalid YAML"),
        ("- image: m.pgm\n", "<top level>", "must be a YAML mapping"),
        (b"image: \xff\n", "", "not UTF-8"),
    ],
    ids=["syntax", "a list", "not utf-8"],
)
def test_unreadable_yaml_names_the_file(tmp_path: Path, content: Any, field: str, problem: str):
    yaml = tmp_path / "bad.yaml"
    yaml.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(WorldError, match=problem) as caught:
        read_map_yaml(yaml)
    assert str(caught.value).startswith(f"{yaml}: ") and caught.value.field == field
    with pytest.raises(WorldError, match="no such map YAML file"):
        read_map_yaml(tmp_path / "absent.yaml")


def test_bad_images_name_the_image(tmp_path: Path) -> None:
    yaml = write_map(tmp_path, GOOD)
    (tmp_path / "m.pgm").write_text("this is not an image\n")
    with pytest.raises(WorldError, match=r"image: is not an image Pillow can read, got '.*m.pgm'"):
        read_map(yaml)
    Image.fromarray(np.zeros((4, 6), dtype=np.uint16)).save(tmp_path / "m.png")  # 16-bit
    yaml16 = write_map(tmp_path, GOOD, name="w", yaml_lines={"image": "m.png"})
    with pytest.raises(WorldError, match=r"image: has unsupported pixel mode 'I;16'"):
        read_map(yaml16)
    Image.fromarray(GOOD).convert("P").save(tmp_path / "p.png")
    yaml_p = write_map(tmp_path, GOOD, name="p0", yaml_lines={"image": "p.png"})
    assert read_map(yaml_p).blocked().sum() == 0  # nav2 expands the palette: all free
    with pytest.raises(WorldError, match=r"image: is a 'P'-mode .* palette indices"):
        read_map(yaml_p, convention="ros1")


@pytest.mark.parametrize(
    ("kwargs", "field", "needle"),
    [
        ({"unknown": "maybe"}, "unknown", "must be one of occupied, free, got 'maybe'"),
        ({"convention": "ros3"}, "convention", "must be one of nav2, humble, ros1"),
        ({"robot_radius": 0.0}, "robot_radius", "must be > 0, got 0.0"),
        ({"start": (1.0,)}, "start", "exactly 2 numbers"),
        ({"start": (0.5, 2.5)}, "start", "lies outside the map"),
        ({"goal": (3.5, 4.01)}, "goal", "lies outside the map"),
        ({"goal": (3.75, 2.25)}, "goal", "lies in blocked cell (row 3, col 5; occupancy 100)"),
        ({"goal": (3.75, 3.25)}, "goal", "lies in blocked cell (row 1, col 5; unknown)"),
    ],
)
def test_bad_arguments_and_endpoints(tmp_path: Path, kwargs: dict[str, Any], field: str,
                                     needle: str) -> None:  # fmt: skip
    pixels = GOOD.copy()
    pixels[3, 5], pixels[1, 5] = 0, 205  # occupied bottom-right cell, an unknown one above
    yaml = write_map(tmp_path, pixels)
    args = {"robot_radius": 0.1, "start": (1.5, 2.5), "goal": (2.5, 3.5), **kwargs}
    with pytest.raises(WorldError) as caught:
        load_map(yaml, **args)
    assert str(caught.value).startswith(f"{yaml}: {field}: ") and needle in str(caught.value)


BAD_TOML = [
    ("map and rectangles", 'rectangles = []', "rectangles", "must be absent when 'map' is given"),
    ("map and bounds", "bounds = [0, 0, 1, 1]", "bounds", "must be absent"),
    ("unknown key", "colour = 1", "colour", "unknown key 'colour'"),
    ("bad unknown", 'unknown = "sometimes"', "unknown", "must be one of occupied, free"),
    ("missing goal", None, "goal", "missing required key"),
    ("start on a rack", None, "start", "lies in blocked cell"),
]  # fmt: skip


@pytest.mark.parametrize(("line", "field", "needle"), [c[1:] for c in BAD_TOML],
                         ids=[c[0] for c in BAD_TOML])  # fmt: skip
def test_bad_toml_map_form(tmp_path: Path, line: str | None, field: str, needle: str) -> None:
    text = (WORLDS / "warehouse.toml").read_text(encoding="utf-8")
    text = text.replace(
        'map = "warehouse.yaml"', f'map = "{(WORLDS / "warehouse.yaml").as_posix()}"'
    )
    if field == "goal":
        text = text.replace("goal = [16.0, 13.5]\n", "")
    elif field == "start":
        text = text.replace("start = [3.5, 13.5]", "start = [3.5, 11.6]")  # rack y 11.2 - 12
    else:
        text += line + "\n"
    path = tmp_path / "w.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(WorldError) as caught:
        load_world(path)
    assert str(caught.value).startswith(f"{path}: {field}: ") and needle in str(caught.value)
    missing = tmp_path / "m.toml"
    missing.write_text('map = "nowhere.yaml"\nrobot_radius = 0.1\nstart = [0, 0]\ngoal = [1, 1]\n')
    with pytest.raises(WorldError, match=r"nowhere.yaml: no such map YAML file"):
        load_world(missing)


def test_worlds_readme_map_messages_are_real(tmp_path: Path) -> None:
    readme = (WORLDS / "README.md").read_text(encoding="utf-8")
    folder = tmp_path / "worlds"
    folder.mkdir()
    good = (WORLDS / "warehouse.yaml").read_text(encoding="utf-8")
    good = good.replace("image: warehouse.pgm", f"image: {(WORLDS / 'warehouse.pgm').as_posix()}")
    table = (f'map = "{(WORLDS / "warehouse.yaml").as_posix()}"\nrobot_radius = 0.25\n'
             "start = [3.5, 13.5]\n")  # fmt: skip
    cases = [
        ("bad.yaml", good.replace("free_thresh: 0.196", "free_thresh: 0.9")),
        ("bad.yaml", good.replace(f"image: {(WORLDS / 'warehouse.pgm').as_posix()}",
                                  "image: nothing.pgm")),
        ("bad.toml", table + "goal = [19.05, 13.55]\n"),
        ("bad.toml", table + "goal = [16.0, 13.5]\nrectangles = []\n"),
    ]  # fmt: skip
    here = os.getcwd()
    os.chdir(tmp_path)  # so that the messages name worlds/bad.yaml, as the README does
    try:
        for name, text in cases:
            (folder / name).write_text(text, encoding="utf-8")
            with pytest.raises(WorldError) as caught:
                (read_map if name.endswith(".yaml") else load_world)(f"worlds/{name}")
            assert str(caught.value) in readme, str(caught.value)
    finally:
        os.chdir(here)
