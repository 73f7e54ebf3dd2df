"""Erosion per wall element from the impact events (the output users look at).

Per element: eroded mass, erosion depth (mass / (target density x element length x span)),
number of impacts (parcels, and real particles), mean impact angle and speed, erosion per
kilogram of injected particles, and the rates a user compares with Fluent's or OpenFOAM's
erosion rate: the erosion rate (kg/m^2/s, per unit area of the wall of depth ``span``) and the
recession rate of the wall (m/s and mm/year) at the case's particle mass flow rate. The run
stands for an exposure of ``injected mass / mass flow rate`` seconds; the rates are the
element's eroded mass and depth over that time. Everything in SI (kg, m, rad, m/s, kg/m^2/s);
``recession_rate_mm_per_year`` is the one named conversion; callers convert the rest at the
edges (mg, um, deg).

Each event's eroded mass is spread over the elements of its contact footprint
(:mod:`particle_erosion.erosion.spread`: uniformly along the wall's arc length from the contact
point at onset to the contact point at the end), so the mass, depth and rates per element
converge as the wall is refined; the counts, mean angle and mean speed are those of the contacts
that began on the element.

No erosion is lost silently: an event whose eroded mass is not finite (NaN: a model that has no
value for it, see :mod:`particle_erosion.erosion.evaluate`) adds nothing to its element's mass
and is counted in that element's ``impacts_left_out``, which a run's summary reports.
"""

from __future__ import annotations

import numpy as np

from particle_erosion.erosion.spread import FootprintShares
from particle_erosion.units import MM_PER_M, SECONDS_PER_YEAR


def exposure_time(injected_mass: float, mass_flow_rate: float | None) -> float:
    """Time (s) that ``injected_mass`` (kg) of particles stands for at ``mass_flow_rate``
    (kg/s); NaN where either is not > 0 (no rate can be given)."""
    if mass_flow_rate is None or not mass_flow_rate > 0.0 or not injected_mass > 0.0:
        return float("nan")
    return float(injected_mass) / float(mass_flow_rate)


def finite_sums(element: np.ndarray, erosion: np.ndarray, n_elements: int,
                shares: FootprintShares | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per element: the sum of the finite ``erosion`` values (kg) of the events, each shared
    over its footprint (``shares``, :func:`~particle_erosion.erosion.spread.footprint_shares`;
    None: each event wholly on its onset element ``element``), and how many events that began
    on the element were left out for a non-finite value."""
    el = np.asarray(element, dtype=np.int64)
    ero = np.asarray(erosion, dtype=float)
    bad = ~np.isfinite(ero)
    shares = FootprintShares.onset(el, n_elements) if shares is None else shares
    mass = shares.per_element(np.where(bad, 0.0, ero))
    return mass, np.bincount(el[bad], minlength=n_elements)


def element_erosion(events: dict, n_elements: int, length: np.ndarray, target_density: float,
                    span: float, injected_mass: float, mass_flow_rate: float | None = None,
                    erosion: np.ndarray | None = None,
                    shares: FootprintShares | None = None) -> dict[str, np.ndarray]:
    """Aggregate event columns (see :data:`~particle_erosion.events.EVENT_COLUMNS`) per element.

    Parameters
    ----------
    events : dict
        Event columns; ``erosion`` already includes each parcel's weight.
    n_elements : int
    length : ndarray
        Element lengths (m).
    target_density : float
        kg/m^3.
    span : float
        Depth of the 2D wall (m).
    injected_mass : float
        Mass of real particles injected (kg).
    mass_flow_rate : float, optional
        The case's particle mass flow rate (kg/s); without it the rates are NaN.
    erosion : ndarray, optional
        Eroded mass of each event (kg, parcel weight included) of the model the table is for
        (default the events' own ``erosion``, the work model's).
    shares : FootprintShares, optional
        How each event's erosion is spread over the elements
        (:func:`~particle_erosion.erosion.spread.footprint_shares`); default none: each event
        wholly on its onset element (the mesh-dependent assignment, for tables without the
        walls).

    Returns
    -------
    dict
        ``erosion_kg``, ``impacts_left_out`` (events of non-finite erosion, not in
        ``erosion_kg``, counted on their onset element), ``depth_m``, ``impacts`` (contacts
        that began on the element, as are ``impacts_real``, ``mean_angle_rad`` and
        ``mean_speed_m_s``), ``erosion_per_kg_particles`` (kg/kg), ``erosion_rate_kg_per_m2_s``,
        ``recession_rate_m_s`` and ``recession_rate_mm_per_year``, one value per element.
    """
    el = np.asarray(events["element"], dtype=np.int64)
    w = np.asarray(events["weight"], dtype=float)
    ero = np.asarray(events["erosion"] if erosion is None else erosion, dtype=float)
    mass, left_out = finite_sums(el, ero, n_elements, shares)
    impacts = np.bincount(el, minlength=n_elements)
    real = np.bincount(el, weights=w, minlength=n_elements)
    with np.errstate(invalid="ignore", divide="ignore"):
        angle = np.bincount(el, weights=w * events["angle"], minlength=n_elements) / real
        speed = np.bincount(el, weights=w * events["speed"], minlength=n_elements) / real
    area = length * span
    exposure = exposure_time(injected_mass, mass_flow_rate)
    rate = mass / area / exposure
    recession = rate / target_density
    return {
        "erosion_kg": mass,
        "impacts_left_out": left_out,
        "depth_m": mass / (target_density * area),
        "impacts": impacts,
        "impacts_real": real,
        "mean_angle_rad": angle,
        "mean_speed_m_s": speed,
        "erosion_per_kg_particles": mass / injected_mass if injected_mass > 0 else mass * 0.0,
        "erosion_rate_kg_per_m2_s": rate,
        "recession_rate_m_s": recession,
        "recession_rate_mm_per_year": recession * SECONDS_PER_YEAR * MM_PER_M,
    }
