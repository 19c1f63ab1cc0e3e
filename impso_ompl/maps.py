"""Occupancy-grid maps (ROS ``map_server`` / Nav2: a YAML file plus an image) as worlds.

:func:`load_map` reads a map the way ``map_server`` does, classifies every cell as free or
blocked the way Nav2's costmap does, covers the blocked cells exactly with few axis-aligned
rectangles (:func:`decompose`) and returns a :class:`~impso_ompl.world.World`. A TOML world may
reference a map instead of listing rectangles (``map = "warehouse.yaml"``, see
``worlds/README.md``); :func:`world_from_map_table` reads that form for ``load_world``.

Sources read (line numbers at the commits named):

* Nav2 ``nav2_map_server/src/map_io.cpp``, ros-navigation/navigation2 ``main`` at a3a97043
  (the same code is on ``jazzy`` and ``kilted``; it came with #5071, April 2025):
  ``loadMapYaml`` (l. 151-206) and ``loadMapFromFile`` (l. 208-347).
* The same file on the ``humble`` branch (3c3db59d; Foxy .. Iron too), l. 145-289.
* ROS 1 ``map_server/src/image_loader.cpp`` (l. 105-158) and ``main.cpp`` (l. 189-283),
  ros-planning/navigation ``noetic-devel`` at 9ad64419; ``map_saver.cpp`` l. 77-82, 115.
* Nav2 ``nav2_costmap_2d/plugins/static_layer.cpp`` ``interpretValue`` (l. 282-299).

YAML keys (all three): ``image``, ``resolution``, ``origin`` (3 numbers), ``negate`` (0/1 or
a bool), ``occupied_thresh`` and ``free_thresh`` are required; ``mode`` is optional and
defaults to ``trinary`` (Nav2 lower-cases it). Other keys are ignored, as ``map_server`` does.
``image`` is relative to the YAML file's directory unless absolute. This module also refuses
what ``map_server`` silently accepts: a resolution <= 0, thresholds outside [0, 1], and
``free_thresh >= occupied_thresh`` (the check Nav2's ``checkSaveParameters`` makes, l. 431).

Pixel -> occupancy value (``nav_msgs/OccupancyGrid``: -1 unknown, 0..100), per ``convention``:

``"nav2"`` (Jazzy and later, the default)
    grey = the image converted to greyscale by GraphicsMagick (Rec. 601 luma,
    ``(306 R + 601 G + 117 B) >> 10``, ``magick/colorspace.h``; a grey image is its own grey),
    ``n = grey / 255`` in float32, ``n = 1 - n`` unless ``negate``; the thresholds are cast to
    float32 (Eigen's scalar comparison). ``trinary``/``scale``: occupied (100) if
    ``n >= occupied_thresh``, free (0) if ``n <= free_thresh``, else unknown; ``scale`` gives
    the in-between cells ``round((n - free) / (occupied - free) * 100)`` (half away from 0);
    then every pixel with alpha < 255 is unknown. ``raw``: grey itself if 0..100, else unknown
    (``negate`` and alpha ignored).
``"humble"`` (Nav2 Foxy .. Humble)
    shade = mean of R, G, B and, in ``trinary`` mode only and if the image has alpha, the
    opacity A (255 = opaque): ``(sum of 16-bit quanta / n) / 65535`` (GraphicsMagick Q16),
    ``occ = shade if negate else 1 - shade``. Strict tests: occupied if
    ``occ > occupied_thresh``, free if ``occ < free_thresh``, else unknown (``trinary``) or
    ``rint((occ - free) / (occupied - free) * 100)`` (``scale``, where any alpha < 255 is
    unknown). ``raw``: ``round(255 shade)`` (of R, G, B) if 0..100, else unknown.
``"ros1"`` (ROS 1 ``map_server``)
    avg = mean of the pixel's bytes as SDL loads them (grey: 1 byte; grey+alpha and RGBA: 4;
    RGB: 3), alpha included in ``trinary`` mode, excluded in ``scale``/``raw``;
    ``avg = 255 - avg`` if ``negate``; ``occ = (255 - avg) / 255``; strict tests as
    ``humble``; ``scale`` in-between: unknown if the last byte is 0 (the alpha, or for RGB the
    blue byte: ROS 1's own quirk), else ``uint8(1 + 98 ratio)``; ``raw``: ``uint8(avg)``
    stored as int8 (128..255 wrap to negative values). Palette and 1-bit images are refused
    (SDL hands ROS 1 their palette indices, not their colours).

Cell -> free or blocked: Nav2's static layer (``trinary_costmap``, ``lethal_cost_threshold``
100): value -1 is unknown; any other value whose unsigned byte is >= 100 is lethal
(blocked); the rest (0..99) is free. Unknown cells are blocked with ``unknown="occupied"``
(the default) and free with ``unknown="free"``.

Why PGM 205 is unknown: ``map_saver`` writes trinary maps as 254 (free), 0 (occupied) and 205
(unknown) with ``occupied_thresh: 0.65`` and ``free_thresh: 0.196`` (ROS 1 ``map_saver.cpp``;
Nav2 ``map_io.cpp`` l. 544-550 and, since #5278, the fixed thresholds of l. 616-617). 205 gives
``occ = 1 - 205/255 = 0.19608``: above 0.196 and below 0.65, so unknown; 254 gives 0.0039
(free), 0 gives 1 (occupied). A YAML with ``free_thresh: 0.25`` (Nav2's ``depot.yaml``)
makes the same 205 pixels free.

Rectangles: :func:`impso_ompl.grid_cover.decompose` covers the blocked cells exactly (row or
column runs merged, a greedy cover by maximal rectangles, or a partition largest rectangle
first: whichever the fewest lines cross, the rectangles grown by the robot's radius); a start
or goal is valid exactly when the resulting :class:`World` says so (its rectangle distances),
and an invalid one is reported by the blocked cell it touches.

Geometry: image row 0 is the top of the map. Cell (row r, col c) of an H x W image covers
``x in [ox + c res, ox + (c + 1) res]``, ``y in [oy + (H - 1 - r) res, oy + (H - r) res]`` in
the map frame, whose origin ``(ox, oy)`` is the lower-left corner of the lower-left cell. The
world's bounds are the map's extent. A non-zero yaw rotates the grid counter-clockwise about
``(ox, oy)`` (the OccupancyGrid origin pose): the rectangles are rotated with it, the bounds
become the axis-aligned box around the rotated map, and four rotated "frame" rectangles
outside the map (each ``robot_radius`` beyond an edge) fill the corners of that box, so that
the disc centre stays on the map exactly as the bounds keep it there for yaw 0. (Nav2's
costmap ignores the yaw; ``map_server`` publishes it.)
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from impso_ompl.geometry import Obstacles, point_distances
from impso_ompl.grid_cover import decompose, rasterise
from impso_ompl.world import Rectangle, World, WorldError

__all__ = [
    "CONVENTIONS",
    "MODES",
    "UNKNOWN_POLICIES",
    "MapInfo",
    "OccupancyMap",
    "blocked_cells",
    "decompose",
    "load_map",
    "occupancy_values",
    "rasterise",
    "read_map",
    "read_map_yaml",
    "world_from_map_table",
]

CONVENTIONS = ("nav2", "humble", "ros1")
MODES = ("trinary", "scale", "raw")
UNKNOWN_POLICIES = ("occupied", "free")

OCC_UNKNOWN = -1
OCC_FREE = 0
OCC_OCCUPIED = 100
LETHAL = 100  # Nav2 static layer: lethal_cost_threshold

YAML_KEYS_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
TOML_KEYS_REQUIRED = ("map", "robot_radius", "start", "goal")
TOML_KEYS_OPTIONAL = ("name", "description", "unknown", "convention")

BoolArray = NDArray[np.bool_]
Int8Array = NDArray[np.int8]
UInt8Array = NDArray[np.uint8]
ArrayLike8 = Any  # array-like; each use documents its shape and dtype


# ---------------------------------------------------------------------------------------------
# The YAML file.


@dataclass(frozen=True)
class MapInfo:
    """A map's YAML metadata, validated.

    Attributes:
        yaml: the YAML file's path.
        image: the image path (resolved against the YAML's directory).
        resolution: cell side, metres (> 0).
        origin: (x, y, yaw) of the lower-left corner of the lower-left cell; yaw in radians.
        negate: whether white means occupied.
        occupied_thresh, free_thresh: in [0, 1], ``free_thresh < occupied_thresh``.
        mode: ``"trinary"``, ``"scale"`` or ``"raw"``.
    """

    yaml: Path
    image: Path
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str = "trinary"


def _yaml_number(value: Any, field: str, origin: str) -> float:
    """A finite number; a numeric string too (yaml-cpp's ``as<double>`` reads ``5e-2``, which
    YAML 1.1, and so PyYAML, leaves a string)."""
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise WorldError(origin, field, "must be a number", value) from None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise WorldError(origin, field, "must be a number", value)
    x = float(value)
    if not math.isfinite(x):
        raise WorldError(origin, field, "must be finite", value)
    return x


def _read_yaml_mapping(file: Path) -> dict[str, Any]:
    import yaml

    origin = str(file)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WorldError(origin, "", "no such map YAML file") from None
    except IsADirectoryError:
        raise WorldError(origin, "", "is a directory, not a map YAML file") from None
    except UnicodeDecodeError as exc:
        raise WorldError(origin, "", f"not UTF-8 text: {exc}") from None
    except OSError as exc:
        raise WorldError(origin, "", f"cannot read: {exc.strerror or exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        problem = " ".join(f"invalid YAML: {exc}".split())
        raise WorldError(origin, "", problem) from None
    if not isinstance(data, dict):
        raise WorldError(origin, "<top level>", "must be a YAML mapping of map keys", data)
    for key in YAML_KEYS_REQUIRED:
        if key not in data:
            raise WorldError(origin, key, "missing required key")
    return data


def read_map_yaml(path: str | os.PathLike[str]) -> MapInfo:
    """Read and validate a ``map_server`` YAML file (keys and defaults: module docstring).

    Raises:
        WorldError: naming the YAML file, the key and the bad value.
    """
    file = Path(path)
    origin = str(file)
    data = _read_yaml_mapping(file)
    image = data["image"]
    if not isinstance(image, str) or not image.strip():
        raise WorldError(origin, "image", "must be a non-empty file name", image)
    resolution = _yaml_number(data["resolution"], "resolution", origin)
    if resolution <= 0.0:
        raise WorldError(origin, "resolution", "must be > 0 (metres per cell)", data["resolution"])
    raw_origin = data["origin"]
    if not isinstance(raw_origin, list) or len(raw_origin) != 3:
        raise WorldError(origin, "origin", "must be a list of 3 numbers [x, y, yaw]", raw_origin)
    xyz = tuple(_yaml_number(v, f"origin[{i}]", origin) for i, v in enumerate(raw_origin))
    negate = data["negate"]
    if negate not in (0, 1) or not isinstance(negate, (int, bool)):
        raise WorldError(origin, "negate", "must be 0, 1, true or false", negate)
    thresholds = {}
    for key in ("occupied_thresh", "free_thresh"):
        t = _yaml_number(data[key], key, origin)
        if not 0.0 <= t <= 1.0:
            raise WorldError(origin, key, "must lie in [0, 1]", data[key])
        thresholds[key] = t
    if not thresholds["free_thresh"] < thresholds["occupied_thresh"]:
        raise WorldError(
            origin,
            "free_thresh",
            f"must be smaller than occupied_thresh ({thresholds['occupied_thresh']!r})",
            data["free_thresh"],
        )
    mode = data.get("mode", "trinary")
    if not isinstance(mode, str) or mode.lower() not in MODES:
        raise WorldError(origin, "mode", f"must be one of {', '.join(MODES)}", mode)
    return MapInfo(
        yaml=file,
        image=file.parent / image,
        resolution=resolution,
        origin=(xyz[0], xyz[1], xyz[2]),
        negate=bool(negate),
        mode=mode.lower(),
        **thresholds,
    )


# ---------------------------------------------------------------------------------------------
# The image.

_PALETTE_MODES = ("P", "PA", "1")


def _read_image(info: MapInfo, convention: str) -> tuple[UInt8Array, bool]:
    """(H, W, C) uint8 channels (C = 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA) and whether the
    last channel is alpha. Row 0 is the image's top row."""
    from PIL import Image, UnidentifiedImageError

    origin, value = str(info.yaml), str(info.image)
    try:
        with warnings.catch_warnings(), Image.open(info.image) as img:
            # Maps are large images by nature: no DecompressionBombWarning between 89M and
            # 179M pixels (beyond, Pillow's DecompressionBombError is reported below).
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            img.load()
            mode, transparent = img.mode, "transparency" in img.info
            if convention == "ros1" and mode in _PALETTE_MODES:
                raise WorldError(
                    origin,
                    "image",
                    f"is a {mode!r}-mode (palette or 1-bit) image: ROS 1's map_server reads "
                    "its palette indices, not its colours; save it as 8-bit grey or RGB",
                    value,
                )
            img = _normalise_mode(img, transparent)
            if img is None:
                raise WorldError(
                    origin,
                    "image",
                    f"has unsupported pixel mode {mode!r} (map images are 8-bit grey, "
                    "grey + alpha, RGB or RGBA)",
                    value,
                )
            pixels = np.asarray(img, dtype=np.uint8)
    except WorldError:
        raise
    except FileNotFoundError:
        raise WorldError(origin, "image", "no such image file", value) from None
    except IsADirectoryError:
        raise WorldError(origin, "image", "is a directory, not an image", value) from None
    except UnidentifiedImageError:
        raise WorldError(origin, "image", "is not an image Pillow can read", value) from None
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as exc:
        problem = " ".join(f"cannot read the image: {exc}".split())
        raise WorldError(origin, "image", problem, value) from None
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if pixels.shape[0] == 0 or pixels.shape[1] == 0:
        raise WorldError(origin, "image", "has no pixels", value)
    return pixels, pixels.shape[2] in (2, 4)


def _normalise_mode(img: Any, transparent: bool) -> Any:
    """The image in mode L, LA, RGB or RGBA (None if its pixels are not 8-bit)."""
    mode = img.mode
    if mode in ("L", "LA", "RGB", "RGBA"):
        if transparent and mode in ("L", "RGB"):  # a tRNS chunk: GraphicsMagick sets matte
            return img.convert(mode + "A")
        return img
    if mode == "1":
        return img.convert("L")
    if mode in ("P", "PA"):
        return img.convert("RGBA" if transparent or mode == "PA" else "RGB")
    if mode == "RGBX":
        return img.convert("RGB")
    if mode in ("La", "RGBa"):  # premultiplied alpha
        return img.convert(mode[:-1] + "A")
    return None


# ---------------------------------------------------------------------------------------------
# Pixels -> occupancy values, one function per convention.


def _round_half_away(x: NDArray[Any]) -> NDArray[Any]:
    """``std::round`` for x >= 0, exact in the array's own precision."""
    floor = np.floor(x)
    return floor + (x - floor >= 0.5)


# Each convention maps a pixel to an integer key (its grey level, or the sum of the channels
# it averages), computes the value of every possible key once with the convention's exact
# arithmetic (a lookup table of at most 1,021 entries), and indexes the table: the same
# numbers as computing per pixel, at the cost of one gather on large maps.


def _nav2_table(info: MapInfo) -> Int8Array:
    """Values of the grey levels 0..255 (float32 arithmetic, ``>=`` / ``<=``)."""
    grey = np.arange(256, dtype=np.uint8)
    if info.mode == "raw":
        values = grey.astype(np.int8)  # Eigen's cast<int8_t>: 128..255 wrap negative
        values[(values < OCC_FREE) | (values > OCC_OCCUPIED)] = OCC_UNKNOWN
        return values
    n = grey.astype(np.float32) / np.float32(255.0)
    if not info.negate:
        n = np.float32(1.0) - n
    occ_t, free_t = np.float32(info.occupied_thresh), np.float32(info.free_thresh)
    values = np.full(grey.shape, OCC_UNKNOWN, dtype=np.int8)
    values[n >= occ_t] = OCC_OCCUPIED
    values[n <= free_t] = OCC_FREE
    if info.mode == "scale":
        between = (n > free_t) & (n < occ_t)
        span = np.float32(info.occupied_thresh - info.free_thresh)
        scaled = ((n[between] - free_t) / span) * np.float32(100.0)
        values[between] = _round_half_away(scaled).astype(np.int8)
    return values


def _nav2_values(pixels: UInt8Array, alpha: bool, info: MapInfo) -> Int8Array:
    if pixels.shape[2] >= 3:  # GraphicsMagick's Rec. 601 luma
        rgb = pixels[:, :, :3].astype(np.uint32)
        grey = (306 * rgb[..., 0] + 601 * rgb[..., 1] + 117 * rgb[..., 2]) >> 10
    else:
        grey = pixels[:, :, 0]
    values = _nav2_table(info)[grey]
    if alpha and info.mode != "raw":
        values[pixels[:, :, -1] < 255] = OCC_UNKNOWN
    return values


def _humble_table(info: MapInfo, count: int) -> Int8Array:
    """Values of the channel sums 0..255 count (double arithmetic, strict tests)."""
    total = np.arange(255 * count + 1, dtype=np.float64)
    shade = ((total * 257.0) / count) / 65535.0  # GraphicsMagick Q16 quanta, averaged
    if info.mode == "raw":
        percent = _round_half_away(shade * 255.0)
        inside = (percent >= OCC_FREE) & (percent <= OCC_OCCUPIED)
        return np.where(inside, percent, OCC_UNKNOWN).astype(np.int8)
    occ = shade if info.negate else 1.0 - shade
    occ_t, free_t = info.occupied_thresh, info.free_thresh
    if info.mode == "trinary":
        middle = np.full(occ.shape, float(OCC_UNKNOWN))
    else:
        middle = np.rint(np.clip((occ - free_t) / (occ_t - free_t), 0.0, 1.0) * 100.0)
    value = np.where(occ < free_t, OCC_FREE, middle)
    return np.where(occ_t < occ, OCC_OCCUPIED, value).astype(np.int8)


def _humble_values(pixels: UInt8Array, alpha: bool, info: MapInfo) -> Int8Array:
    with_alpha = info.mode == "trinary" and alpha  # MaxRGB - opacity (255 opaque) averaged in
    count = 4 if with_alpha else 3
    if pixels.shape[2] <= 2 and not with_alpha:  # grey: R = G = B, index by the grey level
        values = _humble_table(info, 3)[3 * np.arange(256)][pixels[:, :, 0]]
    else:
        channels = pixels.astype(np.int32)
        total = channels[:, :, :3].sum(axis=2) if pixels.shape[2] >= 3 else 3 * channels[:, :, 0]
        if with_alpha:
            total += channels[:, :, -1]
        values = _humble_table(info, count)[total]
    if info.mode == "scale" and alpha:
        values[pixels[:, :, -1] != 255] = OCC_UNKNOWN
    return values


def _ros1_table(info: MapInfo, count: int) -> tuple[Int8Array, BoolArray]:
    """Values of the byte sums 0..255 count, and which of them fall between the thresholds."""
    avg = np.arange(255 * count + 1, dtype=np.float64) / float(count)
    if info.negate:
        avg = 255.0 - avg
    if info.mode == "raw":  # unsigned char value = color_avg, stored as int8
        return avg.astype(np.uint8).view(np.int8), np.zeros(avg.shape, dtype=bool)
    occ = (255.0 - avg) / 255.0
    occ_t, free_t = info.occupied_thresh, info.free_thresh
    occupied, free = occ > occ_t, occ < free_t
    between = ~occupied & ~free
    if info.mode == "trinary":
        middle = np.full(occ.shape, OCC_UNKNOWN, dtype=np.int8)
    else:
        ratio = np.clip((occ - free_t) / (occ_t - free_t), 0.0, 1.0)
        middle = (1.0 + 98.0 * ratio).astype(np.uint8).view(np.int8)
    values = np.where(free, np.int8(OCC_FREE), middle)
    return np.where(occupied, np.int8(OCC_OCCUPIED), values).astype(np.int8), between


def _ros1_values(pixels: UInt8Array, alpha: bool, info: MapInfo) -> Int8Array:
    if pixels.shape[2] == 2:  # SDL_image expands grey + alpha PNGs to RGBA
        grey, a = pixels[:, :, :1], pixels[:, :, 1:]
        pixels = np.concatenate([grey, grey, grey, a], axis=2)
    n_channels = pixels.shape[2]
    count = n_channels if info.mode == "trinary" or not alpha else n_channels - 1
    total = pixels[:, :, 0] if count == 1 else pixels[:, :, :count].astype(np.int32).sum(axis=2)
    table, between = _ros1_table(info, count)
    values = table[total]
    if info.mode == "scale" and n_channels > 1:  # "alpha" is the last byte, even for RGB
        values[between[total] & (pixels[:, :, -1] == 0)] = OCC_UNKNOWN
    return values


_VALUES = {"nav2": _nav2_values, "humble": _humble_values, "ros1": _ros1_values}


def occupancy_values(
    pixels: ArrayLike8, info: MapInfo, *, alpha: bool, convention: str = "nav2"
) -> Int8Array:
    """OccupancyGrid values of an image, the way ``convention``'s map_server computes them.

    Args:
        pixels: (H, W) or (H, W, C) uint8, C = 1 (grey), 2 (grey, alpha), 3 (RGB) or 4 (RGBA).
        info: the YAML metadata (``mode``, ``negate``, thresholds).
        alpha: whether the last channel is alpha (C = 2 or 4).
        convention: ``"nav2"``, ``"humble"`` or ``"ros1"`` (module docstring).

    Returns:
        (H, W) int8: -1 unknown, 0..100 (``ros1`` ``raw`` passes other values through),
        row 0 the image's top row (``map_server`` flips rows only when it fills the message).
    """
    if convention not in _VALUES:
        raise ValueError(f"convention: must be one of {', '.join(CONVENTIONS)}, got {convention!r}")
    p = np.asarray(pixels)
    if p.ndim == 2:
        p = p[:, :, None]
    if p.dtype != np.uint8 or p.ndim != 3 or p.shape[2] not in (1, 2, 3, 4):
        raise ValueError(f"pixels: expected (H, W[, C]) uint8 with C in 1..4, got {p.dtype} "
                         f"{p.shape}")  # fmt: skip
    if alpha and p.shape[2] not in (2, 4):
        raise ValueError(f"alpha: True needs 2 or 4 channels, got {p.shape[2]}")
    return _VALUES[convention](p, alpha, info)


def blocked_cells(values: ArrayLike8, unknown: str = "occupied") -> BoolArray:
    """Which cells the robot may not enter (Nav2 static layer, module docstring).

    Args:
        values: (H, W) int8 OccupancyGrid values.
        unknown: ``"occupied"`` (unknown cells are blocked) or ``"free"``.

    Returns:
        (H, W) bool.
    """
    if unknown not in UNKNOWN_POLICIES:
        raise ValueError(f"unknown: must be 'occupied' or 'free', got {unknown!r}")
    v = np.asarray(values, dtype=np.int8)
    is_unknown = v == OCC_UNKNOWN
    lethal = (v.view(np.uint8) >= LETHAL) & ~is_unknown
    return lethal | is_unknown if unknown == "occupied" else lethal


# ---------------------------------------------------------------------------------------------
# A read map.


@dataclass(frozen=True)
class OccupancyMap:
    """A map as ``map_server`` reads it.

    Attributes:
        info: the YAML metadata.
        values: (H, W) int8 OccupancyGrid values, row 0 the image's top row.
        convention: which map_server computed them (``CONVENTIONS``).
    """

    info: MapInfo
    values: Int8Array
    convention: str

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W): image rows and columns."""
        return int(self.values.shape[0]), int(self.values.shape[1])

    @property
    def size(self) -> tuple[float, float]:
        """(width, height) of the map, metres."""
        h, w = self.shape
        return w * self.info.resolution, h * self.info.resolution

    def blocked(self, unknown: str = "occupied") -> BoolArray:
        """(H, W) bool: the cells the robot may not enter (:func:`blocked_cells`)."""
        return blocked_cells(self.values, unknown)

    def to_map_frame(self, points: ArrayLike8) -> NDArray[np.float64]:
        """(P, 2) world points -> (P, 2) map-frame points (origin at the lower-left corner of
        the lower-left cell, axes along the grid)."""
        ox, oy, yaw = self.info.origin
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2) - np.array([ox, oy])
        if yaw == 0.0:
            return p
        c, s = math.cos(yaw), math.sin(yaw)
        return np.stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]], axis=1)

    def to_world(self, points: ArrayLike8) -> NDArray[np.float64]:
        """(P, 2) map-frame points -> (P, 2) world points (inverse of :meth:`to_map_frame`)."""
        ox, oy, yaw = self.info.origin
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if yaw != 0.0:
            c, s = math.cos(yaw), math.sin(yaw)
            p = np.stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]], axis=1)
        return p + np.array([ox, oy])

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax): the map's extent (the box around it when rotated)."""
        w, h = self.size
        ox, oy, yaw = self.info.origin
        if yaw == 0.0:
            return (ox, oy, ox + w, oy + h)
        corners = self.to_world([(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)])
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def rectangles(self, boxes: ArrayLike8) -> tuple[Rectangle, ...]:
        """World rectangles of (K, 4) cell boxes ``[r0, c0, r1, c1]`` (:func:`decompose`)."""
        b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        res, height = self.info.resolution, self.shape[0]
        centres = np.stack(
            [0.5 * (b[:, 1] + b[:, 3]) * res, (height - 0.5 * (b[:, 0] + b[:, 2])) * res], axis=1
        )
        sizes = np.stack([(b[:, 3] - b[:, 1]) * res, (b[:, 2] - b[:, 0]) * res], axis=1)
        return _rectangles(self.to_world(centres), sizes, math.degrees(self.info.origin[2]))

    def frame(self, margin: float) -> tuple[Rectangle, ...]:
        """For a rotated map: four rectangles outside it, each ``margin`` beyond one edge,
        that fill the rest of :meth:`bounds` (none when the yaw is 0)."""
        if self.info.origin[2] == 0.0:
            return ()
        w, h = self.size
        big = 2.0 * math.hypot(w, h)  # the bounds lie within hypot(w, h) of the map
        near, far = margin, margin + big
        lo_hi = [
            ((-big, w + big), (-far, -near)),  # below
            ((-big, w + big), (h + near, h + far)),  # above
            ((-far, -near), (-big, h + big)),  # left
            ((w + near, w + far), (-big, h + big)),  # right
        ]
        spans = np.array(lo_hi, dtype=np.float64)  # (4, axis, lo/hi)
        centres = spans.mean(axis=2)
        sizes = spans[:, :, 1] - spans[:, :, 0]
        return _rectangles(self.to_world(centres), sizes, math.degrees(self.info.origin[2]))

    def describe(self) -> str:
        """One line: file, size, resolution, origin, mode, thresholds, convention."""
        info = self.info
        h, w = self.shape
        return (
            f"{info.image.name}: {w} x {h} cells of {info.resolution:g} m, origin "
            f"[{info.origin[0]:g}, {info.origin[1]:g}, {info.origin[2]:g}], {info.mode}, "
            f"negate {int(info.negate)}, occupied_thresh {info.occupied_thresh:g}, "
            f"free_thresh {info.free_thresh:g}, {self.convention} convention"
        )


