"""JSON outputs (``summary.json``, ``--json``): plain JSON, with no NaN or Infinity.

Numbers that are not finite (an undefined rate, a model's NaN) are written as ``null``; NumPy
scalars and arrays become numbers and lists; paths become strings.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np


def jsonable(obj):
    """``obj`` with every value made JSON-ready: NumPy to Python, non-finite floats to None,
    tuples to lists, paths to strings (dict keys to strings)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [jsonable(v) for v in obj.tolist()]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, bytes):
        return obj.decode()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def dumps(obj) -> str:
    """``obj`` as indented JSON text (see :func:`jsonable`)."""
    return json.dumps(jsonable(obj), indent=2, allow_nan=False)


def write_json(path: str | os.PathLike[str], obj) -> Path:
    """Write ``obj`` as JSON to ``path`` (through a temporary name, so a reader never sees
    half a file); returns the path."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(dumps(obj) + "\n")
    os.replace(tmp, path)
    return path
