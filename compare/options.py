"""Command-line pieces every ``compare`` script shares: one-line errors, checked values.

:class:`Parser` is an ``argparse.ArgumentParser`` whose errors are one line on stderr
(``prog: error: argument --out: ...``) and exit status 2, without the usage block. The
``type=`` functions check a value when the command line is parsed, before any work: an output
directory or file that can be written (:data:`out_dir`, :data:`out_file`), an integer bound
below (:func:`at_least`), a finite positive number of seconds (:func:`seconds`), any check
that raises ``ValueError`` (:func:`checked`);
:func:`impso_params` reads and checks ``--param KEY=VALUE`` items.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from impso_ompl.cli import OneLineParser
from impso_ompl.outputs import check_output_dir, check_output_file

#: ``argparse.ArgumentParser`` with one-line errors (exit status 2), as ``impso-ompl``'s.
Parser = OneLineParser


def checked(check: Callable[[str], Any]) -> Callable[[str], Any]:
    """A ``type=`` that returns ``check(text)``; its ``ValueError`` (a ``WorldError`` too)
    becomes argparse's one-line error naming the option."""

    def parse(text: str) -> Any:
        try:
            return check(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


#: An output directory: an existing writable one, or one that can be created.
out_dir: Callable[[str], Path] = checked(check_output_dir)
#: An output file: not a directory, in a directory that exists or can be created.
out_file: Callable[[str], Path] = checked(check_output_file)


def at_least(least: int) -> Callable[[str], int]:
    """A ``type=`` for an integer option that must be ``>= least``."""

    def integer(text: str) -> int:
        value = int(text)  # argparse turns a ValueError into "invalid integer value"
        if value < least:
            raise argparse.ArgumentTypeError(f"must be >= {least}, got {value}")
        return value

    return integer


def seconds(text: str) -> float:
    """A ``type=`` for a time limit: a finite number of seconds in (0, 1e9]
    (:data:`impso_ompl.limits.MAX_SECONDS`: OMPL's clock overflows beyond about 7.4e9 s)."""
    from impso_ompl.limits import MAX_SECONDS

    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds > 0, got {text}")
    if value > MAX_SECONDS:
        raise argparse.ArgumentTypeError(
            f"must be at most {MAX_SECONDS:g} seconds (OMPL's clock overflows beyond about "
            f"7.4e9 s), got {text}"
        )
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