def _rectangles(
    centres: NDArray[np.float64], sizes: NDArray[np.float64], rotation_deg: float
) -> tuple[Rectangle, ...]:
    return tuple(
        Rectangle(center=(cx, cy), size=(sw, sh), rotation_deg=rotation_deg)
        for (cx, cy), (sw, sh) in zip(centres.tolist(), sizes.tolist(), strict=True)
    )


def read_map(path: str | os.PathLike[str], *, convention: str = "nav2") -> OccupancyMap:
    """Read a ``map_server`` map (YAML + image) into OccupancyGrid values.

    Raises:
        WorldError: naming the YAML file, the field and the bad value (a missing key, a bad
            number, an image that is missing or not an image, an unknown ``convention``).
    """
    info = read_map_yaml(path)
    if convention not in CONVENTIONS:
        raise WorldError(
            str(info.yaml), "convention", f"must be one of {', '.join(CONVENTIONS)}", convention
        )
    pixels, alpha = _read_image(info, convention)
    values = occupancy_values(pixels, info, alpha=alpha, convention=convention)
    return OccupancyMap(info=info, values=values, convention=convention)


# ---------------------------------------------------------------------------------------------
# Map -> World.


def _outside_map(omap: OccupancyMap, point: tuple[float, float]) -> str | None:
    """Why ``point`` is not on the (closed) map, or None."""
    ((u, v),) = omap.to_map_frame(point)
    w, h = omap.size
    if 0.0 <= u <= w and 0.0 <= v <= h:
        return None
    x0, y0, x1, y1 = omap.bounds()
    return f"lies outside the map (extent [{x0:g}, {y0:g}, {x1:g}, {y1:g}])"


