"""A trial of a faster descent for the slow phase of a quasistatic state's minimisation (the
force ratio from 1e-3 to 1e-6 near J, most of FIRE's steps): L-BFGS preconditioned by the
contact network's stiffness (k_n n n^T per contact, no prestress) + mu I, factorised by SuperLU
and refreshed every `refresh` iterations, with an Armijo line search on the energy (Packwood,
Kermode et al., J. Chem. Phys. 144, 164109, 2016, precondition FIRE and L-BFGS this way).
Measured, not adopted (docs/bench/newton.md): a prototype in numpy, kept so that the page's
numbers can be made again.

    python benchmarks/slow_phase_lbfgs.py 1024 1e-5,1e-4,1e-3 1e-5 1e-3 20
    #                                       N   delta_phi list  mu/k_n handoff refresh

For each state of a chain (seed 1, growth start), compressed from the FIRE state below it:
FIRE to 1e-6 alone, against FIRE to `handoff` then the preconditioned L-BFGS to 1e-6; both
finished by Newton, and whether they are the same minimum (largest network displacement between
them, translation removed, and the energies).
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from jamsweep.sim.newton import (
    MOVED,
    Geometry,
    candidate_pairs,
    energy,
    force_ratio,
    forces,
    newton_finish,
)


def stiffness_factor(pairs, g, k_n: float, n: int, mu: float):
    """LU of the contacts' stiffness matrix (no prestress) + mu I, all particles."""
    t = g.overlap > 0
    i, j = pairs.i[t], pairs.j[t]
    nv = g.r[t] / g.distance[t][:, None]
    b = k_n * nv[:, :, None] * nv[:, None, :]
    rows, cols, vals = [], [], []
    for p in range(2):
        for q in range(2):
            for a, c, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
                rows.append(2 * a + p)
                cols.append(2 * c + q)
                vals.append(sign * b[:, p, q])
    k = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(2 * n, 2 * n)
    )
    shifted = (k + mu * sp.identity(2 * n, format="csc")).tocsc()
    return splu(shifted, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                options=dict(SymmetricMode=True))  # fmt: skip


def preconditioned_lbfgs(x0, diam, L, k_n, tol, mu_rel, refresh, memory=10, max_it=20000):
    """Positions with max|F_i| < tol x the mean contact force, and the work it took."""
    n = len(diam)
    pairs = candidate_pairs(x0, diam, L)
    u = np.zeros((n, 2))
    g = Geometry.of(pairs, u)
    e, grad = energy(g, k_n), -forces(pairs, g, k_n).ravel()
    lu = stiffness_factor(pairs, g, k_n, n, mu_rel * k_n)
    s_hist, y_hist = [], []
    it, factorisations, evaluations = 0, 1, 1
    limit = MOVED * diam.min()
    while it < max_it and force_ratio(pairs, g, k_n) >= tol:
        q, alphas = grad.copy(), []
        for s_, y_ in reversed(list(zip(s_hist, y_hist, strict=True))):
            rho = 1.0 / (y_ @ s_)
            a = rho * (s_ @ q)
            alphas.append((rho, a))
            q -= a * y_
        z = lu.solve(q)
        for (s_, y_), (rho, a) in zip(
            zip(s_hist, y_hist, strict=True), reversed(alphas), strict=True
        ):
            z += s_ * (a - rho * (y_ @ z))
        d = -z
        if d @ grad >= 0:  # not a descent direction: forget the history
            s_hist, y_hist, d = [], [], -lu.solve(grad)
        step = 1.0
        while True:
            trial = u + step * d.reshape(n, 2)
            gt = Geometry.of(pairs, trial)
            et = energy(gt, k_n)
            evaluations += 1
            if et <= e + 1e-4 * step * (d @ grad) or step < 1e-8:
                break
            step *= 0.5
        grad_t = -forces(pairs, gt, k_n).ravel()
        s_, y_ = (trial - u).ravel(), grad_t - grad
        if y_ @ s_ > 1e-30:
            s_hist.append(s_)
            y_hist.append(y_)
            if len(s_hist) > memory:
                s_hist.pop(0)
                y_hist.pop(0)
        u, g, e, grad = trial, gt, et, grad_t
        it += 1
        if np.abs(u).max() > limit:  # a new reference before the candidate pairs run out
            x0 = np.mod(x0 + u, L)
            pairs = candidate_pairs(x0, diam, L)
            u = np.zeros((n, 2))
            g = Geometry.of(pairs, u)
            grad, s_hist, y_hist = -forces(pairs, g, k_n).ravel(), [], []
        if it % refresh == 0:
            lu = stiffness_factor(pairs, g, k_n, n, mu_rel * k_n)
            factorisations += 1
    work = dict(iterations=it, factorisations=factorisations, evaluations=evaluations)
    return np.mod(x0 + u, L), work | {"ratio": force_ratio(pairs, g, k_n)}


def main() -> None:
    import jamsweep
    from jamsweep.sim import chain

    n = int(sys.argv[1])
    dphis = [float(x) for x in sys.argv[2].split(",")]
    mu_rel, handoff, refresh = float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
    cfg = jamsweep.parse_config(
        {
            "protocol": "quasistatic",
            "system": {"n_particles": n},
            "grid": {"rho": [1.4], "seeds": [1], "delta_phi": dphis},
            "quasistatic": {"start": "growth", "finish": "fire"},  # FIRE's chain, as measured
        }
    )
    spec = jamsweep.expand_grid(cfg)[0]
    origin = chain.find_origin(spec)
    _, minimise = chain.minimisers(spec)
    k_n, below = minimise.k_n, origin.jamming_point
    for dphi in sorted(dphis):
        start = below.at(origin.phi_j + dphi)
        t0 = time.perf_counter()
        m_fire = minimise(start)
        fire_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        m_loose = dataclasses.replace(minimise, tolerance=handoff)(start)
        x, work = preconditioned_lbfgs(
            m_loose.packing.positions, start.diameters, start.L, k_n, 1e-6, mu_rel, refresh
        )
        trial_s = time.perf_counter() - t0
        a = newton_finish(m_fire.packing.positions, start.diameters, start.L, k_n)
        b = newton_finish(x, start.diameters, start.L, k_n)
        kept = a.network.kept & b.network.kept
        d = a.positions - b.positions
        d -= start.L * np.round(d / start.L)
        d = d[kept] - d[kept].mean(0)
        zero = np.zeros((n, 2))
        ea = energy(Geometry.of(candidate_pairs(a.positions, start.diameters, start.L), zero), k_n)
        eb = energy(Geometry.of(candidate_pairs(b.positions, start.diameters, start.L), zero), k_n)
        print(
            f"delta_phi {dphi:.0e}: FIRE {m_fire.steps} steps {fire_s:.2f} s | FIRE to "
            f"{handoff:.0e} {m_loose.steps} steps + L-BFGS {work} {trial_s:.2f} s in all | "
            f"shift {np.abs(d).max():.1e} l_u, dE/E {abs(ea - eb) / ea:.1e}",
            flush=True,
        )
        below = m_fire.packing


if __name__ == "__main__":
    main()
