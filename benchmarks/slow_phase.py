"""Trials of a faster descent for the slow phase of a quasistatic state's minimisation (the force
ratio from 1e-3 to 1e-6 near J, most of FIRE's steps), against FIRE on the same starts. Measured,
not adopted (docs/bench/newton.md): prototypes in numpy, kept so that the page's numbers can be
made again.

- `lbfgs`: L-BFGS preconditioned by the contact network's stiffness (k_n n n^T per contact, no
  prestress) + mu I, factorised by SuperLU and refreshed every `refresh` iterations, with an
  Armijo line search on the energy (Packwood, Kermode et al., J. Chem. Phys. 144, 164109, 2016,
  precondition FIRE and L-BFGS this way).
- `damped-newton`: Levenberg-Marquardt steps (H + mu I) du = F on the exact Hessian
  (stiffness and prestress, sim.newton's), mu shrunk 3x after a step that lowers the energy
  and grown 4x (10x where H + mu I is not positive definite) after one that does not; stalled
  once mu exceeds STALL x k_n (steps of F / mu that no longer lower the energy). `--variant`
  (VARIANTS): the finish's rattler-free network with one disk pinned and the rattlers relaxed
  in their cages after each step, the same unpinned (mu I > 0 takes the translations), or every
  particle's Hessian (the default).
- `fire-dt`: our FIRE itself with a larger largest step, `--dt-max` in t_c(S-S) (the
  default quasistatic.fire_dt_max is 0.1; semi-implicit Euler is linearly stable below about
  0.26), from FIRE's `--handoff` state.

    python benchmarks/slow_phase.py lbfgs 1024 1e-5,1e-4,1e-3 --mu 1e-5 --handoff 1e-3 --refresh 20
    python benchmarks/slow_phase.py damped-newton 4096 1e-6,1e-5,1e-4,1e-3,1e-2 --mu 1e-3
    python benchmarks/slow_phase.py fire-dt 4096 1e-6,1e-5,1e-4,1e-3,1e-2 --dt-max 0.25

For each state of a chain (growth start, `--seed`), compressed from the FIRE state below it:
FIRE to 1e-6 alone, against FIRE to `--handoff` then the trial descent to 1e-6; both finished by
Newton, and whether they are the same minimum (largest network displacement between them,
translation removed, and the energies).
"""

from __future__ import annotations

import ast
import dataclasses
import re
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from jamsweep.sim.mechanics.network import network_of_contacts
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
    newton_finish,
)

STALL = 1e6  # damped Newton: mu / k_n beyond which it stops
# damped Newton's matrix: the rattler-free network's Hessian with one disk pinned and the
# rattlers relaxed in their cages after each step, as the Newton finish does ("pinned"); the
# same with no disk pinned ("network"); every particle's, rattlers included, no cages ("all")
VARIANTS = ("pinned", "network", "all")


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


def damped_newton(x0, diam, L, k_n, tol, mu_rel, variant="all", max_it=3000):
    """Levenberg-Marquardt descent (module docstring) to max|F_i| < tol x the mean contact
    force: positions and the work it took. `variant`: the matrix stepped on, VARIANTS."""
    n = len(diam)
    pairs = candidate_pairs(x0, diam, L)
    u = np.zeros((n, 2))
    g = Geometry.of(pairs, u)
    cages = variant != "all"
    floor = 0.1 * tol * _mean_force(g, k_n)  # the rattlers' own forces, as newton_finish
    if cages:
        u, g = _relax_cages(pairs, u, g, k_n, None, floor)
    f, e = forces(pairs, g, k_n), energy(g, k_n)
    mu, it, rejected, reason = mu_rel * k_n, 0, 0, "converged"
    limit = MOVED * diam.min()
    pin = 2 if variant == "pinned" else 0
    while force_ratio(pairs, g, k_n, f) >= tol:
        if it == max_it or mu > STALL * k_n:
            reason = "max_iterations" if it == max_it else "stalled"
            break
        t = g.overlap > 0
        net = network_of_contacts(pairs.i[t], pairs.j[t], g.r[t], g.overlap[t], diam, k_n, L, cages)
        h = hessian(net)[pin:, pin:].tocsc()
        lu = _lu((h + mu * sp.identity(h.shape[0], format="csc")).tocsc())
        negative, zero, trusted = _inertia(lu, k_n)
        it += 1
        if lu is None or negative or zero or not trusted:
            mu, rejected = mu * 10.0, rejected + 1
            continue
        du = np.zeros(2 * net.n)
        du[pin:] = lu.solve(f[net.kept].reshape(-1)[pin:])
        trial = u.copy()
        trial[net.kept] += du.reshape(-1, 2)
        gt = Geometry.of(pairs, trial)
        if cages:
            trial, gt = _relax_cages(pairs, trial, gt, k_n, net.kept, floor)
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


