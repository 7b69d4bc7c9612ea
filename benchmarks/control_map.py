"""What controls phi_c: the (Gamma, Pi) map and the agitation during growth.

    python benchmarks/control_map.py     # -> docs/reproduction/control-map.{md,png}

The inputs give two dimensionless rates: Gamma = g_r m / eta_n (growth per damping time) and
Pi = g_r sqrt(m / k_n) (growth per elastic time), m = m_u = 1. Reads only saved tables: the
protocol map's per-sample bisections (docs/reproduction/protocol-map/NAME.csv, made by
`python benchmarks/protocol_map.py run`, which includes the gp-* campaigns that fill a 3 x 3
grid of eta_n = 1, 0.1, 0.01 and k_n = 1e3, 1e4, 1e5 at the report's g_r) and the agitation
Theta = K_p / (m_L (g_r sigma_L)^2) along the same paths (`python benchmarks/growth_agitation.py`).
Per rho it fits phi_c as a plane in (log10 Gamma, log10 Pi) over the settings that change only
eta_n, k_n or g_r, and phi_c against log10 Theta, each with chi^2 / dof against the samples'
standard errors: which description collapses the settings onto one curve. Last, phi_c(N) at
rho = 1.4 for the report's settings and the nearly elastic limit (N = 256, 1024, 4096: the
*-N256, baseline / eta-0.01 and *-N4096 campaigns) extrapolated to N -> infinity.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import protocol_map  # noqa: E402 (a sibling script)

from jamsweep.analysis import reproduction  # noqa: E402
from jamsweep.files import atomic_path, write_text_atomic  # noqa: E402

ROOT = protocol_map.ROOT
OUT = ROOT / "docs" / "reproduction"
AGITATION = protocol_map.SAVED / "agitation.csv"
AGITATION_PHI = 0.82  # below every setting's phi_c
RATE_AXES = (*protocol_map.RATE_AXES, "(Γ, Π) map")


def points() -> pd.DataFrame:
    """phi_c per (setting, rho) of the settings that change only eta_n, k_n or g_r, with Gamma,
    Pi and (where measured) the mean Theta at AGITATION_PHI."""
    rows, _ = protocol_map.collect()
    out = protocol_map.control_points(rows, RATE_AXES).rename(columns={"gamma_elastic": "pi"})
    if AGITATION.exists():
        a = pd.read_csv(AGITATION)
        a = a[np.isclose(a["phi"], AGITATION_PHI)]
        theta = a.groupby(["setting", "rho"])["theta"].agg(["mean", "sem", "count"]).reset_index()
        theta.columns = ["setting", "rho", "theta", "theta_stderr", "theta_samples"]
        k_p = a.groupby(["setting", "rho"])["kinetic_per_particle"].mean().rename("k_p")
        out = out.merge(theta, on=["setting", "rho"], how="left")
        out = out.merge(k_p.reset_index(), on=["setting", "rho"], how="left")
    return out


# measures of the agitation during growth tried as the single control of phi_c (m_u = 1)
AGITATION_MEASURES = {
    "Θ = K_p / (m (g_r σ)²)": lambda g: g["theta"],
    "K_p": lambda g: g["k_p"],
    "K_p / k_n": lambda g: g["k_p"] / g["k_n"],
    "K_p / g_r": lambda g: g["k_p"] / g["growth_rate"],
    "K_p η_n / g_r": lambda g: g["k_p"] * g["eta_n"] / g["growth_rate"],
}


def linear_fit(x: np.ndarray, y: np.ndarray, err: np.ndarray) -> dict:
    """Weighted least squares y = x @ c: coefficients, their errors (scaled by sqrt(chi2/dof)
    when above 1), chi^2 and dof."""
    w = 1.0 / err**2
    cov = np.linalg.inv((x.T * w) @ x)
    c = cov @ (x.T * w) @ y
    chi2 = float(np.sum(w * (y - x @ c) ** 2))
    dof = len(y) - x.shape[1]
    scale = max(chi2 / dof, 1.0) if dof > 0 else 1.0
    return dict(coef=c, stderr=np.sqrt(np.diag(cov) * scale), chi2=chi2, dof=dof)


def fits(pts: pd.DataFrame) -> dict:
    """Per rho: the plane in (log Gamma, log Pi), the line in log Gamma alone, the line in
    log Theta."""
    out = {}
    for rho, g in pts.groupby("rho"):
        y, e = g["phi_c"].to_numpy(), g["stderr"].to_numpy()
        lg, lp = np.log10(g["gamma"].to_numpy()), np.log10(g["pi"].to_numpy())
        one = np.ones_like(y)
        d = {"n_settings": len(g)}
        d["plane"] = linear_fit(np.column_stack([one, lg, lp]), y, e)
        d["curved"] = linear_fit(np.column_stack([one, lg, lg**2, lp]), y, e)  # saturates in Γ
        d["gamma_only"] = linear_fit(np.column_stack([one, lg]), y, e)
        d["agitation"] = {}
        if "theta" in g and g["theta"].notna().sum() >= 3:
            h = g[g["theta"].notna()]
            yt, et = h["phi_c"].to_numpy(), h["stderr"].to_numpy()
            for name, measure in AGITATION_MEASURES.items():
                x = np.column_stack([np.ones(len(h)), np.log10(measure(h).to_numpy(float))])
                d["agitation"][name] = linear_fit(x, yt, et) | {"n_settings": len(h)}
        out[f"{rho:g}"] = d
    return out


# phi_c(N) at rho = 1.4 for N -> infinity: the settings and their saved tables per N
FINITE_SIZE = {
    "report's settings (η_n = 1)": {
        256: "baseline-N256",
        1024: "baseline",
        4096: "baseline-N4096",
        16384: "baseline-N16384",
    },
    "nearly elastic (η_n = 0.01)": {
        256: "eta-0.01-N256",
        1024: "eta-0.01",
        4096: "eta-0.01-N4096",
        16384: "eta-0.01-N16384",
    },
}
# phi_c(N) = phi_inf - A N^-x: x = 1 / (d nu) with nu = 0.71 in 2D [O'Hern 2003], and x = 1/2
# (a width-like correction), as the two forms whose spread is the extrapolation's systematic error
FINITE_SIZE_EXPONENTS = (1 / (2 * 0.71), 0.5)
FINITE_SIZE_RHO = 1.4


def size_points(names: dict[int, str]) -> list[dict]:
    """phi_c(N) of one setting from its saved bisections. A size bisected for one sample only
    (N = 16384: most of an hour a sample) has no spread of its own: its error adds the sample
    spread of the largest size with >= 3 samples, scaled as N^-1/2 (independent subsystems; the
    1/(2 nu) = 0.70 of the width would give less)."""
    pts = []
    for n, name in names.items():
        path = protocol_map.SAVED / f"{name}.csv"
        if not path.exists():
            continue
        s = pd.read_csv(path)
        s = s[s["rho"] == FINITE_SIZE_RHO].dropna(subset=["phi_c"])
        r = reproduction.per_rho(s)
        if len(r):
            pts.append(
                dict(
                    n=n,
                    phi_c=float(r["phi_c"].iloc[0]),
                    stderr=float(r["stderr"].iloc[0]),
                    samples=int(r["n_samples"].iloc[0]),
                    spread=float(s["phi_c"].std(ddof=1)) if len(s) > 1 else math.nan,
                    spread_from=None,
                )
            )
    ref = [p for p in pts if p["samples"] >= 3]
    for p in pts:
        if p["samples"] == 1 and ref:
            r = max(ref, key=lambda q: q["n"])
            scaled = r["spread"] * math.sqrt(r["n"] / p["n"])
            p["stderr"] = math.sqrt(p["stderr"] ** 2 + scaled**2)
            p["spread_from"] = r["n"]
    return pts


def finite_size() -> list[dict]:
    """Per setting: phi_c(N) at rho = 1.4 and phi_inf for each form, with the distance to Eq. 8."""
    eq8 = reproduction.eq8(FINITE_SIZE_RHO)
    out = []
    for label, names in FINITE_SIZE.items():
        pts = size_points(names)
        d: dict = {"setting": label, "points": pts, "forms": []}
        if len(pts) >= 3:
            n = np.array([p["n"] for p in pts], float)
            y = np.array([p["phi_c"] for p in pts])
            e = np.array([p["stderr"] for p in pts])
            for x in FINITE_SIZE_EXPONENTS:
                f = linear_fit(np.column_stack([np.ones_like(n), -(n**-x)]), y, e)
                inf, inf_err = f["coef"][0], f["stderr"][0]
                d["forms"].append(
                    dict(
                        exponent=x,
                        phi_inf=inf,
                        stderr=inf_err,
                        chi2=f["chi2"],
                        dof=f["dof"],
                        gap=inf - eq8,
                    )
                )
        out.append(d)
    return out


def finite_size_markdown(rows: list[dict]) -> list[str]:
    eq8 = reproduction.eq8(FINITE_SIZE_RHO)
    lines = [
        f"## φ_c at N → ∞ (ρ = {FINITE_SIZE_RHO:g}; Eq. 8: {eq8:.4f})",
        "",
        "φ_c(N) = φ_∞ − A N^−x, weighted least squares over the saved bisections; x = 1/(dν) with "
        "ν = 0.71 (O'Hern et al. 2003) and x = 1/2, whose spread is the form's systematic error.",
        "",
        *_one_sample_note(rows),
        "| setting | φ_c(N): N (samples) | x | φ_∞ | φ_∞ − Eq. 8 | χ²/dof |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        pts = ", ".join(
            f"{p['n']}: {p['phi_c']:.4f}({round(p['stderr'] * 1e4):d}) ({p['samples']}"
            + ("†" if p["spread_from"] else "")
            + ")"
            for p in r["points"]
        )
        if not r["forms"]:
            lines.append(f"| {r['setting']} | {pts} | — | — | — | — |")
        for f in r["forms"]:
            lines.append(
                f"| {r['setting']} | {pts} | {f['exponent']:.2f} | "
                f"{_pm(f['phi_inf'], f['stderr'])} | {f['gap']:+.4f} "
                f"({f['gap'] / f['stderr']:+.1f}σ) | {f['chi2']:.1f}/{f['dof']} |"
            )
    return lines


def _one_sample_note(rows: list[dict]) -> list[str]:
    refs = sorted({p["spread_from"] for r in rows for p in r["points"] if p["spread_from"]})
    if not refs:
        return []
    return [
        "† one sample: its error adds the sample spread at the largest N with ≥ 3 samples "
        f"(N = {', '.join(map(str, refs))}) scaled by N^−1/2.",
        "",
    ]


def _pm(v: float, s: float, digits: int = 4) -> str:
    return f"{v:.{digits}f} ± {s:.{digits}f}"


def grid_markdown(pts: pd.DataFrame) -> list[str]:
    """The 3 x 3 (eta_n, k_n) grid at the report's g_r: phi_c(1.4) / phi_c(2.4) per cell."""
    grid = pts[np.isclose(pts["growth_rate"], 0.04)]
    etas = sorted(grid["eta_n"].unique(), reverse=True)
    kns = sorted(grid["k_n"].unique())
    head = ["η_n \\ k_n"] + [f"{k:g} (Π = {0.04 / math.sqrt(k):.1e})" for k in kns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for eta in etas:
        cells = [f"{eta:g} (Γ = {0.04 / eta:g})"]
        for k in kns:
            c = grid[(grid["eta_n"] == eta) & (grid["k_n"] == k)]
            vals = [
                f"{r.phi_c:.4f}({round(r.stderr * 1e4):d})"
                for r in c.sort_values("rho").itertuples()
            ]
            cells.append(" / ".join(vals) if vals else "—")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def markdown(pts: pd.DataFrame, f: dict) -> str:
    lines = [
        "# What controls φ_c: Γ, Π and the agitation during growth",
        "",
        "`python benchmarks/control_map.py` (from the saved protocol-map bisections, N = 1024, "
        "5 samples per point, and `python benchmarks/growth_agitation.py`).",
        "",
        "## φ_c(1.4) / φ_c(2.4) on the (η_n, k_n) grid at g_r = 0.04 (error in the last digits)",
        "",
        *grid_markdown(pts),
        "",
        "## Every setting that changes only η_n, k_n or g_r",
        "",
        "| setting | axis | ρ | Γ | Π | Θ at φ = 0.82 | φ_c |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in pts.sort_values(["rho", "gamma", "pi"]).to_dict("records"):
        theta = r.get("theta", math.nan)
        t = f"{theta:.3g} ± {r['theta_stderr']:.2g}" if np.isfinite(theta) else "—"
        lines.append(
            f"| {r['setting']} | {r['axis']} | {r['rho']:g} | {r['gamma']:.3g} | {r['pi']:.2e} | "
            f"{t} | {_pm(r['phi_c'], r['stderr'])} |"
        )
    lines += [
        "",
        "## Fits per ρ (weighted by the samples' standard errors)",
        "",
        "| ρ | description | settings | slope per decade | χ²/dof |",
        "|---|---|---|---|---|",
    ]
    for rho, d in f.items():
        p, g = d["plane"], d["gamma_only"]
        lines.append(
            f"| {rho} | φ_c = a + b log Γ + c log Π | {d['n_settings']} | "
            f"b = {_pm(p['coef'][1], p['stderr'][1])}, c = {_pm(p['coef'][2], p['stderr'][2])} | "
            f"{p['chi2']:.1f}/{p['dof']} |"
        )
        q = d["curved"]
        lines.append(
            f"| {rho} | φ_c = a + b log Γ + b₂ log² Γ + c log Π | {d['n_settings']} | "
            f"b = {_pm(q['coef'][1], q['stderr'][1])}, b₂ = {_pm(q['coef'][2], q['stderr'][2])}, "
            f"c = {_pm(q['coef'][3], q['stderr'][3])} | {q['chi2']:.1f}/{q['dof']} |"
        )
        lines.append(
            f"| {rho} | φ_c = a + b log Γ | {d['n_settings']} | "
            f"b = {_pm(g['coef'][1], g['stderr'][1])} | {g['chi2']:.1f}/{g['dof']} |"
        )
        for name, t in d["agitation"].items():
            lines.append(
                f"| {rho} | φ_c = a + b log X, X = {name} at φ = {AGITATION_PHI:g} | "
                f"{t['n_settings']} | b = {_pm(t['coef'][1], t['stderr'][1])} | "
                f"{t['chi2']:.1f}/{t['dof']} |"
            )
    return "\n".join(lines) + "\n"


def plot(pts: pd.DataFrame, f: dict, path: Path) -> None:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    has_theta = "theta" in pts and pts["theta"].notna().any()
    fig, axes = plt.subplots(len(reproduction.RHO_PAIR), 2 if has_theta else 1, squeeze=False)
    fig.set_size_inches(11 if has_theta else 6, 8)
    for row, rho in zip(axes, reproduction.RHO_PAIR, strict=True):
        g = pts[pts["rho"] == rho]
        sc = row[0].scatter(g["gamma"], g["phi_c"], c=np.log10(g["pi"]), cmap="viridis", zorder=3)
        row[0].errorbar(g["gamma"], g["phi_c"], yerr=g["stderr"], fmt="none", ecolor="0.6")
        fig.colorbar(sc, ax=row[0], label="log10 Π")
        row[0].set(xscale="log", xlabel="Γ = g_r m/η_n", ylabel="φ_c", title=f"ρ = {rho:g}")
        row[0].axhline(reproduction.eq8(rho), color="k", ls="--", lw=1, label="Eq. 8")
        row[0].legend(fontsize=8)
        if has_theta:
            h = g[g["theta"].notna()]
            for axis, k in h.groupby("axis"):
                row[1].errorbar(
                    k["theta"], k["phi_c"], yerr=k["stderr"], xerr=k["theta_stderr"], fmt="o",
                    ms=5, capsize=2, label=axis,
                )  # fmt: skip
            t = f[f"{rho:g}"]["agitation"].get(next(iter(AGITATION_MEASURES)))
            if t:
                x = np.geomspace(h["theta"].min(), h["theta"].max(), 50)
                row[1].plot(x, t["coef"][0] + t["coef"][1] * np.log10(x), color="0.4", lw=1)
            row[1].axhline(reproduction.eq8(rho), color="k", ls="--", lw=1)
            row[1].set(xscale="log", xlabel="Θ = K_p / (m_L (g_r σ_L)²) at φ = 0.82", ylabel="φ_c")
            row[1].legend(fontsize=7)
    for ax in fig.axes:  # minor tick labels on short log axes overlap
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)


def page() -> tuple[str, pd.DataFrame, dict]:
    """The page docs/reproduction/control-map.md, with the points and fits it shows."""
    pts = points()
    if pts.empty:
        sys.exit("no saved protocol-map tables: run `python benchmarks/protocol_map.py run`")
    f = fits(pts)
    text = markdown(pts, f) + "\n" + "\n".join(finite_size_markdown(finite_size())) + "\n"
    return text, pts, f


def main() -> None:
    text, pts, f = page()
    write_text_atomic(OUT / "control-map.md", text)
    plot(pts, f, OUT / "control-map.png")
    print(text)


if __name__ == "__main__":
    main()
