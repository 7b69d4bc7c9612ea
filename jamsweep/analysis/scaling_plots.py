"""The scaling figure of a reduced campaign (`jamsweep reduce DIR --figures`), from DIR/tables:
<delta>, z - 4, z - z_iso, p and delta_m against delta_phi with the fitted power laws, and the
local exponents (one decade of delta_phi each) beside the fitted ones. Points the window rule
leaves out (p N^2 / k_n <= 10, or delta_phi above 0.1) are drawn hollow."""

from __future__ import annotations

from jamsweep.analysis import fit
from jamsweep.analysis.figure_registry import figure, finish, panels, power_law, value_colors

PANELS = ("mean_overlap", "delta_z", "delta_z_iso", "pressure", "max_overlap")
LOCAL = ("mu", "zeta", "zeta_iso", "psi", "lambda")
SYMBOL = {"mu": "μ", "zeta": "ζ", "zeta_iso": "ζ_iso", "psi": "ψ", "lambda": "λ"}


def _law_panel(ax, runs, window, obs, fits, colors) -> None:
    ename, aname, _ = fit.POWER_LAWS[obs]
    e = fits.exponents.get(ename)
    for rho, g in runs.groupby("rho"):
        inside = g.index.isin(window.index)
        c = colors[rho]
        ax.loglog(g["delta_phi"][inside], g[obs][inside], ".", color=c, label=f"ρ = {rho:g}")
        ax.loglog(g["delta_phi"][~inside], g[obs][~inside], "o", mfc="none", color=c, ms=3)
        a = fits.amplitudes.get(f"{rho:g}", {}).get(aname)
        if e and a:
            # fits.json before 0.3 did not store the span: the window's, which it fitted over
            span = e.delta_phi_window or (window["delta_phi"].min(), window["delta_phi"].max())
            power_law(ax, a.value, e.value, span, color=c, lw=0.8)
    title = f"{obs}: {SYMBOL.get(ename, ename)} = {e.value:.3f} ± {e.stderr:.3f}" if e else obs
    ax.set(xlabel="Δφ", ylabel=obs, title=title)


def _local_panel(ax, fits) -> None:
    local = fits.local_exponents or []
    colors = value_colors(range(len(LOCAL)), "tab10")
    for k, name in enumerate(LOCAL):
        pts = [(w.delta_phi_centre, w.exponents[name]) for w in local if name in w.exponents]
        if not pts:
            continue
        x = [p[0] for p in pts]
        y = [p[1].value for p in pts]
        err = [p[1].stderr for p in pts]
        ax.errorbar(x, y, yerr=err, fmt="o-", ms=3, lw=0.8, color=colors[k], label=SYMBOL[name])
    below = [w.delta_phi_to for w in local if w.pn2_median <= fit.MIN_PN2]
    if below:  # the decades whose median state is in the finite-size regime
        ax.axvspan(min(w.delta_phi_from for w in local), max(below), color="0.9", zorder=0)
    for level in (0.5, 1.0):
        ax.axhline(level, color="0.5", lw=0.5, ls=":")
    ax.set_xscale("log")
    ax.set(xlabel="Δφ (decade centre)", ylabel="local exponent", title="slope per decade")
    ax.legend(fontsize=7, ncol=2)


@figure("fig04_scalings")
def scalings(t, ax=None):
    runs = t.runs[(t.runs["jammed"] == 1) & (t.runs["delta_phi"] > 0)]
    if runs.empty:
        return None
    if "delta_z_iso" not in runs:
        runs = runs.assign(delta_z_iso=fit.isostatic_excess(runs))
    window = fit.scaling_window(runs)
    colors = value_colors(runs["rho"])
    axes = panels(ax, len(PANELS) + 1, (13, 7.5), ncols=3)
    for a, obs in zip(axes, PANELS, strict=False):
        _law_panel(a, runs[runs[obs] > 0], window, obs, t.fits, colors)
    axes[0].legend(fontsize=7)
    _local_panel(axes[-1], t.fits)
    if ax is None:  # a figure title: only on a figure of its own
        axes[0].figure.suptitle(
            f"filled: the fit window (0 < Δφ ≤ {fit.MAX_DELTA_PHI:g}, p N²/k_n > "
            f"{fit.MIN_PN2:g}); shaded: decades in the finite-size regime",
            fontsize=9,
        )
    return finish(axes, ax)
