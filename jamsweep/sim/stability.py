"""Whether a static state is a minimum, a saddle or marginal, from the factorisation of its pinned
network Hessian that the Newton finish (sim.newton) leaves.

The translations are exactly in the kernel of H, so pinning one disk does not change the energy's
second variation on the rest: the pinned H is positive definite if and only if H is positive
semi-definite with the translations as its only zero modes. Its inertia (the signs of the
pivots of an LDL^T, newton.factorise) is therefore the state's:
- MINIMUM: the unshifted factorisation is trusted (diagonal pivots only) with every pivot
  positive and none near zero. Its lowest non-trivial eigenvalue is then exact and cheap: H^+
  (the inverse orthogonally to the translations) is applied as P (pinned solve) P, P the
  projection off the translations (a right-hand side orthogonal to them is solved exactly with
  one disk pinned, as in response.non_affine_solve), and Lanczos on H^+ gives 1 / lambda_min;
- SADDLE: H + mu I had to be factorised instead (newton.factorise: the smallest mu that makes it
  positive definite), and shift-invert about -mu finds an eigenvalue of the pinned H below
  -ZERO k_n, with its vector: a direction of negative curvature of the energy;
- MARGINAL: neither (near-zero pivots, extra zero modes such as a network in disconnected
  pieces, or pivots SuperLU took off the diagonal): no verdict either way.
Eigenvalues are of the Hessian, in m_u/t_u^2 (the units of k_n), not of the dynamical matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import LinearOperator, eigsh

from jamsweep.sim.mechanics.network import Network
from jamsweep.sim.newton import Factor

MINIMUM = "minimum"
SADDLE = "saddle"
MARGINAL = "marginal"
ZERO = 1e-12  # of k_n: an eigenvalue (or pivot) within this of zero is not a sign


@dataclass(frozen=True)
class Stability:
    """verdict: MINIMUM, SADDLE or MARGINAL; negative: negative pivots of the pinned H (-1 where
    it could not be factorised); lowest: the lowest non-trivial eigenvalue of H for a minimum,
    the pinned H's most negative for a saddle, NaN otherwise; mode: (2n,) that eigenvalue's
    vector on the network (pinned disk zero) for a saddle, else None."""

    verdict: str
    negative: int
    lowest: float
    mode: np.ndarray | None

    @property
    def is_minimum(self) -> bool:
        return self.verdict == MINIMUM


def stability(net: Network, factor: Factor) -> Stability:
    """The stability of the network whose pinned Hessian `factor` factorises."""
    size = 2 * net.n
    if size <= 4:  # one or two disks pinned: no eigenvalue problem left
        verdict = MINIMUM if factor.shift == 0.0 else MARGINAL
        return Stability(verdict, factor.negative, float("nan"), None)
    start = np.random.default_rng(0).standard_normal(size - 2)  # ARPACK's own start is random
    if factor.shift == 0.0:  # trusted, every pivot positive (newton.factorise)
        op = LinearOperator((size, size), matvec=lambda b: _pseudo_inverse(factor, b))
        inv = eigsh(op, k=1, which="LA", v0=np.concatenate([[0, 0], start]))[0]
        return Stability(MINIMUM, 0, float(1.0 / inv[0]), None)
    pinned = LinearOperator((size - 2, size - 2), matvec=factor.lu.solve)
    shifted, vectors = eigsh(pinned, k=1, which="LA", v0=start)
    lowest = float(1.0 / shifted[0] - factor.shift)  # (H + mu)^-1 v = v / (lambda + mu)
    if lowest < -ZERO * net.k_n:
        return Stability(
            SADDLE, factor.negative, lowest, np.concatenate([[0.0, 0.0], vectors[:, 0]])
        )
    return Stability(MARGINAL, factor.negative, float("nan"), None)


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
    """(N, 2) step along a saddle's negative mode, the largest particle displacement 1."""
    step = np.zeros((n, 2))
    step[net.kept] = mode.reshape(-1, 2)
    return step / np.hypot(step[:, 0], step[:, 1]).max()
