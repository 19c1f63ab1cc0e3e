"""Worlds: validation, TOML round trips, the four terrains, random worlds, make_worlds."""

from __future__ import annotations

import math
import pickle
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import impso_ompl
from impso_ompl.geometry import Obstacles, point_distances, segment_distances
from impso_ompl.hypocycloid import polyline_length
from impso_ompl.limits import RESOLUTION
from impso_ompl.optimal import shortest_path
from impso_ompl.world import Rectangle, World, WorldError, dump_world, load_world
from impso_ompl.world_gen import KINDS, free_cells, grid_path, random_world

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
WORLDS = ROOT / "worlds"

# A valid world; every rectangle line is unique so that a case can edit one of them.
BASE_TOML = """\
name = "base"
description = "base world of the malformed-file table"
bounds = [0.0, 0.0, 10.0, 10.0]
robot_radius = 0.5
start = [1.0, 1.0]
goal = [9.0, 9.0]

[[rectangles]]
center = [5.0, 5.0]
size = [2.0, 2.0]

[[rectangles]]
center = [2.0, 8.0]
size = [1.0, 1.5]
rotation_deg = 30.0

[[rectangles]]
center = [8.0, 2.0]
size = [1.0, 1.0]

[[rectangles]]
center = [8.0, 6.0]
size = [1.0, 2.0]
"""

# (case id, line to replace, replacement ("" deletes it), field named, value repr named or None)
MALFORMED = [
    ("missing name", 'name = "base"', "", "name", None),
    ("empty name", 'name = "base"', 'name = "  "', "name", "'  '"),
    ("name not a string", 'name = "base"', "name = 3", "name", "3"),
    ("missing description", 'description = "base world of the malformed-file table"', "",
     "description", None),
    ("unknown top-level key", "robot_radius = 0.5", "robot_radius = 0.5\ncolour = 1", "colour",
     None),
    ("missing robot_radius", "robot_radius = 0.5", "", "robot_radius", None),
    ("zero radius", "robot_radius = 0.5", "robot_radius = 0", "robot_radius", "0"),
    ("negative radius", "robot_radius = 0.5", "robot_radius = -0.5", "robot_radius", "-0.5"),
    ("bool radius", "robot_radius = 0.5", "robot_radius = true", "robot_radius", "True"),
    ("string radius", "robot_radius = 0.5", 'robot_radius = "0.5"', "robot_radius", "'0.5'"),
    ("nan radius", "robot_radius = 0.5", "robot_radius = nan", "robot_radius", "nan"),
    ("bounds too short", "bounds = [0.0, 0.0, 10.0, 10.0]", "bounds = [0.0, 0.0, 10.0]",
     "bounds", "[0.0, 0.0, 10.0]"),
    ("inverted bounds", "bounds = [0.0, 0.0, 10.0, 10.0]", "bounds = [10.0, 0.0, 0.0, 10.0]",
     "bounds", "[10.0, 0.0, 0.0, 10.0]"),
    ("empty bounds", "bounds = [0.0, 0.0, 10.0, 10.0]", "bounds = [0.0, 5.0, 10.0, 5.0]",
     "bounds", "[0.0, 5.0, 10.0, 5.0]"),
    ("infinite bound", "bounds = [0.0, 0.0, 10.0, 10.0]", "bounds = [0.0, 0.0, inf, 10.0]",
     "bounds[2]", "inf"),
    ("date in bounds", "bounds = [0.0, 0.0, 10.0, 10.0]", "bounds = [1979-05-27, 0, 10, 10]",
     "bounds[0]", "datetime.date(1979, 5, 27)"),
    ("start as string", "start = [1.0, 1.0]", 'start = "1, 1"', "start", "'1, 1'"),
    ("start outside", "start = [1.0, 1.0]", "start = [-0.001, 1.0]", "start", "[-0.001, 1.0]"),
    ("goal outside", "goal = [9.0, 9.0]", "goal = [9.0, 10.5]", "goal", "[9.0, 10.5]"),
    # rectangles[0] spans [4, 6]^2: (5, 6.4) is 0.4 < 0.5 from it.
    ("goal in collision", "goal = [9.0, 9.0]", "goal = [5.0, 6.4]", "goal", "[5.0, 6.4]"),
    ("start inside a box", "start = [1.0, 1.0]", "start = [5.0, 5.0]", "start", "[5.0, 5.0]"),
    ("negative size", "size = [1.0, 2.0]", "size = [1.0, -2.0]", "rectangles[3].size[1]", "-2.0"),
    ("zero size", "size = [1.0, 1.0]", "size = [0, 1.0]", "rectangles[2].size[0]", "0"),
    ("size of 3", "size = [2.0, 2.0]", "size = [2.0, 2.0, 2.0]", "rectangles[0].size",
     "[2.0, 2.0, 2.0]"),
    ("missing size", "size = [1.0, 1.5]", "", "rectangles[1].size", None),
    ("infinite centre", "center = [8.0, 2.0]", "center = [-inf, 2.0]",
     "rectangles[2].center[0]", "-inf"),
    ("nan rotation", "rotation_deg = 30.0", "rotation_deg = nan", "rectangles[1].rotation_deg",
     "nan"),
    ("string rotation", "rotation_deg = 30.0", 'rotation_deg = "30"',
     "rectangles[1].rotation_deg", "'30'"),
    ("unknown rectangle key", "rotation_deg = 30.0", "rotation = 30.0", "rectangles[1].rotation",
     None),
]  # fmt: skip


