"""Readings of the report's <delta>_G and P(f*) definitions over a reduced campaign's run files.

    jamsweep reduce results/laptop                  # first: the run table with delta_phi
    python benchmarks/readings.py results/laptop    # -> docs/reproduction/readings.md

<delta>_G: each reading of jamsweep.analysis.readings.delta_g_readings on every unjammed run with
Delta phi < -0.01 (fit.delta_g_below's runs), and the slope of a straight line through them per
rho (report: 0.357). P(f*): each reading of jamsweep.analysis.readings.force_samples on the jammed
runs of rho = 1.4 with 0 < Delta phi < 0.1 (reduce's collapse range), Eq. 15 fitted at three
bin widths, beside the report's parameters. Exponents: fit.power_laws over other windows and phi_c
references than reduce's. Nothing is re-run: only /final states and the run table are read.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep.analysis import fit, forcefit, readings
from jamsweep.campaign.store import read_final, run_path
from jamsweep.files import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
FAR_BELOW = 0.01  # as fit.delta_g_below
REPORT_SLOPE = 0.357
FORCE_RHO = 1.4  # the report gives Eq. 15's parameters at rho = 1.4 only
OURS = "all edges (ours)"
BOX_READING = "all edges, against the φ of the report's box formula sqrt(πN/4φ)"


def delta_g_table(directory: Path, runs: pd.DataFrame) -> pd.DataFrame:
    below = runs[(runs["jammed"] == 0) & (runs["delta_phi"] < -FAR_BELOW)]
    rows = []
    for r in below.itertuples():
        st = read_final(run_path(directory, r.run_id))
        vals = readings.delta_g_readings(st["positions"], st["diameters"], st["box_length"], r.rho)
        rows += [dict(rho=r.rho, phi=r.phi, reading=k, value=v) for k, v in vals.items()]
    values = pd.DataFrame(rows)
    ours = values[values["reading"] == OURS]
    values = pd.concat(
        [
            values,
            ours.assign(reading=BOX_READING, phi=readings.report_box_phi(ours["phi"], ours["rho"])),
        ]
    )
    out = []
    for (reading, rho), g in values.groupby(["reading", "rho"], sort=False):
        g = g.dropna(subset=["value"])  # e.g. "contacts only" where there are none
        slope, se = np.nan, np.nan
        if len(g) >= 3:
            (slope, _), cov = np.polyfit(g["phi"], g["value"], 1, cov=True)
            se = np.sqrt(cov[0, 0])
        out.append(dict(reading=reading, rho=rho, slope=slope, stderr=se, n_runs=len(g)))
    return pd.DataFrame(out).sort_values("rho", kind="stable")


def force_table(directory: Path, runs: pd.DataFrame) -> pd.DataFrame:
    keep = (runs["jammed"] == 1) & (runs["delta_phi"] > 0) & (runs["delta_phi"] < 0.1)
    keep &= np.isclose(runs["rho"], FORCE_RHO)
    samples = []
    for r in runs[keep].itertuples():
        st = read_final(run_path(directory, r.run_id))
        samples.append(
            readings.force_samples(st["positions"], st["diameters"], st["box_length"], st["k_n"])
        )
    table = pd.DataFrame(readings.force_reading_fits(samples))
    table["n_runs"] = len(samples)
    return table


def exponent_windows(runs: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The runs each reading of the power-law fits (Eqs. 9-12, 14) uses. g_plus is reduce's:
    bin width 0.25 <delta>/s, resolved runs only."""
    g = runs.assign(g_plus=runs["g_plus_r0.25"].where(runs["g_plus_resolved"] == 1))
    samples = g.drop_duplicates(fit.SAMPLE)  # one phi_c per sample, whatever its run count
    per_rho = g["rho"].map(samples.groupby("rho")["phi_c"].mean())
    return {
        "ours: 0 < Δφ ≤ 0.1, p N²/k_n > 10, per-sample φ_c": fit.scaling_window(g),
        "Δφ ≤ 0.03": fit.scaling_window(g, max_delta_phi=0.03),
        "Δφ ≥ 3e-3 (away from the per-sample φ_c error)": fit.scaling_window(
            g[g["delta_phi"] >= 3e-3]
        ),
        "ρ ≤ 1.8 (the report's Fig. 4 has 1.2 ≤ ρ ≤ 2.2)": fit.scaling_window(g[g["rho"] <= 1.8]),
        "ρ = 1.4 and 2.4 only": fit.scaling_window(g[g["rho"].isin([1.4, 2.4])]),
        "Δφ from the per-ρ mean φ_c": fit.scaling_window(g.assign(delta_phi=g["phi"] - per_rho)),
    }