def _nearest_blocked_cell(
    omap: OccupancyMap, blocked: BoolArray, point: tuple[float, float], reach: float
) -> tuple[int, int] | None:
    """(row, col) of the blocked cell nearest to ``point`` within ``reach`` metres, or None.
    Only the cells of the window around the point are looked at."""
    ((u, v),) = omap.to_map_frame(point)
    res = omap.info.resolution
    rows_n, cols_n = omap.shape
    c_lo = max(0, math.floor((u - reach) / res) - 1)
    c_hi = min(cols_n, math.floor((u + reach) / res) + 2)
    top = max(0, rows_n - 2 - math.floor((v + reach) / res))
    bottom = min(rows_n, rows_n + 1 - math.floor((v - reach) / res))
    rows, cols = np.nonzero(blocked[top:bottom, c_lo:c_hi])
    if rows.size == 0:
        return None
    rows, cols = rows + top, cols + c_lo
    x_lo, y_lo = cols * res, (rows_n - 1 - rows) * res  # each cell's lower-left corner
    dx = np.maximum(np.maximum(x_lo - u, u - (x_lo + res)), 0.0)
    dy = np.maximum(np.maximum(y_lo - v, v - (y_lo + res)), 0.0)
    k = int(np.argmin(np.hypot(dx, dy)))
    return int(rows[k]), int(cols[k])


