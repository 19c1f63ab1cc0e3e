"""Pictures of worlds and paths (PNG, SVG or PDF); the package's only matplotlib importer.

Functions take data only (a ``World`` and (L, 2) arrays with labels) and draw with
matplotlib's object API (``matplotlib.figure.Figure`` on an Agg canvas): no pyplot, no global
figure state, no display needed. The output format follows the file extension.

Drawn: the workspace bounds, every rectangle (rotated ones included) filled, optionally the
obstacles grown by the robot radius (the region the disc centre must avoid) faintly, each
labelled path, start and goal markers and the robot disc at start and goal. Also the
navigation animation, the scaling figure and the benchmark figures of :mod:`compare.plot`
(boxplots, success bars, convergence curves, best paths per planner, one colour each).
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import matplotlib
import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Patch, Rectangle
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


def _aspect(world: World) -> float:
    """Height / width of the world's bounds, kept within [0.3, 3] (a figure's proportions)."""
    xmin, ymin, xmax, ymax = (float(v) for v in world.bounds)
    return float(np.clip((ymax - ymin) / (xmax - xmin), 0.3, 3.0))


def _figure(width: float, height: float, ncols: int = 1) -> tuple[Figure, list[Axes]]:
    """A figure of ``width`` x ``height`` inches on an Agg canvas with ``ncols`` axes in a row."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]


def world_figure(
    world: World,
    paths: Mapping[str, ArrayLike] | None = None,
    title: str | None = None,
    *,
    inflation: bool = True,
    width_in: float = 6.0,
) -> Figure:
    """A figure of one world with its paths (not saved; see :func:`save_figure`)."""
    fig, (ax,) = _figure(width_in, width_in * _aspect(world))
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


# --------------------------------------------------------------------------- navigation
#
# Pictures of a navigation in partially known terrain (``impso_ompl.navigation``), drawn
# from its data only (:class:`NavigationRun`): the true world, the executed positions, when
# each rectangle was discovered, the plans followed and when each was adopted, the sensor
# range and the radii of its rings.

#: File extensions understood by :func:`animate_navigation`.
ANIMATION_FORMATS = (".gif", ".mp4")

_KNOWN_COLOR = "#555555"
_UNKNOWN_EDGE = "#9a9a9a"
_SENSOR_COLOR = "#2ca02c"
_TRAJECTORY_STYLE = {"color": "#1f77b4", "lw": 1.6}
_PLAN_STYLE = {"color": "#d62728", "lw": 1.0, "ls": "--"}


class NavigationRun(Protocol):
    """The data a navigation picture needs (``impso_ompl.navigation.Navigation`` has it).

    Attributes:
        trajectory: (T, 2) executed positions, start first.
        discovered_at: (M,) trajectory index at which each rectangle was discovered, -1 never.
        plans: the (L_i, 2) plans followed, in order.
        plan_started: (P,) trajectory index at which each plan was adopted (non-decreasing).
        sensor_range: R, world units.
    """

    trajectory: ArrayLike
    discovered_at: ArrayLike
    plans: Sequence[ArrayLike]
    plan_started: ArrayLike
    sensor_range: float


@dataclass(frozen=True, eq=False)
class _RunArrays:
    """A :class:`NavigationRun` as checked float/int arrays."""

    trajectory: FloatArray
    discovered_at: NDArray[np.int64]
    plans: tuple[FloatArray, ...]
    plan_started: NDArray[np.int64]
    sensor_range: float

    @classmethod
    def of(cls, run: NavigationRun) -> _RunArrays:
        traj = np.asarray(run.trajectory, dtype=np.float64)
        if traj.ndim != 2 or traj.shape[1] != 2 or traj.shape[0] < 1:
            raise ValueError(f"run.trajectory: expected a (T >= 1, 2) array, got {traj.shape}")
        plans = []
        for i, plan in enumerate(run.plans):
            xy = np.asarray(plan, dtype=np.float64)
            if xy.ndim != 2 or xy.shape[1] != 2:
                raise ValueError(f"run.plans[{i}]: expected an (L, 2) array, got {xy.shape}")
            plans.append(xy)
        return cls(
            traj,
            np.asarray(run.discovered_at, dtype=np.int64).reshape(-1),
            tuple(plans),
            np.asarray(run.plan_started, dtype=np.int64).reshape(-1),
            float(run.sensor_range),
        )

    @property
    def steps(self) -> int:
        return int(self.trajectory.shape[0] - 1)


