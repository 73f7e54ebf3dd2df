"""A finely sub-stepped velocity-Verlet reference for one contact on any wall set.

Used to measure the ``exact`` integrator where its closed form is not exact: on curved walls
(polylines approximating a leading edge), whose normal turns during the contact. The reference
integrates the same model with the same rules as the ensemble engine, but by brute force:

* the contact constants are set at onset from the velocity and the onset normal, exactly as
  the engine does (:meth:`~particle_erosion.contact.model.ContactModel.constants_arrays`);
* at every sub-step the deepest contact feature (face or vertex,
  :func:`~particle_erosion.geometry.query.contact_features`) gives the normal and the overlap;
  the tangential spring is a stretch vector rotated into the new tangent plane;
* velocity Verlet with the dashpots on the end-of-step velocity (closed form for a linear
  dashpot), no gas.

The sub-step is ``t_col / n_sub``; with ``n_sub`` in the thousands its own error is far below
that of the ``exact`` pieces, so the difference measures the latter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from particle_erosion.contact.collision_time import curvature_stiffness_factor
from particle_erosion.contact.model import ContactModel
from particle_erosion.geometry.query import contact_features, swept_contact_time
from particle_erosion.geometry.walls import WallSet


@dataclass(frozen=True)
class ReferenceContact:
    """Result of :func:`verlet_contact` (SI units)."""

    v_in: np.ndarray
    v_out: np.ndarray
    n_in: np.ndarray
    e_n_target: float
    e_t_target: float
    work_normal: float
    work_tangential: float
    substeps: int

    @property
    def e_n(self) -> float:
        return float(np.dot(self.v_out, self.n_in) / -np.dot(self.v_in, self.n_in))

    @property
    def e_t(self) -> float:
        vt = self.v_in - np.dot(self.v_in, self.n_in) * self.n_in
        mag = float(np.hypot(*vt))
        return float(np.dot(self.v_out, vt / mag) / mag) if mag > 0 else float("nan")


def _deepest(x: np.ndarray, radius: float, walls: WallSet):
    cf = contact_features(x[None, :], radius, walls)
    if cf.particle.size == 0:
        return 0.0, None
    k = int(np.argmin(cf.distance))
    return radius - float(cf.distance[k]), cf.normal[k]


def verlet_contact(walls: WallSet, x0, v0, diameter: float, density: float,
                   model: ContactModel, n_sub: int = 2000, max_flight: float = 1.0,
                   curvature: float = 0.0) -> ReferenceContact:
    """Fly from ``x0`` with ``v0`` (vacuum) to the first contact and integrate it.

    Parameters
    ----------
    walls : WallSet
    x0, v0 : (float, float)
        Start position (m) and velocity (m/s), clear of the walls.
    diameter, density : float
        Particle (m, kg/m^3).
    model : ContactModel
    n_sub : int
        Sub-steps per collision-time parameter ``t_col``.
    max_flight : float
        Longest flight (s) searched for the first contact.
    curvature : float
        Curvature (1/m) of the centre's path where the wall bends towards the particle (0 on
        flat and convex walls): the contact's rates are raised by the concave floor's
        ``lambda`` (``collision_time.curvature_stiffness_factor``, docs/concave_contacts.md),
        set once at onset as the engine sets it.
    """
    r = 0.5 * diameter
    m = density * np.pi / 6.0 * diameter**3
    x = np.asarray(x0, dtype=float).copy()
    v = np.asarray(v0, dtype=float).copy()
    sw = swept_contact_time(x[None, :], v[None, :], r, walls, max_flight)
    t_hit = float(sw.t[0])
    if not np.isfinite(t_hit):
        raise ValueError("the particle hits no wall")
    x = x + v * t_hit
    n = sw.normal[0].copy()
    vn = float(np.dot(v, n))
    vt = v - vn * n
    k = model.constants_arrays(m, diameter, -vn, float(np.hypot(*vt)))
    lam = 1.0
    if curvature > 0.0:
        lam = float(curvature_stiffness_factor(model.max_overlap_fraction * diameter,
                                               float(k["k_n"]) / m, float(k["e_n"]),
                                               float(np.hypot(*vt)), curvature))
    k_n, eta_n = float(k["k_n"]) * lam**2, float(k["eta_n"]) * lam
    k_t, eta_t = float(k["k_t"]) * lam**2, float(k["eta_t"]) * lam
    h = float(k["t_col"]) / lam / n_sub
    v_in, n_in = v.copy(), n.copy()
    stretch = np.zeros(2)
    overlap = 0.0

    def force(overlap, n, stretch, v):
        t = np.array([-n[1], n[0]])
        fn = k_n * overlap - eta_n * float(np.dot(v, n))
        ft = -k_t * float(np.dot(stretch, t)) - eta_t * float(np.dot(v, t))
        return fn * n + ft * t, fn, ft

    f, fn, ft = force(overlap, n, stretch, v)
    w_n = w_t = 0.0
    steps = 0
    while True:
        steps += 1
        t_old = np.array([-n[1], n[0]])
        vn_old, vt_old = float(np.dot(v, n)), float(np.dot(v, t_old))
        v_half = v + 0.5 * h * f / m
        x_new = x + h * v_half
        stretch = stretch + h * float(np.dot(v_half, t_old)) * t_old
        overlap_new, n_new = _deepest(x_new, r, walls)
        if n_new is None or overlap_new <= 0.0:
            v = v_half
            x = x_new
            break
        mag = float(np.hypot(*stretch))
        stretch = stretch - float(np.dot(stretch, n_new)) * n_new
        smag = float(np.hypot(*stretch))
        stretch = stretch * (mag / smag) if smag > 0 else np.zeros(2)
        t_new = np.array([-n_new[1], n_new[0]])
        a = 0.5 * h / m
        vh_n, vh_t = float(np.dot(v_half, n_new)), float(np.dot(v_half, t_new))
        vn_new = (vh_n + a * k_n * overlap_new) / (1.0 + a * eta_n)
        vt_new = (vh_t - a * k_t * float(np.dot(stretch, t_new))) / (1.0 + a * eta_t)
        v = vn_new * n_new + vt_new * t_new
        f_new, fn_new, ft_new = force(overlap_new, n_new, stretch, v)
        w_n -= 0.5 * h * (fn * vn_old + fn_new * vn_new)
        w_t -= 0.5 * h * (ft * vt_old + ft_new * vt_new)
        x, n, f, fn, ft, overlap = x_new, n_new, f_new, fn_new, ft_new, overlap_new
    return ReferenceContact(v_in, v, n_in, float(k["e_n"]), float(k["e_t"]), w_n, w_t, steps)