def _explained(
    exc: WorldError,
    omap: OccupancyMap,
    blocked: BoolArray,
    rectangles: tuple[Rectangle, ...],
    n_cells: int,
    points: dict[str, tuple[float, float]],
    radius: float,
    origin: str,
) -> WorldError:
    """The World's error against ``origin``; a start or goal on (or within ``radius`` of) a
    blocked cell named by its row and column. The verdict stays the World's (its rectangle
    distances), so that a tangency decided by rounding is reported as what it is."""
    args = (exc.value,) if exc._has_value else ()
    if exc.field not in points or not rectangles:
        return WorldError(origin, exc.field, exc.problem, *args)
    point = points[exc.field]
    dist = point_distances(np.array([point]), Obstacles.from_rectangles(rectangles))[0]
    i = int(np.argmin(dist))
    if dist[i] >= radius:
        return WorldError(origin, exc.field, exc.problem, *args)
    cell = None
    if i < n_cells:
        cell = _nearest_blocked_cell(omap, blocked, point, radius + 2.0 * omap.info.resolution)
    if cell is None:
        problem = (
            f"disc of robot_radius {radius!r} reaches beyond the rotated map's edge "
            f"(distance {float(dist[i])!r} to the frame outside it)"
        )
        return WorldError(origin, exc.field, problem, list(point))
    r, c = cell
    value = int(omap.values[r, c])
    kind = "unknown" if value == OCC_UNKNOWN else f"occupancy {value}"
    name = f"blocked cell (row {r}, col {c}; {kind}) of {omap.info.image.name}"
    if dist[i] == 0.0:
        return WorldError(origin, exc.field, f"lies in {name}", list(point))
    problem = f"disc of robot_radius {radius!r} overlaps {name} (distance {float(dist[i])!r})"
    return WorldError(origin, exc.field, problem, list(point))


