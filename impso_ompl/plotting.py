"""Pictures of worlds and paths (PNG, SVG or PDF); the package's only matplotlib importer.

Functions take data only (a ``World`` and (L, 2) arrays with labels) and draw with
matplotlib's object API (``matplotlib.figure.Figure`` on an Agg canvas): no pyplot, no global
figure state, no display needed. The output format follows the file extension.

Drawn: the workspace bounds, every rectangle (rotated ones included) filled, optionally the
obstacles grown by the robot radius (the region the disc centre must avoid) faintly, each
labelled path, start and goal markers and the robot disc at start and goal.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from impso_ompl.world import World

FloatArray = NDArray[np.float64]

#: File extensions understood by :func:`save_figure`.
FORMATS = (".png", ".svg", ".pdf")

_PATH_STYLES = (
    {"color": "#1f77b4", "linestyle": "-"},
    {"color": "#d62728", "linestyle": "-"},
    {"color": "#2ca02c", "linestyle": "--"},
    {"color": "#9467bd", "linestyle": "-."},
    {"color": "#ff7f0e", "linestyle": ":"},
    {"color": "#8c564b", "linestyle": "--"},
)


def inflated_outlines(corners: ArrayLike, radius: float, arc_points: int = 8) -> FloatArray:
    """Outlines of rectangles grown by a disc (Minkowski sum): rounded rectangles.

    Args:
        corners: (M, 4, 2) rectangle corners, counter-clockwise.
        radius: growth, world units (>= 0).
        arc_points: points per rounded corner.

    Returns:
        (M, 4 * arc_points, 2) closed outlines, counter-clockwise.
    """
    c = np.asarray(corners, dtype=np.float64)
    if c.ndim != 3 or c.shape[1:] != (4, 2):
        raise ValueError(f"corners: expected shape (M, 4, 2), got {c.shape}")
    edge = np.roll(c, -1, axis=1) - c  # edge k runs from corner k to corner k + 1
    normal_angle = np.arctan2(-edge[..., 0], edge[..., 1])  # outward normal of a CCW polygon
    start = np.roll(normal_angle, 1, axis=1)  # normal of the edge arriving at corner k
    sweep = np.mod(normal_angle - start, 2.0 * np.pi)  # pi/2 for a rectangle
    t = np.linspace(0.0, 1.0, arc_points)
    phi = start[..., None] + sweep[..., None] * t  # (M, 4, q)
    pts = c[:, :, None, :] + float(radius) * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    return pts.reshape(c.shape[0], -1, 2)


def draw_world(ax: Axes, world: World, *, inflation: bool = True) -> None:
    """Bounds, rectangles (and their growth by the robot radius), start/goal with the disc."""
    xmin, ymin, xmax, ymax = (float(v) for v in world.bounds)
    radius = float(world.robot_radius)
    corners = world.obstacles.corners()
    if inflation and radius > 0.0 and len(corners):
        grown = PolyCollection(
            list(inflated_outlines(corners, radius)),
            facecolors="#bbbbbb",
            edgecolors="none",
            alpha=0.35,
            zorder=1,
            label=f"obstacle + radius {radius:g}",
        )
        ax.add_collection(grown)
    if len(corners):
        ax.add_collection(
            PolyCollection(
                list(corners),
                facecolors="#555555",
                edgecolors="#222222",
                linewidths=0.6,
                zorder=2,
                label="obstacle",
            )
        )
    ax.add_patch(
        Rectangle(
            (xmin, ymin), xmax - xmin, ymax - ymin, fill=False, edgecolor="black", lw=1.0, zorder=3
        )
    )
    for xy, color, marker, name in (
        # black markers: the default colour cycle (tab10) gives paths green and red
        (world.start, "black", "o", "start"),
        (world.goal, "black", "*", "goal"),
    ):
        if radius > 0.0:
            ax.add_patch(
                Circle(tuple(xy), radius, fill=False, edgecolor=color, lw=0.8, ls="--", zorder=5)
            )
        ax.plot(
            [xy[0]],
            [xy[1]],
            marker=marker,
            ms=9 if marker == "*" else 6,
            color=color,
            ls="none",
            zorder=6,
            label=name,
        )
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_paths(
    ax: Axes, paths: Mapping[str, ArrayLike], *, vertices: bool = True, linewidth: float = 1.4
) -> None:
    """Labelled (L, 2) polylines, each in its own colour and line style.

    Args:
        ax: target axes.
        paths: label -> (L, 2) vertices.
        vertices: mark the vertices of paths with few of them (<= 60).
        linewidth: points.
    """
    for i, (label, path) in enumerate(paths.items()):
        xy = np.asarray(path, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 1:
            raise ValueError(f"paths[{label!r}]: expected an (L, 2) array, got shape {xy.shape}")
        style = _PATH_STYLES[i % len(_PATH_STYLES)]
        mark = "o" if vertices and xy.shape[0] <= 60 else None
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            lw=linewidth,
            marker=mark,
            ms=2.5,
            zorder=4,
            label=str(label),
            **style,
        )


def world_figure(
    world: World,
    paths: Mapping[str, ArrayLike] | None = None,
    title: str | None = None,
    *,
    inflation: bool = True,
    width_in: float = 6.0,
) -> Figure:
    """A figure of one world with its paths (not saved; see :func:`save_figure`)."""
    xmin, ymin, xmax, ymax = (float(v) for v in world.bounds)
    aspect = float(np.clip((ymax - ymin) / (xmax - xmin), 0.3, 3.0))
    fig = Figure(figsize=(width_in, width_in * aspect), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_world(ax, world, inflation=inflation)
    if paths:
        draw_paths(ax, paths)
    ax.set_title(title if title is not None else world.name)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", frameon=False)
    return fig


def save_figure(fig: Figure, out_path: str | os.PathLike[str], *, dpi: int = 200) -> Path:
    """Write ``fig`` to PNG, SVG or PDF (chosen by the extension) with a tight bounding box.

    Returns:
        The path written. Parent directories are created.
    """
    out = Path(out_path)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"out_path: extension must be one of {FORMATS}, got {str(out)!r}")
    if int(dpi) != dpi or dpi < 150:
        raise ValueError(f"dpi: must be an integer >= 150, got {dpi}")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format=suffix[1:], dpi=int(dpi), bbox_inches="tight")
    return out


def plot_world_paths(
    world: World,
    paths: Mapping[str, ArrayLike],
    out_path: str | os.PathLike[str],
    title: str | None = None,
    *,
    inflation: bool = True,
    dpi: int = 200,
) -> Path:
    """Draw ``world`` with labelled paths and write it to ``out_path`` (.png/.svg/.pdf).

    Args:
        world: the workspace.
        paths: label -> (L, 2) vertices, e.g. ``{"RRT": raw, "RRT + hypocycloid": smoothed}``.
        out_path: file name; its extension picks the format.
        title: axes title (default: the world's name).
        inflation: also draw the obstacles grown by the robot radius, faintly.
        dpi: raster resolution (PNG), >= 150.

    Returns:
        The path written.
    """
    fig = world_figure(world, paths, title, inflation=inflation)
    return save_figure(fig, out_path, dpi=dpi)
