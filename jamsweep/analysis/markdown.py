"""Markdown for the reduce summary: value ± error cells, tables, the exponents' symbols."""

from __future__ import annotations

import math


def pm(value, stderr=None, digits=3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if stderr is None or not math.isfinite(stderr):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {stderr:.{digits}f}"


def pm_sig(value, stderr) -> str:
    """value ± stderr with the value rounded to the stderr's second significant digit."""
    if value is None or stderr is None or not (math.isfinite(value) and math.isfinite(stderr)):
        return pm(value)
    if stderr <= 0:
        return pm(value)
    digits = max(0, 1 - int(math.floor(math.log10(stderr))))
    return f"{value:.{digits}f} ± {stderr:.{digits}f}"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows, strict=True)]

    def line(cells):
        return "| " + " | ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return [line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|"] + [
        line(r) for r in rows
    ]


EXPONENT_NAMES = {
    "mu": "μ",
    "zeta": "ζ",
    "zeta_iso": "ζ_iso",
    "psi": "ψ",
    "lambda": "λ",
    "eta_plus": "η+",
    "gamma": "γ",
    "gamma_GB": "γ_GB",
}
