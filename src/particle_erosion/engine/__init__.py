"""The ensemble engine's parts that the compiled kernels and the Python step share.

:mod:`~particle_erosion.engine.layout` names the columns and rows of the engine's packed
arrays (the event row, the contact state, the parameter vectors, the hot state).
"""
