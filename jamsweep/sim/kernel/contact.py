"""Linear spring-dashpot normal contacts (report Eq. 1) over a Verlet half list.

For an overlapping pair, delta = s (R_i + R_j) - |x_ij| > 0 with x_ij = x_i - x_j + shift * L and
n_ij = x_ij / |x_ij|, the force on i is (k_n delta - eta_n v_ij . n_ij) n_ij and the opposite on j.
The dashpot is not clipped (docs/physics.md section 1): that is what makes Eqs. 5-6 exact.
"""

import math

from numba import njit

# error_model="numpy": a division by zero gives inf/NaN (caught by the driver's finiteness
# checks) instead of raising ZeroDivisionError from inside a kernel.


@njit(cache=True, error_model="numpy")
def pair_forces(x, y, vx, vy, R, s, L, k_n, eta_n, nb_start, pairs, shift, fx, fy):
    """Eq. 1 forces added to fx, fy (zero them first). vx, vy: the velocities the dashpot sees.

    Shapes (N,) except the list (kernel.neighbors). Units: k_n m_u/t_u^2, eta_n m_u/t_u, l_u."""
    n_pairs = nb_start[x.shape[0]]
    ii = pairs[0]
    jj = pairs[1]
    sx = shift[0]
    sy = shift[1]
    for k in range(n_pairs):
        i = ii[k]
        j = jj[k]
        dx = x[i] - x[j] + sx[k] * L
        dy = y[i] - y[j] + sy[k] * L
        # Branch-free: about a third of the listed pairs do not touch, so a branch mispredicts
        # often; computing every pair and selecting the force is faster (benchmarks/kernel.py).
        d = math.sqrt(dx * dx + dy * dy)
        delta = s * (R[i] + R[j]) - d
        inv_d = 1.0 / d
        vn = ((vx[i] - vx[j]) * dx + (vy[i] - vy[j]) * dy) * inv_d
        fn = k_n * delta - eta_n * vn
        c = fn * inv_d if delta > 0.0 else 0.0
        fx[i] += c * dx
        fy[i] += c * dy
        fx[j] -= c * dx
        fy[j] -= c * dy


@njit(cache=True)
def contact_stats(x, y, R, s, L, k_n, nb_start, pairs, shift, n_contacts):
    """Static contact measures of the current configuration.

    Fills n_contacts (N,) int64 with each particle's number of overlaps (a self-image bond counts
    twice, as it touches two images). Returns (contacts, elastic_energy, max_overlap, virial):
    contacts = number of overlapping pairs, elastic energy = sum k_n delta^2 / 2 (m_u l_u^2/t_u^2),
    virial = sum |x_ij| k_n delta, so that the static pressure is virial / (2 L^2)."""
    n_contacts[:] = 0
    n_found = 0
    energy = 0.0
    dmax = 0.0
    virial = 0.0
    for k in range(nb_start[x.shape[0]]):
        i = pairs[0, k]
        j = pairs[1, k]
        dx = x[i] - x[j] + shift[0, k] * L
        dy = y[i] - y[j] + shift[1, k] * L
        d2 = dx * dx + dy * dy
        sig = s * (R[i] + R[j])
        if d2 < sig * sig:
            d = math.sqrt(d2)
            delta = sig - d
            n_found += 1
            energy += 0.5 * k_n * delta * delta
            virial += d * k_n * delta
            dmax = max(dmax, delta)
            n_contacts[i] += 1
            n_contacts[j] += 1
    return n_found, energy, dmax, virial


@njit(cache=True, error_model="numpy")
def elastic_forces_ref(dx0, dy0, ux, uy, R, k_n, nb_start, pairs, fx, fy):
    """Harmonic (elastic only) forces for FIRE, positions given as reference + displacement.

    dx0, dy0: per-pair reference separations (list order), ux, uy: (N,) displacements since the
    reference; the separation is dx0 + (u_i - u_j), so its round-off is ~eps |x_ij|, not eps L.
    Fills fx, fy and returns (elastic_energy, sum of contact forces, number of contacts)."""
    fx[:] = 0.0
    fy[:] = 0.0
    energy = 0.0
    fsum = 0.0
    n_found = 0
    for k in range(nb_start[ux.shape[0]]):
        i = pairs[0, k]
        j = pairs[1, k]
        dx = dx0[k] + (ux[i] - ux[j])
        dy = dy0[k] + (uy[i] - uy[j])
        d2 = dx * dx + dy * dy
        sig = R[i] + R[j]
        if d2 < sig * sig:
            d = math.sqrt(d2)
            fn = k_n * (sig - d)
            energy += 0.5 * fn * (sig - d)
            fsum += fn
            n_found += 1
            c = fn / d
            fx[i] += c * dx
            fy[i] += c * dy
            fx[j] -= c * dx
            fy[j] -= c * dy
    return energy, fsum, n_found


@njit(cache=True)
def reference_separations(x, y, L, nb_start, pairs, shift, dx0, dy0):
    """dx0[k], dy0[k] = x_i - x_j + shift * L for every listed pair (FIRE's reference)."""
    for k in range(nb_start[x.shape[0]]):
        i = pairs[0, k]
        j = pairs[1, k]
        dx0[k] = x[i] - x[j] + shift[0, k] * L
        dy0[k] = y[i] - y[j] + shift[1, k] * L
