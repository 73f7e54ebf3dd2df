"""Restitution targets ``e_N``, ``e_T`` for a contact, as functions of the impact angle.

A contact's constants are set when it begins, from that impact's angle ``beta_1`` (between the
velocity and the wall, radians) and normal speed, and kept until it ends.

* :class:`ConstantRestitution`: the same ``e_N``, ``e_T`` for every impact (Tables 1-2).
* :class:`GrantTabakoffRestitution`: the polynomial fits of Grant & Tabakoff (1975) for sand on
  2024 aluminium, Eqs. (37)-(38).
* :class:`ForderRestitution`: the polynomial fits of Forder, Thew & Harrison (1998) for sand on
  AISI 4130 steel, as Ansys Fluent's erosion examples use them.
* :class:`TableRestitution`: a user's table of ``e_N``, ``e_T`` against the impact angle,
  interpolated linearly (CSV file or arrays).

Every correlation is checked, when it is built, to stay in (0, 1] over its angles (sampled
every :data:`RANGE_CHECK_STEP_DEG`): one that leaves it raises
:class:`~particle_erosion.errors.InputError` naming the angle. :func:`parse_restitution` turns a
name (``'grant-tabakoff'``, ``'forder'``), ``'EN[,ET]'``, ``'table:FILE.csv'`` or an inline table
(a mapping with ``angle_deg``, ``e_n``, ``e_t``) into a model.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from particle_erosion.errors import InputError, require_in_range

RANGE_CHECK_STEP_DEG = 0.05
"""Spacing (deg) of the angles at which a correlation is checked to stay in (0, 1]."""


def check_targets_in_range(name: str, beta: np.ndarray, e_n: np.ndarray,
                           e_t: np.ndarray) -> None:
    """Raise :class:`InputError` naming the first angle (deg) where ``e_N`` or ``e_T`` of the
    correlation ``name`` leaves (0, 1]."""
    for which, e in (("e_N", e_n), ("e_T", e_t)):
        bad = ~((e > 0.0) & (e <= 1.0))
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise InputError(f"{name} {which} at impact angle {math.degrees(beta[i]):.2f} deg",
                             float(e[i]), "a restitution target must be in (0, 1]")


def _check_correlation(model, low: float = 0.0, high: float = math.pi / 2) -> None:
    n = max(2, int(math.ceil(math.degrees(high - low) / RANGE_CHECK_STEP_DEG)) + 1)
    beta = np.linspace(low, high, n)
    e_n, e_t = model.targets(beta)
    check_targets_in_range(model.name, beta, np.asarray(e_n), np.asarray(e_t))

GT_NORMAL_COEFFS = (0.993, -1.76, 1.56, -0.49)
"""Eq. (37): ``e_N = 0.993 - 1.76 b + 1.56 b^2 - 0.49 b^3``, ``b`` in radians (Grant &
Tabakoff 1975)."""

GT_TANGENTIAL_COEFFS = (0.988, -1.66, 2.11, -0.67)
"""Eq. (38): ``e_T = 0.988 - 1.66 b + 2.11 b^2 - 0.67 b^3``, ``b`` in radians."""


def grant_tabakoff_restitution(beta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Grant & Tabakoff restitution fits, Eqs. (37)-(38).

    Parameters
    ----------
    beta : array_like
        Impact angle between the velocity and the wall (rad), in (0, pi/2].

    Returns
    -------
    e_n, e_t : ndarray
        Normal and tangential restitution (dimensionless).
    """
    return _engine_targets(GrantTabakoffRestitution(), beta)


