"""World/path figures: files by extension, inflated outlines, no matplotlib elsewhere."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from impso_ompl.geometry import Obstacles, point_distances
from impso_ompl.plotting import inflated_outlines, plot_world_paths, world_figure
from impso_ompl.world import Rectangle, World

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

WORLD = World(
    "demo",
    "two boxes, one rotated",
    (0.0, 0.0, 20.0, 10.0),
    0.5,
    (1.0, 1.0),
    (19.0, 9.0),
    (Rectangle((5.0, 5.0), (2.0, 6.0)), Rectangle((12.0, 4.0), (3.0, 2.0), 30.0)),
)
PATHS = {
    "raw": np.array([[1.0, 1.0], [8.0, 9.0], [19.0, 9.0]]),
    "smoothed": np.array([[1.0, 1.0], [4.5, 5.0], [7.0, 8.0], [13.5, 9.0], [19.0, 9.0]]),
}


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) from the IHDR chunk, which follows the 8-byte signature."""
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_png_is_written_with_signature_and_resolution(tmp_path: Path) -> None:
    out = plot_world_paths(WORLD, PATHS, tmp_path / "sub" / "world.png", title="demo", dpi=150)
    data = out.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 10_000
    width, height = png_size(data)
    assert width > 600 and height > 300  # 6 in wide at 150 dpi, cropped tightly


@pytest.mark.parametrize(("suffix", "magic"), [(".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_vector_formats_follow_the_extension(tmp_path: Path, suffix: str, magic: bytes) -> None:
    out = plot_world_paths(WORLD, PATHS, tmp_path / f"world{suffix}")
    data = out.read_bytes()
    assert data.startswith(magic) and len(data) > 2_000


def test_bad_extension_and_dpi_are_rejected(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="out_path"):
        plot_world_paths(WORLD, PATHS, tmp_path / "world.jpg")
    with pytest.raises(ValueError, match="dpi"):
        plot_world_paths(WORLD, PATHS, tmp_path / "world.png", dpi=72)
    with pytest.raises(ValueError, match="paths\\['bad'\\]"):
        plot_world_paths(WORLD, {"bad": np.zeros((3, 3))}, tmp_path / "world.png")


def test_figure_contents() -> None:
    fig = world_figure(WORLD, PATHS)
    (ax,) = fig.axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"raw", "smoothed", "start", "goal", "obstacle"} <= set(labels)
    assert ax.get_aspect() == 1.0
    faces = [len(c.get_paths()) for c in ax.collections]
    assert faces == [2, 2]  # inflated outlines, then the rectangles
    (raw,) = [line for line in ax.get_lines() if line.get_label() == "raw"]
    np.testing.assert_array_equal(np.asarray(raw.get_xydata()), PATHS["raw"])


def test_inflated_outlines_are_at_the_radius() -> None:
    obs = Obstacles.from_rectangles(WORLD.rectangles)
    outline = inflated_outlines(obs.corners(), 0.7, arc_points=9)
    assert outline.shape == (2, 36, 2)
    for m in range(2):
        d = point_distances(outline[m], obs)[:, m]
        np.testing.assert_allclose(d, 0.7, rtol=1e-12)


def test_only_plotting_imports_matplotlib() -> None:
    code = (
        "import sys, impso_ompl.smoothing, impso_ompl.metrics, impso_ompl.hypocycloid\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    root = Path(__file__).resolve().parents[1] / "impso_ompl"
    importers = {
        p.name
        for p in root.rglob("*.py")
        if "import matplotlib" in p.read_text() or "from matplotlib" in p.read_text()
    }
    assert importers <= {"plotting.py"}
