"""FIRE minimisation of the harmonic elastic energy (Bitzek et al., PRL 97, 170201, 2006).

Integrator and step-back follow FIRE 2.0 (Guenole et al., Comput. Mater. Sci. 175, 109584, 2020):
semi-implicit Euler, velocity mixing v <- (1 - alpha) v + alpha |v| F/|F|, and on uphill motion
(P = F.v <= 0) a half step back, v = 0, dt <- dt f_dec, alpha <- alpha_start. Parameters are
Bitzek's: N_min = 5, f_inc = 1.1, f_dec = 0.5, alpha_start = 0.1, f_alpha = 0.99.

Positions are x = x_ref + u with per-pair reference separations (kernel.contact): the force
round-off is ~eps |x_ij| instead of eps L, which is what lets max|F_i| reach 1e-12 of the mean
contact force. u is folded into x_ref at every list rebuild and at the end.
"""

import math

import numpy as np
from numba import njit

from jamsweep.sim.kernel.contact import elastic_forces_ref, reference_separations
from jamsweep.sim.kernel.integrate import FX, FY, INV_MASS, UX, UY, VX, VY
from jamsweep.sim.kernel.neighbors import rebuild
from jamsweep.sim.kernel.records import FireOutcome, FireReference, FireState, Verlet

N_MIN = 5
F_INC = 1.1
F_DEC = 0.5
ALPHA_START = 0.1
F_ALPHA = 0.99
DT_MIN_FRACTION = 0.02  # FIRE 2.0: dt never falls below 0.02 dt_max

FIRE_RUNNING = 0
FIRE_CONVERGED = 1
FIRE_UNJAMMED = 2
FIRE_NONFINITE = 3


@njit(cache=True)
def fold_displacements(x, y, P):
    """x += u, u = 0 (end of FIRE, or before a rebuild)."""
    ux = P[UX]
    uy = P[UY]
    for i in range(x.shape[0]):
        x[i] += ux[i]
        y[i] += uy[i]
        ux[i] = 0.0
        uy[i] = 0.0


@njit(cache=True)
def fire_prepare(particles, verlet, skin):
    """Fold u into x, rebuild the list at s = 1 and compute its reference separations.

    Returns (verlet, reference): the list may have been reallocated (the caller counts the
    rebuild if it is one: the first at the start of a minimisation is not)."""
    x, y, R, P, ids, xb, yb, L = particles
    nb_start, pairs, shift, s_build, rebuilds = verlet
    fold_displacements(x, y, P)
    pairs, shift = rebuild(x, y, L, R, 1.0, skin, xb, yb, P, ids, nb_start, pairs, shift)
    s_build[0] = 1.0
    dx0 = np.empty(pairs.shape[1], np.float64)
    dy0 = np.empty(pairs.shape[1], np.float64)
    reference_separations(x, y, L, nb_start, pairs, shift, dx0, dy0)
    return Verlet(nb_start, pairs, shift, s_build, rebuilds), FireReference(dx0, dy0)


