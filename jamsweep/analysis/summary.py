"""The reduce summary: fits.json as Markdown tables, ours beside the report's (docs/physics.md
section 7), readable in a terminal and pasteable into a README as printed. Every table reads the
typed results (jamsweep.analysis.results), so a renamed field is an error, not a missing row."""

from __future__ import annotations

from jamsweep.analysis import fit, forcefit
from jamsweep.analysis.markdown import EXPONENT_NAMES
from jamsweep.analysis.markdown import pm as _pm
from jamsweep.analysis.markdown import pm_sig as _pm_sig
from jamsweep.analysis.markdown import table as _table
from jamsweep.analysis.results import (
    Corrections,
    Estimate,
    Exponent,
    Fits,
    ForceCoefficients,
    ForceFit,
    LocalRow,
    Mechanics,
    Relation,
    WeightedSum,
    WindowRow,
    parse_fits,
)
from jamsweep.analysis.summary_over_n import (  # noqa: F401 (also the summary's public names)
    collapse_lines,
    mechanics_over_n_lines,
    per_n_lines,
)


def _report_model(rho: float) -> float:
    return float(fit.REPORT["w1"] * fit.phi_1(rho) + fit.REPORT["w2"] * fit.PHI_2)


def main_rows(fits: Fits) -> list[list[str]]:
    rows = []
    name, how = ("φ_J", "quasistatic") if fits.quasistatic else ("φ_c", "z jump")
    for rho, d in fits.phi_c.items():
        rows.append(
            [
                f"{name}(ρ = {rho}), {how}, {d.n_samples} samples",
                _pm(d.value, d.stderr, 4),
                f"{_report_model(float(rho)):.4f} (Eq. 8)",
            ]
        )
    ws = fits.weighted_sum
    if isinstance(ws, WeightedSum):
        rows.append(["w1 (Eq. 8)", _pm(ws.w1, ws.w1_stderr, 4), f"{fit.REPORT['w1']}"])
        rows.append(["w2 (Eq. 8)", _pm(ws.w2, ws.w2_stderr, 4), f"{fit.REPORT['w2']}"])
    for key, e in fits.exponents.items():
        label = f"{EXPONENT_NAMES.get(key, key)} ({e.n_points} runs)"
        if fits.quasistatic and e.delta_phi_window:  # decades: say which
            lo, hi = e.delta_phi_window
            label = f"{EXPONENT_NAMES.get(key, key)} ({e.n_points} states, Δφ {lo:.0e} to {hi:.0e})"
        rows.append([label, _pm(e.value, e.stderr), _report(e)])
    for rho, d in fits.delta_g.items():
        rows.append(
            [f"d⟨δ⟩_G/dφ below φ_c, ρ = {rho}", _pm(d.slope, d.slope_stderr), f"{d.report_slope}"]
        )
    return rows


def _report(e: Exponent) -> str:
    return "—" if e.report is None else f"{e.report}"


def force_rows(fits: Fits) -> list[list[str]]:
    rows = []
    ff = fits.force_fit
    for rho, d in ff.items():
        if not isinstance(d, ForceFit):
            rows.append([f"P(f*) fit, ρ = {rho}", d.note, ""])
            continue
        for k in forcefit.PARAMS:
            report = f"{forcefit.REPORT_FORCE_FIT[k]}" if rho == f"{forcefit.REPORT_RHO:g}" else "—"
            p = getattr(d, k)
            rows.append([f"{k} (Eq. 15), ρ = {rho}", _pm(p.value, p.stderr), report])
    near = fits.nearest_force_fit()
    if near is not None:
        for f_star, c in ff[near].curve.items():
            rows.append([f"P(f* = {f_star}) from the fit, ρ = {near}", _pm(c.ours), _pm(c.report)])
    fc = fits.force_coefficients
    if not isinstance(fc, ForceCoefficients):
        return rows
    # b1 = a1 / <f> has no scale to measure where the pooled a1 is consistent with zero
    a1_zero = [r for r, d in ff.items() if isinstance(d, ForceFit) and d.a1.value < 2 * d.a1.stderr]
    for key, e in fc.exponents.items():
        caveat = f" (a1 ≈ 0 at ρ = {', '.join(a1_zero)})" if key == "b1" and a1_zero else ""
        rows.append(
            [
                f"{key} ∝ Δφ^x (Eq. 16-21), {e.n_points} runs{caveat}",
                _pm(e.value, e.stderr),
                f"{e.report:.2f}",
            ]
        )
    for rho, e in fc.B1.items():
        rows.append(
            [
                f"B1 ∝ Δφ^x (Eq. 18), ρ = {rho}, {e.n_points} runs",
                _pm(e.value, e.stderr),
                f"-(1 + a0) = {e.predicted:.2f}",
            ]
        )
    for rho, d in fc.b0.items():
        rows.append(
            [f"b0 (Eq. 19: = a0), ρ = {rho}", _pm(d.mean, d.stderr), f"a0 = {_pm(d.pooled_a0)}"]
        )
    return rows


