"""FIRE alone against FIRE + the Newton finish and stability check, state by state along
quasistatic chains (fixed seeds; the origin from one growth run, `quasistatic.start: growth`).

    python benchmarks/newton_finish.py                                  # N = 1024, 2 samples
    python benchmarks/newton_finish.py --sizes 1024 4096 --samples 3 --delta-phi 1e-5 1e-4 1e-3 1e-2
    python benchmarks/newton_finish.py --markdown docs/bench/newton/N*.csv   # the page's summary
    python benchmarks/newton_finish.py --chains results/quasistatic-newton --out chains.csv

For each state, compressed from the FIRE state below it (so both finishes start from the same
packing): FIRE's steps and seconds to `force_tolerance` (1e-6), then the finish's seconds
(Newton and the check, escapes included), their force ratios, whether the state is a minimum
(whether the finish had to step off a saddle at FIRE's state), and, where FIRE reaches 1e-12 when
continued, whether it is the same minimum: the largest network displacement between the two
over sigma_S (translation removed), the overlapping pairs of each one's stored positions and
their energies' relative difference. Prints a table; its
medians are per N. One process, one core: run it on an otherwise idle machine for the times.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def spec_for(n: int, seed: int, delta_phi: list[float]):
    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid

    cfg = parse_config(
        {
            "protocol": "quasistatic",
            "system": {"n_particles": n},
            "grid": {"rho": [1.4], "seeds": [seed], "delta_phi": delta_phi},
            # FIRE's chain (the origin's search too): the finish is applied state by state here
            "quasistatic": {"start": "growth", "finish": "fire"},
        }
    )
    return expand_grid(cfg)[0]


def network_shift(a, b, kept, L: float) -> float:
    d = a[kept] - b[kept]
    d -= L * np.round(d / L)
    return float(np.abs(d - d.mean(0)).max())


def network(m, k_n: float) -> np.ndarray:
    """(N,) mask of the load-bearing particles of a minimum (rattlers out)."""
    from jamsweep.sim.newton import Geometry, candidate_pairs, kept_of

    p = m.packing
    pairs = candidate_pairs(p.positions, p.diameters, p.L)
    return kept_of(pairs, Geometry.of(pairs, np.zeros_like(p.positions)))


def contacts(packing, k_n: float) -> int:
    """Overlapping pairs of a packing's stored positions (one definition for both finishes)."""
    from jamsweep.sim.state import State

    st = State.from_arrays(packing.positions, packing.diameters, packing.L)
    return int(st.stats(1.0, k_n).contacts)


def rows_of_chain(n: int, seed: int, delta_phi: list[float], continue_steps: int) -> list[dict]:
    import dataclasses

    from jamsweep.sim import chain
    from jamsweep.sim import quasistatic as qs
    from jamsweep.sim.finish import verified_minimum

    spec = spec_for(n, seed, delta_phi)
    origin = chain.find_origin(spec)
    _, minimise = chain.minimisers(spec)
    tight = dataclasses.replace(minimise, tolerance=1e-12, max_steps=continue_steps)
    below, rows = origin.jamming_point, []
    for dphi in sorted(delta_phi):
        t0 = time.perf_counter()
        m = minimise(below.at(origin.phi_j + dphi))
        fire_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        try:
            v, failure = verified_minimum(minimise, m, 1e-12, 5), ""
        except Exception as err:  # noqa: BLE001 - a failed finish is a row of the table
            v, failure = None, str(err)
        finish_s = time.perf_counter() - t0
        saddle = v is not None and v.verified is not None and v.verified.escapes > 0
        row = dict(
            N=n, seed=seed, delta_phi=dphi, fire_steps=m.steps, fire_s=fire_s,
            fire_ratio=m.residual, finish_s=finish_s, saddle_at_fire=int(saddle),
            failure=failure,
        )  # fmt: skip
        if v is not None:
            row |= dict(
                newton_iterations=v.verified.newton_iterations, escapes=v.verified.escapes,
                ratio=v.residual, lowest=v.verified.lowest_eigenvalue,
            )  # fmt: skip
            c, k = tight(m.packing), minimise.k_n
            if c.stop == qs.FORCES and v.verified.escapes == 0:
                row |= dict(
                    continued_steps=c.steps,
                    shift_over_sigma_s=network_shift(
                        v.packing.positions, c.packing.positions, network(v, k), m.packing.L
                    ) / float(m.packing.diameters.min()),
                    contacts=f"{contacts(v.packing, k)}/{contacts(c.packing, k)}",
                    energy_rel=abs(v.energy - c.energy) / c.energy,
                )  # fmt: skip
        rows.append(row)
        below = m.packing  # the chain as FIRE makes it
    return rows


