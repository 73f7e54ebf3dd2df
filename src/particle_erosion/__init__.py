"""particle_erosion: erosion from airborne particles with a soft-sphere wall-contact model.

The specification is Miranda & Palmore, "Predicting Erosion from Airborne Particles using a
Soft-Sphere Collision Model". Equation numbers in docstrings refer to that paper unless a
different reference is named.

Layout
------
contact/      spring-dashpot closures, tangential model, collision time, integrators
restitution   restitution targets (constant, Grant & Tabakoff correlation)
erosion/      erosion models (work-based, Grant & Tabakoff correlation)
gas/          drag laws and carrier-gas properties
geometry/     walls
impact        one particle hitting one flat plate (the paper's Fig. 3 set-up)
validation    the paper's validation suite (Tables 1-6)
api           run_case: a case run from Python, its events and elements as arrays
"""

__all__ = ["CaseResult", "__version__", "run_case"]

_API = {"run_case", "CaseResult"}
"""Names of :mod:`particle_erosion.api` offered here, imported on first use (so that
``import particle_erosion`` and the command line's start stay light)."""


def _installed_version() -> str:
    """The installed distribution's version (``importlib.metadata``: it reads the
    environment's package records, a fraction of a second on a cold machine, so it is looked up
    on first use, after the command line's Ctrl-C guard, ``startup_guard``, is in place)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("particle-erosion")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0.0.0+unknown"


def __getattr__(name: str):
    if name == "__version__":
        value = _installed_version()
        globals()["__version__"] = value
        return value
    if name in _API:
        from particle_erosion import api

        return getattr(api, name)
    raise AttributeError(f"module 'particle_erosion' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | _API)
