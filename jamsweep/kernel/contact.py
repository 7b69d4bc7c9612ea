"""Linear spring-dashpot normal contacts (report Eq. 1) over a Verlet half list.

For an overlapping pair, delta = s (R_i + R_j) - |x_ij| > 0 with x_ij = x_i - x_j + shift * L and
n_ij = x_ij / |x_ij|, the force on i is (k_n delta - eta_n v_ij . n_ij) n_ij and the opposite on j.
The dashpot is not clipped (PHYSICS.md section 1): that is what makes Eqs. 5-6 exact.
"""

import math

from numba import njit


@njit(cache=True)
def pair_forces(x, y, vx, vy, R, s, L, k_n, eta_n, nb_start, nb_j, nb_sx, nb_sy, fx, fy):
    """Eq. 1 forces added to fx, fy (zero them first). vx, vy: the velocities the dashpot sees.

    Shapes (N,) except the list. Units: k_n m_u/t_u^2, eta_n m_u/t_u, lengths l_u."""
    n = x.shape[0]
    for i in range(n):
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        Ri = R[i]
        fxi = 0.0
        fyi = 0.0
        for k in range(nb_start[i], nb_start[i + 1]):
            j = nb_j[k]
            dx = xi - x[j] + nb_sx[k] * L
            dy = yi - y[j] + nb_sy[k] * L
            # Branch-free: about half of the listed pairs touch, so a branch mispredicts often;
            # computing every pair and selecting the force is faster (benchmarks/kernel.py).
            d = math.sqrt(dx * dx + dy * dy)
            delta = s * (Ri + R[j]) - d
            inv_d = 1.0 / d
            nx = dx * inv_d
            ny = dy * inv_d
            vn = (vxi - vx[j]) * nx + (vyi - vy[j]) * ny
            fn = k_n * delta - eta_n * vn
            fn = fn if delta > 0.0 else 0.0
            fxi += fn * nx
            fyi += fn * ny
            fx[j] -= fn * nx
            fy[j] -= fn * ny
        fx[i] += fxi
        fy[i] += fyi


@njit(cache=True)
def contact_stats(x, y, R, s, L, k_n, nb_start, nb_j, nb_sx, nb_sy, n_contacts):
    """Static contact measures of the current configuration.

    Fills n_contacts (N,) int64 with each particle's number of overlaps (a self-image bond counts
    twice, as it touches two images). Returns (contacts, elastic_energy, max_overlap, virial):
    contacts = number of overlapping pairs, elastic energy = sum k_n delta^2 / 2 (m_u l_u^2/t_u^2),
    virial = sum |x_ij| k_n delta, so that the static pressure is virial / (2 L^2)."""
    n = x.shape[0]
    n_contacts[:] = 0
    pairs = 0
    energy = 0.0
    dmax = 0.0
    virial = 0.0
    for i in range(n):
        for k in range(nb_start[i], nb_start[i + 1]):
            j = nb_j[k]
            dx = x[i] - x[j] + nb_sx[k] * L
            dy = y[i] - y[j] + nb_sy[k] * L
            d2 = dx * dx + dy * dy
            sig = s * (R[i] + R[j])
            if d2 < sig * sig:
                d = math.sqrt(d2)
                delta = sig - d
                pairs += 1
                energy += 0.5 * k_n * delta * delta
                virial += d * k_n * delta
                if delta > dmax:
                    dmax = delta
                n_contacts[i] += 1
                n_contacts[j] += 1
    return pairs, energy, dmax, virial


@njit(cache=True)
def elastic_forces_ref(dx0, dy0, ux, uy, R, k_n, nb_start, nb_j, fx, fy):
    """Harmonic (elastic only) forces for FIRE, positions given as reference + displacement.

    dx0, dy0: per-pair reference separations (list order), ux, uy: (N,) displacements since the
    reference; the separation is dx0 + (u_i - u_j), so its round-off is ~eps |x_ij|, not eps L.
    Fills fx, fy and returns (elastic_energy, sum of contact forces, number of contacts)."""
    n = ux.shape[0]
    fx[:] = 0.0
    fy[:] = 0.0
    energy = 0.0
    fsum = 0.0
    pairs = 0
    for i in range(n):
        uxi = ux[i]
        uyi = uy[i]
        Ri = R[i]
        fxi = 0.0
        fyi = 0.0
        for k in range(nb_start[i], nb_start[i + 1]):
            j = nb_j[k]
            dx = dx0[k] + (uxi - ux[j])
            dy = dy0[k] + (uyi - uy[j])
            d2 = dx * dx + dy * dy
            sig = Ri + R[j]
            if d2 < sig * sig:
                d = math.sqrt(d2)
                delta = sig - d
                fn = k_n * delta
                energy += 0.5 * fn * delta
                fsum += fn
                pairs += 1
                fxi += fn * dx / d
                fyi += fn * dy / d
                fx[j] -= fn * dx / d
                fy[j] -= fn * dy / d
        fx[i] += fxi
        fy[i] += fyi
    return energy, fsum, pairs


@njit(cache=True)
def reference_separations(x, y, L, nb_start, nb_j, nb_sx, nb_sy, dx0, dy0):
    """dx0[k], dy0[k] = x_i - x_j + shift * L for every listed pair (FIRE's reference)."""
    for i in range(x.shape[0]):
        for k in range(nb_start[i], nb_start[i + 1]):
            j = nb_j[k]
            dx0[k] = x[i] - x[j] + nb_sx[k] * L
            dy0[k] = y[i] - y[j] + nb_sy[k] * L