def _engine_targets(model, beta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``(e_N, e_T)`` of ``model`` at the angles ``beta`` (rad) by the function a contact's
    onset calls in the engine (``engine.onset.restitution_targets``, compiled), element by
    element: the correlation is written once."""
    from particle_erosion.engine.kernels import restitution_targets  # (drops stale kernels)
    from particle_erosion.engine.tables import restitution_table

    kind, tab = restitution_table(model)
    e_n, e_t = np.vectorize(lambda b: restitution_targets(kind, tab, b),
                            otypes=[float, float])(np.asarray(beta, dtype=float))
    return (e_n[()], e_t[()]) if e_n.ndim == 0 else (e_n, e_t)


@dataclass(frozen=True)
class ConstantRestitution:
    """The same targets for every impact."""

    e_n: float
    e_t: float

    def __post_init__(self) -> None:
        require_in_range("e_n", self.e_n, 0.0, 1.0)
        require_in_range("e_t", self.e_t, 0.0, 1.0)

    name = "constant"

    def targets(self, beta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(e_N, e_T)`` for impact angles ``beta`` (rad)."""
        b = np.asarray(beta, dtype=float)
        return np.full_like(b, self.e_n), np.full_like(b, self.e_t)

    def describe(self) -> str:
        return f"{self.e_n:g},{self.e_t:g}"


@dataclass(frozen=True)
class GrantTabakoffRestitution:
    """Grant & Tabakoff (1975) correlation of the impact angle, Eqs. (37)-(38)."""

    name = "grant-tabakoff"

    def targets(self, beta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(e_N, e_T)`` for impact angles ``beta`` (rad)."""
        return grant_tabakoff_restitution(beta)

    def describe(self) -> str:
        return self.name


FORDER_NORMAL_COEFFS = (0.988, -0.78, 0.19, -0.024, 0.027)
"""``e_N = 0.988 - 0.78 b + 0.19 b^2 - 0.024 b^3 + 0.027 b^4``, ``b`` in rad (Forder, Thew &
Harrison 1998, sand on AISI 4130 steel; the form Ansys Fluent's erosion documentation and
examples quote)."""

FORDER_TANGENTIAL_COEFFS = (1.0, -0.78, 0.84, -0.21, 0.028, -0.022)
"""``e_T = 1 - 0.78 b + 0.84 b^2 - 0.21 b^3 + 0.028 b^4 - 0.022 b^5``, ``b`` in rad (Forder
et al. 1998)."""


@dataclass(frozen=True)
class ForderRestitution:
    """Forder, Thew & Harrison (1998) correlation of the impact angle.

    Fitted to sand rebounding from AISI 4130 steel (A. Forder, M. Thew, D. Harrison, "A
    numerical investigation of solid particle erosion experienced within oilfield control
    valves", Wear 216 (1998) 184-193); ``e_N`` falls from 0.988 at grazing to 0.30 at normal
    impact, ``e_T`` from 1 to a minimum of 0.79 near 34 deg and back to 0.99. Both stay in
    (0, 1] over [0, 90] deg (checked when built).
    """

    name = "forder"

    def __post_init__(self) -> None:
        _check_correlation(self)

    def targets(self, beta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(e_N, e_T)`` for impact angles ``beta`` (rad)."""
        return _engine_targets(self, beta)

    def describe(self) -> str:
        return self.name


@dataclass(frozen=True)
class TableRestitution:
    """A user's table of targets against the impact angle, interpolated linearly.

    Parameters
    ----------
    angle_deg : tuple of float
        Impact angles (deg), strictly increasing, in [0, 90]; at least two.
    e_n, e_t : tuple of float
        Targets at those angles, each in (0, 1].
    source : str
        Where the table came from (a file name, or ``'inline'``).

    Outside the table the end values are held (``numpy.interp``); linear interpolation of
    values in (0, 1] stays in (0, 1], so the range check is on the values themselves.
    """

    angle_deg: tuple[float, ...]
    e_n: tuple[float, ...]
    e_t: tuple[float, ...]
    source: str = "inline"
    name: str = field(default="table", init=False)

    def __post_init__(self) -> None:
        a = np.asarray(self.angle_deg, dtype=float)
        where = f"restitution table ({self.source})"
        if a.ndim != 1 or a.size < 2:
            raise InputError(f"{where} angle_deg", list(self.angle_deg),
                             "needs at least two angles")
        for col, vals in (("e_n", self.e_n), ("e_t", self.e_t)):
            if np.asarray(vals).shape != a.shape:
                raise InputError(f"{where} {col}", list(vals),
                                 f"needs one value per angle ({a.size})")
        if not np.all(np.isfinite(a)) or a[0] < 0.0 or a[-1] > 90.0 or np.any(np.diff(a) <= 0):
            raise InputError(f"{where} angle_deg", list(self.angle_deg),
                             "must be strictly increasing angles in [0, 90] deg")
        check_targets_in_range(where, np.radians(a), np.asarray(self.e_n, dtype=float),
                               np.asarray(self.e_t, dtype=float))

    def targets(self, beta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(e_N, e_T)`` for impact angles ``beta`` (rad)."""
        return _engine_targets(self, beta)

    def describe(self) -> str:
        return f"table:{self.source}"

    def as_dict(self) -> dict:
        """The inline form: ``{'angle_deg': [...], 'e_n': [...], 'e_t': [...]}``."""
        return {"angle_deg": list(self.angle_deg), "e_n": list(self.e_n),
                "e_t": list(self.e_t)}


TABLE_COLUMNS = ("angle_deg", "e_n", "e_t")
"""Header of a restitution table file (CSV): impact angle in degrees and the two targets."""


def read_restitution_table(path: str | Path, field: str = "--restitution") -> TableRestitution:
    """A :class:`TableRestitution` from a CSV file with the header ``angle_deg,e_n,e_t``.

    Lines starting with ``#`` are comments.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(field, str(path), "no such restitution table file")
    with p.open(newline="") as f:
        rows = [r for r in csv.reader(line for line in f if not line.lstrip().startswith("#"))
                if r and any(c.strip() for c in r)]
    if not rows or tuple(c.strip() for c in rows[0]) != TABLE_COLUMNS:
        raise InputError(f"{field} ({p.name})", rows[0] if rows else "",
                         "the first line must be the header " + ",".join(TABLE_COLUMNS))
    cols: list[list[float]] = [[], [], []]
    for lineno, r in enumerate(rows[1:], start=2):
        if len(r) != 3:
            raise InputError(f"{field} ({p.name}, row {lineno})", ",".join(r),
                             "needs three values: angle_deg,e_n,e_t")
        try:
            for c, v in zip(cols, r, strict=True):
                c.append(float(v))
        except ValueError:
            raise InputError(f"{field} ({p.name}, row {lineno})", ",".join(r),
                             "values must be numbers") from None
    return TableRestitution(tuple(cols[0]), tuple(cols[1]), tuple(cols[2]), source=p.name)


def table_from_mapping(spec: Mapping, field: str = "contact.restitution") -> TableRestitution:
    """A :class:`TableRestitution` from ``{'angle_deg': [...], 'e_n': [...], 'e_t': [...]}``."""
    keys = set(spec)
    if keys != set(TABLE_COLUMNS):
        raise InputError(field, sorted(keys), "an inline table needs exactly the keys "
                         + ", ".join(TABLE_COLUMNS))
    try:
        cols = [tuple(float(v) for v in spec[k]) for k in TABLE_COLUMNS]
    except (TypeError, ValueError):
        raise InputError(field, dict(spec), "angle_deg, e_n and e_t must be lists of numbers"
                         ) from None
    return TableRestitution(*cols)


RestitutionModel = (ConstantRestitution | GrantTabakoffRestitution | ForderRestitution
                    | TableRestitution)

CORRELATIONS = {"grant-tabakoff": GrantTabakoffRestitution, "forder": ForderRestitution}
"""Named correlations of the impact angle."""

RESTITUTION_FORMS = ("grant-tabakoff", "forder", "EN", "EN,ET", "table:FILE.csv")
"""What :func:`parse_restitution` accepts as text."""


def parse_restitution(spec, field: str = "--restitution") -> RestitutionModel:
    """A restitution model from its description.

    Accepts a model (returned as is); a mapping (an inline table, see
    :func:`table_from_mapping`) or an object with ``angle_deg``, ``e_n`` and ``e_t``
    attributes; or text: ``'grant-tabakoff'``, ``'forder'``, ``'table:FILE.csv'`` (see
    :func:`read_restitution_table`), ``'EN'`` (``e_T = e_N``) or ``'EN,ET'``, values in (0, 1].
    """
    if isinstance(spec, RestitutionModel):
        return spec
    if isinstance(spec, Mapping):
        return table_from_mapping(spec, field)
    if all(hasattr(spec, k) for k in TABLE_COLUMNS):
        return table_from_mapping({k: getattr(spec, k) for k in TABLE_COLUMNS}, field)
    if not isinstance(spec, str):
        raise InputError(field, spec, "must be a name, 'EN[,ET]', 'table:FILE.csv' or a table")
    text = spec.strip()
    if text in CORRELATIONS:
        return CORRELATIONS[text]()
    if text.startswith("table:"):
        return read_restitution_table(text.removeprefix("table:").strip(), field)
    allowed = ("must be 'grant-tabakoff', 'forder', 'table:FILE.csv', 'EN' or 'EN,ET' with "
               "values in (0, 1]")
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (1, 2):
        raise InputError(field, spec, allowed)
    values = []
    for p in parts:
        try:
            values.append(float(p))
        except ValueError:
            raise InputError(field, spec, allowed) from None
    if len(values) == 1:
        values.append(values[0])
    for v in values:
        require_in_range(field, v, 0.0, 1.0)
    return ConstantRestitution(values[0], values[1])