def exponent_table(runs: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for name, window in exponent_windows(runs).items():
        laws = fit.power_laws(window)["exponents"]
        row = dict(reading=name, n_runs=len(window))
        for k, v in laws.items():
            row[k], row[f"{k}_stderr"] = v["value"], v["stderr"]
        rows.append(row)
    return pd.DataFrame(rows)


def report_first_bin(width: float) -> float:
    """The report's Eq. 15 curve averaged over [0, width) (midpoint rule, 1000 points)."""
    f = (np.arange(1000) + 0.5) * width / 1000
    return float(forcefit.force_law(f, *forcefit.REPORT_FORCE_FIT.values()).mean())


def markdown(dg: pd.DataFrame, forces: pd.DataFrame, exps: pd.DataFrame, directory: Path) -> str:
    rhos = sorted(dg["rho"].unique())
    lines = [
        f"# Readings of the report's definitions over `{directory}`",
        "",
        f"Command: `python benchmarks/readings.py {directory}`.",
        "",
        f"## d<δ>_G/dφ below φ_c (unjammed runs with Δφ < −{FAR_BELOW}; report {REPORT_SLOPE})",
        "",
        "| reading | " + " | ".join(f"ρ = {r:g}" for r in rhos) + " |",
        "|---|" + "---|" * len(rhos),
    ]
    slope = dg.pivot(index="reading", columns="rho", values="slope").reindex(columns=rhos)
    err = dg.pivot(index="reading", columns="rho", values="stderr").reindex(columns=rhos)
    for reading in dict.fromkeys(dg["reading"]):
        cells = [
            "—" if not np.isfinite(s) else f"{s:.3f} ± {e:.3f}"
            for s, e in zip(slope.loc[reading], err.loc[reading], strict=True)
        ]
        lines.append(f"| {reading} | " + " | ".join(cells) + " |")
    n = int(dg[dg["reading"] == OURS]["n_runs"].sum())
    lines += [
        "",
        f"{n} runs in all.",
        "",
        f"## P(f*), Eq. 15 at ρ = {FORCE_RHO:g} "
        f"({int(forces['n_runs'].iloc[0])} jammed runs, 0 < Δφ < 0.1)",
        "",
    ]
    params = list(forcefit.PARAMS)
    at = [c for c in forces.columns if c.startswith("P(") or c.startswith("chi2")]
    head = ["reading", "bin width"] + params + at
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rep = forcefit.REPORT_FORCE_FIT
    rep_curve = [forcefit.force_law(float(c[2:-1]), *rep.values()) for c in at if c[2].isdigit()]
    lines.append(
        "| **report** | | "
        + " | ".join(f"{rep[p]:.3f}" for p in params)
        + " | "
        + " | ".join(f"{v:.3f}" for v in rep_curve)
        + " | (below) | | |"
    )
    for r in forces.to_dict("records"):
        lines.append(
            f"| {r['reading']} | {r['bin_width']:g} | "
            + " | ".join(f"{r[p]:.3f}" for p in params)
            + " | "
            + " | ".join(f"{r[c]:.3f}" for c in at)
            + " |"
        )
    lines += [
        "",
        "The report's curve averaged over the first bin [0, w), to compare with the measured "
        "column: "
        + ", ".join(
            f"w = {w:g}: {report_first_bin(w):.3f}" for w in sorted(forces["bin_width"].unique())
        )
        + ".",
    ]
    names = list(fit.REPORT_EXPONENTS)
    lines += [
        "",
        "## Exponents (Eqs. 9–12, 14) under readings of the fit",
        "",
        "| reading | runs | " + " | ".join(names) + " |",
        "|---|---|" + "---|" * len(names),
        "| **report** | | " + " | ".join(f"{fit.REPORT_EXPONENTS[k]:g}" for k in names) + " |",
    ]
    for r in exps.to_dict("records"):
        lines.append(
            f"| {r['reading']} | {r['n_runs']} | "
            + " | ".join(f"{r[k]:.3f} ± {r[k + '_stderr']:.3f}" for k in names)
            + " |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("directory", type=Path, help="a reduced campaign directory")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "reproduction" / "readings.md")
    args = ap.parse_args()
    runs_csv = args.directory / "tables" / "runs.csv"
    if not runs_csv.exists():
        raise SystemExit(f"error: {runs_csv} not found: run `jamsweep reduce {args.directory}`")
    runs = pd.read_csv(runs_csv)
    text = markdown(
        delta_g_table(args.directory, runs),
        force_table(args.directory, runs),
        exponent_table(runs),
        args.directory,
    )
    write_text_atomic(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
