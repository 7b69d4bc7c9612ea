"""Velocity Verlet for m_i(t) x_i'' = F_i (Eq. 1) with Lubachevsky-Stillinger radius growth (Eq. 2).

Per-particle state lives in one (NROWS, N) float64 array P so that a cell-order rebuild permutes
everything in one place; x, y, R (final radii) and ids are separate arrays.

One step n -> n+1 (t = n h, exactly; never accumulated):
  a_n = F_n / (s_n^2 m_i)                 masses grow with the diameters, m_i(t) = s^2 m_i
  v <- v + h/2 a_n;  x <- x + h v         half kick, drift
  v_pred = v + h/2 a_n                    predicted v_{n+1}, seen by the dashpot (second order)
  rebuild the Verlet list if needed, at scale s_{n+1}
  F_{n+1} = F(x_{n+1}, v_pred, s_{n+1});  v <- v + h/2 F_{n+1} / (s_{n+1}^2 m_i)
Using the predicted rather than the half-step velocity in the dashpot keeps the scheme second
order for eta_n > 0 (the two-disk test measures it); with eta_n = 0 this is plain velocity Verlet.
"""

import math

import numpy as np
from numba import njit

from jamsweep.sim.kernel.contact import pair_forces
from jamsweep.sim.kernel.neighbors import rebuild
from jamsweep.sim.kernel.records import Verlet

# rows of the per-particle array P
VX, VY, FX, FY, VPX, VPY, MASS, INV_MASS, UX, UY = range(10)
NROWS = 10

STATUS_OK = 0
STATUS_NONFINITE = 1


@njit(cache=True)
def growth_scale(step, n_growth, growth_rate, initial_fraction, h):
    """s = sigma(t)/sigma(t_0) after `step` steps: f (1 + g_r n h); exactly 1 from n_growth on."""
    if step >= n_growth:
        return 1.0
    return initial_fraction * (1.0 + growth_rate * step * h)


@njit(cache=True, error_model="numpy")
def md_steps(particles, verlet, numerics, step0, n_steps):
    """Advance n_steps from step0 (records: kernel.records). On entry and exit P[VX], P[VY] hold
    full-step velocities and P[FX], P[FY] the forces of the current state.

    Inside the chunk the two half kicks of consecutive steps are fused into the drift loop (same
    arithmetic, so the result does not depend on how a run is cut into chunks).
    Returns (status, steps_done, verlet): the list arrays may have been reallocated.
    STATUS_NONFINITE: after steps_done steps a position was non-finite or had moved by more than
    L since the last list build (a blown-up integration); the state is then mid-step."""
    x, y, R, P, ids, xb, yb, L = particles
    nb_start, pairs, shift, s_build, counters = verlet
    k_n, eta_n, h, skin, n_growth, growth_rate, initial_fraction = numerics
    n = x.shape[0]
    vx = P[VX]
    vy = P[VY]
    fx = P[FX]
    fy = P[FY]
    vpx = P[VPX]
    vpy = P[VPY]
    inv_m = P[INV_MASS]
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, R[i])
    half_h = 0.5 * h
    L2 = L * L
    for step in range(step0, step0 + n_steps):
        s_old = growth_scale(step, n_growth, growth_rate, initial_fraction, h)
        s_new = growth_scale(step + 1, n_growth, growth_rate, initial_fraction, h)
        c_old = half_h / (s_old * s_old)
        closing = step > step0  # v holds v_{n-1/2}: close step n-1 with its second half kick
        d2max = 0.0
        runaway = False
        for i in range(n):
            ax = c_old * fx[i] * inv_m[i]
            ay = c_old * fy[i] * inv_m[i]
            vxi = vx[i]
            vyi = vy[i]
            if closing:
                vxi += ax
                vyi += ay
            vxi += ax
            vyi += ay
            vx[i] = vxi
            vy[i] = vyi
            xi = x[i] + h * vxi
            yi = y[i] + h * vyi
            x[i] = xi
            y[i] = yi
            vpx[i] = vxi + ax
            vpy[i] = vyi + ay
            fx[i] = 0.0
            fy[i] = 0.0
            dx = xi - xb[i]
            dy = yi - yb[i]
            d2 = dx * dx + dy * dy
            if d2 > d2max:
                d2max = d2
            if not (d2 < L2):  # NaN-safe: also catches non-finite positions
                runaway = True
        if runaway:  # stop before any cell indexing
            verlet_now = Verlet(nb_start, pairs, shift, s_build, counters)
            return STATUS_NONFINITE, step - step0 + 1, verlet_now
        # 2 max|disp| + 2 growth of R_max since the build >= skin: a contact could be missed
        if 2.0 * math.sqrt(d2max) + 2.0 * (s_new - s_build[0]) * rmax >= skin:
            pairs, shift = rebuild(x, y, L, R, s_new, skin, xb, yb, P, ids, nb_start, pairs, shift)
            s_build[0] = s_new
            counters[0] += 1
        pair_forces(x, y, vpx, vpy, R, s_new, L, k_n, eta_n, nb_start, pairs, shift, fx, fy)
    s_end = growth_scale(step0 + n_steps, n_growth, growth_rate, initial_fraction, h)
    c_end = half_h / (s_end * s_end)
    for i in range(n):
        vx[i] += c_end * fx[i] * inv_m[i]
        vy[i] += c_end * fy[i] * inv_m[i]
    return STATUS_OK, n_steps, Verlet(nb_start, pairs, shift, s_build, counters)


@njit(cache=True)
def kinetic_energy(P, s, n_contacts):
    """(K over all particles, K over particles with at least one contact), m_u l_u^2/t_u^2."""
    vx = P[VX]
    vy = P[VY]
    m = P[MASS]
    k_all = 0.0
    k_net = 0.0
    for i in range(vx.shape[0]):
        e = 0.5 * s * s * m[i] * (vx[i] * vx[i] + vy[i] * vy[i])
        k_all += e
        if n_contacts[i] > 0:
            k_net += e
    return k_all, k_net


@njit(cache=True)
def all_finite(a):
    for v in a.ravel():
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True)
def new_particle_array(n):
    return np.zeros((NROWS, n), np.float64)
