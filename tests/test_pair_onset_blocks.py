"""The pair phase's next onset from block minima (``engine.pairs._pk_set``,
``_pk_first_min``) against the scan of every pair it replaces: the same pair, ties to the
first, over long random sequences of updates."""

from __future__ import annotations

import math

import numpy as np

from particle_erosion.engine.pairs import PK_BLOCK, _pk_first_min, _pk_set


def _scan(pk, n):
    t_next, sel = math.inf, -1
    for k in range(n):
        if pk[k] < t_next:
            t_next, sel = pk[k], k
    return sel, t_next


def test_block_minima_find_the_scan_s_pair():
    rng = np.random.default_rng(21)
    for n in (0, 1, 5, PK_BLOCK - 1, PK_BLOCK, PK_BLOCK + 1, 3 * PK_BLOCK + 7, 700):
        pk = np.full(max(n, 1) + 5, np.nan)
        bm = np.full(max(n, 1) // PK_BLOCK + 2, -1.0)
        for b in range((n + PK_BLOCK - 1) // PK_BLOCK):
            bm[b] = math.inf
        pk[:n] = math.inf
        values = np.array([0.5, 0.25, 1.0, math.inf, np.nan, 0.25, 0.75])
        for k in range(n):
            _pk_set(pk, bm, n, k, float(rng.choice(values)))
        for _ in range(2000 if n else 1):
            assert _pk_first_min(pk, bm, n) == _scan(pk, n)
            if n:
                k = int(rng.integers(0, n))
                t = float(rng.choice(values)) if rng.random() < 0.7 else float(rng.random())
                _pk_set(pk, bm, n, k, t)
