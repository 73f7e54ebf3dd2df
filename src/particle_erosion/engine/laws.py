"""Constants of the laws the engine's kernels compute, beside the kernels' own.

Numba freezes an imported constant into every kernel that reads it: after changing one here,
the cached kernels are dropped on the next import of :mod:`particle_erosion.engine.kernels`
(:func:`~particle_erosion.kernel_cache.drop_stale_kernels`).
"""

from __future__ import annotations
