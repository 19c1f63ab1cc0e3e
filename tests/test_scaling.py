"""compare.scaling: its lattice worlds, a quick sweep's CSV and table, its figure, bad input."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from compare import scaling
from impso_ompl.geometry import BatchChecker
from impso_ompl.plotting import plot_scaling
from impso_ompl.world import load_world

ROOT = Path(__file__).resolve().parents[1]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("n", [30, 300, 3000])
def test_lattice_worlds_are_solvable_with_a_steady_covered_fraction(n: int) -> None:
    world = scaling.lattice_world(n, seed=1)
    assert world.name == f"lattice-{n}"
    assert 0.7 * n <= len(world.rectangles) <= 1.5 * n
    assert 0.12 <= scaling.covered_fraction(world) <= 0.25
    # A hand-made certificate: the lane along x = 3 up, then the lane y = side - 3 across
    # (the rectangles keep r + 0.15 m from their 3 m cells' borders).
    side = world.bounds[2]
    lanes = [world.start, (3.0, 3.0), (3.0, side - 3.0), (side - 3.0, side - 3.0), world.goal]
    assert BatchChecker.from_world(world).paths_valid(np.array([lanes]))[0]
    assert scaling.lattice_world(n, seed=1) == world  # one seed, one world


def test_covered_fraction_counts_overlaps_once() -> None:
    world = load_world(ROOT / "worlds" / "terrain1.toml")
    area = sum(r.size[0] * r.size[1] for r in world.rectangles) / 100.0**2
    assert scaling.covered_fraction(world) == pytest.approx(area, rel=0.05)
    assert scaling.covered_fraction(world) <= area + 1e-12


def test_checker_batches_stay_in_bounds_with_short_steps() -> None:
    world = scaling.lattice_world(100, seed=1)
    walks, edges = scaling.checker_batches(world, np.random.default_rng(0))
    assert walks.shape == (*scaling.WALKS, 2) and edges.shape == (scaling.EDGES, 2, 2)
    for batch in (walks, edges):
        assert np.all(batch >= 0.0) and np.all(batch <= world.bounds[2])
        step = np.hypot(*np.diff(batch, axis=1).transpose(2, 0, 1))
        assert step.max() <= scaling.STEP + 1e-9


def test_quick_sweep_writes_csv_table_and_figure(tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["--sizes", "30", "--maps", str(ROOT / "worlds" / "warehouse.toml"), "--solves", "1"]
    args += ["--jobs", "0", "--repeat", "1", "--optimum-time", "120", "--out", str(out)]
    assert scaling.main(args) == 0
    with (out / "scaling.csv").open(encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["world"] for r in rows] == ["lattice-30", "warehouse"]
    assert list(rows[0]) == list(scaling.COLUMNS)
    worlds = [scaling.lattice_world(30, seed=1), load_world(ROOT / "worlds" / "warehouse.toml")]
    for row, world in zip(rows, worlds, strict=True):
        text = ("world", "kind", "optimum_status")
        value = {k: float(v) for k, v in row.items() if k not in text}
        assert int(value["rects"]) == len(world.rectangles)
        assert row["optimum_status"] == "ok" and 0 < value["lower"] <= value["upper"]
        assert value["optimum_peak_mb"] > 10 and value["optimum_cpu_s"] > 0
        assert value["impso_exact"] == 1 and value["first_exact"] == 1
        for key in ("impso", "first"):  # a valid path is never shorter than the lower bound
            assert value[f"{key}_length"] >= value["lower"] * (1 - 1e-9)
            gap = 100 * (value[f"{key}_length"] - value["lower"]) / value["lower"]
            assert value[f"{key}_gap_pct"] == pytest.approx(gap)
            assert 0 < value[f"{key}_cpu_s"] and 0 < value[f"{key}_s"] < 60
        for key in ("anytime", "bitstar", "rrtstar"):  # at IMPSO's paper-protocol wall time
            if key != "anytime":
                assert value[f"{key}_limit_s"] == value["impso_s"]
            if value[f"{key}_exact"]:
                assert value[f"{key}_length"] >= value["lower"] * (1 - 1e-9)
            else:
                assert math.isnan(value[f"{key}_length"])
        assert value["checker_swarm_us"] > 0 and value["checker_edges_us"] > 0
        assert value["pairs_per_segment"] >= 0
    table = (out / "scaling.md").read_text(encoding="utf-8").splitlines()
    assert len(table) == 2 + len(rows)
    assert table[0].count("|") == table[2].count("|") == table[3].count("|")
    assert "| lattice-30 |" in table[2] and "| warehouse | 23 |" in table[3]
    assert (out / "scaling.png").read_bytes().startswith(PNG_SIGNATURE)
    # --replot redraws from the CSV alone
    (out / "scaling.md").unlink()
    assert scaling.main(["--replot", "--out", str(out), "--plot", str(tmp_path / "f.svg")]) == 0
    assert (out / "scaling.md").read_text(encoding="utf-8").splitlines() == table
    assert (tmp_path / "f.svg").read_text(encoding="utf-8").lstrip().startswith("<?xml")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--sizes", "0"], "--sizes"),
        (["--sizes", "a,b"], "--sizes"),
        (["--maps", "no/such/world.toml"], "--maps"),
        (["--planners", "PRM"], "--planners"),
        (["--optimum-memory-gb", "-1"], "--optimum-memory-gb"),
        (["--solves", "0"], "--solves"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as info:
        scaling.main([*args, "--out", str(tmp_path)])
    assert info.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert needle in line


def test_plot_scaling_checks_its_data(tmp_path: Path) -> None:
    good = {"a": [1.0, 2.0]}
    path = plot_scaling([30, 100], good, good, tmp_path / "s.png", is_map=[False, True])
    assert path.read_bytes().startswith(PNG_SIGNATURE)
    with pytest.raises(ValueError, match="series 'b'"):
        plot_scaling([30, 100], {"b": [1.0]}, good, tmp_path / "s.png")
    with pytest.raises(ValueError, match="rectangles"):
        plot_scaling([0, 100], good, good, tmp_path / "s.png")
    with pytest.raises(ValueError, match="is_map"):
        plot_scaling([30, 100], good, good, tmp_path / "s.png", is_map=[True])