def navigation_frame(
    run: NavigationRun, index: int
) -> tuple[FloatArray, NDArray[np.bool_], FloatArray | None]:
    """The state after ``index`` steps (0 <= index < T): the robot's position (2,), the
    known rectangles (M,) bool, and the plan it follows ((L, 2), None before the first)."""
    r = run if isinstance(run, _RunArrays) else _RunArrays.of(run)
    if not 0 <= index <= r.steps:
        raise ValueError(f"index: must be in [0, {r.steps}], got {index!r}")
    known = (r.discovered_at >= 0) & (r.discovered_at <= index)
    j = int(np.searchsorted(r.plan_started, index, side="right")) - 1
    return r.trajectory[index], known, (r.plans[j] if j >= 0 else None)


def remaining_plan(plan: ArrayLike, position: ArrayLike) -> FloatArray:
    """The part of an (L, 2) plan still ahead of a robot at ``position`` (2,) on it: the
    position followed by the vertices after the plan segment nearest to it."""
    xy = np.asarray(plan, dtype=np.float64).reshape(-1, 2)
    p = np.asarray(position, dtype=np.float64).reshape(2)
    if xy.shape[0] < 2:
        return np.vstack([p[None], xy])
    a, d = xy[:-1], np.diff(xy, axis=0)
    dd = np.einsum("ij,ij->i", d, d)
    t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    gap = np.hypot(*(a + t[:, None] * d - p).T)
    k = int(np.flatnonzero(gap <= gap.min() + 1e-12 * (1.0 + np.abs(p).max()))[-1])
    return np.vstack([p[None], xy[k + 1 :]])


class _NavigationArtists:
    """The artists of one navigation picture, updated in place frame by frame."""

    def __init__(
        self, ax: Axes, world: World, sensor_range: float, rings: ArrayLike | None
    ) -> None:
        self.world = world
        radius = float(world.robot_radius)
        self.corners = world.obstacles.corners()
        self.grown = inflated_outlines(self.corners, radius) if len(self.corners) else None
        draw_world(ax, world, inflation=False)
        for coll in list(ax.collections):  # draw_world's filled obstacles: redrawn below
            coll.remove()
        if len(self.corners):
            ax.add_collection(
                PolyCollection(
                    list(self.corners),
                    facecolors="none",
                    edgecolors=_UNKNOWN_EDGE,
                    linestyles="--",
                    linewidths=0.7,
                    zorder=2,
                    label="unknown obstacle",
                )
            )
        self.grown_known = PolyCollection(
            [], facecolors="#bbbbbb", edgecolors="none", alpha=0.35, zorder=1
        )
        self.known = PolyCollection(
            [],
            facecolors=_KNOWN_COLOR,
            edgecolors="#222222",
            linewidths=0.6,
            zorder=2,
            label="known obstacle",
        )
        ax.add_collection(self.grown_known)
        ax.add_collection(self.known)
        (self.trajectory,) = ax.plot([], [], zorder=5, label="trajectory", **_TRAJECTORY_STYLE)
        (self.plan,) = ax.plot([], [], zorder=4, label="current plan", **_PLAN_STYLE)
        radii = [float(sensor_range)] if rings is None else sorted(float(r) for r in rings)
        self.rings = [
            Circle(
                (0.0, 0.0),
                r,
                fill=False,
                edgecolor=_SENSOR_COLOR,
                lw=1.0 if k == len(radii) - 1 else 0.5,
                ls="-" if k == len(radii) - 1 else ":",
                zorder=6,
                label="sensor range" if k == len(radii) - 1 else None,
            )
            for k, r in enumerate(radii)
        ]
        for ring in self.rings:
            ax.add_patch(ring)
        self.robot = Circle((0.0, 0.0), radius, color=_TRAJECTORY_STYLE["color"], zorder=7)
        ax.add_patch(self.robot)

    def update(self, run: _RunArrays, index: int) -> NDArray[np.bool_]:
        """Show the state after ``index`` steps; returns the known mask."""
        pos, known, plan = navigation_frame(run, index)
        trajectory = run.trajectory
        if len(self.corners):
            self.known.set_verts(list(self.corners[known]))
            self.grown_known.set_verts(list(self.grown[known]))
        self.trajectory.set_data(trajectory[: index + 1, 0], trajectory[: index + 1, 1])
        rest = np.zeros((0, 2)) if plan is None else remaining_plan(plan, pos)
        self.plan.set_data(rest[:, 0], rest[:, 1])
        for ring in self.rings:
            ring.set_center((float(pos[0]), float(pos[1])))
        self.robot.set_center((float(pos[0]), float(pos[1])))
        return known