def _world_from_map(
    omap: OccupancyMap,
    *,
    robot_radius: float,
    start: tuple[float, float],
    goal: tuple[float, float],
    unknown: str,
    name: str | None,
    description: str | None,
    origin: str,
) -> World:
    """The world of a read map; endpoint errors name ``origin``."""
    points = {"start": start, "goal": goal}
    for field, point in points.items():
        problem = _outside_map(omap, point)
        if problem is not None:
            raise WorldError(origin, field, problem, list(point))
    blocked = omap.blocked(unknown)
    boxes = decompose(blocked, radius=robot_radius / omap.info.resolution)
    rectangles = omap.rectangles(boxes) + omap.frame(robot_radius)
    frame = " + 4 frame rectangles outside the rotated map" if omap.info.origin[2] else ""
    source = (
        f"map {omap.info.yaml} ({omap.describe()}; unknown cells {unknown}): "
        f"{int(blocked.sum())} blocked cells as {len(boxes)} rectangles{frame}"
    )
    h, w = omap.shape
    if description is None:
        description = (
            f"ROS map {omap.info.yaml.name}, {w} x {h} cells of {omap.info.resolution:g} m"
        )
    try:
        return World(
            name=name if name is not None else omap.info.yaml.stem,
            description=description,
            bounds=omap.bounds(),
            robot_radius=robot_radius,
            start=start,
            goal=goal,
            rectangles=rectangles,
            source=source,
        )
    except WorldError as exc:
        error = _explained(exc, omap, blocked, rectangles, len(boxes), points, robot_radius, origin)
    raise error


