"""The protocol map: phi_c per setting against the report's Eq. 8, and the control parameter.

Pure functions over per-sample phi_c tables (`jamsweep bisect`'s bisect.csv, or reduce's
samples.csv) and campaign configs; benchmarks/protocol_map.py runs the campaigns and writes
docs/reproduction/protocol-map.md with these.

The dynamics of Eq. 1 with growth Eq. 2 has two dimensionless rates once lengths are in sigma_L
and masses in m_L: the growth rate per damping time, Gamma = g_r m_u / eta_n, and per elastic
time, g_r sqrt(m_u / k_n). Their ratio sets the restitution e (Eq. 6). The report's numbers give
Gamma = 0.04 and e = 0.948-0.978.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from jamsweep.analysis import fit
from jamsweep.campaign.config import Config
from jamsweep.sim import units

RHO_PAIR = (1.4, 2.4)  # the two size ratios of every protocol-map campaign
SIGMA_OK = 2.0  # |phi_c - Eq. 8| within this many standard errors counts as a match


def eq8(rho, w1: float = fit.REPORT["w1"], w2: float = fit.REPORT["w2"]):
    """phi_c of the report's weighted-sum model (Eqs. 7-8); the report's weights by default."""
    return w1 * fit.phi_1(rho) + w2 * fit.PHI_2


def setting(cfg: Config) -> dict:
    """The physical settings of a campaign and its dimensionless rates."""
    c, g, ns = cfg.contact, cfg.growth, cfg.n_values()
    e = [
        units.restitution(c.k_n, c.eta_n, units.pair_mass(rho, p))
        for rho in cfg.grid.rho_values()
        for p in units.PAIR_TYPES
    ]
    return dict(
        n_particles=ns[0] if len(ns) == 1 else ns,
        eta_n=c.eta_n,
        k_n=c.k_n,
        growth_rate=g.rate,
        initial_fraction=g.initial_fraction,
        init=g.init,
        relax_method=cfg.relax.method,
        damped_time=cfg.relax.damped_time,
        e_min=min(e),
        e_max=max(e),
        # m_u = 1 in code units: growth per damping time and per elastic time
        gamma=g.rate / c.eta_n if c.eta_n > 0 else math.inf,
        gamma_elastic=g.rate / math.sqrt(c.k_n),
    )


def per_rho(samples: pd.DataFrame, shared_error: float = 0.0) -> pd.DataFrame:
    """Mean phi_c per rho with its standard error (fit.phi_c_per_rho) and the distance from
    Eq. 8 in standard errors. `shared_error` is an error common to every sample of a rho (a
    phi grid's offset), added in quadrature to the mean's, not divided by the sample count."""
    out = fit.phi_c_per_rho(samples)
    out["stderr"] = np.sqrt(out["stderr"] ** 2 + shared_error**2)
    out["eq8"] = eq8(out["rho"].to_numpy())
    out["sigmas_from_eq8"] = (out["phi_c"] - out["eq8"]) / out["stderr"]
    return out


def verdict(rows: pd.DataFrame) -> str:
    """Against Eq. 8 at each rho in `rows` (a per_rho table): all within SIGMA_OK standard
    errors reproduces it; otherwise the largest distance is quoted."""
    if rows.empty:
        return "no phi_c"
    single = rows[rows["n_samples"] < 2]
    if len(single):  # its error is the bracket's alone: no spread, so no distance in sigma
        diffs = ", ".join(f"{r.phi_c - r.eq8:+.4f} at rho = {r.rho:g}" for r in single.itertuples())
        rest = rows[rows["n_samples"] >= 2]
        one = f"one sample, no sigma: {diffs}"
        return one if rest.empty else f"{verdict(rest)}; {one}"
    z = rows["sigmas_from_eq8"].to_numpy()
    if np.all(np.abs(z) <= SIGMA_OK):
        return "reproduces Eq. 8"
    k = int(np.argmax(np.abs(z)))
    worst = rows.iloc[k]
    close = int(np.sum(np.abs(z) <= SIGMA_OK))
    part = f"matches at {close} of {len(z)} rho; " if close else ""
    return (
        f"{part}ruled out: {worst['phi_c'] - worst['eq8']:+.4f} "
        f"({z[k]:+.1f} sigma) at rho = {worst['rho']:g}"
    )


def summarise(name: str, samples: pd.DataFrame, shared_error: float = 0.0) -> dict:
    """One row of the verdict table: phi_c per rho, implied Eq. 8 weights, verdict."""
    rows = per_rho(samples, shared_error)
    out: dict = {"setting": name, "n_samples": int(rows["n_samples"].sum()) if len(rows) else 0}
    for r in rows.itertuples():
        out[f"phi_c({r.rho:g})"] = r.phi_c
        out[f"stderr({r.rho:g})"] = r.stderr
        out[f"n_samples({r.rho:g})"] = int(r.n_samples)
    w = fit.weighted_sum(rows)
    for k in ("w1", "w2"):
        out[k] = w.get(k, math.nan)
        out[f"{k}_stderr"] = w.get(f"{k}_stderr", math.nan)
    out["verdict"] = verdict(rows)
    return out


def first_jammed_on_grid(samples: pd.DataFrame, step: float, midpoint: bool = False):
    """Per-sample phi_c read as the first jammed point of a phi grid with spacing `step`
    (grid points at multiples of it, as 0.80, 0.81, ... for 0.01), assuming every phi above a
    sample's phi_c is jammed; `midpoint`: the middle of the bracket below it instead. The
    values are exact for that grid (stderr 0): the grid's offset is an error shared by all
    samples, grid_error(step), which summarise takes as `shared_error`."""
    out = samples.copy()
    first = step * np.ceil(out["phi_c"].to_numpy() / step - 1e-9)
    out["phi_c"] = first - 0.5 * step if midpoint else first
    out["stderr"] = 0.0
    return out


def grid_error(step: float) -> float:
    """Standard deviation of a reading quantised to a grid of unknown offset: step / sqrt(12)."""
    return step / math.sqrt(12.0)


def logistic(gamma, phi_low, phi_high, gamma_half, n):
    """phi_c rising from phi_low (Gamma -> 0) to phi_high (Gamma -> oo) around gamma_half."""
    return phi_low + (phi_high - phi_low) / (1.0 + (gamma_half / np.asarray(gamma, float)) ** n)


def trend(points: pd.DataFrame, x: str = "gamma") -> dict:
    """phi_c(Gamma) per rho: the logistic in log Gamma by weighted least squares, with the
    limits, the midpoint and their standard errors, and the distance of the Gamma -> oo limit
    from Eq. 8 in standard errors. Needs >= 5 points with a spread in Gamma."""
    from scipy.optimize import curve_fit

    out = {}
    for rho, g in points.groupby("rho"):
        gx, y, err = g[x].to_numpy(float), g["phi_c"].to_numpy(float), g["stderr"].to_numpy(float)
        if len(g) < 5 or np.ptp(np.log10(gx)) < 1:
            continue
        p0 = (y.min(), y.max(), float(np.exp(np.mean(np.log(gx)))), 1.0)
        try:
            popt, pcov = curve_fit(
                logistic,
                gx,
                y,
                p0=p0,
                sigma=err,
                absolute_sigma=True,
                bounds=([0.5, 0.5, 1e-4, 0.1], [1.0, 1.0, 1e3, 10.0]),
                maxfev=20000,
            )
        except RuntimeError:
            continue
        se = np.sqrt(np.diag(pcov))
        chi2 = float(np.sum(((logistic(gx, *popt) - y) / err) ** 2))
        target = float(eq8(rho))
        out[f"{rho:g}"] = dict(
            phi_low=float(popt[0]),
            phi_low_stderr=float(se[0]),
            phi_high=float(popt[1]),
            phi_high_stderr=float(se[1]),
            gamma_half=float(popt[2]),
            gamma_half_stderr=float(se[2]),
            n=float(popt[3]),
            n_stderr=float(se[3]),
            chi2=chi2,
            dof=int(len(g) - 4),
            n_points=int(len(g)),
            eq8=target,
            high_sigmas_from_eq8=float((popt[1] - target) / se[1]),
        )
    return out