def _navigation_axes(world: World, width_in: float) -> tuple[Figure, Axes]:
    # 40 % wider than the map for the legend on the right (animations are not cropped)
    fig, (ax,) = _figure(1.4 * width_in, width_in * _aspect(world))
    return fig, ax


def _frame_title(title: str, index: int, steps: int, known: NDArray[np.bool_]) -> str:
    return f"{title}: step {index}/{steps}, {int(known.sum())}/{known.size} obstacles known"


def navigation_figure(
    world: World,
    run: NavigationRun,
    *,
    rings: ArrayLike | None = None,
    index: int | None = None,
    title: str | None = None,
    width_in: float = 6.0,
) -> Figure:
    """A still of a navigation after ``index`` steps (default: the final state).

    Drawn: unknown obstacles as dashed outlines, known ones filled (with their growth by the
    robot radius, faintly), the trajectory so far, the rest of the current plan (dashed), the
    robot and the sensor disc with its rings (``rings``: radii, e.g. mu_1..mu_4; None: the
    range only).
    """
    r = _RunArrays.of(run)
    i = r.steps if index is None else int(index)
    fig, ax = _navigation_axes(world, width_in)
    artists = _NavigationArtists(ax, world, r.sensor_range, rings)
    known = artists.update(r, i)
    ax.set_title(_frame_title(title or world.name, i, r.steps, known), fontsize="small")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", frameon=False)
    return fig


def plot_navigation(
    world: World,
    run: NavigationRun,
    out_path: str | os.PathLike[str],
    *,
    rings: ArrayLike | None = None,
    title: str | None = None,
    dpi: int = 200,
) -> Path:
    """Write the final state of a navigation (:func:`navigation_figure`) to .png/.svg/.pdf."""
    return save_figure(navigation_figure(world, run, rings=rings, title=title), out_path, dpi=dpi)


def animation_writer(out_path: str | os.PathLike[str], fps: int, hold_s: float = 0.0) -> Any:
    """The matplotlib writer for ``out_path``: Pillow for .gif, FFmpeg for .mp4.

    A .gif shows its last frame ``hold_s`` seconds longer (one frame with a longer duration);
    an .mp4 repeats it (:func:`animate_navigation` adds the frames).

    Raises:
        ValueError: another extension, or .mp4 without an ``ffmpeg`` executable.
    """
    from matplotlib import animation

    suffix = Path(out_path).suffix.lower()
    if suffix == ".gif":
        return _HoldingPillowWriter(fps=fps, hold_ms=round(1000.0 * hold_s))
    if suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise ValueError(
                f"out_path: writing {str(out_path)!r} (.mp4) needs ffmpeg on the PATH and "
                "none was found; write a .gif instead"
            )
        return animation.FFMpegWriter(fps=fps)
    raise ValueError(
        f"out_path: extension must be one of {ANIMATION_FORMATS}, got {str(out_path)!r}"
    )


class _HoldingPillowWriter(PillowWriter):
    """``PillowWriter`` whose last frame lasts ``hold_ms`` longer (GIF frame durations)."""

    def __init__(self, *, fps: int, hold_ms: int) -> None:
        super().__init__(fps=fps)
        self.hold_ms = int(hold_ms)

    def finish(self) -> None:
        durations = [int(1000 / self.fps)] * len(self._frames)
        durations[-1] += self.hold_ms
        self._frames[0].save(
            self.outfile, save_all=True, append_images=self._frames[1:], duration=durations, loop=0
        )


def animation_frames(steps: int, max_frames: int) -> NDArray[np.int64]:
    """Trajectory indices shown: all of 0..steps if they fit in ``max_frames``, else evenly
    spread ones with the first and the last."""
    if max_frames < 2:
        raise ValueError(f"max_frames: must be >= 2, got {max_frames!r}")
    if steps + 1 <= max_frames:
        return np.arange(steps + 1)
    return np.unique(np.round(np.linspace(0, steps, max_frames)).astype(np.int64))


