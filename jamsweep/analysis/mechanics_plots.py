"""Figures of a campaign's mechanics (`jamsweep reduce DIR --figures`, after `jamsweep
mechanics DIR`), from DIR/tables only: D(omega) per delta_phi with omega* marked, G and B
against delta_phi with the fitted power law, and the finite-size collapse G N against p N^2.
plots.draw_all draws these with the others."""

from __future__ import annotations

import numpy as np

from jamsweep.analysis.figure_registry import figure, finish, panels, power_law, value_colors


@figure("mech01_dos")
def dos(t, ax=None):
    """D(omega) averaged over samples, one curve per delta_phi, each rho a panel; omega* dots."""
    d = t["mechanics_dos"]
    if d.empty:
        return None
    rhos = sorted(d["rho"].unique())
    axes = panels(ax, len(rhos), (5.5 * len(rhos), 4.2))
    for a, rho in zip(axes, rhos, strict=True):
        sub = d[d["rho"] == rho]
        colors = value_colors(sub["delta_phi"], "plasma")
        for dphi, g in sub.groupby("delta_phi"):
            ok = g["dos"] > 0
            a.loglog(g["omega"][ok], g["dos"][ok], color=colors[dphi], lw=1.2, label=f"{dphi:.1e}")
            w = g["omega_star"].iloc[0]
            if np.isfinite(w):
                a.plot([w], [np.interp(w, g["omega"], g["dos"])], "o", color=colors[dphi], ms=5)
        a.set_xlabel("ω (1/t_u)")
        a.set_ylabel("D(ω)")
        n = f", N = {sub['n_particles'].iloc[0]}" if "n_particles" in sub else ""
        a.set_title(f"ρ = {rho:g}{n}: D(ω), ω* marked")
        a.legend(title="Δφ", fontsize=6, ncol=2)
    return finish(axes, ax, layout=False)


@figure("mech02_moduli")
def moduli(t, ax=None):
    """G/k_n and B/k_n against delta_phi, every state, with the fitted G law."""
    runs = t.runs
    if "shear_modulus" not in runs or runs["shear_modulus"].isna().all():
        return None
    have = runs[(runs["jammed"] == 1) & runs["shear_modulus"].notna() & (runs["delta_phi"] > 0)]
    colors = value_colors(have["rho"])
    (a,) = panels(ax, 1, (6, 4.5))
    for rho, g in have.groupby("rho"):
        stable = g["strain_stable"] == 1
        a.loglog(
            g["delta_phi"], g["bulk_modulus"] / g["k_n"], "s", ms=3, color=colors[rho], alpha=0.5
        )
        a.loglog(
            g["delta_phi"][stable],
            (g["shear_modulus"] / g["k_n"])[stable],
            "o",
            ms=3,
            color=colors[rho],
            label=f"G, ρ = {rho:g}",
        )
        a.loglog(
            g["delta_phi"][~stable],
            (g["shear_modulus"] / g["k_n"])[~stable],
            "x",
            ms=4,
            color=colors[rho],
        )
    m = t.fits.mechanics.moduli if t.fits.mechanics else None
    e = m.exponents.get("gamma") if m else None
    if e:
        span = (have["delta_phi"].min(), have["delta_phi"].max())
        k_n = float(have["k_n"].iloc[0])
        for rho, amp in m.amplitudes.items():
            color = colors.get(float(rho), "k")
            power_law(a, amp["A_G"].value / k_n, e.value, span, color=color, lw=1, points=50)
        a.text(0.05, 0.92, f"G ∝ Δφ^{e.value:.3f} ± {e.stderr:.3f}", transform=a.transAxes)
    a.set_xlabel("Δφ")
    a.set_ylabel("modulus / k_n")
    a.set_title("B (squares) and G (circles; ×: unstable to a box shear)")
    a.legend(fontsize=7, loc="lower right")
    return finish([a], ax, layout=False)


@figure("mech03_collapse")
def collapse(t, ax=None):
    """G N / k_n against p N^2 / k_n per N (Goodrich, Liu & Nagel 2012), unstable states as x;
    beside it the fraction unstable to a box strain per decade of p N^2 / k_n, per N."""
    c = t["mechanics_collapse"]
    if c.empty:
        return None
    c = c[(c["pn2"] > 0) & (c["gn"] > 0)]
    colors = value_colors(c["n_particles"], "cividis")
    a, right = panels(ax, 2, (11, 4.5))
    for n, g in c.groupby("n_particles"):
        stable = g["strain_stable"] == 1
        a.loglog(g["pn2"][stable], g["gn"][stable], "o", ms=3, color=colors[n], label=f"N = {n}")
        a.loglog(g["pn2"][~stable], g["gn"][~stable], "x", ms=4, color=colors[n])
    a.set_xlabel("p N² / k_n")
    a.set_ylabel("G N / k_n")
    a.set_title("finite-size collapse of G (×: unstable to a box shear)")
    a.legend(fontsize=7)
    m = t.fits.mechanics
    by_pn2 = m.instability.by_pn2 if m and m.instability else []
    for n in sorted({u.n_particles for u in by_pn2}):
        mine = sorted((u.pn2_from, u.strain_unstable) for u in by_pn2 if u.n_particles == n)
        x, y = np.array(mine).T
        right.semilogx(x * 10**0.5, y, "o-", ms=3, color=colors.get(n), label=f"N = {n}")
    right.set_xlabel("p N² / k_n (decade centres)")
    right.set_ylabel("fraction unstable to a box strain")
    right.set_title("unstable fraction against p N²")
    right.legend(fontsize=7)
    return finish([a, right], ax)
