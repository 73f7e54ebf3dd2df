"""Every erosion model of the package, evaluated on the same recorded impacts.

The event table holds, per impact, the speed and angle just before contact, the particle's
mass and diameter, the works of the contact forces and the targets set at onset; from these each
model gives an eroded mass without re-running the trajectories. Models (kg per event, times the
parcel weight), for a target and a particle material (default: quartz sand on 2024-T3
aluminium, Grant & Tabakoff's pair):

``work``                  the paper's work model (Section VI), as recorded by the run
``grant-tabakoff``        Grant & Tabakoff's correlation, the paper's angle function
``grant-tabakoff-original``  the same with Grant & Tabakoff's original angle function
``finnie``                Finnie (1960), OpenFOAM's form (``K = psi = 2``, ``c = 1``), flow
                          stress = the target's Vickers hardness
``dnv``                   DNVGL-RP-O501 (2015), ``K U^n F(alpha)`` with the target's Table 3-1
                          row (aluminium 2024-T3: the RP's "aluminium" row)
``oka``                   Oka et al. (2005) with the SiO2 constants
``ecrc``                  E/CRC, Zhang et al. (2007), the target's Brinell hardness and the
                          particle's shape factor
``archard``               Archard wear from the tangential work (Rocky's form), ``k = 1e-2``
``bitter``                Bitter (1963) deformation plus cutting wear

:func:`applicability` says which models have constants for a pair; the others are left out of
:func:`evaluate_models`'s result (never given invented constants).

What is not finite, and how it is counted. Grant & Tabakoff's two models give every impact a
finite erosion: beyond their range (normal speed above 190.5 m/s, ``R_T < 0``) the normal term
``K3 V_n^4`` is kept and the tangential one left out
(:func:`~particle_erosion.erosion.grant_tabakoff.grant_tabakoff_erosion_split`); those oblique
impacts are the ones :func:`tangential_left_out` flags (the run counts them in its summary's
warnings). The work model is finite too (:mod:`~particle_erosion.erosion.work_model`). Events no
model accepts (a non-finite value, an angle outside [0, pi/2], a mass or diameter <= 0) give NaN
for the standard models; a table of per-element totals leaves NaN out and counts it
(:func:`~particle_erosion.erosion.maps.element_erosion`'s ``left_out``, the run's
``left_out_<model>`` and summary warnings), never silently.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from particle_erosion.erosion import archard, bitter, dnv, ecrc, finnie, oka
from particle_erosion.erosion.grant_tabakoff import grant_tabakoff_erosion_split
from particle_erosion.erosion.grant_tabakoff import tangential_left_out as gt_tangential_left_out
from particle_erosion.erosion.materials import (
    ALUMINIUM_2024_T3,
    QUARTZ_SAND,
    ParticleMaterial,
    TargetMaterial,
    valid_impacts,
)
from particle_erosion.errors import InputError

DEFAULT_TARGET = ALUMINIUM_2024_T3
"""Target of the models by default (Grant & Tabakoff's alloy)."""

DEFAULT_PARTICLE = QUARTZ_SAND
"""Particle by default (Grant & Tabakoff's erodent)."""

DNV_TARGET = dnv.DEFAULT_MATERIAL
"""DNV's Table 3-1 row of the default target: ``'aluminium'``."""


@dataclass(frozen=True)
class ModelInfo:
    """What ``particle-erosion models`` prints about a model."""

    name: str
    reference: str
    parameters: str
    inputs: str


MODEL_INFO: dict[str, ModelInfo] = {m.name: m for m in (
    ModelInfo("work", "the paper, Section VI (Eqs. 36-46)",
              "C_n, C_t closed from Grant & Tabakoff at each impact's speed, angle and target "
              "restitution", "work_normal, work_tangential (J), targets e_N, e_T"),
    ModelInfo("grant-tabakoff", "Grant & Tabakoff (1975), the paper's Eq. 44",
              "K1 = 3.67e-3 mg/kg (ft/s)^-2, K12 = 0.585, K3 = 6e-9 mg/kg (ft/s)^-4, "
              "beta_0 = 20 deg", "speed, angle, mass"),
    ModelInfo("grant-tabakoff-original", "Grant & Tabakoff (1975), original angle function",
              "as grant-tabakoff, f = (1 + CK K12 sin(beta pi / (2 beta_0)))^2",
              "speed, angle, mass"),
    ModelInfo("finnie", "Finnie (1960); OpenFOAM ParticleErosion",
              f"K = {finnie.FORCE_RATIO_K:g}, psi = {finnie.CONTACT_DEPTH_RATIO_PSI:g}, "
              f"c = {finnie.CUTTING_FRACTION:g}, p = target Vickers hardness",
              "speed, angle, mass; target HV, density"),
    ModelInfo("dnv", "DNVGL-RP-O501 (2015), Sec. 3, Table 3-1",
              f"ductile F: A = {dnv.DUCTILE_A:g}, B = {dnv.DUCTILE_B:g}, C = {dnv.DUCTILE_C:g}, "
              f"k = {dnv.DUCTILE_K:g}; K, n of the target's row", "speed, angle, mass"),
    ModelInfo("oka", "Oka, Okamura & Yoshida (2005), SiO2 constants",
              f"K = {oka.K_MM3_PER_KG:g} mm^3/kg, k1 = {oka.K1_HARDNESS_EXPONENT:g}, "
              f"k2 = {oka.K2_COEFF:g} Hv^{oka.K2_HARDNESS_EXPONENT:g}, "
              f"k3 = {oka.K3_DIAMETER_EXPONENT:g}, V' = {oka.REFERENCE_SPEED:g} m/s, "
              f"D' = {oka.REFERENCE_DIAMETER * 1e6:g} um, n1 = {oka.N1_COEFF:g} "
              f"Hv^{oka.N1_HARDNESS_EXPONENT:g}, n2 = {oka.N2_COEFF:g} "
              f"Hv^{oka.N2_HARDNESS_EXPONENT:g}", "speed, angle, mass, diameter; target HV"),
    ModelInfo("ecrc", "Zhang et al. (2007), E/CRC",
              f"C = {ecrc.C_ECRC:g}, BH^{ecrc.BRINELL_EXPONENT:g}, n = "
              f"{ecrc.VELOCITY_EXPONENT:g}, F_s sharp 1 / semi-rounded 0.53 / rounded 0.2",
              "speed, angle, mass; target HB; particle shape"),
    ModelInfo("archard", "Archard (1953), shear-work form (Rocky)",
              f"k = {archard.WEAR_COEFFICIENT:g}, H = target Vickers hardness",
              "work_tangential (J); target HV, density"),
    ModelInfo("bitter", "Bitter (1963), Parts I-II",
              f"K = {bitter.ELASTIC_LIMIT_COEFF:g} y^2.5 rho_p^-0.5 k^2, C = "
              f"{bitter.CUTTING_C_COEFF:g}/y (rho_p/y)^0.25, K1 = {bitter.CUTTING_K1_COEFF:g} "
              "y^2 (y/rho_p)^0.25 k^2; epsilon, Q of the target",
              "speed, angle, mass; target y, E, nu, epsilon, Q; particle E, nu, density"),
)}
"""Reference, constants and inputs of every model."""

MODELS = tuple(MODEL_INFO)
"""Every model's name, in the order of the tables."""


def _gt_pair(t: TargetMaterial, p: ParticleMaterial) -> str | None:
    if t != ALUMINIUM_2024_T3 or not p.silica:
        return "fitted for quartz sand on 2024 aluminium only"
    return None


def _needs_silica(what: str) -> Callable[[TargetMaterial, ParticleMaterial], str | None]:
    def check(t: TargetMaterial, p: ParticleMaterial) -> str | None:
        return None if p.silica else f"{what} are for quartz (SiO2) particles only"
    return check


def _dnv(t: TargetMaterial, p: ParticleMaterial) -> str | None:
    if t.dnv_row is None:
        return f"DNV's Table 3-1 has no row for {t.name}"
    return _needs_silica("DNV's constants")(t, p)


def _bitter(t: TargetMaterial, p: ParticleMaterial) -> str | None:
    try:
        bitter.constants(t, p)
    except InputError as err:
        return f"no {err.field} for this pair"
    return None


_APPLICABLE: dict[str, Callable[[TargetMaterial, ParticleMaterial], str | None]] = {
    "work": _gt_pair,
    "grant-tabakoff": _gt_pair,
    "grant-tabakoff-original": _gt_pair,
    "finnie": lambda t, p: None,
    "dnv": _dnv,
    "oka": _needs_silica("Oka's K, k1, k3"),
    "ecrc": lambda t, p: None,
    "archard": lambda t, p: None,
    "bitter": _bitter,
}


def applicability(target: TargetMaterial = DEFAULT_TARGET,
                  particle: ParticleMaterial = DEFAULT_PARTICLE) -> dict[str, str | None]:
    """For every model of :data:`MODELS`: None if it has constants for ``particle`` on
    ``target``, else the reason it does not apply."""
    return {name: _APPLICABLE[name](target, particle) for name in MODELS}


def check_models(names: list[str] | tuple[str, ...], field: str = "--models") -> tuple[str, ...]:
    """``names`` if each is a model of :data:`MODELS`, else :class:`InputError`."""
    for n in names:
        if n not in MODEL_INFO:
            raise InputError(field, n, "must be one of: " + ", ".join(MODELS))
    return tuple(names)


def _standard(name: str, speed: np.ndarray, beta: np.ndarray, m: np.ndarray, d: np.ndarray,
              t: TargetMaterial, p: ParticleMaterial) -> np.ndarray:
    """Eroded mass per particle (kg) of a speed-angle model on valid events."""
    if name == "finnie":
        return finnie.finnie_erosion(m, speed, beta, t.flow_stress_pa, t.density)
    if name == "dnv":
        return dnv.dnv_erosion(m, speed, beta, t.dnv_row)
    if name == "oka":
        return oka.oka_erosion(m, speed, beta, d, t.vickers_hardness_gpa, t.density)
    if name == "ecrc":
        return ecrc.ecrc_erosion(m, speed, beta, t.brinell_hardness, ecrc.shape_factor(p.shape))
    if name == "bitter":
        return bitter.bitter_erosion(m, speed, beta, bitter.constants(t, p))
    raise KeyError(name)


def tangential_left_out(events: dict) -> np.ndarray:
    """The events whose tangential erosion Grant & Tabakoff's range leaves out (oblique, normal
    speed above 190.5 m/s): the work model and both Grant & Tabakoff models keep only their
    normal term there."""
    return gt_tangential_left_out(np.asarray(events["speed"], dtype=float),
                        np.asarray(events["angle"], dtype=float))


def evaluate_models(events: dict, target: TargetMaterial = DEFAULT_TARGET,
                    particle: ParticleMaterial = DEFAULT_PARTICLE,
                    models: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """Eroded mass (kg) of every event for every applicable model.

    Parameters
    ----------
    events : dict
        Event columns (:data:`~particle_erosion.events.EVENT_COLUMNS`): ``speed``, ``angle``,
        ``mass``, ``diameter``, ``weight``, ``erosion`` and, for Archard, ``work_tangential``.
    target, particle
        Materials (default: quartz sand on 2024-T3).
    models : tuple of str, optional
        Names to evaluate (default all of :data:`MODELS`); those :func:`applicability` rejects
        for the pair are left out of the result.

    Returns
    -------
    dict
        Model name -> kg per event (parcel weight included), in the order of :data:`MODELS`.
    """
    wanted = check_models(models) if models is not None else MODELS
    ok_for = applicability(target, particle)
    names = [n for n in MODELS if n in wanted and ok_for[n] is None]
    speed = np.asarray(events["speed"], dtype=float)
    beta = np.asarray(events["angle"], dtype=float)
    w = np.asarray(events["weight"], dtype=float)
    m = np.asarray(events["mass"], dtype=float)
    d = np.asarray(events["diameter"], dtype=float)
    valid = valid_impacts(speed, beta, m, d)
    out: dict[str, np.ndarray] = {}
    for name in names:
        val = np.full(speed.size, np.nan)
        if name == "work":
            val = np.asarray(events["erosion"], dtype=float)
        elif name.startswith("grant-tabakoff"):
            form = "original" if name.endswith("original") else "paper"
            if np.any(valid):
                val[valid] = w[valid] * grant_tabakoff_erosion_split(
                    m[valid], speed[valid], beta[valid], form)[0]
        elif name == "archard":
            if "work_tangential" in events:
                wt = np.asarray(events["work_tangential"], dtype=float)
                good = valid & np.isfinite(wt)
                val[good] = w[good] * archard.archard_erosion(
                    wt[good], target.vickers_hardness_pa, target.density)
        elif np.any(valid):
            val[valid] = w[valid] * _standard(name, speed[valid], beta[valid], m[valid],
                                              d[valid], target, particle)
        out[name] = val
    return out