def animate_navigation(
    world: World,
    run: NavigationRun,
    out_path: str | os.PathLike[str],
    *,
    rings: ArrayLike | None = None,
    title: str | None = None,
    fps: int = 10,
    max_frames: int = 200,
    hold_s: float = 1.5,
    dpi: int = 100,
    width_in: float = 6.0,
) -> Path:
    """Write an animation of a navigation (.gif with Pillow, .mp4 with ffmpeg).

    One frame per step (at most ``max_frames``, evenly spread, first and last kept), each
    drawn as :func:`navigation_figure`; the last frame is held ``hold_s`` seconds. Uses
    matplotlib's ``FuncAnimation``; the figure is laid out once.

    Returns:
        The path written (parent directories are created).

    Raises:
        ValueError: bad extension, .mp4 without ffmpeg, ``fps`` < 1, ``max_frames`` < 2.
    """
    from matplotlib.animation import FuncAnimation

    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or fps < 1:
        raise ValueError(f"fps: must be an integer >= 1, got {fps!r}")
    writer = animation_writer(out_path, int(fps), hold_s)
    r = _RunArrays.of(run)
    frames = animation_frames(r.steps, max_frames).tolist()
    if Path(out_path).suffix.lower() != ".gif":  # a .gif holds its last frame itself
        frames += [r.steps] * max(0, round(hold_s * fps))
    fig, ax = _navigation_axes(world, width_in)
    artists = _NavigationArtists(ax, world, r.sensor_range, rings)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", frameon=False)
    name = title or world.name
    ax.set_title(_frame_title(name, r.steps, r.steps, np.ones(len(world.rectangles), bool)))
    fig.canvas.draw()  # lay the figure out once, with the widest title ...
    fig.set_layout_engine("none")  # ... and keep it: constrained layout per frame is costly

    def draw(i: int) -> list[Any]:
        known = artists.update(r, i)
        ax.set_title(_frame_title(name, i, r.steps, known), fontsize="small")
        return []

    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim = FuncAnimation(fig, draw, frames=frames, blit=False, repeat=False)
    anim.save(str(out), writer=writer, dpi=dpi)
    return out


# --------------------------------------------------------------------------- scaling


def _scaling_panel(
    ax: Axes,
    x: FloatArray,
    series: Mapping[str, ArrayLike],
    is_map: NDArray[np.bool_],
    labels: Sequence[str] | None,
    ylabel: str,
) -> None:
    """One log-log panel: each series against ``x``, the generated worlds (``~is_map``)
    joined in order of ``x``, the maps as open markers (annotated with ``labels``)."""
    order = np.argsort(np.where(is_map, np.inf, x), kind="stable")
    order = order[~is_map[order]]
    for k, (name, values) in enumerate(series.items()):
        y = np.asarray(values, dtype=np.float64)
        if y.shape != x.shape:
            raise ValueError(f"series {name!r}: expected {x.shape[0]} values, got {y.shape}")
        style = _PATH_STYLES[k % len(_PATH_STYLES)]
        ok = np.isfinite(y) & (y > 0)
        line = order[ok[order]]
        ax.plot(x[line], y[line], marker="o", ms=4, label=name, **style)
        maps = np.flatnonzero(is_map & ok)
        ax.plot(x[maps], y[maps], ls="none", marker="s", ms=6, mfc="none", color=style["color"])
        for i in maps if labels is not None and k == 0 else ():
            ax.annotate(labels[i], (x[i], y[i]), xytext=(4, 2), textcoords="offset points",
                        fontsize="x-small", color=style["color"])  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("rectangles")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)


