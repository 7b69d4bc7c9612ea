"""Candidate readings of the report's <delta>_G and P(f*) definitions, over stored static states.

The report (Sec. IV B and D) leaves open which Delaunay edges enter <delta>_G, in which length
unit, and how f* and its density are normalised. Each reading here is a few lines over a run's
/final state, so every candidate is computed from the same files (docs/reproduction.md):

- `delta_g_readings`: one number per reading of <delta>_G for one state;
- `force_samples`: the forces of one state under each reading of which contacts count and what
  f is divided by; `force_reading_fits` fits Eq. 15 to them pooled over runs, at several bin
  widths of the density.
"""

from __future__ import annotations

import math

import numpy as np

from jamsweep.analysis import forcefit
from jamsweep.sim import observables

# the report's "mean value of r_i + r_j" of Sec. IV C, (3/2 + 1/rho) l_u: it matches no 50:50 pair
# average ((1 + 1/rho)/2 does), but is tried here as a length unit all the same
REPORT_SCALE = "report (3/2 + 1/rho)"
FIRST_SHELL_XI = 1.25  # first-shell edges: xi = |x_ij| / (r_i + r_j) below this


def delta_g_readings(positions, diameters, L: float, rho: float) -> dict[str, float]:
    """<delta>_G of one state under each candidate reading (lengths in sigma_L unless named)."""
    i, j, d = observables.periodic_delaunay_edges(positions, L)
    r = 0.5 * np.asarray(diameters, float)
    s = r[i] + r[j]
    delta = s - d
    contact = delta > 0
    virtual = ~contact
    mean_all = float(delta.mean())
    # a mean over an empty edge set is undefined (NaN), not 0: below phi_c there are no contacts
    mean_contacts = float(delta[contact].mean()) if contact.any() else math.nan
    mean_virtual = float(delta[virtual].mean()) if virtual.any() else math.nan
    shell = d / s < FIRST_SHELL_XI
    return {
        "all edges (ours)": mean_all,
        "virtual edges only": mean_virtual,
        "contacts only": mean_contacts,
        "mean over contacts + mean over virtual edges": float(
            np.nansum([mean_contacts, mean_virtual])
        ),
        f"first-shell edges (xi < {FIRST_SHELL_XI})": float(delta[shell].mean()),
        "all edges / mean diameter (1 + 1/rho)/2": mean_all / (0.5 * (1.0 + 1.0 / rho)),
        "all edges / sigma_S": mean_all * rho,
        f"all edges / {REPORT_SCALE}": mean_all / (1.5 + 1.0 / rho),
        "per edge delta_ij / (r_i + r_j)": float((delta / s).mean()),
    }


def report_box_phi(phi, rho):
    """The area fraction the report's printed box formula L = sqrt(pi N / (4 phi)) assigns to
    a box that holds area fraction `phi` by Eq. 4: 2 phi / (1 + 1/rho^2) (equal for rho = 1)."""
    return 2.0 * np.asarray(phi, float) / (1.0 + 1.0 / np.asarray(rho, float) ** 2)


def first_bin_density(scaled_forces: np.ndarray, width: float) -> float:
    """The measured P(f*) in the first bin [0, width): no fit, no extrapolation to f* = 0."""
    return float(np.mean(scaled_forces < width) / width)


def chi2_per_dof(scaled_forces: np.ndarray, params, bins: int, f_max: float, n_free: int):
    """chi^2 / dof of Eq. 15 with `params` against the f* histogram that forcefit fits (Poisson
    errors, bins on [0, f_max)): how well a given curve describes the data. `n_free`: how many
    of the parameters were fitted to these data (5 for our fit, 0 for the report's curve)."""
    mid, density, sigma = forcefit.histogram(scaled_forces, bins, f_max)
    resid = (forcefit.force_law(mid, *params) - density) / sigma
    return float(np.sum(resid**2) / (bins - n_free))


def _pair_types(diameters, i, j) -> np.ndarray:
    """0 = S-S, 1 = L-S, 2 = L-L for each contact (large: the larger of the two diameters)."""
    big = np.asarray(diameters) > 0.5 * (np.max(diameters) + np.min(diameters))
    return big[i].astype(int) + big[j].astype(int)


def force_samples(positions, diameters, L: float, k_n: float) -> dict[str, np.ndarray]:
    """Scaled forces f* of one state under each reading of what P(f*) is taken over."""
    c = observables.find_contacts(positions, diameters, L)
    f = k_n * c.overlap
    nr = observables.remove_rattlers(c)
    live = nr[c.i] & nr[c.j]
    types = _pair_types(diameters, c.i, c.j)
    fl, tl = f[live], types[live]
    if fl.size == 0:
        return {}
    by_type = np.empty_like(fl)
    for t in (0, 1, 2):
        m = tl == t
        if m.any():
            by_type[m] = fl[m] / fl[m].mean()
    return {
        "network, f / <f> per run (ours)": fl / fl.mean(),
        "all contacts with rattlers, f / <f> per run": f / f.mean(),
        "network, f / <f> per run and pair type": by_type,
        "network, f / k_n (unscaled, pooled)": fl / k_n,  # scaled later by the pooled mean
    }


def force_reading_fits(
    samples: list[dict[str, np.ndarray]], bin_widths=(0.1, 0.05, 0.025), f_max: float = 4.0
) -> list[dict]:
    """Eq. 15 fitted to each reading's forces pooled over runs, at each bin width of the
    density (0.1 = 40 bins to f* = 4, reduce's). The unscaled reading is divided by its pooled
    mean here: one <f> over all runs, not one per run."""
    rows = []
    names = dict.fromkeys(k for s in samples for k in s)
    for name in names:
        pooled = np.concatenate([s[name] for s in samples if name in s])
        if "unscaled" in name:
            pooled = pooled / pooled.mean()
        for w in bin_widths:
            bins = int(round(f_max / w))
            fit = forcefit.force_fit(pooled, bins=bins, f_max=f_max)
            row = dict(reading=name, bin_width=w, n_forces=int(pooled.size))
            fitted = [fit[k]["value"] for k in forcefit.PARAMS]
            row |= dict(zip(forcefit.PARAMS, fitted, strict=True))
            row |= {f"P({f})": v["ours"] for f, v in fit["curve"].items()}
            row["P(first bin), measured"] = first_bin_density(pooled, w)
            row["chi2/dof, fit"] = chi2_per_dof(pooled, fitted, bins, f_max, n_free=5)
            row["chi2/dof, report's curve"] = chi2_per_dof(
                pooled, tuple(forcefit.REPORT_FORCE_FIT.values()), bins, f_max, n_free=0
            )
            rows.append(row)
    return rows
