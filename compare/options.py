"""Command-line pieces every ``compare`` script shares: one-line errors, checked values.

:class:`Parser` is an ``argparse.ArgumentParser`` whose errors are one line on stderr
(``prog: error: argument --out: ...``) and exit status 2, without the usage block. The
``type=`` functions check a value when the command line is parsed, before any work: an output
directory or file that can be written (:func:`out_dir`, :func:`out_file`), an integer bound
below (:func:`at_least`), a finite positive number of seconds (:func:`seconds`);
:func:`impso_params` reads and checks ``--param KEY=VALUE`` items.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` with one-line errors (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def _writable_dir(path: Path, text: str) -> None:
    """Raise ``ArgumentTypeError`` unless ``path`` is, or can be made, a writable directory."""
    for existing in (path, *path.absolute().parents):
        try:
            if existing.exists():
                break
        except OSError as exc:  # a parent that may not be searched
            raise argparse.ArgumentTypeError(f"{text!r}: {exc.strerror or exc}") from None
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: {existing} is a file, not a directory")
    try:  # the only reliable test (os.access says yes to root on a read-only file system)
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{text!r}: cannot write in {existing} ({exc.strerror or exc})"
        ) from None


def out_dir(text: str) -> Path:
    """An output directory: an existing writable one, or one that can be created."""
    path = Path(text)
    _writable_dir(path, text)
    return path


def out_file(text: str) -> Path:
    """An output file: not a directory, in a directory that exists or can be created."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory, not a file")
    _writable_dir(path.absolute().parent, text)
    return path


def at_least(least: int) -> Callable[[str], int]:
    """A ``type=`` for an integer option that must be ``>= least``."""

    def integer(text: str) -> int:
        value = int(text)  # argparse turns a ValueError into "invalid integer value"
        if value < least:
            raise argparse.ArgumentTypeError(f"must be >= {least}, got {value}")
        return value

    return integer


def seconds(text: str) -> float:
    """A ``type=`` for a time limit: a finite number of seconds > 0."""
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds > 0, got {text}")
    return value


def impso_params(parser: argparse.ArgumentParser, items: Sequence[str]) -> dict[str, Any]:
    """``--param KEY=VALUE`` items as IMPSO parameters, checked now (a bad one exits 2 naming
    it). ``seed`` is refused: the scripts seed every solve themselves."""
    from impso_ompl.cli import UsageError, parse_params
    from impso_ompl.swarm.params import BY_NAME

    try:
        params = parse_params(items)  # checks every parameter it knows
        for key in params:
            if key not in BY_NAME or key == "seed":
                known = ", ".join(name for name in BY_NAME if name != "seed")
                raise UsageError(f"--param {key}: not a parameter here (known: {known})")
    except UsageError as exc:
        parser.error(str(exc))
    return params