def plot_scaling(
    rectangles: ArrayLike,
    times: Mapping[str, ArrayLike],
    per_segment: Mapping[str, ArrayLike],
    out_path: str | os.PathLike[str],
    *,
    is_map: ArrayLike | None = None,
    labels: Sequence[str] | None = None,
    title: str = "Scaling with the number of rectangles",
    dpi: int = 200,
) -> Path:
    """Write the log-log scaling figure: times against rectangle count (left) and the
    checker's time per segment against it (right).

    Args:
        rectangles: (W,) rectangle count of each world.
        times: label -> (W,) seconds per world (NaN or <= 0: not drawn).
        per_segment: label -> (W,) microseconds per segment per world.
        out_path: .png, .svg or .pdf.
        is_map: (W,) True for a map world (drawn as an open square, not joined); default
            all False (every world joined in order of its count).
        labels: (W,) names, written beside the map worlds' markers.
        title: the figure's title; dpi: raster resolution (>= 150).

    Returns:
        The path written (parent directories are created).
    """
    x = np.asarray(rectangles, dtype=np.float64).reshape(-1)
    if x.size == 0 or not np.all(np.isfinite(x) & (x > 0)):
        raise ValueError(f"rectangles: expected counts > 0, got {x.tolist()}")
    maps = np.zeros(x.shape, bool) if is_map is None else np.asarray(is_map, dtype=bool)
    if maps.shape != x.shape:
        raise ValueError(f"is_map: expected {x.shape[0]} flags, got shape {maps.shape}")
    if labels is not None and len(labels) != x.size:
        raise ValueError(f"labels: expected {x.size} names, got {len(labels)}")
    fig, (left, right) = _figure(11.0, 4.2, ncols=2)
    _scaling_panel(left, x, times, maps, labels, "CPU seconds")
    _scaling_panel(right, x, per_segment, maps, labels, "checker CPU us per segment")
    left.set_title("solve times", fontsize="medium")
    right.set_title("BatchChecker per segment", fontsize="medium")
    for ax in (left, right):
        ax.legend(fontsize="small", frameon=False)
    fig.suptitle(f"{title} (open squares: world files)")
    return save_figure(fig, out_path, dpi=dpi)


# --------------------------------------------------------------------------- benchmark figures
# The figures of compare.plot (a benchmark database's runs, as arrays).

Runs = Sequence[tuple[FloatArray, FloatArray]]  # per run: (x (T,), best cost (T,))

#: Colours of OMPL's planners and of IMPSO; IMPSO configurations get :data:`_IMPSO_SHADES`.
_FIXED_COLORS = {
    "IMPSO": "#d62728",
    "PRM": "#1f77b4",
    "RRT": "#2ca02c",
    "RRTstar": "#ff7f0e",
    "PRMstar": "#9467bd",
    "RRTConnect": "#8c564b",
    "InformedRRTstar": "#e377c2",
    "BITstar": "#17becf",
    "SORRTstar": "#bcbd22",
    "AORRTC": "#7f7f7f",
}
_IMPSO_SHADES = ("#a50f15", "#fb6a4a", "#67000d", "#f768a1", "#cb181d", "#fcae91")
_OTHER_COLORS = ("#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd")

