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
mu = 1). reduce fits those exponents across runs (jamsweep.fit.power_laws), so a failure of the
collapse shows up as exponents away from the prediction.

The five parameters are strongly correlated (A0 against A1 f*^a0 near f* = 0 especially), so
besides the parameters `curve` compares the fitted P(f*) itself with the report's at a few f*.
"""

from __future__ import annotations

import numpy as np

REPORT_FORCE_FIT = {"A0": 0.076, "A1": 0.74, "a0": 0.23, "a1": 0.11, "a2": 0.36}  # rho = 1.4
PARAMS = tuple(REPORT_FORCE_FIT)
CURVE_AT = (0.05, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0)

# Eqs. 17-21 as power laws in Delta phi for fit.power_laws: column -> (exponent, amplitude, sign)
COEFFICIENT_LAWS = {
    "B0": ("B0", "A_B0", 1),
    "B1": ("B1", "A_B1", 1),
    "b1": ("b1", "A_b1", 1),
    "b2": ("b2", "A_b2", 1),
}
REPORT_COEFFICIENT_EXPONENTS = {
    "B0": -1.0,
    "B1": -(1.0 + REPORT_FORCE_FIT["a0"]),
    "b1": -1.0,
    "b2": -2.0,
}


def force_law(f, A0, A1, a0, a1, a2):
    """Eq. 15: P(f*) = (A0 + A1 f*^a0) exp(-a1 f* - a2 f*^2) (and Eq. 16 with B, b)."""
    return (A0 + A1 * np.power(f, a0)) * np.exp(-a1 * f - a2 * f * f)


def _fit_scaled(scaled_forces: np.ndarray, bins: int, f_max: float, p0) -> tuple:
    from scipy.optimize import curve_fit

    counts, edges = np.histogram(scaled_forces, bins=bins, range=(0.0, f_max))
    width = np.diff(edges)
    n = len(scaled_forces)
    density = counts / (n * width)
    mid = 0.5 * (edges[1:] + edges[:-1])
    sigma = np.sqrt(np.maximum(counts, 1)) / (n * width)
    return curve_fit(
        force_law,
        mid,
        density,
        p0=p0,
        sigma=sigma,
        absolute_sigma=True,
        bounds=(0, [10, 10, 5, 10, 10]),
        maxfev=20000,
    )


def force_fit(scaled_forces: np.ndarray, bins: int = 40, f_max: float = 4.0) -> dict:
    """Eq. 15 on pooled f*: parameters with standard errors from the covariance, and the fitted
    curve beside the report's at CURVE_AT."""
    popt, pcov = _fit_scaled(scaled_forces, bins, f_max, list(REPORT_FORCE_FIT.values()))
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
    out["report_rho_1.4"] = REPORT_FORCE_FIT
    return out


def unscaled_coefficients(forces: np.ndarray, p0=None, bins: int = 40) -> dict | None:
    """Eq. 16 for one run's forces: {B0, B1, b0, b1, b2, mean_force}, or None if the fit does
    not converge (see the module docstring for why it goes through f*)."""
    if forces.size < 5 * bins:
        return None
    mean_f = float(forces.mean())
    try:
        popt, _ = _fit_scaled(forces / mean_f, bins, 4.0, p0 or list(REPORT_FORCE_FIT.values()))
    except (RuntimeError, ValueError):
        return None
    A0, A1, a0, a1, a2 = popt
    return dict(
        B0=A0 / mean_f,
        B1=A1 / mean_f ** (1.0 + a0),
        b0=a0,
        b1=a1 / mean_f,
        b2=a2 / mean_f**2,
        mean_force=mean_f,
    )
