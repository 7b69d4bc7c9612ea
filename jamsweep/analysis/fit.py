"""Fits on the tidy run table (pure functions: DataFrame in, numbers out).

phi_c per sample, by the z jump: a sample is (rho, seed, n_particles); its runs at increasing phi
are unjammed, then jammed (observables.jammed). phi_c is the midpoint between the highest
unjammed phi below the lowest jammed one and that jammed phi; its uncertainty is half that
bracket (a uniform prior in it: the standard error is bracket / sqrt(12)). Per rho: the mean over
samples with its standard error. Each run's delta_phi is relative to its own sample's phi_c.

Weighted-sum model (report Eqs. 7-8): phi_c(rho) = w1 phi_1(rho) + w2 phi_2 with
phi_1 = (pi/2)(rho^2 + 1)/(rho + 1)^2 and phi_2 = pi/4, by weighted linear least squares
(weights 1/stderr^2), with the covariance of (w1, w2) scaled by the reduced chi^2 when there
are more points than parameters.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

SAMPLE = ["rho", "seed", "n_particles"]

# the report's numbers (docs/physics.md section 7)
REPORT = {"w1": 0.1213, "w2": 0.9550}


def phi_1(rho):
    rho = np.asarray(rho, float)
    return 0.5 * math.pi * (rho**2 + 1) / (rho + 1) ** 2


PHI_2 = math.pi / 4


# what makes two runs of one sample different protocols (other than phi)
PROTOCOL = (
    "protocol",
    "shared_phi_end",
    "relax_method",
    "dt",
    "growth_rate",
    "k_n",
    "eta_n",
    "initial_fraction",
    "init",
)


def mixed_protocols(runs: pd.DataFrame) -> list[str]:
    """Samples whose runs differ in a protocol parameter: their phi_c and delta_phi mix
    protocols (e.g. runs of an edited config left in the same output directory)."""
    cols = [c for c in PROTOCOL if c in runs]
    out = []
    for key, g in runs.groupby(SAMPLE):
        if varied := [c for c in cols if g[c].nunique() > 1]:
            rho, seed, n = key
            out.append(f"sample rho={rho:g} seed={seed} N={n}: runs differ in {', '.join(varied)}")
    return out


def phi_c_per_sample(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per sample: phi_c, its bracket (phi_lo, phi_hi) and standard error.

    Samples without both an unjammed and a jammed run below/above get NaN and a `note`."""
    rows = []
    for key, g in runs.groupby(SAMPLE):
        g = g.sort_values("phi")
        jammed = g["jammed"].astype(bool).to_numpy()
        phi = g["phi"].to_numpy()
        row = dict(zip(SAMPLE, key, strict=True), n_runs=len(g), method="z_jump")
        if not jammed.any() or jammed.all():
            row |= dict(
                phi_c=np.nan,
                phi_lo=np.nan,
                phi_hi=np.nan,
                stderr=np.nan,
                note="no bracket: all runs " + ("jammed" if jammed.all() else "unjammed"),
            )
        else:
            hi = phi[np.argmax(jammed)]  # the lowest jammed phi
            below = phi[(~jammed) & (phi < hi)]
            if below.size == 0:
                row |= dict(
                    phi_c=np.nan,
                    phi_lo=np.nan,
                    phi_hi=hi,
                    stderr=np.nan,
                    note="no unjammed run below the lowest jammed one",
                )
            else:
                lo = below.max()
                late = int(((~jammed) & (phi > hi)).sum())
                row |= dict(
                    phi_c=0.5 * (lo + hi),
                    phi_lo=lo,
                    phi_hi=hi,
                    stderr=(hi - lo) / math.sqrt(12),
                    note=f"{late} unjammed run(s) above phi_hi" if late else "",
                )
        rows.append(row)
    return pd.DataFrame(rows)