def amplitude_rows(fits: Fits) -> tuple[list[str], list[list[str]]]:
    amps = fits.amplitudes
    names = sorted({a for d in amps.values() for a in d})
    rows = [
        [rho] + [_pm_sig(d[a].value, d[a].stderr) if a in d else "—" for a in names]
        for rho, d in amps.items()
    ]
    return ["ρ"] + names, rows


def summary(fits: Fits | dict) -> str:
    """The whole summary of a reduction, as `jamsweep reduce` prints it.

    Parameters
    ----------
    fits
        `Reduced.fits`, a campaign's `fits.json` read back (`load_fits`), or the dict that
        file holds (validated: a field missing or renamed raises FitsError).

    Returns
    -------
    str
        Markdown tables: phi_c, the weighted-sum fit, exponents, amplitudes, force fits, and
        the decades and mechanics tables where the campaign has them.

    Examples
    --------
    >>> import jamsweep
    >>> text = jamsweep.summary(jamsweep.reduce("results/demo").fits)  # after `make demo`
    >>> text.splitlines()[0].endswith("0 failed, 0 unreadable")
    True
    """
    if isinstance(fits, dict):
        fits = parse_fits(fits)
    c = fits.counts
    left_out = fits.selection.left_out if fits.selection else []
    out = [
        f"{c.complete} complete runs ({fits.observables}); "
        f"{c.failed} failed, {c.unreadable} unreadable"
        + (f", {c.left_out} left out ({'; '.join(left_out)})" if c.left_out else ""),
        "",
    ]
    out += _table(["quantity", "jamsweep", "report"], main_rows(fits))
    g = fits.g_plus_convergence
    out += [
        "",
        f"η+ against the g(ξ) bin width ({g.n_resolved} of {g.n_window} runs resolved):",
    ]
    widths = g.eta_plus_matched_bins | g.eta_plus_fixed_bins
    out += _table(["bin width", "η+"], [[k, _pm(v.value, v.stderr)] for k, v in widths.items()])
    rows = force_rows(fits)
    if rows:
        out += [""] + _table(["force distribution", "jamsweep", "report"], rows)
    header, rows = amplitude_rows(fits)
    if rows:
        out += ["", "critical amplitudes per ρ (report: smallest near ρ = 1.8):"]
        out += _table(header, rows)
    out += relation_lines(fits.relations or [])
    out += per_n_lines(fits.per_n or {})
    out += collapse_lines(fits.collapse)
    out += window_lines(fits)
    out += correction_lines(fits.corrections)
    out += mechanics_lines(fits.mechanics)
    return "\n".join(out)


def _window_label(w: WindowRow) -> str:
    where = f"{w.delta_phi_from:.0e} ≤ Δφ ≤ {w.delta_phi_to:.0e}"
    where += f", p N²/k_n > {w.pn2_above:g}" if w.pn2_above else ""
    return where + (" (the rule)" if w.rule else "")


def _exponent_cells(rows: list[WindowRow] | list[LocalRow]) -> tuple[list[str], list[list[str]]]:
    """The exponents of window rows as columns, in the order they first appear."""
    keys = list(dict.fromkeys(k for w in rows for k in w.exponents))
    cells = [
        [
            _pm(w.exponents[k].value, w.exponents[k].stderr) if k in w.exponents else "—"
            for k in keys
        ]
        for w in rows
    ]
    return [EXPONENT_NAMES.get(k, k) for k in keys], cells


def window_scan_rows(
    scan: list[WindowRow], fitted: tuple[str, str] | None = None
) -> tuple[list[str], list[list[str]]]:
    """The window scan as a table; `fitted` = (exponent, header) adds the count of states that
    exponent's fit used (e.g. those with G > 0), where it differs from the window's."""
    names, cells = _exponent_cells(scan)
    rows = []
    for w, c in zip(scan, cells, strict=True):
        counts = [str(w.n_states)]
        if fitted:
            e = w.exponents.get(fitted[0])
            counts.append(str(e.n_points if e else 0))
        rows.append([_window_label(w)] + counts + c)
    return ["window", "states"] + ([fitted[1]] if fitted else []) + names, rows


def window_lines(fits: Fits) -> list[str]:
    """The exponents against the fit window, and their slopes decade by decade."""
    out = []
    if fits.window_scan:
        out += ["", "the exponents against the fit window (bootstrap errors):"]
        out += _table(*window_scan_rows(fits.window_scan))
    local = fits.local_exponents
    if local:
        names, cells = _exponent_cells(local)
        rows = [
            [f"{w.delta_phi_from:.0e}–{w.delta_phi_to:.0e}", str(w.n_states), f"{w.pn2_median:.3g}"]
            + c
            for w, c in zip(local, cells, strict=True)
        ]
        out += ["", "local exponents, one decade of Δφ each (every jammed state, no p N² cut):"]
        out += _table(["Δφ", "states", "median p N²/k_n"] + names, rows)
    return out