#: Font sizes of the benchmark figures (:func:`benchmark_style`).
_FONT = {"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10, "legend.fontsize": 9}
_NO_DATA = {"ha": "center", "va": "center", "rotation": 90, "fontsize": 8, "color": "#666666"}
_DASHED = {"color": "black", "linestyle": "--", "linewidth": 0.9}


def planner_colors(labels: Sequence[str]) -> dict[str, str]:
    """One colour per planner label, stable for a given list of labels."""
    colors: dict[str, str] = {}
    impso = other = 0
    for label in labels:
        if label in colors:
            continue
        if label in _FIXED_COLORS:
            colors[label] = _FIXED_COLORS[label]
        elif label.startswith("IMPSO"):
            colors[label] = _IMPSO_SHADES[impso % len(_IMPSO_SHADES)]
            impso += 1
        else:
            colors[label] = _OTHER_COLORS[other % len(_OTHER_COLORS)]
            other += 1
    return colors


def _style_labels(ax: Axes, labels: Sequence[str]) -> None:
    long = max((len(t) for t in labels), default=0) > 9 or len(labels) > 6
    ax.set_xticks(range(1, len(labels) + 1))
    ax.set_xticklabels(labels, rotation=30 if long else 0, ha="right" if long else "center")
    ax.grid(axis="y", alpha=0.3)


def _finite(values: FloatArray) -> FloatArray:
    values = np.asarray(values, dtype=np.float64)
    return values[np.isfinite(values)]


def _draw_boxes(
    ax: Axes,
    data: Sequence[FloatArray],
    positions: Sequence[float],
    colors: Sequence[str],
    width: float,
    light: bool = False,
) -> None:
    for values, x, color in zip(data, positions, colors, strict=True):
        finite = _finite(values)
        if finite.size == 0:
            ax.text(x, 0.5, "no data", transform=ax.get_xaxis_transform(), **_NO_DATA)
            continue
        style = {"facecolor": color, "edgecolor": color, "alpha": 0.35 if light else 0.8}
        ax.boxplot(
            [finite],
            positions=[x],
            widths=width,
            patch_artist=True,
            manage_ticks=False,
            boxprops={**style, "hatch": "///"} if light else style,
            flierprops={"marker": ".", "markersize": 4, "markeredgecolor": color},
            medianprops={"color": "black", "linewidth": 1.2},
        )


def boxes_figure(
    labels: Sequence[str],
    panels: Sequence[tuple[Sequence[Sequence[FloatArray]], str]],
    colors: Mapping[str, str],
    title: str,
    *,
    reference: tuple[float, str] | None = None,
) -> Figure:
    """One panel per ``(series, y label)``: a box per planner, or two per planner when
    ``series`` holds two lists (hatched: the first, raw; solid: the second, smoothed).

    Args:
        labels: planner labels (P,); ``series``: one or two lists of P arrays (NaN ignored).
        colors: label -> colour.
        title: figure title.
        reference: optional (y value, legend text) dashed line on every panel.

    Single boxes get a log axis when their positive values span more than 30x.
    """
    n, paired = len(labels), len(panels[0][0]) == 2
    width = max(4.5, 1.2 + 1.1 * n) if paired else max(4.0, 1.0 + 0.9 * n)
    fig, axes = _figure(width * len(panels), 3.6 if paired else 3.4, ncols=len(panels))
    x = np.arange(1, n + 1, dtype=np.float64)
    cols = [colors[t] for t in labels]
    for ax, (series, ylabel) in zip(axes, panels, strict=True):
        handles: list[Any] = []
        if paired:
            _draw_boxes(ax, series[0], x - 0.2, cols, 0.36, light=True)
            _draw_boxes(ax, series[1], x + 0.2, cols, 0.36)
            handles += [
                Patch(facecolor="#999999", alpha=0.35, hatch="///", label="raw"),
                Patch(facecolor="#999999", alpha=0.8, label="smoothed"),
            ]
        else:
            _draw_boxes(ax, series[0], x, cols, 0.6)
            values = np.concatenate([_finite(d) for d in series[0]]) if n else np.zeros(0)
            positive = values[values > 0]
            if positive.size and positive.max() / positive.min() > 30.0:
                ax.set_yscale("log")
        if reference is not None and math.isfinite(reference[0]):
            handles.append(ax.axhline(reference[0], label=reference[1], **_DASHED))
        if handles:
            ax.legend(handles=handles, loc="best", frameon=False)
        _style_labels(ax, labels)
        ax.set_xlim(0.4, n + 0.6)
        ax.set_ylabel(ylabel)
    fig.suptitle(title)
    return fig


def success_figure(
    labels: Sequence[str],
    solved: Sequence[int],
    runs: Sequence[int],
    colors: Mapping[str, str],
    title: str,
) -> Figure:
    """Bars of the fraction of runs with an exact solution (%), annotated ``solved/runs``."""
    fig, (ax,) = _figure(max(4.0, 1.0 + 0.9 * len(labels)), 3.2)
    rate = [100.0 * s / r if r else 0.0 for s, r in zip(solved, runs, strict=True)]
    x = np.arange(1, len(labels) + 1)
    ax.bar(x, rate, width=0.6, color=[colors[t] for t in labels], alpha=0.85)
    for xi, r, s, n in zip(x, rate, solved, runs, strict=True):
        ax.text(xi, r + 2.0, f"{s}/{n}", ha="center", va="bottom", fontsize=8)
    ax.set_ylim(0, 112)
    _style_labels(ax, labels)
    ax.set_ylabel("runs with an exact solution (%)")
    ax.set_title(title)
    return fig


def _quantiles(matrix: FloatArray) -> FloatArray:
    """(3, T) 25/50/75 % quantiles over the rows of (R, T); NaN counts as +inf (not solved)."""
    filled = np.where(np.isnan(matrix), np.inf, matrix)
    q = np.quantile(filled, [0.25, 0.5, 0.75], axis=0, method="inverted_cdf")
    return np.where(np.isfinite(q), q, np.nan)


def step_matrix(series: Runs, grid: FloatArray) -> FloatArray:
    """(R, G) value of each run's step function (x (T,), y (T,)) at ``grid`` (G,).

    The value at g is y at the last x <= g (NaN before the first sample); after the run's last
    sample the last value holds (a run that stopped keeps its final best cost).
    """
    out = np.full((len(series), grid.size), np.nan)
    for r, (x, y) in enumerate(series):
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
        k = np.searchsorted(x, grid, side="right") - 1
        valid = k >= 0
        out[r, valid] = y[k[valid]]
    return out


def convergence_figure(
    by_iteration: Mapping[str, Runs],
    by_time: Mapping[str, Runs],
    colors: Mapping[str, str],
    title: str,
    *,
    optimum: float = math.nan,
    finals: Mapping[str, tuple[float, float, float]] | None = None,
) -> Figure:
    """Best cost vs iteration (left) and vs time (right): median line, interquartile band.

    Each curve ends where the planner's longest run ends (a run that stopped earlier keeps its
    last value).

    Args:
        by_iteration: label -> runs of (iterations (T,), best cost (T,)); NaN = infeasible.
        by_time: label -> runs of (time (T,) s, best cost (T,)).
        colors: label -> colour.
        title: figure title.
        optimum: lower bound of the optimum (dashed line), world units.
        finals: label -> (iterations, time s, length m) medians of the solutions the planner
            reported, drawn as a diamond on both panels (IMPSO reports its swarm's best after
            a final refinement, which the per-iteration history does not include).
    """
    fig, axes = _figure(10.0, 3.8, ncols=2)
    panels = ((0, axes[0], by_iteration, "iteration"), (1, axes[1], by_time, "time (s)"))
    for k, ax, data, xlabel in panels:
        for label, runs in data.items():
            tops = [float(np.nanmax(x)) for x, _y in runs if x.size]
            if not tops:
                continue
            top = max(tops)
            grid = np.arange(0.0, top + 1.0) if k == 0 else np.linspace(0.0, top, 400)
            q = _quantiles(step_matrix(runs, grid))
            color = colors[label]
            ax.plot(grid, q[1], color=color, linewidth=1.6, label=f"{label} (n={len(runs)})")
            ax.fill_between(grid, q[0], q[2], color=color, alpha=0.2, linewidth=0)
        for label, final in (finals or {}).items():
            if all(math.isfinite(v) for v in final):
                ax.plot(
                    [final[k]], [final[2]], marker="D", ms=6, color=colors[label], ls="none",
                    markeredgecolor="black", label=f"{label}: reported solution (median)",
                )  # fmt: skip
        if math.isfinite(optimum):
            ax.axhline(optimum, label="optimum (lower bound)", **_DASHED)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("best path length (m)")
        ax.grid(alpha=0.3)
        if ax.has_data():
            ax.legend(loc="best", frameon=False)
        else:
            ax.text(0.5, 0.5, "no progress data", transform=ax.transAxes, ha="center")
    axes[0].set_title("IMPSO: best cost per iteration")
    axes[1].set_title("best cost over time")
    fig.suptitle(title)
    return fig


def paths_figure(
    world: World,
    paths: Mapping[str, tuple[FloatArray, FloatArray]],
    colors: Mapping[str, str],
    title: str,
) -> Figure:
    """The world with each planner's best smoothed path (solid) and its raw solution (faint).

    Args:
        paths: label -> (raw (L, 2), smoothed (L', 2)).
        colors: label -> colour.
        title: axes title.
    """
    fig, (ax,) = _figure(7.0, 5.6 * _aspect(world))
    draw_world(ax, world)
    for label, (raw, smoothed) in paths.items():
        color = colors[label]
        # IMPSO's paths on top: shortest paths of different planners often coincide
        top = 2 if label.startswith("IMPSO") else 0
        ax.plot(raw[:, 0], raw[:, 1], color=color, linewidth=0.8, alpha=0.35, zorder=4 + top)
        ax.plot(
            smoothed[:, 0], smoothed[:, 1], color=color, linewidth=1.6, zorder=5 + top, label=label
        )
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    ax.set_title(title)
    return fig


def benchmark_style() -> contextlib.AbstractContextManager[Any]:
    """The benchmark figures' font sizes for the figures created inside (text takes the
    sizes when it is created)."""
    return matplotlib.rc_context(_FONT)
