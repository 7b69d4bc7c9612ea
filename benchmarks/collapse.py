"""The finite-size collapse over N: quasistatic states of several reduced campaigns together.

    for n in 64 128 256 512 2048 4096; do jamsweep reduce results/decades-N$n; done
    jamsweep reduce results/decades
    python benchmarks/collapse.py results/decades-N* results/decades --rho 1.4 \
        --out docs/reproduction/decades

Reads DIR/tables/runs.parquet of each directory (quasistatic states only), keeps rho, and
builds N dZ against p N^2 / k_n with dZ = z - (4 - 4 / N_nr) (jamsweep.analysis.collapse).
Prints per N: the states, the slope and amplitude of the branch above p N^2 / k_n = 100, the
plateau below 0.1, and the same for the report's dz = z - 4 (which does not collapse at small
p N^2); writes OUT/collapse-N.md and OUT/collapse-N.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep.analysis.collapse import collapse_table, crossover


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", type=Path, nargs="+")
    ap.add_argument("--rho", type=float, default=1.4)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    runs = pd.concat(
        [pd.read_parquet(d / "tables" / "runs.parquet") for d in args.dirs], ignore_index=True
    )
    runs = runs[(runs["protocol"] == "quasistatic") & np.isclose(runs["rho"], args.rho)]
    table = collapse_table(runs)
    fit = crossover(table)
    lines = [
        f"rho = {args.rho:g}; N dZ against p N^2 / k_n, dZ = z - (4 - 4/N_nr); slope and "
        f"amplitude above p N^2 / k_n = {fit['large_pn2']:g}, median below {fit['small_pn2']:g}.",
        "",
        "| N | states | slope | amplitude | plateau N dZ | samples |",
        "|---|---|---|---|---|---|",
    ]
    for n, d in sorted(fit["per_n"].items(), key=lambda kv: int(kv[0])):
        samples = runs[runs["n_particles"] == int(n)]["seed"].nunique()
        lines.append(
            f"| {n} | {d['n_states']} | {d.get('slope', float('nan')):.3f} | "
            f"{d.get('amplitude', float('nan')):.3g} | {d.get('plateau', float('nan')):.2f} | "
            f"{samples} |"
        )
    a = fit["all"]
    lines.append(
        f"| all | {a['n_states']} | {a.get('slope', float('nan')):.3f} | "
        f"{a.get('amplitude', float('nan')):.3g} | {a.get('plateau', float('nan')):.2f} | |"
    )
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "collapse-N.md").write_text(text + "\n")
        _figure(table, fit, runs, args.out / "collapse-N.png")


def _figure(table: pd.DataFrame, fit: dict, runs: pd.DataFrame, path: Path) -> None:
    """The collapse (analysis.plots.collapse_panel) beside the report's unscaled dz."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jamsweep.analysis.plots import collapse_panel

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.2))
    collapse_panel(ax, table, fit["all"], plt)
    sizes = sorted(table["n_particles"].unique())
    cmap = plt.get_cmap("viridis")
    for k, n in enumerate(sizes):
        r = runs[(runs["n_particles"] == n) & (runs["jammed"] == 1) & (runs["delta_z"] > 0)]
        color = cmap(k / max(1, len(sizes) - 1))
        bx.loglog(r["delta_phi"], r["delta_z"], ".", color=color, ms=4, label=f"N = {n}")
    bx.set(xlabel="Δφ", ylabel="Δz = z − 4 (the report's)", title="unscaled")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
