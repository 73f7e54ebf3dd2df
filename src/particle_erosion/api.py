"""Run a case from Python: :func:`run_case` and its :class:`CaseResult`.

``particle_erosion.run_case`` does what ``particle-erosion run`` does (it writes the same
outputs) and hands back the impact events and the per-element erosion as NumPy arrays, and as
pandas DataFrames where pandas is installed::

    import particle_erosion as pe

    result = pe.run_case("cascade", overrides={"injection.parcels": 2000},
                         out="results/api_demo")
    print(result.summary)
    ev = result.events_frame()

Overrides are the command line's ``--set``: a dict ``{"injection.parcels": 2000}`` or a list
of ``"key=value"`` strings. A mistake in the case or an override raises
:class:`~particle_erosion.errors.InputError` naming the key and the value.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import shutil
import sys
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from particle_erosion import runner
from particle_erosion.config import CaseConfig, load_run_config, load_run_config_from_dict
from particle_erosion.errors import InputError
from particle_erosion.events import EVENT_COLUMNS
from particle_erosion.io.hdf5 import ELEMENT_UNITS

WALL_COLUMNS = ("wall_index", "side", "length", "surface_distance")
"""Columns of ``/walls`` in ``run.h5`` added to the element table: the wall each element
belongs to, its side label, its length (m) and its distance along the surface (m)."""

WALL_UNITS = {"wall_index": "", "side": "", "length": "m", "surface_distance": "m"}

TEMP_PREFIX = "particle_erosion_"
"""Prefix of the temporary output folder of a run with ``out=None``."""


@dataclass(frozen=True)
class CaseResult:
    """What a run left: its status, its summary, its tables and its files.

    Attributes
    ----------
    status : str
        ``"complete"``, ``"stopped at max_steps"``, ``"interrupted"`` (Ctrl-C) or
        ``"gas solver diverged: ..."``.
    summary : str
        The terminal summary of ``particle-erosion run`` (also in ``summary.txt``).
    events : dict of str to ndarray
        The impact event table, one row per contact: the columns of ``/events`` in
        ``run.h5`` (SI units, see :attr:`event_units`).
    elements : dict of str to ndarray
        One row per wall element (segment): the columns of ``/elements`` in ``run.h5``, and
        the element's ``wall_index``, ``side``, ``length`` and ``surface_distance`` from
        ``/walls`` (see :attr:`element_units`).
    files : dict of str to Path
        The files written (``hdf5``: ``run.h5``, ``summary``, ``walls_vtp``, the figures...).
    folder : Path
        The output folder (a temporary folder, kept, for a run with ``out=None``).
    config : CaseConfig
        The validated case, overrides applied.
    elapsed_s : float
        Wall-clock time of the run (s).
    event_units, element_units : dict of str to str
        Unit of each column (``""``: dimensionless or a count).
    pair_events : dict of str to ndarray
        With ``collisions.enabled``: the ended particle-particle contacts, one row per
        contact, the columns of ``/pair_events`` in ``run.h5`` (``docs/pair_contacts.md``);
        empty otherwise.
    """

    status: str
    summary: str
    events: dict[str, np.ndarray]
    elements: dict[str, np.ndarray]
    files: dict[str, Path]
    folder: Path
    config: CaseConfig
    elapsed_s: float
    event_units: dict[str, str] = field(default_factory=dict)
    element_units: dict[str, str] = field(default_factory=dict)
    pair_events: dict[str, np.ndarray] = field(default_factory=dict)

    def events_frame(self):
        """The impact event table as a :class:`pandas.DataFrame` (needs pandas)."""
        return _frame(self.events, "events")

    def elements_frame(self):
        """The per-element table as a :class:`pandas.DataFrame` (needs pandas)."""
        return _frame(self.elements, "elements")


def _frame(table: dict[str, np.ndarray], name: str):
    try:
        import pandas as pd
    except ImportError:
        raise ImportError(
            f"{name}_frame() needs pandas, which is not installed (pip install pandas); the "
            f"same table is in result.{name} as NumPy arrays") from None
    return pd.DataFrame(table)


def toml_value(value: object, key: str) -> str:
    """``value`` written as a TOML value (the text ``--set key=VALUE`` takes).

    Numbers, booleans, strings, lists (or tuples, NumPy arrays) and dicts (inline tables);
    ``key`` names the override in the error for anything else."""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(value, str):
        return json.dumps(value)   # a JSON string is a TOML basic string
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v, key) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(v, key)}"
                               for k, v in value.items()) + "}"
    raise InputError(f"overrides[{key!r}]", value,
                     "must be a number, a boolean, a string, a list or a dict "
                     "(TOML has no null)")


def override_items(overrides: Mapping | Sequence[str] | str | None) -> list[str]:
    """Overrides as the ``"key=value"`` strings of ``--set``: from a dict (key -> value) or a
    sequence of such strings."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        items = []
        for key, value in overrides.items():
            if not isinstance(key, str) or not key.strip() or "=" in key:
                raise InputError("overrides", key, "keys must be dotted case keys such as "
                                 "'injection.parcels'")
            items.append(f"{key}={toml_value(value, key)}")
        return items
    if isinstance(overrides, Sequence):
        bad = [o for o in overrides if not isinstance(o, str)]
        if bad:
            raise InputError("overrides", bad[0], "a list of overrides holds 'key=value' "
                             "strings, e.g. 'injection.parcels=500'")
        return list(overrides)
    raise InputError("overrides", type(overrides).__name__,
                     "must be a dict (key -> value) or a list of 'key=value' strings")


