"""Trials of a faster descent for the slow phase of a quasistatic state's minimisation (the force
ratio from 1e-3 to 1e-6 near J, most of FIRE's steps), against FIRE on the same starts. Measured,
not adopted (docs/bench/newton.md): prototypes in numpy, kept so that the page's numbers can be
made again.

- `lbfgs`: L-BFGS preconditioned by the contact network's stiffness (k_n n n^T per contact, no
  prestress) + mu I, factorised by SuperLU and refreshed every `refresh` iterations, with an
  Armijo line search on the energy (Packwood, Kermode et al., J. Chem. Phys. 144, 164109, 2016,
  precondition FIRE and L-BFGS this way).
- `damped-newton`: Levenberg-Marquardt steps (H + mu I) du = F on the exact Hessian of the
  rattler-free network (stiffness and prestress, sim.newton's), mu shrunk 3x after a step that
  lowers the energy and grown 4x (10x where H + mu I is not positive definite) after one that
  does not, the rattlers relaxed in their cages after each step. It stops as stalled once mu
  exceeds STALL x k_n (steps of F / mu that no longer lower the energy).

    python benchmarks/slow_phase.py lbfgs 1024 1e-5,1e-4,1e-3 --mu 1e-5 --handoff 1e-3 --refresh 20
    python benchmarks/slow_phase.py damped-newton 4096 1e-6,1e-5,1e-4,1e-3,1e-2 --mu 1e-3

For each state of a chain (growth start, `--seed`), compressed from the FIRE state below it:
FIRE to 1e-6 alone, against FIRE to `--handoff` then the trial descent to 1e-6; both finished by
Newton, and whether they are the same minimum (largest network displacement between them,
translation removed, and the energies).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from jamsweep.sim.mechanics.response import hessian
from jamsweep.sim.newton import (
    MOVED,
    Geometry,
    _inertia,
    _lu,
    _mean_force,
    _relax_cages,
    candidate_pairs,
    energy,
    force_ratio,
    forces,
    network_of,
    newton_finish,
)

STALL = 1e6  # damped Newton: mu / k_n beyond which it stops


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


def damped_newton(x0, diam, L, k_n, tol, mu_rel, max_it=3000):
    """Levenberg-Marquardt descent (module docstring) to max|F_i| < tol x the mean contact
    force: positions and the work it took."""
    n = len(diam)
    pairs = candidate_pairs(x0, diam, L)
    u = np.zeros((n, 2))
    g = Geometry.of(pairs, u)
    floor = 0.1 * tol * _mean_force(g, k_n)  # the rattlers' own forces, as newton_finish
    u, g = _relax_cages(pairs, u, g, k_n, None, floor)
    f, e = forces(pairs, g, k_n), energy(g, k_n)
    mu, it, rejected, reason = mu_rel * k_n, 0, 0, "converged"
    limit = MOVED * diam.min()
    while force_ratio(pairs, g, k_n, f) >= tol:
        if it == max_it or mu > STALL * k_n:
            reason = "max_iterations" if it == max_it else "stalled"
            break
        net = network_of(pairs, g, k_n, L, diam)
        h = hessian(net)[2:, 2:].tocsc()  # network disk 0 pinned: the translations
        lu = _lu((h + mu * sp.identity(h.shape[0], format="csc")).tocsc())
        negative, zero, trusted = _inertia(lu, k_n)
        it += 1
        if lu is None or negative or zero or not trusted:
            mu, rejected = mu * 10.0, rejected + 1
            continue
        du = np.zeros(2 * net.n)
        du[2:] = lu.solve(f[net.kept].reshape(-1)[2:])
        trial = u.copy()
        trial[net.kept] += du.reshape(-1, 2)
        trial, gt = _relax_cages(pairs, trial, Geometry.of(pairs, trial), k_n, net.kept, floor)
        et = energy(gt, k_n)
        if et < e:
            u, g, e, f = trial, gt, et, forces(pairs, gt, k_n)
            mu = max(mu / 3.0, 1e-9 * k_n)
        else:
            mu, rejected = mu * 4.0, rejected + 1
        if np.abs(u).max() > limit:  # a new reference before the candidate pairs run out
            x0 = np.mod(x0 + u, L)
            pairs = candidate_pairs(x0, diam, L)
            u = np.zeros((n, 2))
            g = Geometry.of(pairs, u)
            f, e = forces(pairs, g, k_n), energy(g, k_n)
    work = dict(iterations=it, rejected=rejected, stop=reason)
    return np.mod(x0 + u, L), work | {"ratio": force_ratio(pairs, g, k_n, f)}


def same_minimum(x_a, x_b, diameters, L, k_n) -> str:
    """Both finished by Newton: the largest displacement between their networks (translation
    removed, in l_u), their relative energy difference and contact counts."""
    a = newton_finish(x_a, diameters, L, k_n)
    b = newton_finish(x_b, diameters, L, k_n)
    kept = a.network.kept & b.network.kept
    d = a.positions - b.positions
    d -= L * np.round(d / L)
    d = d[kept] - d[kept].mean(0)
    zero = np.zeros((len(diameters), 2))
    ea = energy(Geometry.of(candidate_pairs(a.positions, diameters, L), zero), k_n)
    eb = energy(Geometry.of(candidate_pairs(b.positions, diameters, L), zero), k_n)
    return (
        f"shift {np.abs(d).max():.1e} l_u, dE/E {(eb - ea) / ea:+.1e}, "
        f"contacts {a.network.i.size} / {b.network.i.size}"
    )


def main() -> None:
    import argparse

    import jamsweep
    from jamsweep.sim import chain

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("method", choices=["lbfgs", "damped-newton"])
    ap.add_argument("n", type=int)
    ap.add_argument("delta_phi", help="comma-separated list")
    ap.add_argument("--mu", type=float, default=1e-5, help="mu / k_n (the first, if damped)")
    ap.add_argument("--handoff", type=float, default=1e-3, help="FIRE's force ratio before it")
    ap.add_argument("--refresh", type=int, default=20, help="lbfgs: preconditioner refresh")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    dphis = [float(x) for x in args.delta_phi.split(",")]
    cfg = jamsweep.parse_config(
        {
            "protocol": "quasistatic",
            "system": {"n_particles": args.n},
            "grid": {"rho": [1.4], "seeds": [args.seed], "delta_phi": dphis},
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
        m_loose = dataclasses.replace(minimise, tolerance=args.handoff)(start)
        x0 = m_loose.packing.positions
        if args.method == "lbfgs":
            x, work = preconditioned_lbfgs(
                x0, start.diameters, start.L, k_n, 1e-6, args.mu, args.refresh
            )
        else:
            x, work = damped_newton(x0, start.diameters, start.L, k_n, 1e-6, args.mu)
        trial_s = time.perf_counter() - t0
        print(
            f"delta_phi {dphi:.0e}: FIRE {m_fire.steps} steps {fire_s:.2f} s | FIRE to "
            f"{args.handoff:.0e} {m_loose.steps} steps + {args.method} {work} {trial_s:.2f} s "
            f"in all | {same_minimum(m_fire.packing.positions, x, start.diameters, start.L, k_n)}",
            flush=True,
        )
        below = m_fire.packing


if __name__ == "__main__":
    main()
