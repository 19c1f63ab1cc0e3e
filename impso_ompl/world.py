"""Worlds: a bounded 2-D workspace, a disc robot, a start, a goal and rectangle obstacles.

A world is two frozen dataclasses, :class:`World` and :class:`Rectangle`, read from and
written to TOML (schema in ``worlds/README.md``). Every way in (the constructors,
:meth:`World.from_dict`, :func:`load_world`) validates and raises :class:`WorldError`, whose
message names the origin (file path or ``"<dict>"``), the field (``rectangles[3].size[1]``)
and the offending value.

Validity rules (the same as the collision checkers'): a state is valid when the disc centre
lies inside the closed bounds and the disc overlaps no rectangle, i.e. its centre is at
distance >= ``robot_radius`` from every rectangle (tangency is valid). Start and goal must be
valid states. The disc itself need not fit inside the bounds; only its centre is bounded.
Rectangles may overlap each other and may extend beyond the bounds.

Lengths are world units (metres); ``rotation_deg`` is degrees, counter-clockwise about the
rectangle's centre.

A world may also come from a ROS occupancy-grid map (:mod:`impso_ompl.maps`; in TOML the
``map = "x.yaml"`` form). Such a world holds the rectangles that cover the map's blocked cells
and a ``source`` naming the map file; :meth:`World.to_dict` and :meth:`World.save` write those
rectangles (a self-contained file that loads back as an equal world), not the map reference.
"""

from __future__ import annotations

import math
import numbers
import os
import reprlib
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from impso_ompl.geometry import Obstacles, point_distances
from impso_ompl.limits import MAX_COORDINATE, MIN_EXTENT, MIN_LENGTH, RESOLUTION

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "Rectangle",
    "World",
    "WorldError",
    "dump_world",
    "load_world",
]

WORLD_KEYS_REQUIRED = ("name", "description", "bounds", "robot_radius", "start", "goal")
WORLD_KEYS_OPTIONAL = ("source", "rectangles")
RECTANGLE_KEYS_REQUIRED = ("center", "size")
RECTANGLE_KEYS_OPTIONAL = ("rotation_deg",)

_NO_VALUE = object()
_REPR = reprlib.Repr()
_REPR.maxstring = 80
_REPR.maxother = 80
_REPR.maxlong = 40
_REPR.maxlevel = 3


def _short_repr(value: Any) -> str:
    """A bounded ``repr`` that never raises (broken ``__repr__`` methods included)."""
    try:
        return _REPR.repr(value)
    except Exception:  # an error message must not itself fail
        return f"<unrepresentable {type(value).__name__}>"


class WorldError(ValueError):
    """A world description is malformed or describes an impossible problem.

    Attributes:
        origin: where the description came from (a file path, ``"<dict>"``, ``"<World>"``).
        field: the field path, e.g. ``"rectangles[3].size[1]"`` (``""`` for the whole file).
        problem: what is wrong, in words.
        value: the offending value (absent for e.g. a missing file).
    """

    def __init__(self, origin: str, field: str, problem: str, value: Any = _NO_VALUE) -> None:
        self.origin = origin
        self.field = field
        self.problem = problem
        self.value = None if value is _NO_VALUE else value
        self._has_value = value is not _NO_VALUE
        where = f"{origin}: {field}" if field else origin
        message = f"{where}: {problem}"
        if self._has_value:
            message += f", got {_short_repr(value)}"
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:  # picklable across processes
        args = (self.origin, self.field, self.problem)
        return type(self), (*args, self.value) if self._has_value else args


# ---------------------------------------------------------------------------------------------
# Field parsers: each returns the normalised value or raises WorldError naming ``path``.