def _write(tmp_path: Path, text: str, name: str = "world.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [case[1:] for case in MALFORMED],
    ids=[case[0] for case in MALFORMED],
)
def test_malformed_file_names_file_field_and_value(
    tmp_path: Path, old: str, new: str, field: str, value: str | None
) -> None:
    assert BASE_TOML.count(old) == 1
    text = BASE_TOML.replace(old + "\n", new + "\n" if new else "")
    path = _write(tmp_path, text)
    with pytest.raises(WorldError) as info:
        load_world(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {field}:"), message
    assert info.value.field == field and info.value.origin == str(path)
    if value is not None:
        assert message.endswith(f"got {value}"), message


def test_rectangles_must_be_an_array_of_tables() -> None:
    data = tomllib.loads(BASE_TOML)
    data["rectangles"] = data["rectangles"][0]
    with pytest.raises(WorldError, match=r"^<dict>: rectangles: must be an array of tables"):
        World.from_dict(data)
    with pytest.raises(WorldError, match=r"^<dict>: <top level>: must be a table"):
        World.from_dict([("name", "x")])


def test_unknown_key_lists_allowed_keys() -> None:
    data = tomllib.loads(BASE_TOML)
    data["rectangles"][1]["colour"] = "red"
    with pytest.raises(WorldError, match=r"rectangles\[1\]\.colour: unknown key 'colour'; allowed "
                       r"keys: center, rotation_deg, size"):  # fmt: skip
        World.from_dict(data)


def test_base_world_is_valid_and_tangency_and_bounds_edges_are_valid(tmp_path: Path) -> None:
    world = load_world(_write(tmp_path, BASE_TOML))
    assert len(world.rectangles) == 4 and world.robot_radius == 0.5
    # (5, 3.5) is exactly 0.5 below rectangles[0] (y >= 4): tangency is valid.
    tangent = BASE_TOML.replace("start = [1.0, 1.0]", "start = [5.0, 3.5]")
    assert load_world(_write(tmp_path, tangent, "t.toml")).start == (5.0, 3.5)
    # The centre may lie on the bounds (the disc itself may stick out).
    edge = BASE_TOML.replace("start = [1.0, 1.0]", "start = [0.0, 10.0]")
    assert load_world(_write(tmp_path, edge, "e.toml")).start == (0.0, 10.0)


@pytest.mark.parametrize(
    ("content", "problem"),
    [
        (b'name = "x"\nbounds = [0, 0', "invalid TOML"),
        (b'name = "x"\nname = "y"\n', "invalid TOML"),
        (b'name = "\xff"\n', "not UTF-8 text"),
    ],
    ids=["syntax error", "duplicate key", "not utf-8"],
)
def test_unreadable_file_names_the_file(tmp_path: Path, content: bytes, problem: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    with pytest.raises(WorldError, match=problem) as info:
        load_world(path)
    assert str(info.value).startswith(f"{path}: ")


def test_missing_file_and_directory_name_the_path(tmp_path: Path) -> None:
    with pytest.raises(WorldError, match="no such world file") as info:
        load_world(tmp_path / "nope.toml")
    assert str(tmp_path / "nope.toml") in str(info.value)
    with pytest.raises(WorldError, match="is a directory") as info:
        load_world(tmp_path)
    assert str(tmp_path) in str(info.value)


def test_direct_construction_is_validated_and_normalised() -> None:
    with pytest.raises(WorldError, match=r"<Rectangle>: size\[0\]: must be > 0, got 0"):
        Rectangle(center=(0, 0), size=(0, 1))
    with pytest.raises(WorldError, match=r"<Rectangle>: center\[1\]: must be a number"):
        Rectangle(center=(0, np.bool_(True)), size=(1, 1))
    rect = Rectangle(center=np.array([1, 2]), size=[3, 4], rotation_deg=np.float32(10))
    assert rect == Rectangle((1.0, 2.0), (3.0, 4.0), 10.0)
    assert all(type(v) is float for v in (*rect.center, *rect.size, rect.rotation_deg))
    with pytest.raises(WorldError, match=r"<World>: rectangles\[0\]: must be a Rectangle"):
        World("w", "", (0, 0, 1, 1), 0.1, (0.5, 0.5), (0.6, 0.6), ({"center": [0, 0]},))
    with pytest.raises(WorldError, match=r"<World>: goal: disc of robot_radius 0.1 overlaps"):
        World("w", "", (0, 0, 9, 9), 0.1, (0.5, 0.5), (2.05, 2), (Rectangle((3, 2), (2, 2)),))
    assert isinstance(WorldError("o", "f", "p"), ValueError)
    for err in (WorldError("o", "f", "p"), WorldError("o", "f", "p", [1.5])):
        again = pickle.loads(pickle.dumps(err))  # e.g. raised in a worker process
        assert (str(again), again.field, again.value) == (str(err), err.field, err.value)


def test_obstacles_match_rectangles() -> None:
    world = World.from_dict(tomllib.loads(BASE_TOML))
    obs = world.obstacles
    assert len(obs) == 4 and world.obstacles is obs  # cached
    np.testing.assert_allclose(obs.centers[1], [2.0, 8.0])
    np.testing.assert_allclose(obs.half_sizes[1], [0.5, 0.75])
    np.testing.assert_allclose(obs.rotations[1], math.radians(30.0))
    empty = World("e", "", (0, 0, 1, 1), 0.1, (0.2, 0.2), (0.8, 0.8))
    assert len(empty.obstacles) == 0 and empty.to_dict()["rectangles"] == []
    assert World.from_dict(empty.to_dict()) == empty
    assert load_world_text(empty.to_toml()) == empty
    assert math.isclose(empty.straight_line_length, math.hypot(0.6, 0.6))


def load_world_text(text: str) -> World:
    return World.from_dict(tomllib.loads(text), origin="<text>")


# ---------------------------------------------------------------------------------------------
# Hypothesis: broken mappings never raise anything but WorldError.

_leaf = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.just(10**400)
    | st.floats()
    | st.text(max_size=4)
    | st.binary(max_size=3)
    | st.just(np.float64(2.0))
    | st.just(np.array([1.0, 2.0]))
)
GARBAGE = st.recursive(
    _leaf,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.tuples(inner, inner)
        | st.dictionaries(st.text(max_size=6) | st.integers(), inner, max_size=3)
    ),
    max_leaves=8,
)
NUMBER = st.floats() | st.integers(-20, 20) | st.floats(-1.0, 11.0)
FIELD_KEYS = st.sampled_from(
    ["name", "description", "source", "bounds", "robot_radius", "start", "goal", "rectangles",
     "center", "size", "rotation_deg", "extra"]
)  # fmt: skip


