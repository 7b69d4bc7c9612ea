"""The protocol map of phi_c: per-sample phi_c under each setting of campaigns/protocol-map/.

    python benchmarks/protocol_map.py run [NAME ...]   # jamsweep bisect each campaign not yet done
    python benchmarks/protocol_map.py table [--laptop results/laptop]
                                                       # docs/reproduction/protocol-map.md + figure

`run` calls `jamsweep bisect CAMPAIGN --resolution 2e-4` for every campaign file (or the NAMEs
given) whose saved table docs/reproduction/protocol-map/NAME.csv is missing, and saves its
bisect.csv and printed output there. `table` reads only those saved tables: phi_c per rho with
errors, the Eq. 8 weights implied by rho = 1.4 and 2.4, a verdict against the report, and the
figure of phi_c against the control parameter (docs/reproduction.md says how to read them).
`--laptop DIR` (a reduced laptop campaign) adds its per-sample p -> 0 extrapolation, saved as
docs/reproduction/protocol-map/laptop-p0.csv for later tables.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep.analysis import reproduction
from jamsweep.campaign.config import load_config
from jamsweep.files import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
CAMPAIGNS = ROOT / "campaigns" / "protocol-map"
SAVED = ROOT / "docs" / "reproduction" / "protocol-map"
RESOLUTION = "2e-4"


def campaign_names(campaigns: Path = CAMPAIGNS) -> list[str]:
    return sorted(p.stem for p in campaigns.glob("*.yaml"))


def run(names: list[str], jobs: int, campaigns: Path = CAMPAIGNS, saved: Path = SAVED) -> int:
    """Bisect each campaign not saved yet; the number that failed."""
    saved.mkdir(parents=True, exist_ok=True)
    jamsweep = Path(sys.executable).with_name("jamsweep")
    failed = 0
    for name in names or campaign_names(campaigns):
        if (saved / f"{name}.csv").exists():
            print(f"{name}: saved, skipped", flush=True)
            continue
        path = campaigns / f"{name}.yaml"
        cfg = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        t0 = time.perf_counter()
        cmd = [str(jamsweep), "bisect", str(cfg), "--resolution", RESOLUTION, "-j", str(jobs)]
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if done.returncode != 0:
            print(f"{name}: failed (exit {done.returncode})\n{done.stderr}", flush=True)
            failed += 1
            continue
        out = ROOT / load_config(path).output
        shutil.copyfile(out / "bisect.csv", saved / f"{name}.csv")
        shutil.copyfile(out / "bisect-evaluations.csv", saved / f"{name}-evaluations.csv")
        shown = " ".join(["jamsweep", *cmd[1:]])
        write_text_atomic(saved / f"{name}.txt", f"$ {shown}\n{done.stdout}wall {wall:.0f} s\n")
        print(f"{name}: {wall:.0f} s", flush=True)
    return failed


MORE_RHO = "-more-rho"  # NAME-more-rho.yaml: the setting NAME at the other size ratios
AXES = {
    "eta": "dissipation",
    "growth": "growth rate",
    "kn": "stiffness",
    "init": "initial state",
    "gp": "(Γ, Π) map",  # eta_n and k_n together: benchmarks/control_map.py
}
AXIS_ORDER = (
    "report's settings",
    "dissipation",
    "growth rate",
    "stiffness",
    "(Γ, Π) map",
    "initial state",
    "relax times x m/eta_n",
    "system size",
)
GRID_STEPS = (0.002, 0.005, 0.01)  # coarse phi grids for the "first jammed point" reading


def axis_of(name: str) -> str:
    if name == "baseline":
        return "report's settings"
    if name.endswith("-scaled"):
        return "relax times x m/eta_n"
    if "-N" in name:
        return "system size"
    return AXES.get(name.split("-")[0], "combination")


def collect() -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """One row per saved campaign (settings, phi_c per rho, weights, verdict) and its samples."""
    rows, samples = [], {}
    for name in campaign_names():
        saved = SAVED / f"{name}.csv"
        if not saved.exists():
            continue
        s = pd.read_csv(saved)
        samples[name] = s
        if name.endswith(MORE_RHO):
            continue  # only in the four-rho rows
        cfg = load_config(CAMPAIGNS / f"{name}.yaml")
        pair = s[s["rho"].isin(reproduction.RHO_PAIR)]  # every setting on the same two rho
        rows.append(
            dict(axis=axis_of(name))
            | reproduction.setting(cfg)
            | reproduction.summarise(name, pair)
            | dict(
                notes=int(s["note"].notna().sum()),
                core_hours=float(s["wall_seconds"].sum()) / 3600,
                bisected=len(s),
            )
        )
    table = pd.DataFrame(rows)
    if not table.empty:  # one axis after another, each in rising Gamma
        order = {a: i for i, a in enumerate(AXIS_ORDER)}
        table = table.assign(_axis=table["axis"].map(order).fillna(len(order)))
        table = table.sort_values(["_axis", "gamma", "setting"]).drop(columns="_axis")
    return table.reset_index(drop=True), samples


def pressure_extrapolation(runs_csv: Path) -> pd.DataFrame:
    """Per-sample phi_c where p(phi) of a reduced campaign's jammed runs with
    0 < Delta phi <= 0.01 (Delta phi from the z jump) extrapolates linearly to 0."""
    from jamsweep.bench.accuracy import phi_c_by_pressure

    runs = pd.read_csv(runs_csv).assign(variant="runs")
    runs["delta_phi_nominal"] = runs["delta_phi"]
    p0 = phi_c_by_pressure(runs).rename(columns={"phi_c_p": "phi_c"}).drop(columns="variant")
    p0["stderr"] = 0.0  # no bracket: the scatter between samples is the error
    return p0


def definition_rows(
    samples: pd.DataFrame, laptop: pd.DataFrame | None, p0: pd.DataFrame | None
) -> list[dict]:
    """The same packings read with other phi_c definitions (the report does not say which)."""
    rows = [reproduction.summarise("bisection on the shared path (this map)", samples)]
    if laptop is not None:
        rows.append(reproduction.summarise("z-jump bracket midpoint, independent runs", laptop))
    if p0 is not None:
        rows.append(reproduction.summarise("p → 0 extrapolation, independent runs", p0))
    for step in GRID_STEPS:
        err = reproduction.grid_error(step)
        first = reproduction.first_jammed_on_grid(samples, step)
        rows.append(reproduction.summarise(f"first jammed point, phi step {step:g}", first, err))
        mid = reproduction.first_jammed_on_grid(samples, step, midpoint=True)
        rows.append(reproduction.summarise(f"bracket midpoint, phi step {step:g}", mid, err))
    return rows


def _fmt(v, se) -> str:
    return "—" if not np.isfinite(v) else f"{v:.4f} ± {se:.4f}"


def markdown(table: pd.DataFrame, rhos=reproduction.RHO_PAIR) -> str:
    head = ["setting", "axis", "N", "η_n", "k_n", "g_r", "f", "init", "e", "Γ = g_r m/η_n"]
    head += [f"φ_c({r:g})" for r in rhos] + ["w1", "w2", "verdict vs Eq. 8", "core-h"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table.to_dict("records"):
        cells = [
            r["setting"],
            r.get("axis", ""),
            str(r["n_particles"]),
            f"{r['eta_n']:g}",
            f"{r['k_n']:g}",
            f"{r['growth_rate']:g}",
            f"{r['initial_fraction']:g}",
            r["init"],
            f"{r['e_min']:.3f}–{r['e_max']:.3f}",
            f"{r['gamma']:.3g}",
        ]
        cells += [
            _fmt(r.get(f"phi_c({x:g})", np.nan), r.get(f"stderr({x:g})", np.nan))
            + (" (1 sample: bracket only)" if r.get(f"n_samples({x:g})") == 1 else "")
            for x in rhos
        ]
        cells += [
            _fmt(r["w1"], r["w1_stderr"]),
            _fmt(r["w2"], r["w2_stderr"]),
            r["verdict"],
            f"{r['core_hours']:.2f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append(
        f"\nTotal: {table['core_hours'].sum():.2f} core-hours (summed per-sample bisection "
        f"wall times of all {int(table['bisected'].sum())} samples)."
    )
    return "\n".join(lines)


def definitions_markdown(rows: list[dict], first: str = "φ_c definition") -> str:
    rhos = sorted({float(k[6:-1]) for r in rows for k in r if k.startswith("phi_c(")})
    head = [first] + [f"φ_c({x:g})" for x in rhos] + ["w1", "w2", "verdict vs Eq. 8"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["setting"]]
        cells += [
            _fmt(r.get(f"phi_c({x:g})", np.nan), r.get(f"stderr({x:g})", np.nan))
            + (" (1 sample: bracket only)" if r.get(f"n_samples({x:g})") == 1 else "")
            for x in rhos
        ]
        cells += [_fmt(r["w1"], r["w1_stderr"]), _fmt(r["w2"], r["w2_stderr"]), r["verdict"]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


RATE_AXES = ("report's settings", "dissipation", "growth rate", "stiffness")


def control_points(table: pd.DataFrame, axes=RATE_AXES) -> pd.DataFrame:
    """phi_c per (setting, rho) for the settings of `axes` (by default those that only change
    eta_n, g_r or k_n, one at a time), with their rates."""
    pts = []
    for r in table[table["axis"].isin(axes)].to_dict("records"):
        for rho in reproduction.RHO_PAIR:
            if f"phi_c({rho:g})" in r and np.isfinite(r[f"phi_c({rho:g})"]):
                pts.append(
                    dict(
                        setting=r["setting"],
                        axis=r["axis"],
                        rho=rho,
                        eta_n=r["eta_n"],
                        k_n=r["k_n"],
                        growth_rate=r["growth_rate"],
                        gamma=r["gamma"],
                        gamma_elastic=r["gamma_elastic"],
                        phi_c=r[f"phi_c({rho:g})"],
                        stderr=r[f"stderr({rho:g})"],
                    )
                )
    return pd.DataFrame(pts)


def plot(points: pd.DataFrame, trends: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jamsweep.files import atomic_path

    marker = {"report's settings": "*", "dissipation": "o", "growth rate": "s", "stiffness": "^"}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    for ax, rho in zip(axes, reproduction.RHO_PAIR, strict=True):
        g = points[points["rho"] == rho]
        for axis, h in g.groupby("axis"):
            ax.errorbar(
                h["gamma"],
                h["phi_c"],
                yerr=h["stderr"],
                fmt=marker.get(axis, "x"),
                ms=9 if axis == "report's settings" else 6,
                capsize=2,
                label=axis,
            )
        ax.axhline(reproduction.eq8(rho), color="k", ls="--", lw=1, label="report, Eq. 8")
        t = trends.get(f"{rho:g}")
        if t:
            x = np.logspace(np.log10(g["gamma"].min()), np.log10(g["gamma"].max()), 100)
            params = (t["phi_low"], t["phi_high"], t["gamma_half"], t["n"])
            ax.plot(
                x,
                reproduction.logistic(x, *params),
                color="0.5",
                lw=1,
                label=f"logistic fit: Γ → ∞ at {t['phi_high']:.4f}",
            )
        ax.set_xscale("log")
        ax.set_xlabel("Γ = g_r m_u / η_n  (growth per damping time)")
        ax.set_title(f"ρ = {rho:g}, N = 1024, 5 samples each")
    axes[0].set_ylabel("φ_c (bisection, per sample, mean ± s.e.)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)


# reduced campaigns of independent runs whose samples.csv is saved in docs/reproduction/
INDEPENDENT = {
    "laptop (η_n = 1)": "laptop-samples.csv",
    "laptop-eta-0.01 (η_n = 0.01)": "laptop-eta-0.01-samples.csv",
}


def _read_optional(path: Path) -> pd.DataFrame | None:
    return pd.read_csv(path) if path.exists() else None


def table(laptop_dir: Path | None, out: Path = SAVED.parent) -> str:
    rows, samples = collect()
    if rows.empty:
        sys.exit("no saved tables: run `python benchmarks/protocol_map.py run` first")
    laptop_csv = ROOT / "docs" / "reproduction" / "laptop-samples.csv"
    laptop = pd.read_csv(laptop_csv) if laptop_csv.exists() else None
    p0_csv = SAVED / "laptop-p0.csv"
    if laptop_dir is not None:
        pressure_extrapolation(laptop_dir / "tables" / "runs.csv").to_csv(p0_csv, index=False)
    p0 = pd.read_csv(p0_csv) if p0_csv.exists() else None
    points = control_points(rows)
    # the logistic in Gamma over the axes that move Gamma; k_n moves e at fixed Gamma (its
    # spread at Gamma = 0.04 is the second parameter, shown beside the fit, not in it)
    trends = reproduction.trend(points[points["axis"] != "stiffness"])
    parts = ["## Settings (per-sample bisection)", "", markdown(rows), ""]
    if "baseline" in samples:
        base = samples["baseline"]
        parts += [
            "## φ_c definitions on the report's settings",
            "",
            definitions_markdown(definition_rows(base, laptop, p0)),
            "",
        ]
    four = (
        [reproduction.summarise("baseline", samples["baseline"])] if "baseline" in samples else []
    )
    four += [
        reproduction.summarise(
            n[: -len(MORE_RHO)], pd.concat([samples[n[: -len(MORE_RHO)]], samples[n]])
        )
        for n in samples
        if n.endswith(MORE_RHO) and n[: -len(MORE_RHO)] in samples
    ]
    if four:
        parts += ["## All four ρ", "", definitions_markdown(four, first="setting"), ""]
    independent = [
        reproduction.summarise(label, t[t["rho"].isin(reproduction.RHO_PAIR)])
        for label, csv in INDEPENDENT.items()
        if (t := _read_optional(SAVED.parent / csv)) is not None
    ]
    if independent:
        parts += [
            "## Independent runs (z jump, reduce), on ρ = 1.4 and 2.4",
            "",
            definitions_markdown(independent, first="campaign"),
            "",
        ]
    parts += [
        "## Control parameter: φ_c(Γ) = φ_0 + (φ_∞ − φ_0) / (1 + (Γ_½/Γ)^n)",
        "",
        "Over the settings that change only η_n or g_r (weighted least squares; the k_n axis "
        "changes e at fixed Γ and is left out):",
        "",
    ]
    for rho, t in trends.items():
        parts.append(
            f"- ρ = {rho}: φ_0 = {t['phi_low']:.4f} ± {t['phi_low_stderr']:.4f}, "
            f"φ_∞ = {t['phi_high']:.4f} ± {t['phi_high_stderr']:.4f} "
            f"({t['high_sigmas_from_eq8']:+.1f}σ from Eq. 8, {t['eq8']:.4f}), "
            f"Γ_½ = {t['gamma_half']:.3g} ± {t['gamma_half_stderr']:.2g}, n = {t['n']:.2f} ± "
            f"{t['n_stderr']:.2f}; χ² = {t['chi2']:.1f} for {t['dof']} degrees of freedom, "
            f"{t['n_points']} settings"
        )
    text = "\n".join(parts) + "\n"
    write_text_atomic(out / "protocol-map.md", text)
    write_text_atomic(out / "protocol-map.csv", rows.to_csv(index=False))
    write_text_atomic(out / "protocol-map-points.csv", points.to_csv(index=False))
    plot(points, trends, out / "protocol-map.png")
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="bisect every campaign not yet saved")
    r.add_argument("names", nargs="*", help="campaign names (default: all)")
    r.add_argument("-j", "--jobs", type=int, default=0, help="worker processes (0 = all)")
    r.add_argument("--campaigns", type=Path, default=CAMPAIGNS, help="folder of campaign files")
    r.add_argument("--saved", type=Path, default=SAVED, help="where the tables are saved")
    t = sub.add_parser("table", help="verdict table and figure from the saved tables")
    t.add_argument("--laptop", type=Path, help="a reduced laptop campaign: adds the p -> 0 row")
    t.add_argument("--out", type=Path, default=SAVED.parent, help="where the table and figure go")
    args = ap.parse_args()
    if args.command == "run":
        sys.exit(1 if run(args.names, args.jobs, args.campaigns, args.saved) else 0)
    else:
        print(table(args.laptop, args.out))


if __name__ == "__main__":
    main()
