"""The records the stepping kernels take and give back, named once (numba NamedTuples).

A record of arrays is a view, not a copy: the kernels change the arrays in place, and only a
record whose arrays may be reallocated (the Verlet list grows) is returned anew. Scalars are
fixed in type here so that a kernel compiles once whatever the caller passes (an int k_n, a
numpy float) and its machine code does not depend on it.
"""

from typing import NamedTuple

import numpy as np


class Particles(NamedTuple):
    """Per-particle arrays in kernel (cell) order and the square box side."""

    x: np.ndarray
    y: np.ndarray
    R: np.ndarray  # final radii, l_u
    P: np.ndarray  # (NROWS, N) rows of kernel.integrate: velocities, forces, masses, ...
    ids: np.ndarray  # particle id of each slot
    xb: np.ndarray  # positions at the last list build
    yb: np.ndarray
    L: float


class Verlet(NamedTuple):
    """The Verlet list (CSR, kernel.neighbors) with its build scale and rebuild count.

    pairs and shift are reallocated when the list outgrows them, so a kernel that may rebuild
    returns the record; s_build and rebuilds are (1,) arrays updated in place."""

    nb_start: np.ndarray
    pairs: np.ndarray
    shift: np.ndarray
    s_build: np.ndarray  # (1,) growth scale at the last build
    rebuilds: np.ndarray  # (1,) builds so far


class MDNumerics(NamedTuple):
    """What md_steps needs of a run's settings (docs/physics.md sections 2-4)."""

    k_n: float
    eta_n: float
    h: float  # time step, t_u
    skin: float
    n_growth: int  # steps of radius growth; from there s = 1
    growth_rate: float  # g_r
    initial_fraction: float  # s at step 0

    @classmethod
    def of(cls, k_n, eta_n, h, skin, n_growth=0, growth_rate=0.0, initial_fraction=1.0):
        """Fixed scalar types (fixed diameters unless n_growth > 0)."""
        return cls(
            float(k_n),
            float(eta_n),
            float(h),
            float(skin),
            int(n_growth),
            float(growth_rate),
            float(initial_fraction),
        )


class FireNumerics(NamedTuple):
    """What fire_steps needs of the settings (kernel.fire)."""

    k_n: float
    skin: float
    dt_max: float  # t_u
    tolerance: float  # converged once max|F_i| < tolerance * mean contact force
    energy_floor: float  # unjammed once U / (N k_n) < this

    @classmethod
    def of(cls, k_n, skin, dt_max, tolerance, energy_floor):
        return cls(float(k_n), float(skin), float(dt_max), float(tolerance), float(energy_floor))


class FireState(NamedTuple):
    """FIRE's adaptive step: a run that stops and resumes with it continues bit for bit."""

    dt: float
    alpha: float
    n_positive: int  # consecutive steps with F.v > 0

    @classmethod
    def of(cls, dt, alpha, n_positive=0):
        return cls(float(dt), float(alpha), int(n_positive))


class FireReference(NamedTuple):
    """Per-pair reference separations of the current list (kernel.contact); x = x_ref + u."""

    dx0: np.ndarray
    dy0: np.ndarray


class FireOutcome(NamedTuple):
    """What a call of fire_steps ends with (status: kernel.fire's FIRE_*)."""

    status: int
    steps: int
    energy: float  # elastic energy, total
    mean_contact_force: float
    max_force: float
    contacts: int
    state: FireState
