"""The ensemble engine's parts outside the compiled kernels (``docs/architecture.md``).

:mod:`~particle_erosion.engine.build` builds a run from its case (walls, domain, carrier,
injection); :mod:`~particle_erosion.engine.stepper` holds the stepping state and the compiled
kernels' buffers and calls the kernels; :mod:`~particle_erosion.engine.layout` names the
columns and rows of the engine's packed arrays (the event row, the contact state, the parameter
vectors, the hot state). The compiled kernels are one module per phase, in the one namespace
:mod:`~particle_erosion.engine.kernels`; the laws they compute are the compiled functions of
:mod:`particle_erosion.contact`, :mod:`particle_erosion.gas.drag_laws` and
:mod:`~particle_erosion.engine.flight`.
"""