LINE = re.compile(
    r"delta_phi (\S+): FIRE (\d+) steps ([\d.]+) s \| FIRE to \S+ (\d+) steps \+ (\S+) "
    r"(\{.*?\}) ([\d.]+) s in all \| shift (\S+) l_u"
)
LABELLED = ("--variant", "--dt-max")  # the options a row's descent is named by
SAME = 1e-10  # l_u: two finished states this close are the same minimum (round-off is ~1e-13)


def summary_markdown(outputs: list[str]) -> str:
    """One row per saved output (its '# python benchmarks/slow_phase.py ...' line and the
    lines it printed): starts whose minimum is FIRE's, another one, or none (stalled, not
    balanced), and per start (in order of delta_phi) FIRE's seconds over the trial's, marked
    * where the minimum is another."""
    rows = [
        "| descent | N | starts | FIRE's minimum | another | stalled | FIRE's time / its time, "
        "Δφ = 1e-6 … 1e-2 |",
        "|---|---|---|---|---|---|---|",
    ]
    for text in outputs:
        command, *lines = [line for line in text.splitlines() if line.strip()]
        words = command.split()
        method, n = words[words.index("benchmarks/slow_phase.py") + 1 :][:2]
        options = zip(words, words[1:], strict=False)
        label = method + "".join(f" {w[2:]} {v}" for w, v in options if w in LABELLED)
        same = other = stalled = 0
        speedups = []
        for line in lines:
            m = LINE.match(line)
            if m is None:
                raise ValueError(f"not an output line of slow_phase.py: {line!r}")
            work = ast.literal_eval(m.group(6))
            if (
                work.get("stop", "converged") not in ("converged", "forces")
                or work["ratio"] >= 1e-6
            ):
                stalled += 1
                speedups.append("stalled")
                continue
            ratio = f"{float(m.group(3)) / float(m.group(7)):.2f}"
            if float(m.group(8)) < SAME:
                same += 1
                speedups.append(ratio)
            else:
                other += 1
                speedups.append(ratio + "*")
        cells = [label, n, len(lines), same, other, stalled, ", ".join(speedups)]
        rows.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(rows)


def main() -> None:
    import argparse

    import jamsweep
    from jamsweep.sim import chain

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("method", nargs="?", choices=["lbfgs", "damped-newton", "fire-dt"])
    ap.add_argument("n", nargs="?", type=int)
    ap.add_argument("delta_phi", nargs="?", help="comma-separated list")
    ap.add_argument("--mu", type=float, default=1e-5, help="mu / k_n (the first, if damped)")
    ap.add_argument("--handoff", type=float, default=1e-3, help="FIRE's force ratio before it")
    ap.add_argument("--refresh", type=int, default=20, help="lbfgs: preconditioner refresh")
    ap.add_argument("--variant", choices=VARIANTS, default="all", help="damped-newton's matrix")
    ap.add_argument("--dt-max", type=float, default=0.25, help="fire-dt: in t_c(S-S)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--summarise", nargs="+", metavar="FILE", help="saved outputs: table only")
    args = ap.parse_args()
    if args.summarise:
        print(summary_markdown([Path(f).read_text() for f in args.summarise]))
        return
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
    q_dt = spec.quasistatic.fire_dt_max  # minimise.dt_max is q_dt t_c(S-S)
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
        elif args.method == "damped-newton":
            x, work = damped_newton(x0, start.diameters, start.L, k_n, 1e-6, args.mu, args.variant)
        else:
            faster = dataclasses.replace(minimise, dt_max=minimise.dt_max * args.dt_max / q_dt)
            m = faster(m_loose.packing)
            x, work = m.packing.positions, dict(steps=m.steps, stop=m.stop, ratio=m.residual)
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
