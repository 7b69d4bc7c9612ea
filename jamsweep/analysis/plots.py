"""Figures of a reduced campaign (`jamsweep reduce DIR --figures`), drawn from DIR/tables only.

Numbered as the report's figures they reproduce (fig03 is the report's protocol sketch, not a
result); fig16 shows the unscaled Eq. 16 coefficients against delta_phi (Eqs. 17-21), and
fig09 also shows g_plus against the bin width. Needs the optional extra `plot` (matplotlib).

Each figure is a function `(tables, ax=None)` that draws on the axes given, or on a figure of
its own, and returns the axes (analysis.figure_registry); in a notebook:

    from jamsweep.analysis import plots
    t = plots.Tables("results/laptop/tables")
    fig, (left, right) = plt.subplots(1, 2)
    plots.phi_c(t, ax=left); plots.delta_g(t, ax=right)
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep.analysis import (  # noqa: F401 (mechanics_plots, scaling_plots: their figures)
    fit,
    forcefit,
    mechanics_plots,
    scaling_plots,
)
from jamsweep.analysis.figure_registry import (
    FIGURES,
    figure,
    figure_of,
    finish,
    panels,
    power_law,
    value_colors,
)
from jamsweep.analysis.results import (
    Branches,
    Fits,
    ForceCoefficients,
    ForceFit,
    WeightedSum,
    load_fits,
)
from jamsweep.files import write_files_atomic

REPORT_GXI_DELTA_PHI = 5.25e-2  # report Fig. 7: g(xi) of one jammed state
REPORT_JUMP_DELTA_PHI = (-1.74e-2, 2.25e-2)  # report Fig. 8: g(xi) near xi = 1, below and above


class Tables:
    """Lazy access to DIR/tables: t.runs, t.fits, t["gxi"] (missing tables are empty)."""

    def __init__(self, directory: Path | str):
        self.dir = Path(directory)
        self._cache: dict = {}

    def __getitem__(self, name: str) -> pd.DataFrame:
        if name not in self._cache:
            path = self.dir / f"{name}.csv"
            ok = path.exists() and path.stat().st_size > 1
            self._cache[name] = pd.read_csv(path) if ok else pd.DataFrame()
        return self._cache[name]

    @property
    def runs(self) -> pd.DataFrame:
        if "runs" not in self._cache:
            self._cache["runs"] = pd.read_parquet(self.dir / "runs.parquet")
        return self._cache["runs"]

    @property
    def fits(self) -> Fits:
        if "fits" not in self._cache:
            self._cache["fits"] = load_fits(self.dir / "fits.json")
        return self._cache["fits"]


def draw_all(tables_dir: Path, out_dir: Path) -> list[Path]:
    """Every figure whose tables exist, as out_dir/<name>.png; returns the files written."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    t = Tables(tables_dir)
    images = {}
    for name, draw in FIGURES.items():
        axes = draw(t)
        if axes is None:
            continue
        fig = figure_of(axes)
        for ax in fig.axes:  # minor tick labels on short log axes overlap
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        png = io.BytesIO()
        fig.savefig(png, format="png", dpi=120, bbox_inches="tight")
        plt.close(fig)
        images[out_dir / f"{name}.png"] = png.getvalue()
    # a failed write keeps the previous figures; none is left from an earlier selection
    write_files_atomic(images, stale=out_dir.glob("*.png"))
    return list(images)


def _nearest_run(
    table: pd.DataFrame, delta_phi: float, rho: float = forcefit.REPORT_RHO
) -> pd.DataFrame:
    """The rows of the run nearest (rho, delta_phi) in a long per-run table."""
    if table.empty:
        return table
    rhos = table["rho"].unique()
    sub = table[table["rho"] == rhos[np.argmin(np.abs(rhos - rho))]]
    runs = sub.drop_duplicates("run_id")
    pick = runs.iloc[int(np.argmin(np.abs(runs["delta_phi"] - delta_phi)))]
    return sub[sub["run_id"] == pick["run_id"]]