def relation_lines(rows: list[Relation]) -> list[str]:
    """Eqs. 17-21 against the fits, each consistent or rejected (σ: our error only)."""
    if not rows:
        return []
    cells = [
        [
            f"Eq. {r.equation}: {r.relation}" + (f", ρ = {r.rho}" if r.rho else ""),
            r.against,
            _pm(r.predicted),
            _pm(r.measured, r.stderr),
            r.verdict + (f" ({r.sigma:+.1f}σ)" if r.verdict != "untested" else ""),
        ]
        for r in rows
    ]
    out = ["", "the report's relations (Eqs. 17-21; σ is our error alone, the report gives none):"]
    return out + _table(["relation", "against", "predicted", "measured", "verdict"], cells)


def correction_lines(c: Corrections | None) -> list[str]:
    """psi - mu, lambda - mu and eta_plus split into measured factors (corrections module);
    errors from the same bootstrap resamplings for every exponent of a split."""

    def pm(d: Estimate) -> str:
        return _pm_sig(d.value, d.stderr)

    if c is None:
        return []
    rows = []
    if p := c.pressure:
        rows.append(["ψ − μ (measured)", pm(p.minus_mu)])
        rows.append(["  from z, 1 − f_r and φ (network growth)", _pm(p.network_growth)])
        for k, e in p.factors.items():
            rows.append([f"  e({k})", pm(e)])
    if m := c.max_overlap:
        rows.append(["λ − μ (measured) = e(f*_max)", pm(m.minus_mu)])
        rows.append(["  Gaussian tail: e(√(ln C_nr / a2))", pm(m.predicted_minus_mu)])
        rows.append(["  e(a2), a2 = b2 ⟨f⟩²", pm(m.a2)])
        rows.append(
            [
                "  median f*_max: measured, √(ln C_nr / a2)",
                f"{m.median_f_star_max:.2f}, {m.median_gaussian_tail:.2f}",
            ]
        )
    if g := c.g_plus:
        rows.append(["η+ (measured)", pm(g.eta_plus)])
        rows.append(["  μ", pm(g.mu)])
        for k, e in g.factors.items():
            rows.append([f"  − e({k})", _pm_sig(-e.value, e.stderr)])
    if not rows:
        return []
    splits = {"pressure": c.pressure, "max_overlap": c.max_overlap, "g_plus": c.g_plus}
    n = ", ".join(f"{k} {d.n_states}" for k, d in splits.items() if d)
    out = ["", f"corrections to scaling, exponents of measured factors (states: {n}):"]
    return out + _table(["exponent", "value"], rows)


MECHANICS_LAWS = {
    "gamma": "γ: G ∝ Δφ^γ",
    "gamma_GB": "G/B ∝ Δφ^γ_GB",
    "omega_star_vs_delta_z": "ω* ∝ Δz^a",
    "omega_star_vs_delta_phi": "ω* ∝ Δφ^b",
}


def mechanics_rows(m: Mechanics) -> list[list[str]]:
    """The mechanics table: exponents against the literature, B at jamming, unstable counts."""
    rows = []
    exps = (m.moduli.exponents if m.moduli else {}) | (m.omega_star or {})
    for key, label in MECHANICS_LAWS.items():
        if key in exps:
            e = exps[key]
            lo, hi = e.window
            rows.append(
                [
                    f"{label} ({e.n_points} states, {lo:.0e}–{hi:.0e})",
                    _pm(e.value, e.stderr),
                    f"{e.report}",
                ]
            )
    for rho, b in (m.bulk_modulus_at_jamming or {}).items():
        rows.append(
            [
                f"B/k_n(ρ = {rho}), Δφ ≤ {b.delta_phi_max:.0e}, {b.n_states} states",
                _pm(b.value, b.stderr),
                "finite (jumps at J)",
            ]
        )
    return rows


def mechanics_lines(m: Mechanics | None) -> list[str]:
    if m is None or not m.n_with:
        return []  # `jamsweep reduce` says so in a line of its own
    out = ["", f"mechanics of {m.n_with} runs ({m.n_without} without):"]
    out += _table(["mechanics", "jamsweep", "literature"], mechanics_rows(m))
    if m.gamma_by_window:
        out += ["", "the G exponents against the fit window:"]
        out += _table(*window_scan_rows(m.gamma_by_window, fitted=("gamma", "with G > 0")))
    unstable = m.instability.by_delta_phi if m.instability else []
    if unstable:
        out += ["", "unstable to a volume-preserving strain of the box (by N and Δφ decade):"]
        rows = [
            [
                str(u.n_particles),
                f"{u.delta_phi_from:.0e}",
                str(u.n_states),
                f"{u.strain_unstable:.2f}",
                f"{u.mode_unstable:.2f}",
            ]
            for u in unstable
        ]
        out += _table(["N", "Δφ from", "states", "strain-unstable", "mode-unstable"], rows)
    return out + mechanics_over_n_lines(m)