def _slots(obj: Any, out: list[tuple[Any, Any]]) -> list[tuple[Any, Any]]:
    """Every (container, key) position inside nested dicts and lists."""
    if isinstance(obj, dict):
        for key in list(obj):
            out.append((obj, key))
            _slots(obj[key], out)
    elif isinstance(obj, list):
        for i, item in enumerate(obj):
            out.append((obj, i))
            _slots(item, out)
    return out


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_broken_mappings_raise_only_world_error(data: st.DataObject) -> None:
    mapping: Any = tomllib.loads(BASE_TOML)
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        slots = _slots(mapping, [])
        op = data.draw(st.sampled_from(["garbage", "number", "number", "delete", "add"]))
        if not slots or data.draw(st.integers(0, 24), label="root?") == 24:
            mapping = data.draw(GARBAGE, label="root")
            continue
        numbers = [(c, k) for c, k in slots if type(c[k]) in (int, float)]
        if op == "number" and numbers:
            slots = numbers
        container, key = slots[data.draw(st.integers(0, len(slots) - 1), label="slot")]
        if op == "garbage":
            container[key] = data.draw(GARBAGE, label="value")
        elif op == "number":  # plausible types, bad values: reaches the geometric checks
            container[key] = data.draw(NUMBER, label="number")
        elif op == "delete":
            del container[key]
        elif isinstance(container, dict):
            container[data.draw(FIELD_KEYS | GARBAGE.filter(_hashable), label="key")] = data.draw(
                GARBAGE, label="value"
            )
        else:
            container.insert(key, data.draw(GARBAGE, label="value"))
    try:
        world = World.from_dict(mapping, origin="<hyp>")
    except WorldError as exc:
        assert str(exc).startswith("<hyp>: ")
    else:
        assert World.from_dict(world.to_dict()) == world


