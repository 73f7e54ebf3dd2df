"""Whether the engine's compiled kernels are in Numba's on-disk cache.

The kernels of :mod:`particle_erosion.engine.kernels` are compiled on their first call and kept
on disk (``cache=True``): in ``__pycache__`` beside the module, or under ``NUMBA_CACHE_DIR``
where that is set. A cold cache (a fresh install, a new Numba or Python, an edited module, a
new processor) means a compile of about a minute before the first step; :func:`compile_notice`
says so beforehand. The test is Numba's own: an index entry for the function's current source
stamp, bytecode and processor, with its data file present, is what Numba loads instead of
compiling.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

ENGINE_COMPILE_S = 60.0
"""Seconds the first run spends compiling the engine's kernels with a cold cache: a cold
``particle-erosion run cascade`` (fresh ``NUMBA_CACHE_DIR``) minus a warm one, 64.7 - 6.1 s of
CPU (64.5 - 5.9 s wall, the machine near idle), measured by ``benchmarks/quickstart.py`` on the
development machine (2-core AMD EPYC, znver3), see ``benchmarks/README.md``. The compile runs
on one core: on an idle machine wall = CPU time."""

ENGINE_ENTRY_POINTS = ("run_workspace", "run_steps", "advance_workspace", "advance")
"""The kernels that Python calls (the others are compiled as their callees): the fused steps
(``run_steps``) and the per-step path (``advance``), each with its workspace."""


def is_cached(dispatcher) -> bool:
    """True if Numba would load ``dispatcher`` (an ``njit(cache=True)`` function) from its
    on-disk cache rather than compile it.

    True when the cache index (for this Numba version and the source file's current stamp)
    holds an entry whose key, recomputed for this processor and the function's bytecode, is
    unchanged, and whose data file exists. False for a function without ``cache=True``.
    """
    from numba.core.caching import FunctionCache

    cache = getattr(dispatcher, "_cache", None)
    if not isinstance(cache, FunctionCache):
        return False
    index = cache._cache_file._load_index()  # {} if absent, from another Numba, or stale
    codegen = dispatcher.targetctx.codegen()
    return any(cache._index_key(key[0], codegen) == key
               and os.path.exists(cache._cache_file._data_path(name))
               for key, name in index.items())


def kernels_need_compiling(names: tuple[str, ...] = ENGINE_ENTRY_POINTS) -> bool:
    """True if any of the engine's entry kernels ``names`` is not in Numba's cache."""
    from particle_erosion.engine import kernels

    return not all(is_cached(getattr(kernels, n)) for n in names)


def compile_notice() -> str | None:
    """The line to print before a run that will compile the kernels; None if they are cached.

    None too where Numba's cache internals that :func:`is_cached` reads are not as expected (a
    Numba that changed them, an unreadable cache folder): the notice is advice, not worth a
    failed run.
    """
    try:
        if not kernels_need_compiling():
            return None
    except (AttributeError, TypeError, OSError):
        return None
    return f"compiling the engine's kernels, once: about {ENGINE_COMPILE_S:.0f} s"


CONSTANTS_STAMP_SUFFIX = ".constants"
"""Suffix of the file, beside a module's Numba cache index, that holds the fingerprint of the
constants its kernels were compiled with (:func:`drop_stale_kernels`)."""


def constants_fingerprint(module) -> str:
    """SHA-256 of the values of ``module``'s global numbers, strings, tuples of them and
    arrays: what Numba freezes into a kernel that reads a global, whichever module the name
    was imported from."""
    items = []
    for name, value in sorted(vars(module).items()):
        if name.startswith("__"):
            continue
        if isinstance(value, bool | int | float | complex | str | np.generic):
            items.append(f"{name}={value!r}")
        elif isinstance(value, tuple) and all(
                isinstance(v, bool | int | float | str) for v in value):
            items.append(f"{name}={value!r}")
        elif isinstance(value, np.ndarray):
            items.append(f"{name}={value.dtype.str}{value.shape}{value.tobytes().hex()}")
    return hashlib.sha256("\n".join(items).encode()).hexdigest()


def kernels_fingerprint(modules) -> str:
    """SHA-256 of what the cached kernels of ``modules`` depend on beyond Numba's own key:
    each module's source text and the values of its globals (:func:`constants_fingerprint`).
    A kernel that calls a kernel of another module compiles that callee into itself, so an
    edit of one module makes the others' cached kernels stale too."""
    parts = []
    for module in modules:
        parts.append(Path(module.__file__).name)
        parts.append(hashlib.sha256(Path(module.__file__).read_bytes()).hexdigest())
        parts.append(constants_fingerprint(module))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _own_kernels(module) -> list:
    """The ``njit(cache=True)`` functions defined in ``module`` (not imported into it)."""
    from numba.core.caching import FunctionCache

    return [v for v in vars(module).values()
            if isinstance(getattr(v, "_cache", None), FunctionCache)
            and getattr(getattr(v, "py_func", None), "__module__", None) == module.__name__]


def drop_stale_kernels(modules, depends_on=()) -> bool:
    """Empty the on-disk cache of the kernels of ``modules`` (a module, or a tuple of modules
    whose kernels call each other) if they were compiled from other sources or other values of
    their global constants; True if it did.

    Numba keys a module's cache on that module's source stamp only, but compiles a callee of
    another module into its caller and freezes the globals a kernel reads, imported ones
    included (``engine.layout``'s indices, ``gas.drag_laws``' constants): an edit of those
    alone would leave the cached kernels stale. ``depends_on``: modules whose kernels those of
    ``modules`` compile into themselves, fingerprinted with them but whose own caches are left
    alone. The fingerprint (:func:`kernels_fingerprint`)
    is kept beside the first module's cache index; where it cannot be written (a read-only
    cache), nothing is dropped, so that a run never compiles twice for it.
    """
    if not isinstance(modules, tuple | list):
        modules = (modules,)
    kernels = [k for module in modules for k in _own_kernels(module)]
    if not kernels:
        return False
    first = modules[0]
    stamp = (Path(_own_kernels(first)[0]._cache._cache_path)
             / (Path(first.__file__).stem + CONSTANTS_STAMP_SUFFIX))
    fingerprint = kernels_fingerprint(tuple(modules) + tuple(depends_on))
    try:
        if stamp.read_text() == fingerprint:
            return False
    except OSError:
        pass  # no stamp yet: the cache may hold kernels of any sources and constants
    try:
        stamp.write_text(fingerprint)
    except OSError:
        return False
    for kernel in kernels:
        kernel._cache.flush()
    return True
