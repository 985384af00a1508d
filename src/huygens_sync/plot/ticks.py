"""Readable tick labels for the figures' parameter axes."""

from __future__ import annotations


def readable_log_ticks(axis) -> None:
    """On a log-scaled matplotlib ``axis``: ticks at 1, 2 and 5 × 10^k, labelled as plain
    numbers (``60``, ``200``, ``0.5``; not ``6×10¹``), no minor labels."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    axis.set_minor_formatter(NullFormatter())
