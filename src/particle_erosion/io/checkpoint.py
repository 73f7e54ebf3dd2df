"""Checkpoints: the whole state of a run in ``run.h5``'s ``/checkpoint`` group, to resume it.

``particle-erosion run CASE --out DIR --resume`` continues a run that stopped (Ctrl-C,
``--max-steps``, a crash) from the last checkpoint in ``DIR/run.h5`` and ends with the same
results, bit for bit, as a run that never stopped. A checkpoint is written at every output
interval (``run.output_interval``) and when a run stops before it is complete.

Layout (the keys of :meth:`~particle_erosion.simulation.Simulation.snapshot`)::

    /checkpoint        attrs: format, and the run's scalars (time, step, dt, next output
                       time, next parcel, exits per side, ...)
        arrays/<name>  particle arrays (contact state included), time left in the step, ...
        events/<col>   every column of the event table (a hard link to the run file's
                       ``/events/<col>`` where that holds the same values: stored once)
        ledgers/<f>    the ledgers taken at output times
        errors/        particle, reason
        tracks/        ids, step, time, x, v, status

Everything is stored at full precision (float64 as float64). A checkpoint is resumed only by
the same package version and for the same resolved configuration (``config_json``, every key
after ``--set``); a run coupled to its gas flow (``gas.flow.coupling`` ``one-way`` or
``two-way``) is refused, as the gas solver's state is not checkpointed (a frozen flow is
reloaded from ``/flow``).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import h5py
import numpy as np

from particle_erosion import __version__
from particle_erosion.errors import InputError

GROUP = "checkpoint"
FORMAT = 2
"""Version of the group's layout (2: the event table has the centre at the contact's end,
``x_end``, ``y_end``)."""


SHARED_GROUPS = {"events": "/events"}
"""Snapshot parts whose columns the run file already holds (bit for bit, as the event table
it writes): the checkpoint links to them instead of storing them again."""


class ResumeError(InputError):
    """A run that cannot be resumed: one line saying why (the CLI exits 2)."""

    def __init__(self, path: Path, why: str) -> None:
        super().__init__("--resume", str(path), why)
        self.message = f"--resume: {path}: {why}"

    def __str__(self) -> str:
        return self.message


def write_group(f: h5py.File | h5py.Group, snap: dict) -> h5py.Group:
    """Write a snapshot (nested dicts of arrays; ``scalars`` as attributes) into group
    ``/checkpoint`` of the open file ``f``, replacing one there."""
    if GROUP in f:
        del f[GROUP]
    g = f.create_group(GROUP)
    g.attrs["format"] = FORMAT
    for key, val in snap["scalars"].items():
        g.attrs[key] = val
    for name, part in snap.items():
        if name == "scalars":
            continue
        sub = g.create_group(name)
        shared = f.file.get(SHARED_GROUPS.get(name, ""))
        for key, arr in part.items():
            arr = np.asarray(arr)
            same = shared.get(key) if isinstance(shared, h5py.Group) else None
            if (isinstance(same, h5py.Dataset) and same.dtype == arr.dtype
                    and same.shape == arr.shape and same[()].tobytes() == arr.tobytes()):
                sub[key] = same  # a hard link: the same values are stored once
            elif arr.dtype == object:
                sub.create_dataset(key, data=arr.astype(str).astype(object),
                                   dtype=h5py.string_dtype())
            else:
                sub.create_dataset(key, data=arr)
    return g


def read_group(f: h5py.File | h5py.Group) -> dict:
    """The snapshot in group ``/checkpoint`` of ``f`` (inverse of :func:`write_group`)."""
    g = f[GROUP]
    snap: dict = {"scalars": {k: v for k, v in g.attrs.items() if k != "format"}}
    for name, sub in g.items():
        snap[name] = {k: (d.asstr()[()] if h5py.check_string_dtype(d.dtype) else d[()])
                      for k, d in sub.items()}
    return snap


def add_to_file(path: Path, snap: dict) -> Path:
    """Add a checkpoint to an existing run file (a copy written and renamed: a reader never
    sees half a file)."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    shutil.copyfile(path, tmp)
    with h5py.File(tmp, "r+") as f:
        write_group(f, snap)
    os.replace(tmp, path)
    return path