def _number(value: Any, path: str, origin: str) -> float:
    """A finite real number (int or float; not bool) as ``float``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise WorldError(origin, path, "must be a number (int or float, not bool)", value)
    try:
        x = float(value)
    except Exception:  # e.g. OverflowError for an int beyond float range
        raise WorldError(origin, path, "must be a finite number", value) from None
    if not math.isfinite(x):
        raise WorldError(origin, path, "must be finite", value)
    return x


#: Why the magnitudes are limited, for the error messages (limits.py has the measurements).
_WHY_MAX = "products of three coordinates overflow beyond"
_WHY_MIN = "products of three lengths underflow below"


def _coordinate(value: Any, path: str, origin: str) -> float:
    """A finite number of magnitude at most :data:`~impso_ompl.limits.MAX_COORDINATE`."""
    x = _number(value, path, origin)
    if abs(x) > MAX_COORDINATE:
        problem = f"|coordinate| must be at most {MAX_COORDINATE:g} ({_WHY_MAX})"
        raise WorldError(origin, path, problem, value)
    return x


def _positive(value: Any, path: str, origin: str) -> float:
    """A length: a number in [MIN_LENGTH, MAX_COORDINATE] (``> 0`` named first)."""
    x = _number(value, path, origin)
    if x <= 0.0:
        raise WorldError(origin, path, "must be > 0", value)
    if x > MAX_COORDINATE:
        raise WorldError(origin, path, f"must be at most {MAX_COORDINATE:g} ({_WHY_MAX})", value)
    if x < MIN_LENGTH:
        raise WorldError(origin, path, f"must be at least {MIN_LENGTH:g} ({_WHY_MIN})", value)
    return x


def _check_reach(center: Sequence[float], size: Sequence[float], path: str, origin: str) -> None:
    """A rectangle's corners stay within :data:`~impso_ompl.limits.MAX_COORDINATE`."""
    reach = max(abs(center[0]), abs(center[1])) + 0.5 * math.hypot(size[0], size[1])
    if reach > MAX_COORDINATE:
        problem = (
            f"corners reach |coordinate| {reach:.3g} (|centre| + half diagonal), beyond "
            f"{MAX_COORDINATE:g} ({_WHY_MAX})"
        )
        raise WorldError(origin, path, problem, {"center": list(center), "size": list(size)})