def phi_j_per_sample(runs: pd.DataFrame) -> pd.DataFrame:
    """Quasistatic states: one row per sample with its own jamming point phi_J, stored in each
    of its states (the same in all), and the error of its bracket."""
    rows = []
    for key, g in runs.groupby(SAMPLE):
        first = g.iloc[0]
        rows.append(
            dict(zip(SAMPLE, key, strict=True), n_runs=len(g), method="quasistatic")
            | dict(
                phi_c=first["phi_j"],
                phi_lo=first["phi_j_lo"],
                phi_hi=first["phi_j_hi"],
                stderr=(first["phi_j_hi"] - first["phi_j_lo"]) / math.sqrt(12),
                note="" if g["phi_j"].nunique() == 1 else "states disagree on phi_J",
            )
        )
    return pd.DataFrame(rows)


def phi_c_per_rho(samples: pd.DataFrame) -> pd.DataFrame:
    """Mean phi_c over samples per rho. Its standard error adds the scatter between samples
    (standard error of the mean) and their bracket errors: sqrt(sem^2 + mean(se_i^2) / n), so a
    coarse phi grid on which all samples land in the same bracket is not taken as exact."""
    rows = []
    for rho, g in samples.dropna(subset=["phi_c"]).groupby("rho"):
        v = g["phi_c"].to_numpy()
        n = len(v)
        sem2 = v.var(ddof=1) / n if n > 1 else 0.0
        err = math.sqrt(sem2 + float(np.mean(g["stderr"].to_numpy() ** 2)) / n)
        rows.append(dict(rho=rho, phi_c=v.mean(), stderr=err, n_samples=n))
    return pd.DataFrame(rows, columns=["rho", "phi_c", "stderr", "n_samples"])


def add_delta_phi(runs: pd.DataFrame, samples: pd.DataFrame) -> pd.DataFrame:
    """runs with delta_phi = phi - phi_c of the run's own sample (NaN without a bracket)."""
    merged = runs.merge(samples[SAMPLE + ["phi_c"]], on=SAMPLE, how="left")
    merged["delta_phi"] = merged["phi"] - merged["phi_c"]
    return merged


def weighted_sum(per_rho: pd.DataFrame) -> dict:
    """w1, w2 of Eq. 8 with standard errors, their correlation and the residuals."""
    ok = per_rho.dropna(subset=["phi_c"])
    if len(ok) < 2:
        return {"note": f"needs phi_c at >= 2 values of rho, have {len(ok)}"}
    A = np.column_stack([phi_1(ok["rho"]), np.full(len(ok), PHI_2)])
    y = ok["phi_c"].to_numpy()
    err = ok["stderr"].to_numpy()
    err = np.where(np.isfinite(err) & (err > 0), err, np.nanmax(np.r_[err, 1e-6]))
    W = 1.0 / err**2
    AtW = A.T * W
    cov = np.linalg.inv(AtW @ A)
    w = cov @ AtW @ y
    resid = y - A @ w
    dof = len(y) - 2
    chi2 = float(np.sum(W * resid**2))
    if dof > 0:
        cov = cov * max(chi2 / dof, 1.0)  # never claim more precision than the scatter allows
    se = np.sqrt(np.diag(cov))
    return dict(
        w1=float(w[0]),
        w1_stderr=float(se[0]),
        w2=float(w[1]),
        w2_stderr=float(se[1]),
        correlation=float(cov[0, 1] / (se[0] * se[1])),
        chi2=chi2,
        dof=dof,
        residuals={f"{r:g}": float(e) for r, e in zip(ok["rho"], resid, strict=True)},
        report=REPORT,
    )


# observable -> (exponent name, amplitude name, sign): y = A delta_phi^(sign * exponent)
POWER_LAWS = {
    "mean_overlap": ("mu", "A_delta", 1),  # Eq. 9
    "delta_z": ("zeta", "A_z", 1),  # Eq. 10
    "delta_z_iso": ("zeta_iso", "A_z_iso", 1),  # Eq. 10 with z - z_iso(N_nr), not z - 4
    "pressure": ("psi", "A_p", 1),  # Eq. 11
    "max_overlap": ("lambda", "A_m", 1),  # Eq. 12
    "g_plus": ("eta_plus", "A_plus", -1),  # Eq. 14
}
REPORT_DELTA_G_SLOPE = 0.357  # d<delta>_G/dphi below phi_c (report Sec. IV, Fig. 6)
REPORT_EXPONENTS = {"mu": 1.0, "zeta": 0.55, "psi": 1.03, "lambda": 0.97, "eta_plus": 0.962}


