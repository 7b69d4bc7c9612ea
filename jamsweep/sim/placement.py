"""Initial configuration of a run: particle types and random positions from the sample's seed
(docs/physics.md section 3)."""

from __future__ import annotations

import numpy as np

from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.kernel import initial
from jamsweep.sim.spec import RunSpec


def final_diameters(spec: RunSpec) -> np.ndarray:
    """sigma_i(t_0): the first N/2 ids are large (1), the rest small (1/rho)."""
    return np.where(np.arange(spec.n_particles) < spec.n_particles // 2, 1.0, 1.0 / spec.rho)


def initial_configuration(spec: RunSpec) -> tuple[np.ndarray, np.ndarray]:
    """Initial positions (N, 2) and final diameters (N,) of a spec, from its sample's seed.

    Types: the first N/2 ids are large (sigma = 1), the rest small (sigma = 1/rho). Positions are
    drawn in units of L so that one sample gives the same random numbers at every target phi."""
    n, L = spec.n_particles, spec.box_length
    diam = final_diameters(spec)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(spec.sample_entropy)))
    if spec.init == "random":
        return rng.random((n, 2)) * L, diam
    order = rng.permutation(n)  # insertion order mixes the two species
    r0 = 0.5 * diam[order] * spec.initial_fraction
    x, y = np.empty(n), np.empty(n)
    nc, count, members = initial.rsa_cells(L, 2 * r0.max(), 2 * r0.min())
    placed, tries = 0, 0
    while placed < n:
        batch = rng.random((2, max(4 * n, 4096))) * L
        placed, used = initial.rsa_place(
            x, y, r0, placed, batch[0], batch[1], L, nc, count, members
        )
        tries += used
        if tries > 1000 * n:
            raise SimulationFailure(
                "init",
                f"RSA could not place {n} disks at phi(0) = "
                f"{spec.phi * spec.initial_fraction**2:.3f}",
            )
    pos = np.empty((n, 2))
    pos[order, 0], pos[order, 1] = x, y
    return pos, diam
