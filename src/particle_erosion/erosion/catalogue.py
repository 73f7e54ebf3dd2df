"""``particle-erosion models``: the erosion models, their constants, the rebound correlations
and the material presets, as text or as one JSON-ready dict; and the model a run's headline
erosion comes from (:func:`headline_model`)."""

from __future__ import annotations

from particle_erosion.erosion.evaluate import (
    DEFAULT_PARTICLE,
    DEFAULT_TARGET,
    MODEL_INFO,
    MODELS,
    applicability,
)
from particle_erosion.erosion.materials import (
    PA_PER_KGF_PER_MM2,
    PARTICLES,
    TARGETS,
    ParticleMaterial,
    TargetMaterial,
)
from particle_erosion.restitution import CORRELATIONS, RESTITUTION_FORMS

MPA_PER_PA = 1.0e-6
"""MPa per Pa."""

GPA_PER_PA = 1.0e-9
"""GPa per Pa."""


HEADLINE_ORDER: tuple[str, ...] = ("work", "grant-tabakoff", "oka", "dnv", "ecrc", "finnie",
                                   "bitter", "archard", "grant-tabakoff-original")
"""The order in which a run's headline erosion model is chosen: the first that applies to the
case's target and particle. The paper's work model first; then Oka (hardness and diameter
dependent, SiO2 constants), DNV's RP-O501 and E/CRC, the engineering correlations of Fluent's
and OpenFOAM's users; Finnie (cutting only), Bitter and Archard (shear work only) last.
Finnie, E/CRC and Archard apply to every pair, so there is always one."""


def headline_model(target: TargetMaterial = DEFAULT_TARGET,
                   particle: ParticleMaterial = DEFAULT_PARTICLE) -> tuple[str, dict[str, str]]:
    """The model of a run's headline erosion, and why each model before it in
    :data:`HEADLINE_ORDER` was passed over (model -> reason it does not apply)."""
    ok_for = applicability(target, particle)
    skipped: dict[str, str] = {}
    for name in HEADLINE_ORDER:
        if ok_for[name] is None:
            return name, skipped
        skipped[name] = ok_for[name]
    raise AssertionError("no erosion model applies")  # pragma: no cover: finnie always does


def _opt(value: float | None, scale: float, fmt: str) -> str:
    return "-" if value is None else format(value * scale, fmt)


def models_text() -> str:
    """The listing printed by ``particle-erosion models``."""
    lines = ["Erosion models (eroded mass in kg inside; shown in mg, per kg of particles):", ""]
    for m in MODEL_INFO.values():
        lines += [f"{m.name}", f"    reference:  {m.reference}",
                  f"    constants:  {m.parameters}", f"    inputs:     {m.inputs}"]
    lines += ["", "A run's headline erosion: the first of " + ", ".join(HEADLINE_ORDER)
              + " that applies to the case's target and particle."]
    lines += ["", "Applicable models per target (particle: quartz sand):"]
    width = max(len(k) for k in TARGETS)
    for key, t in TARGETS.items():
        ok = applicability(t, PARTICLES["quartz-sand"])
        lines.append(f"  {key:<{width}}  " + ", ".join(n for n, why in ok.items() if why is None))
    lines += ["", "Applicable models per particle (target: aluminium-2024-t3):"]
    width = max(len(k) for k in PARTICLES)
    for key, p in PARTICLES.items():
        ok = applicability(TARGETS["aluminium-2024-t3"], p)
        lines.append(f"  {key:<{width}}  " + ", ".join(n for n, why in ok.items() if why is None))
    lines += ["", "Target presets:",
              f"  {'name':<18} {'rho kg/m^3':>10} {'HV':>5} {'HB':>5} {'HV GPa':>7} "
              f"{'yield MPa':>9} {'E GPa':>6} {'nu':>5}  DNV row"]
    for key, t in TARGETS.items():
        lines.append(f"  {key:<18} {t.density:>10g} {t.vickers_hardness:>5g} "
                     f"{t.brinell_hardness:>5g} "
                     f"{t.vickers_hardness * PA_PER_KGF_PER_MM2 * GPA_PER_PA:>7.3f} "
                     f"{_opt(t.yield_strength, MPA_PER_PA, 'g'):>9} "
                     f"{_opt(t.youngs_modulus, GPA_PER_PA, 'g'):>6} "
                     f"{_opt(t.poisson_ratio, 1.0, 'g'):>5}  {t.dnv_row or '-'}")
    lines += ["", "Particle presets:",
              f"  {'name':<13} {'rho kg/m^3':>10} {'shape':<14} {'E GPa':>6} {'nu':>5}  SiO2"]
    for key, p in PARTICLES.items():
        lines.append(f"  {key:<13} {p.density:>10g} {p.shape:<14} "
                     f"{_opt(p.youngs_modulus, GPA_PER_PA, 'g'):>6} "
                     f"{_opt(p.poisson_ratio, 1.0, 'g'):>5}  {'yes' if p.silica else 'no'}")
    lines += ["", "Rebound correlations (--restitution, contact.restitution): "
              + ", ".join(RESTITUTION_FORMS) + f" (named: {', '.join(CORRELATIONS)})",
              "", "Sources: the docstrings of particle_erosion.erosion.materials and of each "
              "model's module."]
    return "\n".join(lines)



