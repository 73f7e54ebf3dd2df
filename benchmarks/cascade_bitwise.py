r"""Bit-for-bit check of a cascade run against a stored reference run.h5.

Compares every dataset of ``/events`` and ``/particles`` of two ``run.h5`` files with
``np.array_equal`` (NaN equal to NaN) and prints one line per dataset, then ``ALL EQUAL`` or
the number of datasets that differ (exit status 1). Used to check that a change of the engine
leaves the default ``particle-erosion run cascade`` unchanged:

    .venv/bin/particle-erosion run cascade --out /tmp/c --quiet --no-figures
    .venv/bin/python benchmarks/cascade_bitwise.py REFERENCE.h5 /tmp/c/run.h5

The default cascade has the paper's geometry (the stator row raised by its ``row_offset``,
leading edges 0.9 mm apart) since issue 14; a reference run.h5 of an earlier version (up to
67034b0) holds the rows level with each other. Compare against one with the offset set to 0,
which reproduces it bit for bit (checked against the run of 67034b0: ALL EQUAL):

    .venv/bin/particle-erosion run cascade --set walls.1.row_offset=0 --out /tmp/c0 --quiet \
        --no-figures

With ``--common`` a dataset that only one file has (a column added to the event table since
the reference was written) is listed as ``only in ...`` and not counted as a difference; the
datasets both have must still be equal.
"""

from __future__ import annotations

import argparse
import sys

import h5py
import numpy as np

GROUPS = ("events", "particles")
"""The groups whose every dataset must be equal."""


def equal(a: np.ndarray, b: np.ndarray) -> bool:
    """True where ``a`` and ``b`` have the same shape, dtype and values (NaN equal to NaN)."""
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reference")
    ap.add_argument("candidate")
    ap.add_argument("--common", action="store_true",
                    help="compare only the datasets both files have")
    args = ap.parse_args(argv)
    bad = 0
    with h5py.File(args.reference, "r") as ref, h5py.File(args.candidate, "r") as new:
        for group in GROUPS:
            names = sorted(set(ref[group]) | set(new[group]))
            for name in names:
                if name not in ref[group] or name not in new[group]:
                    where = "reference" if name in ref[group] else "candidate"
                    if args.common:
                        print(f"{group}/{name}: only in {where} (not compared)")
                    else:
                        print(f"{group}/{name}: missing in "
                              f"{'candidate' if where == 'reference' else 'reference'}")
                        bad += 1
                    continue
                a, b = ref[group][name][()], new[group][name][()]
                ok = equal(a, b)
                bad += not ok
                print(f"{group}/{name}: {'equal' if ok else 'DIFFERENT'} {a.shape}")
    print("ALL EQUAL" if bad == 0 else f"{bad} DATASETS DIFFER")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
