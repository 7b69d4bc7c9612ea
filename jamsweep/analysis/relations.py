"""The report's relations between force coefficients (Eqs. 17-21), each tested against the fits.

A relation is rejected when the measurement is more than REJECT_SIGMA of its own standard error
from the prediction. The report gives no errors, so sigma is ours alone: a rejection says the
prediction is outside our error bar, not that the report's number is.
"""

from __future__ import annotations

import math

from jamsweep.analysis.results import Fits, ForceCoefficients, ForceFit, Relation

REJECT_SIGMA = 3.0


def _verdict(measured: float, stderr: float, predicted: float) -> dict:
    d = {"measured": measured, "stderr": stderr, "predicted": predicted}
    if not all(math.isfinite(v) for v in (measured, stderr, predicted)) or stderr <= 0:
        return d | {"sigma": math.nan, "verdict": "untested"}
    sigma = (measured - predicted) / stderr
    return d | {
        "sigma": sigma,
        "verdict": "rejected" if abs(sigma) > REJECT_SIGMA else "consistent",
    }


def _number(value: float | None) -> float:
    return float(value) if value is not None else math.nan


def relations(fits: Fits) -> list[Relation]:
    """One row per relation and rho (where it depends on rho): Eqs. 17, 20 and 21 against the
    report's exponents (-1, -1, -2) and against the -mu, -mu, -2 mu that our mu implies, Eq. 18
    against -(1 + a0) mu, Eq. 19 (b0 = a0) with both errors combined."""
    fc = fits.force_coefficients
    if not isinstance(fc, ForceCoefficients):  # no jammed runs to fit the coefficients of
        return []
    mu = _number(fits.exponents["mu"].value) if "mu" in fits.exponents else math.nan
    rows = []
    for eq, key, power, law in (
        ("17", "B0", 1.0, "B0 ∝ Δφ^-μ"),
        ("20", "b1", 1.0, "b1 ∝ Δφ^-μ"),
        ("21", "b2", 2.0, "b2 ∝ Δφ^-2μ"),
    ):
        e = fc.exponents.get(key)
        if e is None:
            continue
        m, s = _number(e.value), _number(e.stderr)
        for against, predicted in (("report (μ = 1)", -power), ("our μ", -power * mu)):
            rows.append(
                Relation(
                    equation=eq,
                    relation=law,
                    rho=None,
                    against=against,
                    **_verdict(m, s, predicted),
                )
            )
    for rho, e in fc.B1.items():
        rows.append(
            Relation(
                equation="18",
                relation="B1 ∝ Δφ^-(1 + a0)μ",
                rho=rho,
                against="our μ, a0",
                **_verdict(_number(e.value), _number(e.stderr), _number(e.predicted) * mu),
            )
        )
    for rho, d in fc.b0.items():
        pooled = fits.force_fit.get(rho)
        a0_err = _number(pooled.a0.stderr) if isinstance(pooled, ForceFit) else math.nan
        s = math.hypot(_number(d.stderr), a0_err if math.isfinite(a0_err) else 0.0)
        rows.append(
            Relation(
                equation="19",
                relation="b0 = a0",
                rho=rho,
                against="pooled a0",
                **_verdict(_number(d.mean), s, _number(d.pooled_a0)),
            )
        )
    return rows