def load_case_config(case: str | os.PathLike | Mapping,
              overrides: Mapping | Sequence[str] | None = None
              ) -> tuple[CaseConfig, Path | None]:
    """Validate ``case`` (a built-in name, a path to a ``.toml`` file or a dict of its
    tables) with ``overrides``; returns the config and the folder its relative paths are
    taken from (the case file's; None for a dict: the current folder)."""
    items = override_items(overrides)
    if isinstance(case, Mapping):
        return load_run_config_from_dict(case, items, source="case dict"), None
    if isinstance(case, str | os.PathLike):
        cfg, path = load_run_config(os.fspath(case), items)
        return cfg, path.parent
    raise InputError("case", type(case).__name__,
                     "must be a built-in case name, a path to a .toml file or a dict")


def _check_max_steps(max_steps) -> int | None:
    if max_steps is None:
        return None
    if (isinstance(max_steps, bool) or not isinstance(max_steps, numbers.Integral)
            or max_steps <= 0):
        raise InputError("max_steps", max_steps, "must be an integer > 0 or None")
    return int(max_steps)


def _progress_factory():
    from particle_erosion.progress import RunProgress

    def bar(total: int, label: str = "particle steps"):
        # the command line's bar: its time estimate starts at the first step
        return RunProgress(total, label, file=sys.stderr)

    return bar


def _read_tables(run_file: Path) -> tuple[dict, dict, dict, dict]:
    """``(events, elements, event_units, element_units)`` of a run file."""
    with h5py.File(run_file, "r") as f:
        g = f["events"]
        order = [name for name, *_ in EVENT_COLUMNS if name in g]
        order += sorted(set(g) - set(order))
        events = {k: g[k][()] for k in order}
        event_units = {k: str(g[k].attrs.get("unit", "")) for k in order}
        g = f["elements"]
        order = [name for name in ELEMENT_UNITS if name in g]
        order += sorted(set(g) - set(order))
        elements = {k: g[k][()] for k in order}
        element_units = {k: str(g[k].attrs.get("unit", "")) for k in order}
        walls = f["walls"]
        for name in WALL_COLUMNS:
            if name in walls and name not in elements:
                col = walls[name][()]
                if col.dtype.kind == "S":
                    col = col.astype(str)
                elements[name] = col
                element_units[name] = WALL_UNITS[name]
    return events, elements, event_units, element_units


def run_case(case: str | os.PathLike | Mapping,
             overrides: Mapping | Sequence[str] | None = None,
             out: str | os.PathLike | None = None, *, figures: bool | None = None,
             max_steps: int | None = None, quiet: bool = True) -> CaseResult:
    """Run a case and return its result; writes the outputs of ``particle-erosion run``.

    Parameters
    ----------
    case : str, path-like or dict
        A built-in case name (``"cascade"``, see ``particle-erosion cases``), a path to a
        ``.toml`` case file, or a dict with the content of one (relative paths in it are
        taken from the current folder).
    overrides : dict or list of str, optional
        As ``--set``: ``{"injection.parcels": 2000, "contact.restitution": "0.6,0.8"}`` (values
        numbers, strings, booleans, lists or dicts) or ``["injection.parcels=2000"]``.
    out : str or path-like, optional
        Output folder (created); None: a new temporary folder, which is kept (its path is
        ``result.folder``; delete it when done).
    figures : bool, optional
        Write the PNG figures; default True with an ``out`` folder, False without.
    max_steps : int, optional
        Stop after this many time steps (status ``"stopped at max_steps"``).
    quiet : bool
        False: a progress bar and the gas flow's lines on stderr, and the summary printed.

    Returns
    -------
    CaseResult

    Raises
    ------
    InputError
        A case, override or argument that is not allowed, named with its value.
    """
    cfg, base_dir = load_case_config(case, overrides)
    steps = _check_max_steps(max_steps)
    if figures is None:
        figures = out is not None
    folder = Path(tempfile.mkdtemp(prefix=TEMP_PREFIX)) if out is None else Path(out)
    try:
        outputs = runner.run_case(
            cfg, folder, base_dir=base_dir, max_steps=steps, figures=bool(figures),
            progress_factory=None if quiet else _progress_factory(),
            log=None if quiet else (lambda line: print(line, file=sys.stderr)))
    except BaseException:
        if out is None:   # a temporary folder no result points to
            shutil.rmtree(folder, ignore_errors=True)
        raise
    if not quiet:
        print(outputs.summary)
    events, elements, event_units, element_units = _read_tables(outputs.files["hdf5"])
    with h5py.File(outputs.files["hdf5"], "r") as f:
        pair_events = ({k: v[()] for k, v in f["pair_events"].items()}
                       if "pair_events" in f else {})
    return CaseResult(status=outputs.status, summary=outputs.summary, events=events,
                      elements=elements, files=dict(outputs.files), folder=outputs.folder,
                      config=cfg, elapsed_s=outputs.elapsed_s, event_units=event_units,
                      element_units=element_units, pair_events=pair_events)
