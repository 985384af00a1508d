"""A progress bar on stderr for long work: shown only on a terminal, and only after a second."""

from __future__ import annotations

import sys
import time
from typing import TextIO

DELAY = 1.0
"""Seconds before the bar appears: short runs print nothing."""


class ProgressBar:
    """Call with the fraction done (0-1); ``close()`` clears the line.

    ``enabled=False`` (``--quiet``) or a stream that is not a terminal makes it silent.
    """

    def __init__(self, label: str, *, enabled: bool = True, stream: TextIO | None = None, width: int = 30):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.label, self.width = label, width
        self.started = time.monotonic()
        self.shown = False

    def __call__(self, fraction: float, detail: str = "") -> None:
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.started
        if elapsed < DELAY and not self.shown:
            return
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(round(self.width * fraction))
        eta = elapsed * (1.0 - fraction) / fraction if fraction > 0 else float("nan")
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] "
                          f"{100 * fraction:5.1f}% {detail} ETA {_duration(eta)} ")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * (len(self.label) + self.width + 30) + "\r")
            self.stream.flush()

    @property
    def callback(self):
        """The bar itself, or None when it would stay silent (callers can then skip progress)."""
        return self if self.enabled else None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _duration(seconds: float) -> str:
    if seconds != seconds:  # nan
        return "--"
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"