# The one window rule of every power law, whatever the protocol (docs/reduce.md): jammed states
# with 0 < delta_phi <= MAX_DELTA_PHI and p N^2 / k_n > MIN_PN2, above the finite-size crossover
# at p N^2 / k_n ~ 1 where z - 4 and G stop scaling [Goodrich 2012]
MAX_DELTA_PHI = 0.1
MIN_PN2 = 10.0
ROUNDING = 1e-9  # Delta phi bounds are inclusive up to the rounding of a log grid


def pn2(runs: pd.DataFrame) -> pd.Series:
    """p N^2 / k_n of each run: the distance from the finite-size crossover."""
    return runs["pressure"] / runs["k_n"] * runs["n_particles"].astype(float) ** 2


def scaling_window(
    runs: pd.DataFrame, max_delta_phi: float = MAX_DELTA_PHI, min_pn2: float = MIN_PN2
) -> pd.DataFrame:
    """Jammed runs in the scaling regime: 0 < delta_phi <= max_delta_phi (inclusive up to
    rounding: a log grid's 0.1 may be stored as 0.1000000001) and p N^2 / k_n above min_pn2."""
    keep = (
        (runs["jammed"] == 1)
        & (runs["delta_phi"] > 0)
        & (runs["delta_phi"] <= max_delta_phi * (1 + ROUNDING))
        & (pn2(runs) > min_pn2)
    )
    return runs[keep]


def isostatic_excess(runs: pd.DataFrame) -> pd.Series:
    """dZ = z - z_iso(N_nr), z_iso = 4 - 4 / N_nr: the contacts above the finite-N isostatic
    count 2 N_nr - 2 (2D, periodic: the two translations are free), per non-rattler. NaN for
    a run with no network."""
    n_nr = runs["n_particles"].astype(float) - runs["n_rattlers"].astype(float)
    return (runs["z"] - 4.0 + 4.0 / n_nr.where(n_nr > 0)).astype(float)


def _shared_exponent_fit(log_x, log_y, groups):
    """log y = log A_g + e log x, e shared: returns (e, {g: log A_g})."""
    labels = sorted(set(groups))
    cols = [log_x] + [(groups == g).astype(float) for g in labels]
    A = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(A, log_y, rcond=None)
    return coef[0], dict(zip(labels, coef[1:], strict=True))


def bootstrap_picks(window: pd.DataFrame, n_boot: int, seed: int = 0) -> tuple:
    """(sample index of each row, n_boot resamplings of whole samples within each rho, each an
    array of sample indices). Every law of one fit uses the same resamplings, so an exponent's
    error does not depend on which other laws are fitted, and differences of exponents have a
    paired error."""
    rng = np.random.default_rng(seed)
    keys = window[SAMPLE].drop_duplicates().reset_index(drop=True)
    by_rho = [g.index.to_numpy() for _, g in keys.groupby("rho")]
    sample_of = window.merge(keys.reset_index(), on=SAMPLE)["index"].to_numpy()
    if not by_rho:  # no rows: nothing to resample
        return sample_of, []
    picks = [np.concatenate([rng.choice(ix, size=len(ix)) for ix in by_rho]) for _ in range(n_boot)]
    return sample_of, picks


def fit_law(window: pd.DataFrame, column: str, x: str, sample_of, picks) -> dict | None:
    """One law log y = log A_rho + e log x over the rows with positive values: the exponent,
    log-amplitudes, the bootstrap exponents and amplitudes (None below 3 points)."""
    ok = np.nan_to_num(window[column].to_numpy(float), nan=0.0) > 0
    ok &= np.nan_to_num(window[x].to_numpy(float), nan=0.0) > 0
    if ok.sum() < 3:
        return None
    log_x = np.log(window[x].to_numpy(float)[ok])
    y = np.log(window[column].to_numpy()[ok])
    rho = window["rho"].to_numpy()[ok]
    samp = sample_of[ok]
    e, log_a = _shared_exponent_fit(log_x, y, rho)
    boot_e = np.full(len(picks), np.nan)
    boot_a: dict = {r: [] for r in log_a}
    for b, pick in enumerate(picks):
        rows = np.concatenate([np.flatnonzero(samp == k) for k in pick])
        if len(set(rho[rows])) < len(log_a) or np.ptp(log_x[rows]) == 0:
            continue
        boot_e[b], ba = _shared_exponent_fit(log_x[rows], y[rows], rho[rows])
        for r, v in ba.items():
            boot_a[r].append(np.exp(v))
    return dict(
        exponent=float(e),
        log_amplitudes=log_a,
        boot_exponents=boot_e,
        boot_amplitudes=boot_a,
        n_points=int(ok.sum()),
        x_range=(float(np.exp(log_x.min())), float(np.exp(log_x.max()))),
    )


