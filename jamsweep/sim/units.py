"""Reduced units of the report (Sec. III B) and the derived numbers of one run.

Code units: m_u = m_L(t_0) = 1, l_u = sigma_L(t_0) = 1; time is measured in t_u = m_u / eta_n of the
report's default eta_n = 1, so k_n and eta_n are plain numbers in these units. Masses have a fixed
areal density, m_i = sigma_i**2, so m_S(t_0) = 1 / rho**2.

docs/physics.md section 8 lists a slip in the report: its box size L = sqrt(pi N / 4 phi) only
holds for rho = 1. We use Eq. 4 solved for L with the final diameters (sigma_L = 1,
sigma_S = 1 / rho).
"""

from __future__ import annotations

import math

PAIR_TYPES = ("ss", "ls", "ll")


def diameters(rho: float) -> tuple[float, float]:
    """Final (large, small) diameters in l_u: (1, 1/rho)."""
    return 1.0, 1.0 / rho


def box_length(n_particles: int, phi: float, rho: float) -> float:
    """Side L of the periodic box for a 50:50 mixture at area fraction phi (Eq. 4 solved for L).

    L = sqrt(N pi (1 + 1/rho^2) / (8 phi)), in l_u.
    """
    return math.sqrt(n_particles * math.pi * (1.0 + 1.0 / rho**2) / (8.0 * phi))


def pair_mass(rho: float, pair: str) -> float:
    """Reduced mass m_ij = m_i m_j / (m_i + m_j) at t_0 for pair type 'ss', 'ls' or 'll'."""
    m_large, m_small = 1.0, 1.0 / rho**2
    mi, mj = {"ss": (m_small, m_small), "ls": (m_large, m_small), "ll": (m_large, m_large)}[pair]
    return mi * mj / (mi + mj)


def contact_time(k_n: float, eta_n: float, m_ij: float) -> float:
    """Duration of a binary contact, Eq. 5: t_c = pi / sqrt(k_n/m_ij - eta_0^2),
    eta_0 = eta_n / (2 m_ij).

    Raises ValueError for an overdamped pair (no oscillation, no finite t_c).
    """
    eta0 = eta_n / (2.0 * m_ij)
    omega2 = k_n / m_ij - eta0**2
    if omega2 <= 0.0:
        raise ValueError(f"overdamped contact: k_n/m_ij = {k_n / m_ij:g} <= eta_0^2 = {eta0**2:g}")
    return math.pi / math.sqrt(omega2)


def damping_ratio(k_n: float, eta_n: float, m_ij: float) -> float:
    """zeta = eta_0 / omega_0 = eta_n / (2 sqrt(k_n m_ij)); the contact oscillates for zeta < 1."""
    return eta_n / (2.0 * math.sqrt(k_n * m_ij))


def restitution(k_n: float, eta_n: float, m_ij: float) -> float:
    """Normal restitution coefficient of the linear spring-dashpot, Eq. 6: e = exp(-eta_0 t_c)."""
    eta0 = eta_n / (2.0 * m_ij)
    return math.exp(-eta0 * contact_time(k_n, eta_n, m_ij))


def time_step(k_n: float, eta_n: float, rho: float, dt_fraction: float) -> float:
    """h = dt_fraction * t_c of the small-small pair, the shortest contact (Sec. III C)."""
    return dt_fraction * contact_time(k_n, eta_n, pair_mass(rho, "ss"))


def growth_time(growth_rate: float, initial_fraction: float) -> float:
    """t_0 at which sigma_i(0) (1 + g_r t) reaches its final value: (1/f - 1) / g_r, Eq. 2."""
    return (1.0 / initial_fraction - 1.0) / growth_rate


def growth_steps(growth_rate: float, initial_fraction: float, h: float) -> int:
    """Number of time steps of the growth phase; the last one is cut to land on sigma_L = 1."""
    return max(1, math.ceil(growth_time(growth_rate, initial_fraction) / h - 1e-9))