def _first_difference(a, b, key: str = "") -> tuple[str, object, object] | None:
    """The first key (dotted) where two JSON values differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            d = _first_difference(a.get(k), b.get(k), f"{key}.{k}" if key else k)
            if d is not None:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _first_difference(x, y, f"{key}.{i}")
            if d is not None:
                return d
        return None
    return None if a == b else (key, a, b)


def read_for_resume(path: Path, cfg) -> tuple[dict, dict]:
    """Check that the run file ``path`` can be resumed with the configuration ``cfg`` and
    return ``(snapshot, file attributes)``; otherwise raise :class:`ResumeError` saying why
    (no file, not a run file, complete, no checkpoint, another version, another case or
    configuration)."""
    path = Path(path)
    if not path.is_file():
        raise ResumeError(path, "no such file: there is no run to resume in this folder "
                          "(start it without --resume)")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise ResumeError(path, "is not a run file (HDF5)") from None
    with f:
        attrs = dict(f.attrs)
        status = str(attrs.get("status", ""))
        if status == "complete":
            raise ResumeError(path, "the run is complete: nothing to resume")
        version = str(attrs.get("package_version", "?"))
        if version != __version__:
            raise ResumeError(path, f"was written by particle-erosion {version}, this is "
                              f"{__version__}: its checkpoint is not resumed by another "
                              "version (start the run again without --resume)")
        stored = json.loads(str(attrs.get("config_json", "{}")))
        here = json.loads(cfg.model_dump_json())
        diff = _first_difference(here, stored)
        if diff is not None:
            key, now, then = diff
            raise ResumeError(path, f"the case differs from the stopped run's at {key} "
                              f"({json.dumps(now)} here, {json.dumps(then)} in the run file): "
                              "resume with the same case and --set options")
        if GROUP not in f:
            raise ResumeError(path, f"holds no checkpoint (status {status!r}: stopped before "
                              "its first step); start it again without --resume")
        if int(f[GROUP].attrs.get("format", -1)) != FORMAT:
            raise ResumeError(path, "holds a checkpoint of another layout")
        snap = read_group(f)
    problem = pair_state_problem(snap.get("pairs"), cfg.collisions.enabled)
    if problem is not None:
        raise ResumeError(path, f"{problem}; start the run again without --resume")
    return snap, attrs


def pair_state_layout() -> dict[str, tuple[int | None, ...]]:
    """The shape of each array of the pair contacts' state in a checkpoint
    (:meth:`~particle_erosion.engine.pairs.PairPhase.snapshot`): ``None`` for a length that
    varies (the rows of open contacts, clusters, ended contacts, wall members)."""
    from particle_erosion.engine import pairs as pr

    return {"ci": (None, pr.PI_FIELDS), "cs": (None, pr.PC_FIELDS), "cl_t": (None,),
            "cl_h": (None,), "events": (None, pr.PAIR_EVENT_FIELDS), "dropped": (),
            "late_onsets": (), "near_wall": (), "wall_wi": (None, pr.WI_FIELDS),
            "wall_ws": (None, pr.WS_FIELDS)}


PAIR_ROWS_TOGETHER = (("ci", "cs"), ("cl_t", "cl_h"), ("wall_wi", "wall_ws"))
"""Arrays of the pair state with one row per open contact, cluster or wall member each."""


def pair_state_problem(pairs: dict | None, collisions: bool) -> str | None:
    """What keeps the pair contacts' state ``pairs`` of a checkpoint (``None``: none in it)
    from resuming a case with ``collisions.enabled = collisions``, in words naming the
    datasets of ``/checkpoint/pairs`` missing or of another shape; ``None`` if nothing."""
    where = f"/{GROUP}/pairs"
    if pairs is None:
        return (f"holds no pair-contact state ({where}) for a case with collisions.enabled = "
                "true: a checkpoint of another layout" if collisions else None)
    if not collisions:
        return (f"holds pair-contact state ({where}) but the case has collisions.enabled = "
                "false")
    layout = pair_state_layout()
    missing = [k for k in layout if k not in pairs]
    if missing:
        return (f"its pair-contact state ({where}) lacks {', '.join(missing)}: a checkpoint "
                "of an earlier layout")
    for key, shape in layout.items():
        got = np.shape(pairs[key])
        if len(got) != len(shape) or any(w is not None and g != w
                                         for g, w in zip(got, shape, strict=True)):
            want = "(" + ", ".join("rows" if w is None else str(w) for w in shape) + ")"
            return (f"its pair-contact state ({where}) has {key} of shape {got}, not {want}: a "
                    "checkpoint of another layout")
    for a, b in PAIR_ROWS_TOGETHER:
        if np.shape(pairs[a])[0] != np.shape(pairs[b])[0]:
            return (f"its pair-contact state ({where}) has {np.shape(pairs[a])[0]} rows of {a} "
                    f"and {np.shape(pairs[b])[0]} of {b}: not one checkpoint")
    return None
