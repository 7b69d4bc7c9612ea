"""Campaigns under different protocols, side by side: cost and phi_c on the runs they share.

    python benchmarks/protocols.py results/laptop results/laptop-shared results/laptop-damped

Each argument is a campaign output directory (run files in DIR/runs). The first is the
baseline. Printed, as Markdown:
1. cost per campaign: runs, core-hours (the runs' summed wall time), particle-steps actually
   integrated (a shared growth path counted once), and the same on the (rho, phi, seed) points
   every campaign has, with the speed-up against the baseline there;
2. phi_c per rho (z jump, per-sample mean) from those common points only, so that the grids
   are the same, and the mean per-sample difference from the baseline;
3. the median relative difference of p and |z| from the baseline's run at the same point, for
   runs jammed in both.
Reads attributes only; the wall times are as measured when the campaigns ran (README says how).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

POINT = ["rho", "phi", "seed", "n_particles"]


def read_campaign(directory: Path) -> pd.DataFrame:
    from jamsweep.campaign.store import StoreError, read_row

    rows = []
    for path in sorted((directory / "runs").glob("*.h5")):
        try:
            rows.append(read_row(path))
        except StoreError as err:
            print(f"skipped: {err}")
    if not rows:
        raise SystemExit(f"{directory}: no run files in {directory / 'runs'}")
    runs = pd.DataFrame(rows)
    return runs[runs["status"] == "complete"]


def particle_steps(runs: pd.DataFrame) -> float:
    """Integrated particle-steps: every run's relaxation, plus each growth once (a shared path's
    growth is its longest branch's steps_growth)."""
    n = runs["n_particles"]
    relax = ((runs["steps"] - runs["steps_growth"]) * n).sum()
    shared = runs["protocol"] == "shared-growth"
    own = (runs.loc[~shared, "steps_growth"] * n[~shared]).sum()
    paths = runs[shared].groupby(["rho", "seed", "n_particles"])["steps_growth"].max()
    path_steps = sum(s * k[2] for k, s in paths.items())
    return float(relax + own + path_steps)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", type=Path, nargs="+")
    args = ap.parse_args()

    from jamsweep.analysis import fit

    camps = {d.name: read_campaign(d) for d in args.dirs}
    names = list(camps)
    common = set.intersection(*(set(map(tuple, c[POINT].to_numpy())) for c in camps.values()))
    on_common = {k: c[[tuple(p) in common for p in c[POINT].to_numpy()]] for k, c in camps.items()}
    base = names[0]

    print(f"common points: {len(common)} (rho, phi, seed)\n")
    print(
        "| campaign | protocol | relax | runs | core-h | particle-steps | "
        "common: core-h | common: particle-steps | speed-up, wall | speed-up, steps |"
    )
    print("|---" * 10 + "|")
    base_wall = on_common[base]["wall_seconds"].sum()
    base_steps = particle_steps(on_common[base])
    for k in names:
        c, cc = camps[k], on_common[k]
        wall, steps = cc["wall_seconds"].sum(), particle_steps(cc)
        print(
            f"| {k} | {'/'.join(sorted(c['protocol'].unique()))} | "
            f"{'/'.join(sorted(c['relax_method'].unique()))} | {len(c)} | "
            f"{c['wall_seconds'].sum() / 3600:.3f} | {particle_steps(c):.3g} | "
            f"{wall / 3600:.3f} | {steps:.3g} | {base_wall / wall:.2f} | {base_steps / steps:.2f} |"
        )

    samples = {k: fit.phi_c_per_sample(c) for k, c in on_common.items()}
    print("\nphi_c per rho on the common points (z jump; ± standard error):\n")
    print(
        "| rho | "
        + " | ".join(names)
        + " | "
        + " | ".join(f"{k} − {base}" for k in names[1:])
        + " |"
    )
    print("|---" * (1 + 2 * len(names) - 1) + "|")
    per_rho = {k: fit.phi_c_per_rho(s).set_index("rho") for k, s in samples.items()}
    for rho in sorted(set.intersection(*(set(p.index) for p in per_rho.values()))):
        cells = [
            f"{per_rho[k].loc[rho, 'phi_c']:.4f} ± {per_rho[k].loc[rho, 'stderr']:.4f}"
            for k in names
        ]
        diffs = []
        b = samples[base].set_index(["rho", "seed"])["phi_c"]
        for k in names[1:]:
            d = (samples[k].set_index(["rho", "seed"])["phi_c"] - b).xs(rho, level="rho").dropna()
            sem = d.std(ddof=1) / math.sqrt(len(d)) if len(d) > 1 else float("nan")
            diffs.append(f"{d.mean():+.4f} ± {sem:.4f} (max {d.abs().max():.4f})")
        print(f"| {rho:g} | " + " | ".join(cells) + " | " + " | ".join(diffs) + " |")

    print("\nsame point, both jammed: median relative difference from the baseline\n")
    print("| campaign | runs | p | z |")
    print("|---|---|---|---|")
    b = on_common[base].set_index(POINT)
    for k in names[1:]:
        c = on_common[k].set_index(POINT)
        both = b.index.intersection(c.index)
        jam = both[
            (b.loc[both, "jammed"] == 1).to_numpy() & (c.loc[both, "jammed"] == 1).to_numpy()
        ]
        p = np.abs(c.loc[jam, "final_pressure"] / b.loc[jam, "final_pressure"] - 1)
        z = np.abs(c.loc[jam, "z"] / b.loc[jam, "z"] - 1)
        print(f"| {k} | {len(jam)} | {np.median(p):.3g} | {np.median(z):.3g} |")


if __name__ == "__main__":
    main()