@njit(cache=True, error_model="numpy")
def fire_steps(particles, verlet, reference, numerics, state, n_steps):
    """Up to n_steps FIRE iterations at fixed diameters (s = 1), from state with u = 0 or as left.

    Records: kernel.records. `reference` must match the current list (from `fire_prepare`);
    `state` is FIRE's adaptive step as the previous call left it. Returns
    (FireOutcome, verlet, reference), the last two possibly rebuilt.
    FireOutcome.status: FIRE_CONVERGED when max|F_i| < tolerance * mean contact force,
    FIRE_UNJAMMED when no contact is left or the elastic energy per particle / k_n < energy_floor,
    FIRE_NONFINITE on a blow-up, else FIRE_RUNNING (n_steps done)."""
    x, y, R, P, ids, xb, yb, L = particles
    nb_start, pairs, shift, s_build, counters = verlet
    k_n, skin, dt_max, tolerance, energy_floor = numerics
    dx0, dy0 = reference
    n = x.shape[0]
    vx = P[VX]
    vy = P[VY]
    fx = P[FX]
    fy = P[FY]
    ux = P[UX]
    uy = P[UY]
    inv_m = P[INV_MASS]
    dt = state.dt
    alpha = state.alpha
    n_pos = state.n_positive
    energy, fsum, contacts = elastic_forces_ref(dx0, dy0, ux, uy, R, k_n, nb_start, pairs, fx, fy)
    status = FIRE_RUNNING
    fmax = 0.0
    done = 0
    while True:
        f2max = 0.0
        power = 0.0
        v2 = 0.0
        f2 = 0.0
        for i in range(n):
            fi2 = fx[i] * fx[i] + fy[i] * fy[i]
            f2max = max(f2max, fi2)
            f2 += fi2
            v2 += vx[i] * vx[i] + vy[i] * vy[i]
            power += fx[i] * vx[i] + fy[i] * vy[i]
        fmax = math.sqrt(f2max)
        if not math.isfinite(energy + f2 + v2):
            status = FIRE_NONFINITE
            break
        if contacts == 0 or energy / (n * k_n) < energy_floor:
            status = FIRE_UNJAMMED
            break
        if fmax < tolerance * fsum / contacts:
            status = FIRE_CONVERGED
            break
        if done == n_steps:
            break
        if power > 0.0:
            n_pos += 1
            if n_pos > N_MIN:
                dt = min(dt * F_INC, dt_max)
                alpha *= F_ALPHA
        else:
            n_pos = 0
            dt = max(dt * F_DEC, DT_MIN_FRACTION * dt_max)
            alpha = ALPHA_START
            for i in range(n):
                ux[i] -= 0.5 * dt * vx[i]
                uy[i] -= 0.5 * dt * vy[i]
                vx[i] = 0.0
                vy[i] = 0.0
        # semi-implicit Euler, then mixing with the norms of the updated velocities
        v2 = 0.0
        for i in range(n):
            vx[i] += dt * fx[i] * inv_m[i]
            vy[i] += dt * fy[i] * inv_m[i]
            v2 += vx[i] * vx[i] + vy[i] * vy[i]
        mix = alpha * math.sqrt(v2 / f2) if f2 > 0.0 else 0.0
        for i in range(n):
            vx[i] = (1.0 - alpha) * vx[i] + mix * fx[i]
            vy[i] = (1.0 - alpha) * vy[i] + mix * fy[i]
            ux[i] += dt * vx[i]
            uy[i] += dt * vy[i]
        done += 1
        rebuild_now, runaway = _u_exceeds(ux, uy, skin, L)
        if runaway:  # non-finite or moved by > L: stop before any cell indexing
            status = FIRE_NONFINITE
            break
        if rebuild_now:
            rebuilt, ref = fire_prepare(
                particles, Verlet(nb_start, pairs, shift, s_build, counters), skin
            )
            pairs, shift = rebuilt.pairs, rebuilt.shift
            dx0, dy0 = ref
            counters[0] += 1
        energy, fsum, contacts = elastic_forces_ref(
            dx0, dy0, ux, uy, R, k_n, nb_start, pairs, fx, fy
        )
    mean_f = fsum / contacts if contacts > 0 else 0.0
    outcome = FireOutcome(status, done, energy, mean_f, fmax, contacts, FireState(dt, alpha, n_pos))
    return outcome, Verlet(nb_start, pairs, shift, s_build, counters), FireReference(dx0, dy0)


@njit(cache=True)
def _u_exceeds(ux, uy, skin, L):
    """(rebuild needed: 2 max|u| >= skin, runaway: some |u| >= L or non-finite)."""
    d2max = 0.0
    runaway = False
    for i in range(ux.shape[0]):
        d2 = ux[i] * ux[i] + uy[i] * uy[i]
        d2max = max(d2max, d2)
        if not (d2 < L * L):
            runaway = True
    return 2.0 * math.sqrt(d2max) >= skin, runaway