@figure("fig01_network")
def network(t: Tables, ax=None):
    seg, disks = t["network"], t["network_disks"]
    if seg.empty:
        return None
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    (a,) = panels(ax, 1, (7, 7))
    L = float(seg["box_length"].iloc[0])
    circles = [Circle((r.x, r.y), r.diameter / 2) for r in disks.itertuples()]
    face = np.where(disks["rattler"].astype(bool), "0.6", "0.92")
    a.add_collection(PatchCollection(circles, facecolor=face, edgecolor="0.5", lw=0.3))
    virt = seg[seg["kind"] == "virtual"]
    a.add_collection(
        LineCollection(
            virt[["x0", "y0", "x1", "y1"]].to_numpy().reshape(-1, 2, 2),
            colors="tab:blue",
            linewidths=0.7,
            linestyles=(0, (2, 2)),
        )
    )
    real = seg[seg["kind"] == "contact"]
    f = real["force"].to_numpy()
    a.add_collection(
        LineCollection(
            real[["x0", "y0", "x1", "y1"]].to_numpy().reshape(-1, 2, 2),
            colors="tab:red",
            linewidths=0.3 + 3.0 * f / max(f.max(), 1e-300),
        )
    )
    a.set(xlim=(0, L), ylim=(0, L), aspect="equal", xticks=[], yticks=[])
    a.set_title(
        f"force chains (red, width ∝ f) and virtual contacts (blue); run {seg['run_id'].iloc[0]}"
        "\nrattlers dark grey",
        fontsize=9,
    )
    return finish([a], ax, layout=False)


@figure("fig02_phi_c")
def phi_c(t: Tables, ax=None):
    per, samples = t["phi_c"], t["samples"]
    if per.empty:
        return None
    (a,) = panels(ax, 1, (5.5, 4))
    a.plot(samples["rho"], samples["phi_c"], ".", color="0.6", label="samples")
    a.errorbar(per["rho"], per["phi_c"], per["stderr"], fmt="o", capsize=3, label="mean ± s.e.")
    rho = np.linspace(1.0, 2.6, 100)
    ws = t.fits.weighted_sum
    if isinstance(ws, WeightedSum):
        a.plot(rho, ws.w1 * fit.phi_1(rho) + ws.w2 * fit.PHI_2, label="Eq. 8, our w")
    rep = fit.REPORT
    a.plot(rho, rep["w1"] * fit.phi_1(rho) + rep["w2"] * fit.PHI_2, "--", label="Eq. 8, report")
    a.set(xlabel="ρ", ylabel="φ_c")
    a.legend(fontsize=8)
    return finish([a], ax, layout=False)


def _window_points(t: Tables) -> pd.DataFrame:
    return fit.scaling_window(t.runs)


@figure("fig05_amplitudes")
def amplitudes(t: Tables, ax=None):
    amps = t.fits.amplitudes
    if not amps:
        return None
    names = sorted({a for d in amps.values() for a in d})
    axes = panels(ax, len(names), (3 * len(names), 3))
    for a, name in zip(axes, names, strict=True):
        rho = [float(r) for r, d in amps.items() if name in d]
        v = [d[name].value for d in amps.values() if name in d]
        se = [d[name].stderr or 0.0 for d in amps.values() if name in d]
        a.errorbar(rho, v, se, fmt="o-", capsize=3)
        a.set(xlabel="ρ", title=name)
    return finish(axes, ax)


@figure("fig06_delta_g")
def delta_g(t: Tables, ax=None):
    runs = t.runs.dropna(subset=["mean_overlap_g"])
    if runs.empty:
        return None
    colors = value_colors(runs["rho"])
    (a,) = panels(ax, 1, (5.5, 4))
    for rho, g in runs.groupby("rho"):
        m = g.groupby("phi")["mean_overlap_g"].mean()
        a.plot(m.index, m.values, "o-", ms=3, color=colors[rho], label=f"ρ = {rho:g}")
        d = t.fits.delta_g.get(f"{rho:g}")
        if d:
            a.text(
                0.02,
                0.95 - 0.06 * list(colors).index(rho),
                f"ρ = {rho:g}: slope {d.slope:.3f} (report {d.report_slope:g})",
                transform=a.transAxes,
                fontsize=7,
            )
    a.set(xlabel="φ", ylabel="⟨δ⟩_G (mean over Delaunay edges)")
    a.legend(fontsize=7, loc="lower right")
    return finish([a], ax, layout=False)


@figure("fig07_gxi")
def gxi(t: Tables, ax=None):
    g = _nearest_run(t["gxi"], REPORT_GXI_DELTA_PHI)
    if g.empty:
        return None
    (a,) = panels(ax, 1, (6, 4))
    a.step(g["xi_lo"], g["g"], where="post", lw=0.8)
    a.set(
        xlabel="ξ = r_ij / (r_i + r_j)",
        ylabel="g(ξ)",
        yscale="log",
        title=f"ρ = {g['rho'].iloc[0]:g}, Δφ = {g['delta_phi'].iloc[0]:.3g}",
    )
    return finish([a], ax, layout=False)


