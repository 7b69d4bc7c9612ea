"""The reduce summary of a campaign over N: fits per N, the N dZ collapse, and G N with the
unstable fraction against p N^2 / k_n."""

from __future__ import annotations

from jamsweep.analysis.markdown import EXPONENT_NAMES
from jamsweep.analysis.markdown import pm as _pm
from jamsweep.analysis.markdown import table as _table
from jamsweep.analysis.results import Branches, Collapse, Mechanics, PerN


def _by_n(per_n: dict) -> list:
    return sorted(per_n.items(), key=lambda kv: int(kv[0]))


def per_n_lines(per_n: dict[str, PerN]) -> list[str]:
    """N as an axis: phi_c per rho and the exponents by the window rule, per N."""
    if not per_n:
        return []
    rhos = sorted({r for d in per_n.values() for r in d.phi_c}, key=float)
    keys = list(dict.fromkeys(k for d in per_n.values() for k in d.exponents))
    rows = []
    for n, d in _by_n(per_n):
        phi = [d.phi_c.get(r) for r in rhos]
        e = d.exponents
        rows.append(
            [n, str(max((c.n_samples for c in phi if c), default=0)), str(d.n_runs)]
            + [_pm(c.value, c.stderr, 4) if c else "—" for c in phi]
            + [_pm(e[k].value, e[k].stderr) if k in e else "—" for k in keys]
        )
    header = ["N", "samples", "in window"] + [f"φ_c(ρ = {r})" for r in rhos]
    header += [EXPONENT_NAMES.get(k, k) for k in keys]
    return ["", "per N (the fits above pool every N):"] + _table(header, rows)


def collapse_lines(c: Collapse | None) -> list[str]:
    """The finite-size collapse N dZ against p N^2 / k_n (analysis.collapse.crossover)."""
    if c is None or not c.per_n:
        return []

    def meet(d: Branches) -> str:
        if d.meet_pn2 is None:
            return "—"
        err = d.meet_log10_stderr
        return f"{d.meet_pn2:.3g}" + (f" (×/÷ {10**err:.2f})" if err is not None else "")

    def row(label: str, d: Branches) -> list[str]:
        return [
            label,
            str(d.n_states),
            "" if d.n_samples is None else str(d.n_samples),
            _cell(d.slope, ".3f"),
            _cell(d.amplitude, ".3g"),
            _cell(d.plateau, ".2f"),
            meet(d),
        ]

    rows = [row(n, d) for n, d in _by_n(c.per_n)]
    rows.append(row("all", c.all))
    return [
        "",
        f"finite-size collapse, N dZ against p N²/k_n with dZ = z − (4 − 4/N_nr): square-root "
        f"branch fitted above p N²/k_n = {c.large_pn2:g}, plateau = median below "
        f"{c.small_pn2:g}, where they meet (bootstrap over samples):",
    ] + _table(
        ["N", "states", "samples", "slope", "amplitude", "plateau N dZ", "meet at p N²/k_n"], rows
    )


def mechanics_over_n_lines(m: Mechanics | None) -> list[str]:
    """A campaign over N: per N the G N branch (analysis.mechanics.gn_collapse) and the
    strain-unstable fraction per decade of p N^2 / k_n."""
    if m is None or m.collapse is None or len(m.collapse.per_n) < 2:
        return []
    by_pn2 = m.instability.by_pn2 if m.instability else []
    decades = sorted({u.pn2_from for u in by_pn2})
    frac = {(str(u.n_particles), u.pn2_from): u.strain_unstable for u in by_pn2}
    rows = []
    for n, d in _by_n(m.collapse.per_n):
        rows.append(
            [n, str(d.n_states), str(d.n_samples)]
            + [_cell(d.slope, ".3g"), _cell(d.amplitude, ".3g")]
            + [str(d.n_g_nonpositive)]
            + [f"{frac[n, x]:.2f}" if (n, x) in frac else "" for x in decades]
        )
    return [
        "",
        f"over N: G N / k_n against p N²/k_n (square-root branch above {m.collapse.large_pn2:g}) "
        "and the fraction unstable to a box strain per decade of p N²/k_n:",
    ] + _table(
        ["N", "states", "samples", "slope G N", "amplitude", "G ≤ 0"]
        + [f"{x:.0e}" for x in decades],
        rows,
    )


def _cell(value: float | None, fmt: str) -> str:
    return "—" if value is None else format(value, fmt)
