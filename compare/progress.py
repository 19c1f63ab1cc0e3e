"""A plain progress bar on stderr for long benchmark sweeps (no dependency).

On a terminal the bar redraws in place; otherwise (a log file, a pipe) it prints one line
each time another tenth of the work is done, so logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

#: Characters of the bar.
WIDTH = 24


def _clock(seconds: float) -> str:
    hours, rest = divmod(max(0, round(seconds)), 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class ProgressBar:
    """Counts finished runs out of ``total`` and shows the count, elapsed time and an ETA.

    Args:
        total: number of runs of the sweep (> 0).
        stream: where to draw (stderr by default).
        enabled: False draws nothing (messages are still printed).
        unit: what is counted (``runs``, ``solves``).
    """

    def __init__(
        self, total: int, *, stream: TextIO | None = None, enabled: bool = True, unit: str = "runs"
    ) -> None:
        self.total = max(1, int(total))
        self.done = 0
        self.unit = unit
        self.note = ""
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self._start = time.monotonic()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile = -1
        self._drawn = False

    def advance(self, count: int = 1, note: str = "") -> None:
        """Count ``count`` more finished runs; ``note`` says what is running (e.g. the planner)."""
        self.done = min(self.total, self.done + count)
        self.note = note or self.note
        self._draw()

    def message(self, text: str) -> None:
        """Print a line of text (above the bar on a terminal)."""
        if self._drawn and self._tty:
            self.stream.write("\r\033[K")
        self.stream.write(text.rstrip("\n") + "\n")
        self._drawn = False
        self._draw(force=True)

    def close(self) -> None:
        """Finish the bar's line."""
        if self.enabled and self._tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
        self._drawn = False

    def _line(self) -> str:
        fraction = self.done / self.total
        filled = round(fraction * WIDTH)
        elapsed = time.monotonic() - self._start
        eta = _clock(elapsed / fraction - elapsed) if fraction > 0 else "?"
        return (
            f"[{'#' * filled}{'.' * (WIDTH - filled)}] {self.done}/{self.total} {self.unit} "
            f"{100 * fraction:3.0f}%  elapsed {_clock(elapsed)}  eta {eta}  {self.note[:60]}"
        ).rstrip()

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        if self._tty:
            self.stream.write("\r\033[K" + self._line())
            self._drawn = True
        else:
            decile = (10 * self.done) // self.total
            if decile == self._last_decile or force:
                return
            self._last_decile = decile
            self.stream.write(self._line() + "\n")
        self.stream.flush()
