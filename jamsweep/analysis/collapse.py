"""Finite-size collapse of quasistatic states [Goodrich 2012].

A jammed packing of N_nr non-rattlers in a periodic box needs N_c = 2 N_nr - 2 contacts
(2D: d N_nr constraints less the d global translations), so its isostatic contact number is
z_iso = 4 - 4 / N_nr, not 4. The excess dZ = z - z_iso, scaled by N, collapses onto one curve of
p N^2 / k_n: N dZ ~ (p N^2 / k_n)^(1/2) far above the crossover at p N^2 / k_n ~ 1, and a
plateau of a few extra contacts below it (N dZ >= 2 for a jammed packing by our jammed rule,
C_nr >= 2 N_nr - 1).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from jamsweep.analysis import fit

LARGE_PN2 = 100.0  # "far above the crossover": where the square-root branch is fitted
SMALL_PN2 = 0.1  # "far below": the plateau


def collapse_table(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per jammed state: p N^2 / k_n and N dZ with dZ = z - (4 - 4 / N_nr)."""
    jammed = runs[runs["jammed"] == 1]
    n = jammed["n_particles"].astype(float)
    table = pd.DataFrame(
        dict(
            rho=jammed["rho"],
            n_particles=jammed["n_particles"],
            seed=jammed["seed"],
            delta_phi=jammed["delta_phi"],
            pn2=fit.pn2(jammed),
            n_dz=n * fit.isostatic_excess(jammed),
        )
    )
    return table.sort_values(["n_particles", "seed", "delta_phi"]).reset_index(drop=True)


def crossover(table: pd.DataFrame, n_boot: int = 200, seed: int = 0) -> dict:
    """The two branches of the collapse: the slope and amplitude of log N dZ against
    log p N^2 / k_n above LARGE_PN2 (1/2 in theory), and the median N dZ below SMALL_PN2,
    per N and over all N; where they meet, p N^2 / k_n = (plateau / amplitude)^(1 / slope),
    with a bootstrap error over samples (rho, seed, N)."""
    out: dict = {"large_pn2": LARGE_PN2, "small_pn2": SMALL_PN2, "per_n": {}}
    for n, g in table.groupby("n_particles"):
        out["per_n"][str(int(n))] = _with_meeting(g, n_boot, seed)
    out["all"] = _with_meeting(table, n_boot, seed)
    return out


def _branches(g: pd.DataFrame) -> dict:
    big = g[(g["pn2"] > LARGE_PN2) & (g["n_dz"] > 0)]
    small = g[g["pn2"] < SMALL_PN2]
    d: dict = {"n_states": int(len(g)), "n_samples": int(len(g.groupby(_sample_keys(g))))}
    if len(big) >= 3 and np.ptp(np.log(big["pn2"])) > 0:
        slope, intercept = np.polyfit(np.log(big["pn2"]), np.log(big["n_dz"]), 1)
        d |= {"slope": float(slope), "amplitude": float(np.exp(intercept))}
    if len(small):
        d["plateau"] = float(small["n_dz"].median())
    if {"slope", "plateau"} <= set(d) and d["slope"] > 0:
        d["meet_pn2"] = float((d["plateau"] / d["amplitude"]) ** (1.0 / d["slope"]))
    return d


MIN_SAMPLES_FOR_ERROR = 3
MAX_FAILED_RESAMPLES = 0.1  # more resamplings without a meeting point than this: no error


def _with_meeting(g: pd.DataFrame, n_boot: int, seed: int) -> dict:
    """_branches, with the meeting point's bootstrap error (over samples) where there are at
    least MIN_SAMPLES_FOR_ERROR samples and almost every resampling has both branches."""
    d = _branches(g)
    if "meet_pn2" not in d or d["n_samples"] < MIN_SAMPLES_FOR_ERROR:
        return d
    groups = [s for _, s in g.groupby(_sample_keys(g))]
    rng = np.random.default_rng(seed)
    meets = []
    for _ in range(n_boot):
        pick = rng.integers(0, len(groups), len(groups))
        meets.append(_branches(pd.concat([groups[k] for k in pick])).get("meet_pn2", np.nan))
    logs = np.log(np.asarray(meets, float))
    d["meet_failed_resamples"] = int(np.sum(~np.isfinite(logs)))
    if d["meet_failed_resamples"] <= MAX_FAILED_RESAMPLES * n_boot:
        # the error of log10 p N^2: the meeting point is known to a factor, not a shift
        d["meet_log10_stderr"] = float(np.std(logs[np.isfinite(logs)], ddof=1) / np.log(10))
    return d


def _sample_keys(g: pd.DataFrame) -> list[str]:
    return [c for c in fit.SAMPLE if c in g]