def _hashable(value: Any) -> bool:
    try:
        hash(value)
    except TypeError:
        return False
    return True


# ---------------------------------------------------------------------------------------------
# Round trips of valid worlds.

COORD = st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False)
SPAN = st.floats(1e-6, 1e9, allow_nan=False, allow_infinity=False)
UNIT = st.floats(0.0, 1.0)


@st.composite
def valid_worlds(draw: st.DrawFn) -> World:
    xmin, ymin = draw(COORD), draw(COORD)
    # Extents and radius above the resolution limit: RESOLUTION x an upper bound of the
    # world's magnitude (|bounds| + the largest rectangle's half diagonal, ~7.1e8).
    least = 1.001 * RESOLUTION * (max(abs(xmin), abs(ymin)) + 3e9)
    width, height = max(draw(SPAN), least), max(draw(SPAN), least)
    bounds = (xmin, ymin, xmin + width, ymin + height)
    point = st.tuples(UNIT, UNIT).map(lambda u: (xmin + u[0] * width, ymin + u[1] * height))
    start, goal = draw(point), draw(point)
    radius = max(draw(st.floats(1e-9, 1e3)), least)
    rects = draw(
        st.lists(
            st.builds(
                Rectangle,
                center=point,
                size=st.tuples(SPAN, SPAN),
                rotation_deg=st.floats(-1e6, 1e6),
            ),
            max_size=5,
        )
    )
    if rects:  # keep only the rectangles clear of start and goal
        d = point_distances(np.array([start, goal]), Obstacles.from_rectangles(rects))
        rects = [r for r, ok in zip(rects, (d >= radius).all(axis=0), strict=True) if ok]
    text = st.text(max_size=30)
    return World(
        name=draw(text.filter(lambda s: s.strip())),
        description=draw(text),
        bounds=bounds,
        robot_radius=radius,
        start=start,
        goal=goal,
        rectangles=tuple(rects),
        source=draw(text),
    )


