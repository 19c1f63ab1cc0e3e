"""Output paths checked before any work: a writable directory, a file that can be written.

The command line (``impso-ompl plan --plot``, ``navigate --plot/--animate``) and the
``compare`` scripts (``--out``, via :mod:`compare.options`) check where their results go
before planning, so that a path that cannot be written costs one line, not a finished plan.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

__all__ = ["check_output_dir", "check_output_file"]


def _writable_dir(path: Path, text: str) -> None:
    """Raise ``ValueError`` unless ``path`` is, or can be made, a writable directory."""
    for existing in (path, *path.absolute().parents):
        try:
            if existing.exists():
                break
        except OSError as exc:  # a parent that may not be searched
            raise ValueError(f"{text!r}: {exc.strerror or exc}") from None
    if not existing.is_dir():
        raise ValueError(f"{text!r}: {existing} is a file, not a directory")
    try:  # the only reliable test (os.access says yes to root on a read-only file system)
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise ValueError(f"{text!r}: cannot write in {existing} ({exc.strerror or exc})") from None


def check_output_dir(text: str) -> Path:
    """An output directory: an existing writable one, or one that can be created.

    Raises:
        ValueError: naming the path and why (a file in the way, no permission, ...).
    """
    path = Path(text)
    _writable_dir(path, text)
    return path


def check_output_file(text: str, suffixes: Sequence[str] | None = None) -> Path:
    """An output file: not a directory, with one of ``suffixes`` (any case; None: any), in a
    directory that exists or can be created and is writable.

    Raises:
        ValueError: naming the path and why.
    """
    path = Path(text)
    if not text:
        raise ValueError("the path is empty")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise ValueError(
            f"unsupported extension {path.suffix!r} in {text!r} (use {', '.join(suffixes)})"
        )
    if path.is_dir():
        raise ValueError(f"{text!r} is a directory, not a file")
    _writable_dir(path.absolute().parent, text)
    return path