def _check_choice(value: Any, field: str, choices: Sequence[str], origin: str) -> str:
    if not isinstance(value, str) or value not in choices:
        raise WorldError(origin, field, f"must be one of {', '.join(choices)}", value)
    return value


def load_map(
    yaml_path: str | os.PathLike[str],
    *,
    robot_radius: float,
    start: Sequence[float],
    goal: Sequence[float],
    unknown: str = "occupied",
    convention: str = "nav2",
    name: str | None = None,
    description: str | None = None,
) -> World:
    """A world from a ROS ``map_server`` / Nav2 map (YAML + PGM/PNG image).

    Args:
        yaml_path: the map's YAML file.
        robot_radius: disc radius, metres (> 0).
        start, goal: (x, y) disc centres in the map's frame ("map"), metres.
        unknown: ``"occupied"`` (unknown cells are obstacles) or ``"free"``.
        convention: whose ``map_server`` to follow: ``"nav2"`` (Jazzy and later),
            ``"humble"`` (Nav2 up to Humble) or ``"ros1"`` (module docstring).
        name, description: of the world (default: the YAML's stem, a summary of the map).

    Returns:
        A :class:`World` whose rectangles cover the blocked cells exactly
        (:func:`decompose`), whose bounds are the map's extent and whose ``source`` names
        the map file, its parameters and the rectangle count.

    Raises:
        WorldError: naming the YAML file, the field and the value: a missing key, a bad
            number, an image that is missing or not an image, thresholds out of [0, 1] or
            inverted, a non-positive resolution, a start or goal outside the map or on (or
            within ``robot_radius`` of) a blocked cell, a bad ``unknown`` or ``convention``.
    """
    return _map_world(
        yaml_path,
        origin=str(yaml_path),
        robot_radius=robot_radius,
        start=start,
        goal=goal,
        unknown=unknown,
        convention=convention,
        name=name,
        description=description,
    )


