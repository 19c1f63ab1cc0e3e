"""Draw the two shipped ROS maps (image + map_server YAML) of ``worlds/``.

``python worlds/draw_maps.py [DIR]`` writes, into DIR (default: this script's directory):

* ``warehouse.pgm`` + ``warehouse.yaml``: 200 x 150 cells of 0.1 m (20 m x 15 m), trinary,
  written like ``map_saver`` writes maps (254 free, 0 occupied, 205 unknown; thresholds
  0.65 / 0.196). A storage hall (x < 12 m) with eight shelf racks, a wall at x = 12 m with a
  1.5 m doorway (y 6 - 7.5 m) and a "glass door" (y 12.4 - 13.6 m) that the lidar never saw
  (unknown cells), a loading room (x > 12 m) with pallets, the sensor shadows behind two of
  them (unknown) and an unexplored corner (unknown).
* ``office.png`` + ``office.yaml``: 240 x 160 cells of 0.05 m (12 m x 8 m) with its origin at
  (-6, -4), an 8-bit grey + alpha PNG: a corridor along y = 0 between six rooms whose 1 m
  doors open onto it, desks in the rooms, and a transparent (alpha 0, so unknown) storeroom.

Everything is drawn in map-frame cells (column = x / resolution, row counted from the bottom)
and flipped once at the end, since image row 0 is the top of the map. The output is
deterministic: the tests compare it byte for byte with the shipped files.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image

FREE, OCCUPIED, UNKNOWN = 254, 0, 205  # map_saver's trinary pixel values


class Canvas:
    """A grey image drawn in map-frame metres (x right, y up), resolution ``res``."""

    def __init__(self, width_m: float, height_m: float, res: float, fill: int) -> None:
        self.res = res
        self.cells = np.full((round(height_m / res), round(width_m / res)), fill, dtype=np.uint8)

    def box(self, x0: float, y0: float, x1: float, y1: float, value: int) -> None:
        """Fill the cells of [x0, x1] x [y0, y1] (metres, map frame) with ``value``."""
        c0, c1 = round(x0 / self.res), round(x1 / self.res)
        r0, r1 = round(y0 / self.res), round(y1 / self.res)
        self.cells[r0:r1, c0:c1] = value

    def walls(self, thickness: float, value: int = OCCUPIED) -> None:
        """The outer walls, ``thickness`` metres thick."""
        h, w = self.cells.shape
        width, height = w * self.res, h * self.res
        t = thickness
        for box in ((0, 0, width, t), (0, height - t, width, height), (0, 0, t, height),
                    (width - t, 0, width, height)):  # fmt: skip
            self.box(*box, value)

    def image_rows(self) -> np.ndarray:
        """The cells with row 0 at the top, as an image stores them."""
        return self.cells[::-1]


def warehouse() -> Canvas:
    c = Canvas(20.0, 15.0, 0.1, FREE)
    c.walls(0.2)
    # The wall between hall and loading room, with a doorway and an unseen glass door.
    c.box(11.9, 0.0, 12.1, 15.0, OCCUPIED)
    c.box(11.9, 6.0, 12.1, 7.5, FREE)
    c.box(11.9, 12.4, 12.1, 13.6, UNKNOWN)
    # Eight racks: four rows, each split by a 1 m cross aisle at x = 5.5 .. 6.5.
    for y0 in (2.0, 4.4, 8.8, 11.2):
        c.box(1.5, y0, 5.5, y0 + 0.8, OCCUPIED)
        c.box(6.5, y0, 10.5, y0 + 0.8, OCCUPIED)
    # Pallets in the loading room; the lidar saw nothing behind two of them.
    for x0, y0, x1, y1 in ((14.0, 3.5, 15.2, 4.7), (16.5, 7.5, 17.7, 8.7), (14.5, 10.0, 15.7, 11.2),
                           (17.8, 2.0, 19.0, 3.2)):  # fmt: skip
        c.box(x0, y0, x1, y1, OCCUPIED)
    c.box(15.2, 3.6, 15.6, 4.6, UNKNOWN)
    c.box(17.7, 7.6, 18.1, 8.6, UNKNOWN)
    # The unexplored corner of the loading room.
    c.box(17.0, 12.0, 19.8, 14.8, UNKNOWN)
    return c


def office() -> Canvas:
    c = Canvas(12.0, 8.0, 0.05, 255)
    c.walls(0.1)
    # Corridor walls at y = 3 and y = 5 (map frame; the world's y = -1 and 1), doors 1 m wide.
    c.box(0.0, 2.9, 12.0, 3.0, OCCUPIED)
    c.box(0.0, 5.0, 12.0, 5.1, OCCUPIED)
    for x_room in (0.0, 4.0, 8.0):
        c.box(x_room + 1.5, 2.9, x_room + 2.5, 3.0, 255)  # door of the room below
        c.box(x_room + 1.0, 5.0, x_room + 2.0, 5.1, 255)  # door of the room above
    # Walls between rooms.
    for x in (4.0, 8.0):
        c.box(x - 0.05, 0.0, x + 0.05, 2.9, OCCUPIED)
        c.box(x - 0.05, 5.1, x + 0.05, 8.0, OCCUPIED)
    # Desks, two per room.
    for x_room in (0.0, 4.0, 8.0):
        c.box(x_room + 0.5, 0.6, x_room + 1.7, 1.3, OCCUPIED)
        c.box(x_room + 2.4, 1.6, x_room + 3.5, 2.3, OCCUPIED)
        c.box(x_room + 2.3, 6.8, x_room + 3.5, 7.5, OCCUPIED)
        c.box(x_room + 0.5, 5.8, x_room + 1.2, 6.9, OCCUPIED)
    # A cabinet in the corridor.
    c.box(6.0, 4.4, 7.0, 5.0, OCCUPIED)
    return c


def office_alpha(c: Canvas) -> np.ndarray:
    """Alpha of the office: the storeroom (top-right room's right half) is transparent."""
    alpha = np.full(c.cells.shape, 255, dtype=np.uint8)
    r0, r1 = round(5.1 / c.res), round(7.9 / c.res)
    c0, c1 = round(10.0 / c.res), round(11.9 / c.res)
    alpha[r0:r1, c0:c1] = 0
    return alpha[::-1]


WAREHOUSE_YAML = """\
image: warehouse.pgm
mode: trinary
resolution: 0.1
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
"""

OFFICE_YAML = """\
image: office.png
mode: trinary
resolution: 0.05
origin: [-6.0, -4.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
"""


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else Path(__file__).resolve().parent
    out.mkdir(parents=True, exist_ok=True)
    Image.fromarray(warehouse().image_rows()).save(out / "warehouse.pgm")
    (out / "warehouse.yaml").write_text(WAREHOUSE_YAML, encoding="utf-8", newline="\n")
    o = office()
    grey_alpha = np.stack([o.image_rows(), office_alpha(o)], axis=2)
    Image.fromarray(grey_alpha).save(out / "office.png", optimize=False)
    (out / "office.yaml").write_text(OFFICE_YAML, encoding="utf-8", newline="\n")
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