@settings(max_examples=150, deadline=None)
@given(
    valid_worlds(), st.none() | st.text(st.characters(exclude_categories=["Cc", "Cs"]), max_size=40)
)
def test_valid_worlds_round_trip_through_dict_and_toml(world: World, comment: str | None) -> None:
    assert World.from_dict(world.to_dict()) == world
    assert load_world_text(world.to_toml(comment=comment)) == world


def test_save_and_load_round_trip(tmp_path: Path) -> None:
    world = World.from_dict(tomllib.loads(BASE_TOML))
    weird = World(
        name='quote " backslash \\ tab \t',
        description="line\nbreak \x00 nul \x7f del, unicode é ∑ 🚀",
        bounds=world.bounds,
        robot_radius=world.robot_radius,
        start=world.start,
        goal=world.goal,
        rectangles=world.rectangles,
        source="a 'single' quote",
    )
    for w in (world, weird):
        path = w.save(tmp_path / f"{len(w.name)}.toml", comment="header\n\nsecond line")
        assert load_world(path) == w and load_world(str(path)) == w
        assert path.read_text(encoding="utf-8").startswith("# header\n#\n# second line\n")
    assert load_world(dump_world(world, tmp_path / "d.toml")) == world
    with pytest.raises(ValueError, match="comment: control characters"):
        world.to_toml(comment="bell \x07")


# ---------------------------------------------------------------------------------------------
# The four terrains.

TERRAINS = {  # from the paper (terrain 4's start/goal and radii 2-4 are choices, see README)
    1: ((0.0, 0.0, 100.0, 100.0), (34.0, 10.0), (70.0, 90.0), 0.25),
    2: ((0.0, 0.0, 50.0, 50.0), (1.0, 1.0), (49.0, 49.0), 0.125),
    3: ((0.0, 0.0, 400.0, 400.0), (340.0, 380.0), (10.0, 10.0), 1.0),
    4: ((0.0, 0.0, 20.0, 20.0), (1.0, 1.0), (19.0, 19.0), 0.05),
}


def _path_valid(world: World, path: np.ndarray) -> bool:
    """Exact check: every segment stays >= radius from every rectangle, vertices in bounds."""
    xmin, ymin, xmax, ymax = world.bounds
    inside = bool(np.all((path >= [xmin, ymin]) & (path <= [xmax, ymax])))
    if not world.rectangles:
        return inside
    dist = segment_distances(path[:-1], path[1:], world.obstacles)
    return inside and bool(np.all(dist >= world.robot_radius))


@pytest.mark.parametrize("n", sorted(TERRAINS))
def test_terrain_loads_valid_blocked_and_solvable(n: int) -> None:
    world = load_world(WORLDS / f"terrain{n}.toml")
    bounds, start, goal, radius = TERRAINS[n]
    assert (world.name, world.bounds, world.start, world.goal) == (
        f"terrain{n}",
        bounds,
        start,
        goal,
    )
    assert world.robot_radius == radius
    assert 8 <= len(world.rectangles) <= 30
    assert "reconstructed" in world.description and "Kumar & Sikander" in world.source
    header = (WORLDS / f"terrain{n}.toml").read_text(encoding="utf-8").split("\n\n")[0]
    assert "RECONSTRUCTED" in header and "Taken from the paper" in header
    # No trivial solution: the straight start-goal segment collides.
    seg = segment_distances(np.array([start]), np.array([goal]), world.obstacles)
    assert seg.min() < radius
    # Solvable: the conservative grid search finds a path, which the exact check accepts.
    path = grid_path(world)
    assert path is not None and _path_valid(world, path)
    assert np.array_equal(path[0], start) and np.array_equal(path[-1], goal)