def _vector(
    value: Any, path: str, origin: str, names: Sequence[str], *, positive: bool = False
) -> tuple[float, ...]:
    """A list of ``len(names)`` coordinates (lengths if ``positive``) as a float tuple."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    layout = "[" + ", ".join(names) + "]"
    if not isinstance(value, (list, tuple)):
        raise WorldError(origin, path, f"must be a list of {len(names)} numbers {layout}", value)
    if len(value) != len(names):
        problem = f"must have exactly {len(names)} numbers {layout}, not {len(value)}"
        raise WorldError(origin, path, problem, value)
    parse = _positive if positive else _coordinate
    return tuple(parse(v, f"{path}[{i}]", origin) for i, v in enumerate(value))


def _string(value: Any, path: str, origin: str, *, nonempty: bool = False) -> str:
    if not isinstance(value, str):
        raise WorldError(origin, path, "must be a string", value)
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise WorldError(
            origin, path, "must be valid Unicode text (no lone surrogates)", value
        ) from None
    if nonempty and not value.strip():
        raise WorldError(origin, path, "must be a non-empty string", value)
    return value


def _check_keys(
    mapping: Mapping[Any, Any],
    path: str,
    origin: str,
    required: Sequence[str],
    optional: Sequence[str],
) -> None:
    """Reject unknown keys (listing the allowed ones) and missing required keys."""
    allowed = (*required, *optional)
    for key in mapping:
        if key not in allowed:  # non-string keys are unknown too
            if isinstance(key, str) and key.isidentifier():
                field = f"{path}.{key}" if path else key
            else:
                field = path or "<top level>"
            raise WorldError(
                origin,
                field,
                f"unknown key {_short_repr(key)}; allowed keys: {', '.join(sorted(allowed))}",
            )
    for key in required:
        if key not in mapping:
            raise WorldError(origin, f"{path}.{key}" if path else key, "missing required key")


def _rectangles_tuple(value: Any, path: str, origin: str) -> tuple[Rectangle, ...]:
    if not isinstance(value, (list, tuple)):
        raise WorldError(origin, path, "must be a list of Rectangle objects", value)
    for i, rect in enumerate(value):
        if not isinstance(rect, Rectangle):
            raise WorldError(origin, f"{path}[{i}]", "must be a Rectangle", rect)
    return tuple(value)


def _check_problem(
    bounds: tuple[float, ...],
    robot_radius: float,
    start: tuple[float, ...],
    goal: tuple[float, ...],
    rectangles: Sequence[Rectangle],
    origin: str,
) -> None:
    """Non-empty bounds, extents and radius above resolution; start and goal centres inside
    the closed bounds and collision-free."""
    xmin, ymin, xmax, ymax = bounds
    if not (xmin < xmax and ymin < ymax):
        raise WorldError(
            origin,
            "bounds",
            "must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax",
            list(bounds),
        )
    obs = Obstacles.from_rectangles(rectangles) if rectangles else None
    _check_resolution(bounds, robot_radius, obs, origin)
    points = {"start": start, "goal": goal}
    for name, (x, y) in points.items():
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            raise WorldError(
                origin, name, f"centre must lie inside bounds {list(bounds)}", list((x, y))
            )
    if obs is None:
        return
    dist = point_distances(np.array([start, goal]), obs)
    hit = ~(dist >= robot_radius)  # (2, M); NaN counts as a collision
    for row, name in enumerate(points):
        if hit[row].any():
            i = int(np.argmax(hit[row]))
            raise WorldError(
                origin,
                name,
                f"disc of robot_radius {robot_radius!r} overlaps rectangles[{i}] "
                f"(distance {float(dist[row, i])!r} < robot_radius)",
                list(points[name]),
            )


def _check_resolution(
    bounds: tuple[float, ...], robot_radius: float, obs: Obstacles | None, origin: str
) -> None:
    """The bounds' larger extent at least :data:`~impso_ompl.limits.MIN_EXTENT`; both extents
    and the radius resolved at the world's magnitude: at least
    :data:`~impso_ompl.limits.RESOLUTION` times the largest coordinate or rectangle reach
    (``limits.world_magnitude``)."""
    magnitude = max(max(abs(v) for v in bounds), robot_radius)
    if obs is not None:
        reach = np.abs(obs.centers).max(axis=1) + np.hypot(*obs.half_sizes.T)
        magnitude = max(magnitude, float(reach.max()))
    least = RESOLUTION * magnitude
    shown = f"{least:.9g}"  # short, unless that hides why a value just below it is rejected
    if float(shown) <= min(robot_radius, bounds[2] - bounds[0], bounds[3] - bounds[1]):
        shown = repr(least)
    why = (
        f"below floating-point resolution for coordinates of magnitude {magnitude:.3g} (the "
        f"largest |bound| or rectangle reach): must be at least {RESOLUTION:g} x that, {shown}"
    )
    extents = (bounds[2] - bounds[0], bounds[3] - bounds[1])
    if max(extents) < MIN_EXTENT:
        problem = (
            f"larger extent {max(extents)!r} must be at least {MIN_EXTENT:g} (OMPL's state "
            f"space needs 1 % of its diagonal to exceed machine epsilon, 2.2e-16)"
        )
        raise WorldError(origin, "bounds", problem, list(bounds))
    for extent, name in zip(extents, ("xmax - xmin", "ymax - ymin"), strict=True):
        if extent < least:
            raise WorldError(origin, "bounds", f"extent {extent!r} ({name}) is {why}", list(bounds))
    if robot_radius < least:
        raise WorldError(origin, "robot_radius", f"is {why}", robot_radius)


# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Rectangle:
    """A filled rectangle obstacle.

    Attributes:
        center: (x, y) centre, world units.
        size: (width, height), full side lengths before rotation, world units, both > 0.
        rotation_deg: counter-clockwise rotation about the centre, degrees (finite).
    """

    center: tuple[float, float]
    size: tuple[float, float]
    rotation_deg: float = 0.0

    def __post_init__(self) -> None:
        origin = "<Rectangle>"
        object.__setattr__(self, "center", _vector(self.center, "center", origin, ("x", "y")))
        object.__setattr__(
            self, "size", _vector(self.size, "size", origin, ("w", "h"), positive=True)
        )
        object.__setattr__(self, "rotation_deg", _number(self.rotation_deg, "rotation_deg", origin))
        _check_reach(self.center, self.size, "center", origin)

    @classmethod
    def from_dict(
        cls, mapping: Any, *, origin: str = "<dict>", path: str = "rectangle"
    ) -> Rectangle:
        """Parse ``{"center": [x, y], "size": [w, h], "rotation_deg": a}`` (angle optional)."""
        if not isinstance(mapping, Mapping):
            raise WorldError(origin, path, "must be a table {center, size, rotation_deg}", mapping)
        _check_keys(mapping, path, origin, RECTANGLE_KEYS_REQUIRED, RECTANGLE_KEYS_OPTIONAL)
        center = _vector(mapping["center"], f"{path}.center", origin, ("x", "y"))
        size = _vector(mapping["size"], f"{path}.size", origin, ("w", "h"), positive=True)
        _check_reach(center, size, path, origin)
        return cls(
            center=center,
            size=size,
            rotation_deg=_number(mapping.get("rotation_deg", 0.0), f"{path}.rotation_deg", origin),
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-ready mapping; ``Rectangle.from_dict(r.to_dict()) == r``."""
        return {
            "center": list(self.center),
            "size": list(self.size),
            "rotation_deg": self.rotation_deg,
        }


