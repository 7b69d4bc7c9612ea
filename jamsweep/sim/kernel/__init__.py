"""Numba kernels: pure functions over arrays, in reduced units (docs/physics.md section 2).

This package imports only numpy, numba and math (and typing, for the NamedTuple records the
kernels take: records.py), never anything else from jamsweep, so the
physics can be read and tested on its own. Positions are separate x / y arrays (faster than (N, 2)
in the pair loops); radii and masses are stored at their final values R_i, m_i and scaled by the
growth factor s: r_i(t) = s R_i, m_i(t) = s^2 m_i.

Their on-disk cache is stamped with a hash of all the kernel sources (cache.py, which also uses
hashlib and os to read them), so an edit in one module recompiles the kernels of every other
one that calls it.
"""

from jamsweep.sim.kernel import cache as _cache

_cache.install()
