"""Numba kernels: pure functions over arrays, in reduced units (docs/physics.md section 2).

This package imports only numpy, numba and math, never anything else from jamsweep, so the
physics can be read and tested on its own. Positions are separate x / y arrays (faster than (N, 2)
in the pair loops); radii and masses are stored at their final values R_i, m_i and scaled by the
growth factor s: r_i(t) = s R_i, m_i(t) = s^2 m_i.
"""
