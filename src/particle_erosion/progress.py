"""A terminal progress bar whose time estimate leaves the start-up out.

click's own estimate is the items left times the mean time per item, sampled from the bar's
creation. A run's first update comes only after the engine's kernels are loaded or compiled
(seconds from Numba's cache, minutes on a first run) and counts a single step, so that estimate
starts as the start-up time times the number of steps (tens of minutes for a run of seconds)
and falls off slowly. :class:`RunProgress` measures the rate from its first update on.

A run does not know its number of steps beforehand (a few slow particles rebounding near the
walls can take most of them), so a run's bar follows what it knows
(:meth:`RunProgress.follow`): the fraction of the run done
(:meth:`~particle_erosion.simulation.Simulation.progress`), with the steps as a count and
what is left in words, and no time left that it cannot know.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import IO

import click

SECONDS_PER_MINUTE = 60
SECONDS_PER_HOUR = 3600

FRACTION_UNITS = 1000
"""Units of a bar that follows a fraction (1): a tenth of a per cent each."""

RENDER_INTERVAL_S = 0.1
"""Least time (s) between two redraws of the bar: a run updates it at every step, and
drawing it each time would cost more than the steps."""


def format_seconds(seconds: float) -> str:
    """``'HH:MM:SS'`` of a duration (s), rounded up to a whole second."""
    s = max(0, int(-(-seconds // 1)))
    return (f"{s // SECONDS_PER_HOUR:02d}:{s % SECONDS_PER_HOUR // SECONDS_PER_MINUTE:02d}:"
            f"{s % SECONDS_PER_MINUTE:02d}")


class RunProgress:
    """A click progress bar of ``total`` (estimated) units with a time estimate from the rate
    since the first update.

    Use it as a context manager and call :meth:`update` with the units done since the last
    call, like :func:`click.progressbar`. The bar is redrawn at most every
    :data:`RENDER_INTERVAL_S`.

    Parameters
    ----------
    total : int
        Estimated number of units (steps) of the whole task.
    label : str
        Text before the bar.
    file : file-like, optional
        Where to draw it (default: standard output); click draws nothing but the label where
        it is not a terminal.
    clock : callable, optional
        Seconds of a monotonic clock (default :func:`time.monotonic`).
    """

    def __init__(self, total: int, label: str, file: IO[str] | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        self.total = max(1, int(total))
        self.done = 0
        self._clock = clock or time.monotonic
        self._first: tuple[int, float] | None = None
        self._drawn = 0
        self._drawn_at = -float("inf")
        self._bar = click.progressbar(length=self.total, label=label, file=file,
                                      show_eta=False, item_show_func=lambda text: text)
        self._fraction: Callable[[], tuple[float, str]] | None = None
        self._shown = (0.0, "")
        """The fraction and words last drawn (a bar that follows a fraction)."""

    def follow(self, fraction: Callable[[], tuple[float, str]]) -> None:
        """Draw the fraction ``fraction()[0]`` (in ``[0, 1]``, read at each redraw) instead of
        the units done over ``total``, with the units (steps) as a count and
        ``fraction()[1]`` (what is left, in words) after it; no time left is shown: the rate
        of such a fraction does not say when it reaches 1."""
        self._fraction = fraction
        self.total = FRACTION_UNITS
        self._bar.length = FRACTION_UNITS

    def _draw(self) -> None:
        if self._fraction is None:
            self._bar.update(self.done - self._drawn, current_item=self.text())
            self._drawn = self.done
            return
        f, words = self._fraction()
        self._shown = (min(max(float(f), 0.0), 1.0), words)
        units = round(self._shown[0] * FRACTION_UNITS)
        self._bar.update(units - self._drawn, current_item=self.text())
        self._drawn = units

    def __enter__(self) -> RunProgress:
        self._bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._fraction is not None or self.done > self._drawn:
            self._draw()
        self._bar.__exit__(*exc)

    def update(self, n: int) -> None:
        """``n`` more units done."""
        self.done += int(n)
        now = self._clock()
        if self._first is None:
            self._first = (self.done, now)
        if (now - self._drawn_at >= RENDER_INTERVAL_S
                or (self._fraction is None and self.done == self.total)):
            self._draw()
            self._drawn_at = now

    def seconds_left(self) -> float | None:
        """Estimated seconds to the end, from the rate since the first update; ``None`` before
        two updates, or once more units than estimated are done."""
        if self._fraction is not None:
            return None
        if self._first is None or self.done >= self.total:
            return None
        done0, t0 = self._first
        elapsed = self._clock() - t0
        if self.done <= done0 or elapsed <= 0.0:
            return None
        return (self.total - self.done) * elapsed / (self.done - done0)

    def text(self) -> str:
        """What the bar shows after it: the time left, or that the estimate is passed (a
        bar that follows a fraction: the steps done and what is left)."""
        if self._fraction is not None:
            return f"{self.done} steps, {self._shown[1]}" if self._shown[1] else (
                f"{self.done} steps")
        if self.done >= self.total:
            return f"{self.done} steps, more than the {self.total} estimated"
        left = self.seconds_left()
        return "" if left is None else f"{format_seconds(left)} left"
