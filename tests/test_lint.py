"""Lint is part of the test command: ruff must pass over the package, scripts and tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean() -> None:
    cmd = [sys.executable, "-m", "ruff"]
    proc = subprocess.run(
        [*cmd, "check", "impso_ompl", "compare", "tests"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