def boot_stderr(boot: np.ndarray) -> float:
    """Standard deviation of the bootstrap values that exist (NaN: a skipped resampling)."""
    d = boot[np.isfinite(boot)]
    return float(np.std(d, ddof=1)) if len(d) > 1 else float("nan")


def paired_stderr(a: np.ndarray, b: np.ndarray, sign: float = 1.0) -> float:
    """Bootstrap standard error of a + sign * b from the same resamplings."""
    return boot_stderr(a + sign * b)


def power_laws(
    window: pd.DataFrame,
    n_boot: int = 200,
    seed: int = 0,
    laws: dict = POWER_LAWS,
    report: dict = REPORT_EXPONENTS,
    x: str = "delta_phi",
) -> dict:
    """Shared exponents and per-rho amplitudes of Eqs. 9-12, 14 (or other `laws`: column ->
    (exponent, amplitude, sign)) by least squares in log-log, with standard errors from a
    bootstrap over samples (rho, seed, N), resampled within rho, the same resamplings for every
    law. Rows with a non-positive or missing value of a column are left out of that column's
    fit; `n_points` says how many were used. `x`: the column the laws are powers of (delta_phi
    unless told)."""
    out: dict = {"exponents": {}, "amplitudes": {}, "n_runs": int(len(window))}
    sample_of, picks = bootstrap_picks(window, n_boot, seed)
    for obs, (ename, aname, sign) in laws.items():
        if obs not in window:
            continue
        law = fit_law(window, obs, x, sample_of, picks)
        if law is None:
            continue
        out["exponents"][ename] = {
            "value": float(sign * law["exponent"]),
            "stderr": boot_stderr(law["boot_exponents"]),
            "report": report.get(ename),
            "n_points": law["n_points"],
            f"{x}_window": list(law["x_range"]),
        }
        for r, v in law["log_amplitudes"].items():
            a = out["amplitudes"].setdefault(f"{r:g}", {})
            bs = law["boot_amplitudes"][r]
            a[aname] = {
                "value": float(np.exp(v)),
                "stderr": float(np.std(bs, ddof=1)) if len(bs) > 1 else float("nan"),
            }
    return out


def delta_g_below(runs: pd.DataFrame, far: float = 0.01) -> dict:
    """<delta>_G below phi_c (report Sec. IV, Fig. 6), per rho: the slope d<delta>_G/dphi of a
    straight line through the unjammed runs with delta_phi < -far (report: 0.357), and the jump
    at phi_c: mean over samples of <delta>_G of the lowest jammed run minus the line there."""
    out = {}
    for rho, g in runs.dropna(subset=["delta_phi", "mean_overlap_g"]).groupby("rho"):
        below = g[(g["jammed"] == 0) & (g["delta_phi"] < -far)]
        if len(below) < 3 or np.ptp(below["phi"]) == 0:
            continue
        (slope, icpt), cov = np.polyfit(below["phi"], below["mean_overlap_g"], 1, cov=True)
        jumps = []
        for _, s in g[g["jammed"] == 1].groupby(SAMPLE):
            first = s.loc[s["phi"].idxmin()]
            jumps.append(first["mean_overlap_g"] - (slope * first["phi"] + icpt))
        out[f"{rho:g}"] = {
            "slope": float(slope),
            "slope_stderr": float(np.sqrt(cov[0, 0])),
            "jump": float(np.mean(jumps)) if jumps else float("nan"),
            "jump_stderr": float(np.std(jumps, ddof=1) / np.sqrt(len(jumps)))
            if len(jumps) > 1
            else float("nan"),
            "n_below": int(len(below)),
            "report_slope": REPORT_DELTA_G_SLOPE,
        }
    return out