def summary_markdown(table) -> str:
    """The per-N summary of docs/bench/newton.md from the table of every state."""
    lines = [
        "| N | states | FIRE to 1e-6, median s | finish, median s | finish / FIRE | largest final "
        "ratio | saddles at FIRE's state | escapes | failed | compared with FIRE at 1e-12 | "
        "largest shift / σ_S | largest ΔE/E | contact counts differing |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, t in table.groupby("N"):
        both = t.dropna(subset=["shift_over_sigma_s"])
        differ = sum(a != b for a, b in (c.split("/") for c in both["contacts"]))
        fire_s, finish_s = t["fire_s"].median(), t["finish_s"].median()
        failed = sum(isinstance(x, str) and bool(x) for x in t["failure"])  # CSV: NaN if none
        lines.append(
            f"| {n} | {len(t)} | {fire_s:.2f} | {finish_s:.2f} | {finish_s / fire_s:.2f} | "
            f"{t['ratio'].max():.1e} | {int(t['saddle_at_fire'].sum())} | "
            f"{int(t['escapes'].sum())} | {failed} | {len(both)} | "
            f"{both['shift_over_sigma_s'].max():.1e} | {both['energy_rel'].max():.1e} | "
            f"{differ} |"
        )
    return "\n".join(lines)


CHAIN_COLUMNS = [
    "run_id", "seed", "delta_phi", "status", "stop_reason", "final_newton_iterations",
    "final_escapes", "final_newton_residual", "final_residual_force", "final_lowest_eigenvalue",
    "phi_j_hi_verified",
]  # fmt: skip


def chain_table(directory: str):
    """Per state of a finished campaign with `finish: newton`, what its run file says."""
    import glob

    import pandas as pd

    from jamsweep.campaign.store import read_row

    rows = [read_row(p) for p in sorted(glob.glob(f"{directory}/runs/*.h5"))]
    return pd.DataFrame(rows)[CHAIN_COLUMNS].sort_values(["seed", "delta_phi"])


def chains_markdown(table) -> str:
    """The page's summary of whole chains made with the finish."""
    it = table["final_newton_iterations"].value_counts().sort_index()
    counts = ", ".join(f"{n} iterations: {c}" for n, c in it.items())
    complete = int((table["status"] == "complete").sum())
    return (
        "| states | complete | Newton iterations | escapes | largest Newton ratio | lowest "
        "eigenvalue, m_u/t_u² | bases verified |\n|---|---|---|---|---|---|---|\n"
        f"| {len(table)} | {complete} | {counts} | {int(table['final_escapes'].sum())} | "
        f"{table['final_newton_residual'].max():.1e} | "
        f"{table['final_lowest_eigenvalue'].min():.3g} – "
        f"{table['final_lowest_eigenvalue'].max():.3g} | "
        f"{int(table.groupby('seed')['phi_j_hi_verified'].min().sum())} of "
        f"{table['seed'].nunique()} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024])
    ap.add_argument("--samples", type=int, default=2)
    ap.add_argument("--delta-phi", type=float, nargs="+", default=[1e-5, 1e-4, 1e-3, 1e-2])
    ap.add_argument("--continue-steps", type=int, default=200_000, help="FIRE to 1e-12 cap")
    ap.add_argument("--out", help="also write the table to this CSV file")
    ap.add_argument("--markdown", nargs="+", help="print the summary of these CSV tables, only")
    ap.add_argument("--chains", help="a campaign made with finish: newton: its table, to --out")
    args = ap.parse_args()
    import pandas as pd

    if args.chains:
        table = chain_table(args.chains)
        if args.out:
            table.to_csv(args.out, index=False)
        print(chains_markdown(table))
        return
    if args.markdown:
        print(summary_markdown(pd.concat([pd.read_csv(f) for f in args.markdown])))
        return

    rows = []
    for n in args.sizes:
        for seed in range(1, args.samples + 1):
            rows += rows_of_chain(n, seed, args.delta_phi, args.continue_steps)
            print(pd.DataFrame(rows).tail(len(args.delta_phi)).to_string(index=False), flush=True)
            if args.out:
                pd.DataFrame(rows).to_csv(args.out, index=False)
    table = pd.DataFrame(rows)
    pd.set_option("display.width", 200)
    print("\nall states:\n" + table.to_string(index=False))
    print("\n" + summary_markdown(table))


if __name__ == "__main__":
    main()