@dataclass(frozen=True)
class World:
    """A planning problem for a disc robot among rectangles.

    Attributes:
        name: short identifier (non-empty).
        description: free text.
        bounds: (xmin, ymin, xmax, ymax) of the workspace; the disc centre stays inside.
        robot_radius: disc radius (> 0), world units.
        start, goal: (x, y) disc centres; valid states.
        rectangles: the obstacles (possibly none, possibly overlapping).
        source: where the world comes from (paper, generator call, ...), free text.
    """

    name: str
    description: str
    bounds: tuple[float, float, float, float]
    robot_radius: float
    start: tuple[float, float]
    goal: tuple[float, float]
    rectangles: tuple[Rectangle, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        origin = "<World>"
        values = {
            "name": _string(self.name, "name", origin, nonempty=True),
            "description": _string(self.description, "description", origin),
            "source": _string(self.source, "source", origin),
            "bounds": _vector(self.bounds, "bounds", origin, ("xmin", "ymin", "xmax", "ymax")),
            "robot_radius": _positive(self.robot_radius, "robot_radius", origin),
            "start": _vector(self.start, "start", origin, ("x", "y")),
            "goal": _vector(self.goal, "goal", origin, ("x", "y")),
            "rectangles": _rectangles_tuple(self.rectangles, "rectangles", origin),
        }
        for key, value in values.items():
            object.__setattr__(self, key, value)
        _check_problem(
            self.bounds, self.robot_radius, self.start, self.goal, self.rectangles, origin
        )

    @classmethod
    def from_dict(
        cls,
        mapping: Any,
        *,
        origin: str = "<dict>",
        base_dir: str | os.PathLike[str] | None = None,
    ) -> World:
        """Validate a mapping shaped like the TOML schema and build the world.

        Either form of the schema: rectangles and bounds, or a ``map`` key naming a ROS map
        YAML file (relative to ``base_dir``, default the current directory), read by
        :func:`impso_ompl.maps.world_from_map_table`.

        Raises:
            WorldError: naming ``origin``, the field path and the bad value, for any
                malformed input (never another exception type).
        """
        if not isinstance(mapping, Mapping):
            raise WorldError(origin, "<top level>", "must be a table (mapping)", mapping)
        if "map" in mapping:
            from impso_ompl.maps import world_from_map_table  # lazy: maps imports this module

            return world_from_map_table(mapping, origin=origin, base_dir=base_dir)
        _check_keys(mapping, "", origin, WORLD_KEYS_REQUIRED, WORLD_KEYS_OPTIONAL)
        raw_rects = mapping.get("rectangles", [])
        if not isinstance(raw_rects, (list, tuple)):
            raise WorldError(origin, "rectangles", "must be an array of tables", raw_rects)
        rectangles = tuple(
            Rectangle.from_dict(r, origin=origin, path=f"rectangles[{i}]")
            for i, r in enumerate(raw_rects)
        )
        fields: dict[str, Any] = {
            "name": _string(mapping["name"], "name", origin, nonempty=True),
            "description": _string(mapping["description"], "description", origin),
            "source": _string(mapping.get("source", ""), "source", origin),
            "bounds": _vector(
                mapping["bounds"], "bounds", origin, ("xmin", "ymin", "xmax", "ymax")
            ),
            "robot_radius": _positive(mapping["robot_radius"], "robot_radius", origin),
            "start": _vector(mapping["start"], "start", origin, ("x", "y")),
            "goal": _vector(mapping["goal"], "goal", origin, ("x", "y")),
        }
        _check_problem(
            fields["bounds"],
            fields["robot_radius"],
            fields["start"],
            fields["goal"],
            rectangles,
            origin,
        )
        return cls(rectangles=rectangles, **fields)

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-ready mapping; ``World.from_dict(w.to_dict()) == w``."""
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "bounds": list(self.bounds),
            "robot_radius": self.robot_radius,
            "start": list(self.start),
            "goal": list(self.goal),
            "rectangles": [r.to_dict() for r in self.rectangles],
        }

    @cached_property
    def obstacles(self) -> Obstacles:
        """The rectangles as arrays (``geometry.Obstacles``, M = ``len(rectangles)``)."""
        if not self.rectangles:
            return Obstacles.empty()
        return Obstacles.from_rectangles(self.rectangles)

    @property
    def straight_line_length(self) -> float:
        """Euclidean start-goal distance (a lower bound on any path length)."""
        return math.dist(self.start, self.goal)

    def to_toml(self, *, comment: str | None = None) -> str:
        """The world as TOML text (``comment`` lines, if any, go first as ``#`` lines)."""
        return _world_to_toml(self, comment)

    def save(self, path: str | os.PathLike[str], *, comment: str | None = None) -> Path:
        """Write the world as TOML to ``path`` (UTF-8); ``load_world(path) == self``."""
        return dump_world(self, path, comment=comment)


# ---------------------------------------------------------------------------------------------
# TOML reading and writing.


def load_world(path: str | os.PathLike[str]) -> World:
    """Read and validate a TOML world file (rectangles, or a ``map`` relative to the file).

    Raises:
        WorldError: naming the file for a missing file, a directory, unreadable or non-UTF-8
            content, a TOML syntax error, or any schema violation.
    """
    if not os.fspath(path):  # Path("") is ".", the current directory
        raise WorldError("''", "", "no world file given (the path is empty)")
    file = Path(path)
    origin = str(file)
    try:
        with file.open("rb") as stream:
            data = tomllib.load(stream)
    except FileNotFoundError:
        raise WorldError(origin, "", "no such world file") from None
    except IsADirectoryError:
        raise WorldError(origin, "", "is a directory, not a world file") from None
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(origin, "", f"invalid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise WorldError(origin, "", f"not UTF-8 text: {exc}") from None
    except OSError as exc:
        raise WorldError(origin, "", f"cannot read: {exc.strerror or exc}") from None
    return World.from_dict(data, origin=origin, base_dir=file.parent)


def dump_world(world: World, path: str | os.PathLike[str], *, comment: str | None = None) -> Path:
    """Write ``world`` as TOML to ``path`` and return the path."""
    file = Path(path)
    file.write_text(_world_to_toml(world, comment), encoding="utf-8", newline="\n")
    return file


_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _toml_string(text: str) -> str:
    """A TOML basic string; control characters are escaped."""
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value: Any) -> str:
    """TOML text for the value types a world uses: str, finite float, int, list."""
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write a non-finite float {value!r} to a world file")
        return repr(value)  # shortest repr: round-trips exactly, valid TOML float syntax
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} to TOML")


def _comment_lines(comment: str | None) -> list[str]:
    if comment is None:
        return []
    lines = comment.splitlines() or [""]
    for line in lines:
        if any((ord(ch) < 0x20 and ch != "\t") or ord(ch) == 0x7F for ch in line):
            raise ValueError(f"comment: control characters are not allowed, got {line!r}")
    return [f"# {line}".rstrip() for line in lines]


def _world_to_toml(world: World, comment: str | None) -> str:
    data = world.to_dict()
    rects = data.pop("rectangles")
    lines = _comment_lines(comment)
    if lines:
        lines.append("")
    lines += [f"{key} = {_toml_value(value)}" for key, value in data.items()]
    if not rects:
        lines.append("rectangles = []")
    for i, rect in enumerate(rects):
        lines += ["", f"[[rectangles]]  # {i}"]
        lines += [f"{key} = {_toml_value(value)}" for key, value in rect.items()]
    return "\n".join(lines) + "\n"