def _map_world(
    yaml_path: str | os.PathLike[str],
    *,
    origin: str,
    robot_radius: Any,
    start: Any,
    goal: Any,
    unknown: Any,
    convention: Any,
    name: str | None,
    description: str | None,
) -> World:
    """Validate the arguments (errors name ``origin``), read the map, build the world."""
    from impso_ompl.world import _positive, _vector

    unknown = _check_choice(unknown, "unknown", UNKNOWN_POLICIES, origin)
    convention = _check_choice(convention, "convention", CONVENTIONS, origin)
    radius = _positive(robot_radius, "robot_radius", origin)
    a = _vector(start, "start", origin, ("x", "y"))
    b = _vector(goal, "goal", origin, ("x", "y"))
    omap = read_map(yaml_path, convention=convention)
    return _world_from_map(
        omap,
        robot_radius=radius,
        start=(a[0], a[1]),
        goal=(b[0], b[1]),
        unknown=unknown,
        name=name,
        description=description,
        origin=origin,
    )


def world_from_map_table(
    table: Mapping[str, Any], *, origin: str, base_dir: str | os.PathLike[str] | None = None
) -> World:
    """The TOML map form: ``map`` (relative to ``base_dir``, default the current directory),
    ``robot_radius``, ``start``, ``goal``, optional ``unknown``, ``convention``, ``name``,
    ``description`` (``worlds/README.md``).

    Raises:
        WorldError: naming ``origin`` (the TOML file) for its own fields, the YAML file for
            the map's.
    """
    from impso_ompl.world import _check_keys, _string

    for key in ("rectangles", "bounds"):
        if key in table:
            raise WorldError(
                origin,
                key,
                "must be absent when 'map' is given (the map gives the obstacles and bounds)",
            )
    _check_keys(table, "", origin, TOML_KEYS_REQUIRED, TOML_KEYS_OPTIONAL)
    ref = _string(table["map"], "map", origin, nonempty=True)
    path = Path(ref) if base_dir is None else Path(base_dir) / ref
    name = _string(table["name"], "name", origin, nonempty=True) if "name" in table else None
    description = (
        _string(table["description"], "description", origin) if "description" in table else None
    )
    return _map_world(
        path,
        origin=origin,
        robot_radius=table["robot_radius"],
        start=table["start"],
        goal=table["goal"],
        unknown=table.get("unknown", "occupied"),
        convention=table.get("convention", "nav2"),
        name=name,
        description=description,
    )
