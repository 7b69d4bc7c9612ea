"""Force distributions: the scaled fit (Eq. 15) and the unscaled coefficients (Eqs. 16-21).

Eq. 15: P(f*) = (A0 + A1 f*^a0) exp(-a1 f* - a2 f*^2), f* = f / <f>, fitted to the normalised
histogram of pooled f* (40 bins on [0, 4), Poisson weights).

Eq. 16: P(f) = (B0 + B1 f^b0) exp(-b1 f - b2 f^2) per run. Because P(f) = P(f*) / <f>, the
least-squares fit of Eq. 16 to a run's histogram in bins of width 0.1 <f> is the fit of Eq. 15
to that run's f* histogram mapped by
    B0 = A0 / <f>,  B1 = A1 / <f>^(1 + a0),  b0 = a0,  b1 = a1 / <f>,  b2 = a2 / <f>^2
(the residuals and Poisson weights scale by the same 1 / <f>), so that is how it is computed:
the fit stays well conditioned whatever the force unit. With <f> = k_n <delta> ~ Delta phi^mu,
Eqs. 17-21 follow: B0 ~ Dphi^-1, B1 ~ Dphi^-(a0 + 1), b0 = a0, b1 ~ Dphi^-1, b2 ~ Dphi^-2 (for
mu = 1). reduce fits each run twice: with b0 free (to test Eq. 19) and with b0 held at the
pooled a0 of its rho (for B0, B1, b1, b2, whose exponents it then fits across runs with
jamsweep.analysis.fit.power_laws), so a failure of the collapse shows up as exponents away from the
prediction.

The five parameters are strongly correlated (A0 against A1 f*^a0 near f* = 0 especially), so
besides the parameters `curve` compares the fitted P(f*) itself with the report's at a few f*.
"""

from __future__ import annotations

import numpy as np

REPORT_RHO = 1.4  # the size ratio of the report's force fit, and of its single-rho figures
REPORT_FORCE_FIT = {"A0": 0.076, "A1": 0.74, "a0": 0.23, "a1": 0.11, "a2": 0.36}  # at REPORT_RHO
PARAMS = tuple(REPORT_FORCE_FIT)
AT_BOUND = 1e-8  # an Eq. 15 parameter below this sits on its lower bound 0
CURVE_AT = (0.05, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0)

# Eqs. 17-21 as power laws in Delta phi for fit.power_laws: column -> (exponent, amplitude, sign)
COEFFICIENT_LAWS = {
    "B0": ("B0", "A_B0", 1),
    "B1": ("B1", "A_B1", 1),  # Eq. 18's exponent -(1 + a0) depends on rho through a0
    "b1": ("b1", "A_b1", 1),
    "b2": ("b2", "A_b2", 1),
}
SHARED_COEFFICIENTS = ("B0", "b1", "b2")
REPORT_COEFFICIENT_EXPONENTS = {
    "B0": -1.0,
    "B1": -(1.0 + REPORT_FORCE_FIT["a0"]),
    "b1": -1.0,
    "b2": -2.0,
}


def force_law(f, A0, A1, a0, a1, a2):
    """Eq. 15: P(f*) = (A0 + A1 f*^a0) exp(-a1 f* - a2 f*^2) (and Eq. 16 with B, b)."""
    return (A0 + A1 * np.power(f, a0)) * np.exp(-a1 * f - a2 * f * f)


# starting points of the fit: the parameters are nearly degenerate (A0 against A1 f*^a0 at small
# f*), so a single start stays in whichever valley it begins in; the best of these is kept
STARTS = tuple((A0, 0.7, a0, 0.3, 0.4) for A0 in (0.05, 0.4) for a0 in (0.25, 0.6, 1.2, 2.0)) + (
    tuple(REPORT_FORCE_FIT.values()),
)


def histogram(scaled_forces: np.ndarray, bins: int, f_max: float) -> tuple:
    """(bin centres, density, Poisson error of the density) of f* on [0, f_max): what Eq. 15
    is fitted to (an empty bin gets the error of one count)."""
    counts, edges = np.histogram(scaled_forces, bins=bins, range=(0.0, f_max))
    width = np.diff(edges)
    n = len(scaled_forces)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return mid, counts / (n * width), np.sqrt(np.maximum(counts, 1)) / (n * width)