def target_data(t: TargetMaterial) -> dict:
    """A target preset's properties, units in the keys (SI; hardness numbers as HV, HB)."""
    return {"name": t.name, "density_kg_m3": t.density, "vickers_hardness_hv": t.vickers_hardness,
            "vickers_hardness_pa": t.vickers_hardness_pa,
            "brinell_hardness_hb": t.brinell_hardness, "yield_strength_pa": t.yield_strength,
            "youngs_modulus_pa": t.youngs_modulus, "poisson_ratio": t.poisson_ratio,
            "dnv_row": t.dnv_row, "bitter_deformation_factor_j_m3": t.bitter_deformation_factor,
            "bitter_cutting_factor_j_m3": t.bitter_cutting_factor, "source": t.source}


def particle_data(p: ParticleMaterial) -> dict:
    """A particle preset's properties, units in the keys (SI)."""
    return {"name": p.name, "density_kg_m3": p.density, "shape": p.shape,
            "mohs_hardness": p.mohs_hardness, "youngs_modulus_pa": p.youngs_modulus,
            "poisson_ratio": p.poisson_ratio, "silica": p.silica, "source": p.source}


def models_data() -> dict:
    """What ``particle-erosion models --json`` prints: the models (reference, constants,
    inputs), which apply to each target (with quartz sand) and to each particle (on 2024-T3),
    the order of a run's headline model, the presets and the rebound correlations."""
    quartz, alu = PARTICLES["quartz-sand"], TARGETS["aluminium-2024-t3"]
    return {
        "models": {m.name: {"reference": m.reference, "constants": m.parameters,
                            "inputs": m.inputs} for m in MODEL_INFO.values()},
        "model_order": list(MODELS),
        "headline_order": list(HEADLINE_ORDER),
        "applicable_per_target": {
            key: {"particle": "quartz-sand", "headline": headline_model(t, quartz)[0],
                  "applicable": [n for n, why in applicability(t, quartz).items() if why is None],
                  "not_applicable": {n: why for n, why in applicability(t, quartz).items()
                                     if why is not None}}
            for key, t in TARGETS.items()},
        "applicable_per_particle": {
            key: {"target": "aluminium-2024-t3", "headline": headline_model(alu, p)[0],
                  "applicable": [n for n, why in applicability(alu, p).items() if why is None],
                  "not_applicable": {n: why for n, why in applicability(alu, p).items()
                                     if why is not None}}
            for key, p in PARTICLES.items()},
        "targets": {key: target_data(t) for key, t in TARGETS.items()},
        "particles": {key: particle_data(p) for key, p in PARTICLES.items()},
        "restitution_forms": list(RESTITUTION_FORMS),
        "restitution_correlations": list(CORRELATIONS),
    }
