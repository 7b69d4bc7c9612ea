"""The finite-size campaign with verified minima against FIRE's, sample by sample: two result
directories of the same quasistatic grid (ρ, seeds, Δφ), one made with `finish: newton` (results
version 3's default) and one with `finish: fire` (version 2's), per N.

    jamsweep run campaigns/finite-size-verified.yaml -j 2     # (or a subset of its N)
    jamsweep run campaigns/finite-size.yaml -j 2
    python benchmarks/verified_vs_fire.py results/finite-size-verified results/finite-size \\
        --out docs/bench/newton/finite-size.md

Per N: chains and states of each; states failed (with their reasons), stopped at FIRE's step
cap, not jammed (`observables.jammed` 0: the lowest states that slide to p ~ 0), escapes from
saddles; the verified states' lowest non-trivial eigenvalue and the jammed states' largest
force ratio (Newton's, else the stored positions'); phi_J
against FIRE's chain of the same sample (mean and largest shift); the cost in core-minutes
from the run files' wall times (origin once per chain, then the states), as
docs/reproduction/decades/collapse-N.md counts it, and per chain (medians) the origin's
seconds and its states'.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

from jamsweep.files import write_text_atomic


def states(directory: Path) -> pd.DataFrame:
    """One row per run file of a quasistatic campaign. Not store.read_row: that reads complete
    files only (a failed one has no /observables), and the table counts failures; nor does it
    hold origin_seconds."""
    rows = []
    for path in sorted((directory / "runs").glob("*.h5")):
        with h5py.File(path) as f:
            a, fin = f.attrs, f["final"].attrs if "final" in f else {}
            obs = f["observables"].attrs if "observables" in f else {}
            rows.append(
                dict(
                    n=int(a["n_particles"]),
                    seed=int(a["seed"]),
                    rho=float(a["rho"]),
                    delta_phi=float(a["delta_phi"]),
                    status=str(a["status"]),
                    stop=str(a["stop_reason"]),
                    phi_j=float(a.get("phi_j", np.nan)),
                    origin_s=float(a.get("origin_seconds", np.nan)),  # a failed state has none
                    wall_s=float(a["wall_seconds"]),
                    jammed=int(obs.get("jammed", -1)),
                    escapes=int(fin.get("escapes", 0)),
                    lowest=float(fin.get("lowest_eigenvalue", np.nan)),
                    ratio=float(fin.get("newton_residual", fin.get("residual_force", np.nan))),
                )
            )
    return pd.DataFrame(rows)


def _range(x: pd.Series) -> str:
    return f"{x.min():.3g} – {x.max():.3g}" if len(x) else "—"


def table(verified: pd.DataFrame, fire: pd.DataFrame) -> list[str]:
    head = (
        "| N | chains | states | failed | FIRE cap | not jammed | escapes | lowest eigenvalue "
        "| largest force ratio | φ_J − FIRE's: mean | largest | core-min | FIRE's core-min "
        "| origin s | FIRE's | states s a chain | FIRE's |"
    )
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for n, v in verified.groupby("n"):
        f = fire[fire["n"] == n]
        failed = Counter(v.loc[v["status"] != "complete", "stop"])
        why = " (" + ", ".join(f"{k} {c}" for k, c in failed.items()) + ")" if failed else ""
        done = v[v["status"] == "complete"]
        chain = ["rho", "seed"]
        shift = (v.groupby(chain)["phi_j"].first() - f.groupby(chain)["phi_j"].first()).dropna()
        cells = [
            n,
            len(v.groupby(["rho", "seed"])),
            len(v),
            f"{sum(failed.values())}{why}",
            int((v["stop"] == "fire_max_steps").sum()),
            int((done["jammed"] == 0).sum()),
            int(done["escapes"].sum()),
            _range(done["lowest"].dropna()),
            f"{done.loc[done['jammed'] == 1, 'ratio'].max():.1e}",  # unjammed: no network
            f"{shift.mean():+.1e}" if len(shift) else "—",
            f"{shift.abs().max():.1e}" if len(shift) else "—",
            f"{core_minutes(v):.1f}",
            f"{core_minutes(f):.1f}" if len(f) else "—",
            *(
                f"{x:.1f}" if x == x else "—"
                for pair in zip(chain_seconds(v), chain_seconds(f), strict=True)
                for x in pair
            ),
        ]
        out.append("| " + " | ".join(map(str, cells)) + " |")
    return out


def chain_seconds(runs: pd.DataFrame) -> tuple[float, float]:
    """Medians over the chains: the origin's seconds, and its states' (nan: no runs)."""
    if not len(runs):
        return (float("nan"), float("nan"))
    chains = runs.groupby(["rho", "seed"])
    return (float(chains["origin_s"].first().median()), float(chains["wall_s"].sum().median()))


def core_minutes(runs: pd.DataFrame) -> float:
    """Wall time of a campaign's runs: each chain's origin once, then its states."""
    return (runs.groupby(["rho", "seed"])["origin_s"].first().sum() + runs["wall_s"].sum()) / 60


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("verified", type=Path)
    ap.add_argument("fire", type=Path)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    lines = table(states(args.verified), states(args.fire))
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)


if __name__ == "__main__":
    main()