def _fit_scaled(
    scaled_forces: np.ndarray,
    bins: int,
    f_max: float,
    a0: float | None = None,
    starts=STARTS,
) -> tuple:
    """(popt, pcov) of Eq. 15 on the f* histogram, least chi^2 over `starts`; with `a0` given,
    that exponent is held fixed (popt still has all five, pcov is that of the other four)."""
    from scipy.optimize import curve_fit

    mid, density, sigma = histogram(scaled_forces, bins, f_max)
    free = [0, 1, 2, 3, 4] if a0 is None else [0, 1, 3, 4]
    upper = np.array([10, 10, 5, 10, 10])[free]

    def model(f, *p):
        full = np.insert(np.asarray(p), 2, a0) if a0 is not None else p
        return force_law(f, *full)

    best, best_chi2, last_err = None, np.inf, None
    for p0 in dict.fromkeys(tuple(np.asarray(s, float)[free]) for s in starts):
        try:
            popt, pcov = curve_fit(
                model,
                mid,
                density,
                p0=p0,
                sigma=sigma,
                absolute_sigma=True,
                bounds=(0, upper),
                maxfev=20000,
            )
        except RuntimeError as err:
            last_err = err
            continue
        chi2 = float(np.sum(((model(mid, *popt) - density) / sigma) ** 2))
        if chi2 < best_chi2:
            full = np.insert(popt, 2, a0) if a0 is not None else popt
            best, best_chi2 = (full, pcov), chi2
    if best is None:
        raise RuntimeError(f"Eq. 15 fit did not converge from any start: {last_err}")
    return best


def force_fit(scaled_forces: np.ndarray, bins: int = 40, f_max: float = 4.0) -> dict:
    """Eq. 15 on pooled f*: parameters with standard errors from the covariance, and the fitted
    curve beside the report's at CURVE_AT."""
    popt, pcov = _fit_scaled(scaled_forces, bins, f_max)
    se = np.sqrt(np.diag(pcov))
    out: dict = {
        k: {"value": float(v), "stderr": float(e)} for k, v, e in zip(PARAMS, popt, se, strict=True)
    }
    out["n_forces"] = int(len(scaled_forces))
    out["curve"] = {
        f"{f:g}": {
            "ours": float(force_law(f, *popt)),
            "report": float(force_law(f, *REPORT_FORCE_FIT.values())),
        }
        for f in CURVE_AT
    }
    out[f"report_rho_{REPORT_RHO:g}"] = REPORT_FORCE_FIT
    return out


def unscaled_coefficients(
    forces: np.ndarray, a0: float | None = None, start=None, bins: int = 40
) -> dict | None:
    """Eq. 16 for one run's forces: {B0, B1, b0, b1, b2, mean_force}, or None if the fit does
    not converge (see the module docstring for why it goes through f*). With `a0`, b0 is held
    at it (Eq. 19): B1's scale moves as <f>^-b0, so a free b0 scatters B1 by decades. `start`
    (five Eq. 15 parameters, e.g. the pooled fit of the run's rho) replaces the STARTS grid."""
    if forces.size < 5 * bins:
        return None
    mean_f = float(forces.mean())
    try:
        starts = STARTS if start is None else (tuple(start),)
        popt, _ = _fit_scaled(forces / mean_f, bins, 4.0, a0, starts)
    except (RuntimeError, ValueError):
        return None
    # a parameter pinned at its bound 0 was not measured (the degeneracy): NaN, not 0
    A0, A1, b0, a1, a2 = np.where(popt > AT_BOUND, popt, np.nan)
    return dict(
        B0=A0 / mean_f,
        B1=A1 / mean_f ** (1.0 + b0),
        b0=b0,
        b1=a1 / mean_f,
        b2=a2 / mean_f**2,
        mean_force=mean_f,
    )
