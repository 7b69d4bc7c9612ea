"""The mechanics of a campaign's static states in reduce's tables and fits (docs/reduce.md).

Each run's DIR/mechanics/<run_id>.h5 (`jamsweep mechanics DIR`) adds its scalars to the run
table; a run without one has empty cells there. Fits, over the jammed states that have them:
- G (orientation-averaged shear modulus) ~ Delta phi^gamma and G/B ~ Delta phi^gamma_GB, one
  exponent for all rho, amplitudes per rho, bootstrap over samples (fit.power_laws);
- B as Delta phi -> 0: the mean B / k_n over the lowest decade of Delta phi present, per rho;
- omega* ~ Delta z^a and ~ Delta phi^b over the states whose omega* is resolved;
- the fraction of states unstable to a volume-preserving strain of their box, and of states with
  negative or extra zero modes, per decade of Delta phi and per bin of p N^2 / k_n (and per N).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from jamsweep.analysis import fit, windows
from jamsweep.campaign.mechanics import current, mechanics_path, read_mechanics
from jamsweep.campaign.store import StoreError

# always in the run table (empty where a run has no mechanics file)
REQUIRED = (
    "bulk_modulus",
    "shear_modulus",
    "c_xxxx",
    "c_yyyy",
    "c_xxyy",
    "c_xyxy",
    "negative_modes",
    "extra_zero_modes",
    "strain_stable",
    "omega_star",
)
# scalars of a mechanics file that are not mechanics columns (or would clash with the run's own)
SKIP = {"format", "run_id", "jamsweep_version", "results_version", "git_commit"}
RENAME = {"pressure": "network_pressure"}
LAWS = {
    "shear_modulus": ("gamma", "A_G", 1),
    "g_over_b": ("gamma_GB", "A_GB", 1),
}
# harmonic disks near point J: O'Hern et al. 2003 (G ~ dphi^0.5, G/B ~ dz ~ dphi^0.5),
# Silbert et al. 2005 and Wyart et al. 2005 (omega* ~ dz)
LITERATURE = {
    "gamma": 0.5,
    "gamma_GB": 0.5,
    "omega_star_vs_delta_z": 1.0,
    "omega_star_vs_delta_phi": 0.5,
}


def columns(directory, row: dict) -> dict:
    """The mechanics columns of one run (a read_row dict): empty cells without a current
    mechanics file; `mechanics_stale` = 1 where the file is of an earlier run file or results
    version (jamsweep mechanics recomputes it)."""
    out: dict = {k: math.nan for k in REQUIRED} | {"mechanics_stale": 0}
    path = mechanics_path(directory, row["run_id"])
    if not path.exists():
        return out
    try:
        scalars = read_mechanics(path).scalars
    except StoreError:
        return out
    if not current(scalars, row["run_id"], str(row.get("created_utc", ""))):
        out["mechanics_stale"] = 1
        return out
    for key, value in scalars.items():
        if key in SKIP or key.startswith("run_"):
            continue
        out[RENAME.get(key, key)] = value
    return out


def fits(runs: pd.DataFrame, states: pd.DataFrame) -> dict:
    """The mechanics fits of the module docstring, with counts over all `runs`. `states`: the
    jammed states above phi_c; the power laws use reduce's window rule
    (jamsweep.analysis.fit.scaling_window), B at jamming and the unstable fractions every state."""
    with_mechanics = runs["bulk_modulus"].notna()
    out: dict = {
        "n_with": int(with_mechanics.sum()),
        "n_without": int((~with_mechanics).sum()),
        "n_stale": int(runs["mechanics_stale"].sum()) if "mechanics_stale" in runs else 0,
    }
    states = states[states["bulk_modulus"].notna()]
    if len(states) < 3:
        return out
    states = states.assign(
        g_over_b=states["shear_modulus"] / states["bulk_modulus"], pn2=fit.pn2(states)
    )
    window = fit.scaling_window(states)
    out["moduli"] = fit.power_laws(window, laws=LAWS, report=LITERATURE)
    out["gamma_by_window"] = windows.scan(states, laws=LAWS, report=LITERATURE)
    resolved = window[window["omega_star_resolved"] == 1]
    omega = {}
    for x in ("delta_z", "delta_phi"):
        name = f"omega_star_vs_{x}"
        res = fit.power_laws(
            resolved, laws={"omega_star": (name, f"A_{name}", 1)}, report=LITERATURE, x=x
        )
        omega |= res["exponents"]
    out["omega_star"] = omega
    out["bulk_modulus_at_jamming"] = _b_at_jamming(states)
    out["instability"] = {
        "by_delta_phi": _fractions(states, "delta_phi"),
        "by_pn2": _fractions(states, "pn2"),
    }
    out["collapse"] = gn_collapse(states)
    out["window"] = (
        "power laws over reduce's window rule (0 < delta_phi <= 0.1, p N^2 / k_n > 10), states "
        "with mechanics (log-log least squares, exponent shared by all rho, amplitude per rho, "
        "bootstrap over samples); omega* over the states whose omega* is resolved; B at "
        "jamming and the unstable fractions over every jammed state"
    )
    return out


def gn_collapse(states: pd.DataFrame) -> dict:
    """Per N, G N / k_n against p N^2 / k_n [Goodrich 2012]: the slope and amplitude of the
    square-root branch above collapse.LARGE_PN2 (log-log least squares over its states with
    G > 0; 1/2 if G ~ p^(1/2)), and how many states have G <= 0."""
    from jamsweep.analysis.collapse import LARGE_PN2

    out: dict = {"large_pn2": LARGE_PN2, "per_n": {}}
    for n, g in states.groupby("n_particles"):
        gn = g["shear_modulus"] / g["k_n"] * float(n)
        big = (g["pn2"] > LARGE_PN2) & (gn > 0)
        d: dict = {
            "n_states": int(len(g)),
            "n_samples": int(len(g.groupby(fit.SAMPLE))),
            "n_g_nonpositive": int((gn <= 0).sum()),
        }
        x, y = np.log(g["pn2"][big].to_numpy(float)), np.log(gn[big].to_numpy(float))
        if len(x) >= 3 and np.ptp(x) > 0:
            slope, intercept = np.polyfit(x, y, 1)
            d |= {"slope": float(slope), "amplitude": float(np.exp(intercept))}
        out["per_n"][str(int(n))] = d
    return out


def _b_at_jamming(window: pd.DataFrame) -> dict:
    """Mean B / k_n over the lowest decade of delta_phi of each rho, with its standard error."""
    out = {}
    for rho, g in window.groupby("rho"):
        low = g[g["delta_phi"] <= 10 * g["delta_phi"].min()]
        b = (low["bulk_modulus"] / low["k_n"]).to_numpy(float)
        out[f"{rho:g}"] = {
            "value": float(b.mean()),
            "stderr": float(b.std(ddof=1) / np.sqrt(len(b))) if len(b) > 1 else math.nan,
            "n_states": int(len(b)),
            "delta_phi_max": float(low["delta_phi"].max()),
        }
    return out


def _fractions(window: pd.DataFrame, column: str) -> list[dict]:
    """Per decade of `column` (and per N): states, the fraction unstable to a strain of the box,
    the fraction with negative or extra zero modes."""
    decade = np.floor(np.log10(window[column].to_numpy(float)))
    rows = []
    for (n, d), g in window.assign(decade=decade).groupby(["n_particles", "decade"]):
        rows.append(
            {
                "n_particles": int(n),
                f"{column}_from": float(10**d),
                "n_states": int(len(g)),
                # of the states whose moduli are defined; `undefined` counts the others
                "strain_unstable": float((g["strain_stable"][g["strain_stable"] >= 0] == 0).mean()),
                "undefined": int((g["strain_stable"] < 0).sum()),
                "mode_unstable": float(
                    ((g["negative_modes"] > 0) | (g["extra_zero_modes"] > 0)).mean()
                ),
            }
        )
    return rows


def collapse_table(runs: pd.DataFrame) -> pd.DataFrame:
    """G N / k_n and p N^2 / k_n of every jammed state with mechanics (Goodrich et al. 2012)."""
    have = runs[(runs["jammed"] == 1) & runs["shear_modulus"].notna()]
    n = have["n_particles"].astype(float)
    return pd.DataFrame(
        {
            "run_id": have["run_id"],
            "n_particles": have["n_particles"],
            "rho": have["rho"],
            "pn2": fit.pn2(have),
            "gn": have["shear_modulus"] / have["k_n"] * n,
            "bulk_modulus": have["bulk_modulus"] / have["k_n"],
            "strain_stable": have["strain_stable"],
        }
    )


def dos_table(directory, runs: pd.DataFrame, bins: int = 40) -> pd.DataFrame:
    """D(omega) averaged over the samples of each rho and quarter-decade of delta_phi, on
    common log-spaced bins: rho, n_particles, delta_phi (the group's geometric mean), omega (bin
    centre), dos, n_states, omega_star (the group's mean resolved omega*). From the mechanics
    files' complete spectra, of the largest N with any (D(omega) at low omega depends on N:
    sizes are not pooled)."""
    from jamsweep.analysis.figtables import largest_n
    from jamsweep.sim.mechanics.modes import ZERO_MODE

    have = runs[(runs["jammed"] == 1) & runs["bulk_modulus"].notna() & (runs["delta_phi"] > 0)]
    spectra = {}
    for r in have.itertuples():
        m = read_mechanics(mechanics_path(directory, r.run_id))
        if not m.scalars.get("spectrum_complete"):
            continue
        w2 = m.arrays["omega2"]
        spectra[r.run_id] = np.sqrt(w2[w2 > ZERO_MODE * r.k_n])
    if not spectra:
        return pd.DataFrame()
    have = largest_n(have[have["run_id"].isin(spectra)])
    spectra = {i: spectra[i] for i in have["run_id"]}
    lo = min(w.min() for w in spectra.values())
    hi = max(w.max() for w in spectra.values())
    edges = np.geomspace(lo, hi * (1 + 1e-12), bins + 1)
    centres = np.sqrt(edges[1:] * edges[:-1])
    group = np.round(4 * np.log10(have["delta_phi"].to_numpy(float))) / 4
    rows = []
    for (rho, _), g in have.assign(group=group).groupby(["rho", "group"]):
        d = np.mean(
            [
                np.histogram(spectra[i], edges)[0] / (np.diff(edges) * len(spectra[i]))
                for i in g["run_id"]
            ],
            axis=0,
        )
        resolved = g[g["omega_star_resolved"] == 1]["omega_star"]
        for w, v in zip(centres, d, strict=True):
            rows.append(
                dict(
                    rho=rho,
                    n_particles=int(g["n_particles"].iloc[0]),
                    delta_phi=float(np.exp(np.log(g["delta_phi"]).mean())),
                    omega=w,
                    dos=v,
                    n_states=len(g),
                    omega_star=float(resolved.mean()) if len(resolved) else math.nan,
                )
            )
    return pd.DataFrame(rows)