def test_terrain1_hindrances_are_upright_4_by_24() -> None:
    world = load_world(WORLDS / "terrain1.toml")
    assert {(r.size, r.rotation_deg) for r in world.rectangles} == {((4.0, 24.0), 0.0)}


@pytest.mark.parametrize("n", sorted(TERRAINS))
def test_terrain_optimum_agrees_with_grid_path(n: int) -> None:
    """Two independent solvers: the exact optimum lies between the straight line and the
    (valid, conservative) grid path, and its own path passes the exact check."""
    world = load_world(WORLDS / f"terrain{n}.toml")
    best = shortest_path(world)
    grid = grid_path(world)
    assert grid is not None
    assert world.straight_line_length < best.lower <= best.upper <= polyline_length(grid)
    assert _path_valid(world, best.path)
    # The bracket printed in the file's header comment (and worlds/README.md) is this one.
    text = (WORLDS / f"terrain{n}.toml").read_text(encoding="utf-8")
    printed = re.search(r"([0-9.]+) <= L\* <= ([0-9.]+)", text)
    assert printed is not None
    assert abs(float(printed[1]) - best.lower) < 1e-4 and abs(float(printed[2]) - best.upper) < 1e-4
    readme = (WORLDS / "README.md").read_text(encoding="utf-8")
    assert f"| `terrain{n}.toml` |" in readme and f"{printed[1]} .. {printed[2]}" in readme


def test_readme_example_and_messages_are_real() -> None:
    readme = (WORLDS / "README.md").read_text(encoding="utf-8")
    example = readme.split("```toml\n")[1].split("```")[0]
    world = load_world_text(example)
    assert world.name == "example" and len(world.rectangles) == 2
    bad = BASE_TOML.replace("goal = [9.0, 9.0]", "goal = [5.0, 6.4]")
    with pytest.raises(WorldError) as info:
        World.from_dict(tomllib.loads(bad), origin="worlds/bad.toml")
    assert str(info.value) in readme


# ---------------------------------------------------------------------------------------------
# Random worlds.


@pytest.mark.parametrize("kind", KINDS)
def test_random_world_valid_solvable_deterministic(kind: str) -> None:
    worlds = [random_world(seed, n_obstacles=12, kind=kind) for seed in (0, 1)]
    assert random_world(0, n_obstacles=12, kind=kind) == worlds[0]  # same seed, same world
    assert worlds[0] != worlds[1] and worlds[0].rectangles != worlds[1].rectangles
    for world in worlds:
        assert len(world.rectangles) == 12
        assert world.bounds == (0.0, 0.0, 100.0, 100.0) and world.robot_radius == 0.25
        assert world.straight_line_length > 50.0  # start and goal far apart
        assert World.from_dict(world.to_dict()) == world  # re-validates
        path = grid_path(world)
        assert path is not None and _path_valid(world, path)
        assert load_world_text(world.to_toml()) == world


@pytest.mark.parametrize("kind", KINDS)
def test_random_world_other_sizes_counts_and_radius(kind: str) -> None:
    small = random_world(3, size=7.0, n_obstacles=4, kind=kind, robot_radius=0.1)
    assert small.bounds == (0.0, 0.0, 7.0, 7.0) and small.robot_radius == 0.1
    assert len(small.rectangles) == 4 and grid_path(small) is not None
    empty = random_world(5, n_obstacles=0, kind=kind)
    assert empty.rectangles == () and empty.straight_line_length > 50.0
    assert impso_ompl.random_world(2, n_obstacles=3, kind=kind) == random_world(
        2, n_obstacles=3, kind=kind
    )


