"""Errors raised for invalid user input.

Every check names the field, the value it got and what is allowed, so that the command line
can print it as one line without a traceback.
"""

from __future__ import annotations

import math
import numbers
import os
from pathlib import Path

MEMORY_FRACTION = 0.5
"""Largest fraction of the machine's available memory one run's arrays may take
(:func:`require_fits_in_memory`)."""


class InputError(ValueError):
    """A user-supplied value is outside what the model allows.

    Parameters
    ----------
    field : str
        Name of the option or configuration key.
    value : object
        The offending value.
    allowed : str
        Human-readable description of the allowed range or names.
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: {value!r} is not allowed; {allowed}")


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def require_positive(field: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it is a finite number > 0, else raise :class:`InputError`."""
    suffix = f" ({unit})" if unit else ""
    if not _is_real(value) or not math.isfinite(value) or value <= 0:
        raise InputError(field, value, f"must be a finite number > 0{suffix}")
    return float(value)


def require_in_range(
    field: str,
    value: float,
    low: float,
    high: float,
    *,
    low_open: bool = True,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``value`` if it lies in the interval, else raise :class:`InputError`.

    The interval is ``(low, high]`` by default; ``low_open`` and ``high_open`` select the ends.
    """
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    suffix = f" {unit}" if unit else ""
    interval = f"must be in {lo}{low:g}, {high:g}{hi}{suffix}"
    if not _is_real(value) or not math.isfinite(value):
        raise InputError(field, value, interval)
    below = value <= low if low_open else value < low
    above = value >= high if high_open else value > high
    if below or above:
        raise InputError(field, value, interval)
    return float(value)


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation: ``MemAvailable`` of ``/proc/meminfo``
    (Linux), else the free physical pages (``os.sysconf``); None where neither is known."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def require_fits_in_memory(field: str, value: object, count: int, bytes_each: int,
                           what: str, available: int | None = None) -> None:
    """Raise :class:`InputError` naming ``field`` when ``count`` items (``what``, e.g.
    ``"parcel"``) of ``bytes_each`` bytes exceed :data:`MEMORY_FRACTION` of ``available``
    bytes (default :func:`available_memory`; nothing is checked where that is unknown)."""
    available = available_memory() if available is None else available
    if available is None:
        return
    need = count * bytes_each
    limit = MEMORY_FRACTION * available
    if need > limit:
        raise InputError(
            field, value,
            f"needs about {need / 2**30:.3g} GiB ({count} {what}s of {bytes_each} B), above "
            f"the limit of {limit / 2**30:.3g} GiB ({MEMORY_FRACTION:g} of the "
            f"{available / 2**30:.3g} GiB of memory available): at most "
            f"{int(limit // bytes_each)} {what}s here")


def require_choice(field: str, value: str, choices: list[str] | tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`InputError`."""
    if value not in choices:
        raise InputError(field, value, "must be one of: " + ", ".join(choices))
    return value