@figure("fig08_gxi_jump")
def gxi_jump(t: Tables, ax=None):
    if t["gxi"].empty:
        return None
    axes = panels(ax, 2, (9, 3.5))
    for a, dphi in zip(axes, REPORT_JUMP_DELTA_PHI, strict=True):
        g = _nearest_run(t["gxi"], dphi)
        near = g[(g["xi_lo"] > 0.9) & (g["xi_hi"] < 1.1)]
        a.step(near["xi_lo"], near["g"], where="post", lw=0.8)
        a.axvline(1.0, color="0.5", lw=0.5)
        a.set(
            xlabel="ξ",
            ylabel="g(ξ)",
            title=f"ρ = {g['rho'].iloc[0]:g}, Δφ = {g['delta_phi'].iloc[0]:.3g}",
        )
    return finish(axes, ax)


@figure("fig09_g_plus")
def g_plus(t: Tables, ax=None):
    runs = _window_points(t)
    if runs.empty or "g_plus_r0.25" not in runs:
        return None
    colors = value_colors(runs["rho"])
    axes = panels(ax, 2, (10, 4))
    ok = runs[runs["g_plus_resolved"] == 1]
    for rho, g in ok.groupby("rho"):
        axes[0].loglog(
            g["mean_overlap"], g["g_plus_r0.25"], "o", ms=3, color=colors[rho], label=f"ρ = {rho:g}"
        )
    e = t.fits.exponents.get("eta_plus")
    axes[0].set(
        xlabel="⟨δ⟩",
        ylabel="g_+ (bin 0.25 ⟨δ⟩/s)",
        title=f"η+ = {e.value:.3f} ± {e.stderr:.3f}" if e else "g_+",
    )
    axes[0].legend(fontsize=7)
    for col, style in (("g_plus_w1", "x"), ("g_plus_w8", "+"), ("g_plus_r0.25", "o")):
        axes[1].loglog(runs["delta_phi"], runs[col], style, ms=3, label=col)
    axes[1].set(xlabel="Δφ", ylabel="g_+", title="bin-width dependence (all ρ)")
    axes[1].legend(fontsize=7)
    return finish(axes, ax)


def _force_curves(t: Tables):
    pdf = t["force_pdf"]
    if pdf.empty:
        return None, None, None
    ff = t.fits.force_fit
    rho = t.fits.nearest_force_fit()
    rhos = pdf["rho"].unique()
    show_rho = float(rho) if rho else rhos[np.argmin(np.abs(rhos - forcefit.REPORT_RHO))]
    return pdf[np.isclose(pdf["rho"], show_rho)], (ff[rho] if rho else None), show_rho


@figure("fig10_force_pdf")
def force_pdf(t: Tables, ax=None):
    pdf, ff, rho = _force_curves(t)
    if pdf is None:
        return None
    axes = panels(ax, 2, (10, 4))
    for _, g in pdf[pdf["kind"] == "f"].sort_values("delta_phi").groupby("run_id", sort=False):
        axes[0].plot(
            0.5 * (g["lo"] + g["hi"]),
            g["density"],
            "-",
            lw=0.8,
            label=f"Δφ = {g['delta_phi'].iloc[0]:.2g}",
        )
    axes[0].set(xlabel="f", ylabel="P(f)", yscale="log", title=f"ρ = {rho:g}")
    axes[0].legend(fontsize=6)
    _scaled_panel(axes[1], pdf, ff, np.linspace(0, 5, 200), lambda x: x, "f*")
    axes[1].set(ylabel="P(f*)")
    return finish(axes, ax)


def _scaled_panel(ax, pdf, ff, f_star, xmap, xlabel, log=False):
    for _, g in pdf[pdf["kind"] == "f*"].groupby("run_id"):
        ax.plot(xmap(0.5 * (g["lo"] + g["hi"])), g["density"], ".", ms=2, color="0.6")
    pooled = pdf[pdf["kind"] == "pooled f*"]
    ax.plot(
        xmap(0.5 * (pooled["lo"] + pooled["hi"])),
        pooled["density"],
        "o",
        ms=3,
        label="pooled, 0 < Δφ < 0.1",
    )
    if ff:
        ours = [getattr(ff, k).value for k in forcefit.PARAMS]
        ax.plot(xmap(f_star), forcefit.force_law(f_star, *ours), "-", label="Eq. 15, our fit")
    rep = list(forcefit.REPORT_FORCE_FIT.values())
    ax.plot(
        xmap(f_star),
        forcefit.force_law(f_star, *rep),
        "--",
        label=f"Eq. 15, report (ρ = {forcefit.REPORT_RHO:g})",
    )
    ax.set(xlabel=xlabel, yscale="log" if log else "linear")
    ax.legend(fontsize=7)