def test_clutter_has_some_rotated_boxes() -> None:
    rotations = [r.rotation_deg for r in random_world(0, n_obstacles=30, kind="clutter").rectangles]
    assert any(a != 0.0 for a in rotations) and any(a == 0.0 for a in rotations)


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"seed": -1}, "seed: must be an integer >= 0, got -1"),
        ({"seed": 1.5}, "seed: must be an integer >= 0, got 1.5"),
        ({"n_obstacles": -1}, "n_obstacles: must be an integer >= 0, got -1"),
        ({"n_obstacles": True}, "n_obstacles: must be an integer >= 0, got True"),
        ({"size": 0.0}, "size: must be a finite number > 0, got 0.0"),
        ({"size": math.inf}, "size: must be a finite number > 0, got inf"),
        ({"kind": "spiral"}, "kind: must be one of clutter, corridor, maze-like, got 'spiral'"),
        ({"robot_radius": 0.0}, "robot_radius: must be a finite number > 0, got 0.0"),
        ({"robot_radius": 3.0}, "robot_radius: must be <= size / 40 = 2.5, got 3.0"),
        ({"kind": "maze-like", "n_obstacles": 5000}, "n_obstacles: 5000 walls"),
    ],
)
def test_random_world_bad_arguments(kwargs: dict[str, Any], named: str) -> None:
    args = {"seed": 0, **kwargs}
    with pytest.raises(ValueError) as info:
        random_world(**args)
    assert str(info.value).startswith(named)


def test_grid_path_is_conservative_and_reports_no_path() -> None:
    # A wall across the map leaving a 0.9-wide slit: passable for radius 0.25 but the grid
    # (cells 0.25, so a free cell needs 0.25 + 0.177 clearance) may only find it when fine.
    wall = (Rectangle((5.0, 2.0), (1.0, 4.0)), Rectangle((5.0, 7.45), (1.0, 5.1)))
    world = World("slit", "", (0, 0, 10, 10), 0.25, (1.0, 1.0), (9.0, 9.0), wall)
    coarse, fine = grid_path(world, cell=0.25), grid_path(world, cell=0.05)
    assert coarse is None
    assert fine is not None and _path_valid(world, fine)
    closed = World("closed", "", (0, 0, 10, 10), 0.25, (1.0, 1.0), (9.0, 9.0),
                   (Rectangle((5.0, 5.0), (1.0, 10.0)),))  # fmt: skip
    assert grid_path(closed, cell=0.05) is None
    free, xs, ys = free_cells(closed, cell=0.5)
    assert free.shape == (20, 20) and xs[0] == 0.25 and ys[-1] == 9.75
    # Columns 9 and 10 (x in [4.5, 5.5]) are the wall; the centres of columns 8 and 11 are
    # 0.25 from it, less than 0.25 + half the cell diagonal (0.354): blocked; 7 and 12 free.
    assert not free[8:12].any() and free[:8].all() and free[12:].all()
    with pytest.raises(ValueError, match="cell: must be a finite number > 0"):
        grid_path(closed, cell=0.0)


# ---------------------------------------------------------------------------------------------
# compare.make_worlds


def test_make_worlds_writes_files_that_read_back(tmp_path: Path) -> None:
    from compare.make_worlds import main

    out = tmp_path / "w"
    assert main(["--kind", "maze-like", "--count", "2", "--seed", "4", "--n-obstacles", "9",
                 "--out", str(out)]) == 0  # fmt: skip
    files = sorted(out.glob("*.toml"))
    assert [f.name for f in files] == ["maze-like-0004.toml", "maze-like-0005.toml"]
    for seed, file in zip((4, 5), files, strict=True):
        assert load_world(file) == random_world(seed, n_obstacles=9, kind="maze-like")
        assert f"--seed {seed} " in file.read_text(encoding="utf-8").splitlines()[1]
    proc = subprocess.run(
        [sys.executable, "-m", "compare.make_worlds", "--kind", "corridor", "--count", "1",
         "--seed", "0", "--out", str(out)],
        cwd=ROOT, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert load_world(proc.stdout.strip()) == random_world(0, kind="corridor")
    with pytest.raises(SystemExit):
        main(["--count", "-1", "--out", str(out)])
