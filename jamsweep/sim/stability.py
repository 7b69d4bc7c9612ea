"""Whether a static state is a minimum, and the way down from one that is not.

After a Newton finish (sim.newton) the factorisation of the pinned network Hessian is at hand:
its inertia (negative pivots) counts the unstable directions exactly, and with it the lowest
eigenvalues cost a few solves:
- a positive definite pinned H: H^+ (the inverse orthogonally to the two translations) is
  applied as P (pinned solve) P, P the projection off the translations (response.
  non_affine_solve's argument: a right-hand side orthogonal to them is solved exactly with one
  disk pinned), and Lanczos on H^+ gives 1 / the lowest non-trivial eigenvalues of H;
- an indefinite one was factorised shifted, H + mu I positive definite (newton.factorise):
  shift-invert about -mu gives the eigenvalues of the pinned H nearest -mu, its most negative
  ones, with their vectors: directions of negative curvature of the energy.
Eigenvalues are of the Hessian, in units of k_n (m_u/t_u^2), not of the dynamical matrix.

escape_direction turns the most negative mode into an (N, 2) step; the caller (quasistatic)
steps along it with a line search on the energy and minimises again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import LinearOperator, eigsh

from jamsweep.sim.mechanics.network import Network
from jamsweep.sim.newton import Factor, Geometry, Pairs, energy

LOWEST = 1  # eigenvalues reported (the lowest alone: a third fewer solves than three)
STEPS = 2.0 ** np.arange(-12, 3)  # escape steps, in units of the smallest diameter


@dataclass(frozen=True)
class Stability:
    """negative: unstable directions (negative pivots of the pinned H); lowest: its lowest
    eigenvalues (non-trivial, translations removed, for a stable state; the pinned H's most
    negative for an unstable one), ascending; mode: (2n,) the lowest's vector on the network
    (pinned disk zero) where it is negative, else None."""

    negative: int
    lowest: np.ndarray
    mode: np.ndarray | None

    @property
    def is_minimum(self) -> bool:
        return self.negative == 0


def stability(net: Network, factor: Factor, count: int = LOWEST) -> Stability:
    """The stability of the network whose pinned Hessian `factor` factorises."""
    size = 2 * net.n
    count = min(count, size - 3)
    if count < 1:
        return Stability(factor.negative, np.empty(0), None)
    start = np.random.default_rng(0).standard_normal(size - 2)  # ARPACK's own start is random
    if factor.shift == 0.0:
        op = LinearOperator((size, size), matvec=lambda b: _pseudo_inverse(factor, b))
        inv = eigsh(op, k=count, which="LA", v0=np.concatenate([[0, 0], start]))[0]
        return Stability(0, np.sort(1.0 / inv), None)
    pinned = LinearOperator((size - 2, size - 2), matvec=factor.lu.solve)
    shifted, vectors = eigsh(pinned, k=count, which="LA", v0=start)
    values = 1.0 / shifted - factor.shift  # (H + mu)^-1 v = v / (lambda + mu)
    order = np.argsort(values)
    mode = np.concatenate([[0.0, 0.0], vectors[:, order[0]]])
    return Stability(factor.negative, values[order], mode if values[order[0]] < 0 else None)


def _pseudo_inverse(factor: Factor, b: np.ndarray) -> np.ndarray:
    """H^+ b: b projected off the translations, solved with disk 0 pinned, projected again."""
    b = _off_translations(np.asarray(b, float).ravel())
    x = np.zeros_like(b)
    x[2:] = factor.lu.solve(b[2:])
    return _off_translations(x)


def _off_translations(v: np.ndarray) -> np.ndarray:
    xy = v.reshape(-1, 2)
    return (xy - xy.mean(0)).ravel()


def escape_direction(net: Network, mode: np.ndarray, n: int) -> np.ndarray:
    """(N, 2) step along a negative mode of the network, the largest displacement 1."""
    step = np.zeros((n, 2))
    step[net.kept] = mode.reshape(-1, 2)
    return step / np.hypot(step[:, 0], step[:, 1]).max()


def lowest_energy_step(pairs: Pairs, u: np.ndarray, step: np.ndarray, k_n: float, scale: float):
    """u + s step for the s of +-STEPS x `scale` that lowers the energy most (None: none does).
    Both signs are tried: a negative mode is a way down either way, not always as far."""
    before = energy(Geometry.of(pairs, u), k_n)
    best, best_u = before, None
    for sign in (1.0, -1.0):
        for s in STEPS * scale:
            trial = u + sign * s * step
            e = energy(Geometry.of(pairs, trial), k_n)
            if e < best:
                best, best_u = e, trial
    return best_u