@figure("fig11_force_log")
def force_log(t: Tables, ax=None):
    pdf, ff, rho = _force_curves(t)
    if pdf is None:
        return None
    axes = panels(ax, 2, (10, 4))
    f_star = np.linspace(1e-3, 5, 200)
    _scaled_panel(axes[0], pdf, ff, f_star, lambda x: x, "f*", log=True)
    _scaled_panel(axes[1], pdf, ff, f_star, lambda x: x**2, "f*²", log=True)
    axes[0].set(ylabel=f"P(f*), ρ = {rho:g}")
    return finish(axes, ax)


@figure("fig12_force_params")
def force_params(t: Tables, ax=None):
    ff = {float(k): v for k, v in t.fits.force_fit.items() if isinstance(v, ForceFit)}
    if not ff:
        return None
    rho = sorted(ff)
    axes = panels(ax, 2, (10, 4))
    for k in forcefit.PARAMS:
        a = axes[1] if k == "a2" else axes[0]
        v = [getattr(ff[r], k).value for r in rho]
        se = [getattr(ff[r], k).stderr for r in rho]
        line = a.errorbar(rho, v, se, fmt="o-", capsize=3, label=k)
        report = forcefit.REPORT_FORCE_FIT[k]
        a.plot([forcefit.REPORT_RHO], [report], "*", ms=10, color=line[0].get_color())
    for a in axes:
        a.set(xlabel="ρ")
        a.legend(fontsize=7, title=f"★ report, ρ = {forcefit.REPORT_RHO:g}", title_fontsize=7)
    return finish(axes, ax)


@figure("fig16_force_coefficients")
def force_coefficients(t: Tables, ax=None):
    c = t["force_coefficients"]
    fc = t.fits.force_coefficients
    if c.empty or not isinstance(fc, ForceCoefficients):
        return None
    colors = value_colors(c["rho"])
    axes = panels(ax, 4, (14, 3.5))
    for a, (col, (ename, aname, _)) in zip(axes, forcefit.COEFFICIENT_LAWS.items(), strict=True):
        e = fc.exponents.get(ename)
        for rho, g in c.groupby("rho"):
            pos = g[g[col] > 0]
            a.loglog(pos["delta_phi"], pos[col], ".", color=colors[rho], label=f"ρ = {rho:g}")
            amp = fc.amplitudes.get(f"{rho:g}", {}).get(aname)
            if e and amp and len(pos):
                span = (pos["delta_phi"].min(), pos["delta_phi"].max())
                power_law(a, amp.value, e.value, span, color=colors[rho], lw=0.8)
        want = forcefit.REPORT_COEFFICIENT_EXPONENTS[ename]
        if col == "B1":
            a.set(xlabel="Δφ", title="B1 (exponent per ρ: see the summary)")
            continue
        a.set(
            xlabel="Δφ",
            title=f"{col}: {e.value:.2f} ± {e.stderr:.2f} (report {want:.2f})" if e else col,
        )
    axes[0].legend(fontsize=7)
    return finish(axes, ax)


@figure("decades_collapse")
def collapse(t: Tables, ax=None):
    """N dZ against p N^2 / k_n per N (quasistatic states; analysis.collapse)."""
    table = t["collapse"]
    if table.empty:
        return None
    (a,) = panels(ax, 1, (5.5, 4.2))
    fits = t.fits.collapse
    collapse_panel(a, table, fits.all if fits else None)
    return finish([a], ax)


def collapse_panel(ax, table: pd.DataFrame, fit_all: Branches | None) -> None:
    """The collapse on `ax`: one colour per N, and the fitted square-root branch (`fit_all`:
    analysis.collapse.crossover's "all") beside slope 1/2."""
    colors = value_colors(table["n_particles"])
    for n, color in colors.items():
        g = table[(table["n_particles"] == n) & (table["n_dz"] > 0)]
        ax.loglog(g["pn2"], g["n_dz"], ".", color=color, ms=4, label=f"N = {n}")
    fit_all = fit_all or Branches(n_states=len(table))
    if fit_all.amplitude is not None:
        span = (table["pn2"].min(), table["pn2"].max())
        power_law(ax, fit_all.amplitude, fit_all.slope, span, "k-", lw=0.8, points=30)
        power_law(ax, fit_all.amplitude, 0.5, span, "k:", lw=0.8, label="slope 1/2", points=30)
    if fit_all.plateau is not None:
        ax.axhline(fit_all.plateau, color="0.4", lw=0.8, ls="--", label="plateau")
    if fit_all.meet_pn2 is not None:
        ax.axvline(fit_all.meet_pn2, color="0.4", lw=0.8, ls="-.", label="branches meet")
    ax.set(xlabel="p N² / k_n", ylabel="N ΔZ,  ΔZ = z − (4 − 4/N_nr)")
    ax.set_title("finite-size collapse (quasistatic states)", fontsize=9)
    ax.legend(fontsize=7)
