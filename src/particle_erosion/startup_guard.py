"""Ctrl-C while the command line's modules load: one line and exit status 130, no traceback.

Importing this module (the first of the package's modules that ``particle_erosion.cli``
imports, before NumPy, SciPy and Numba, which take seconds to load on a cold machine) makes
SIGINT raise ``SystemExit(130)`` after printing one line; :func:`release` gives SIGINT back to
Python's own handler (``KeyboardInterrupt``) once the imports are done, so that a run's
Ctrl-C is handled as before (its outputs kept). Nothing changes where SIGINT is not Python's
default handler (ignored, or set by the host program) or outside the main thread.
"""

from __future__ import annotations

import signal
import sys
import threading

EXIT_INTERRUPTED = 130
"""Exit status of a program stopped by SIGINT (128 + 2), as shells report it."""


def _interrupted_while_starting(signum, frame) -> None:
    sys.stderr.write("particle-erosion: interrupted while starting\n")
    raise SystemExit(EXIT_INTERRUPTED)


_installed = (threading.current_thread() is threading.main_thread()
              and signal.getsignal(signal.SIGINT) is signal.default_int_handler)
if _installed:
    signal.signal(signal.SIGINT, _interrupted_while_starting)


def release() -> None:
    """Give SIGINT back to ``KeyboardInterrupt`` (if this module took it)."""
    global _installed
    if _installed and signal.getsignal(signal.SIGINT) is _interrupted_while_starting:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    _installed = False
