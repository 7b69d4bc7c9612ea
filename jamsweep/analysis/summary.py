"""The reduce summary: fits.json as Markdown tables, ours beside the report's (docs/physics.md
section 7), readable in a terminal and pasteable into a README as printed."""

from __future__ import annotations

from jamsweep.analysis import fit, forcefit
from jamsweep.analysis.markdown import EXPONENT_NAMES
from jamsweep.analysis.markdown import pm as _pm
from jamsweep.analysis.markdown import pm_sig as _pm_sig
from jamsweep.analysis.markdown import table as _table
from jamsweep.analysis.summary_over_n import (  # noqa: F401 (also the summary's public names)
    collapse_lines,
    mechanics_over_n_lines,
    per_n_lines,
)


def _report_model(rho: float) -> float:
    return float(fit.REPORT["w1"] * fit.phi_1(rho) + fit.REPORT["w2"] * fit.PHI_2)


def main_rows(fits: dict) -> list[list[str]]:
    rows = []
    quasistatic = fits.get("phi_c_method", "").startswith("quasistatic")
    name, how = ("φ_J", "quasistatic") if quasistatic else ("φ_c", "z jump")
    for rho, d in fits.get("phi_c", {}).items():
        rows.append(
            [
                f"{name}(ρ = {rho}), {how}, {d['n_samples']} samples",
                _pm(d["value"], d["stderr"], 4),
                f"{_report_model(float(rho)):.4f} (Eq. 8)",
            ]
        )
    ws = fits.get("weighted_sum", {})
    for w in ("w1", "w2"):
        if w in ws:
            rows.append([f"{w} (Eq. 8)", _pm(ws[w], ws[f"{w}_stderr"], 4), f"{fit.REPORT[w]}"])
    for key, e in fits.get("exponents", {}).items():
        label = f"{EXPONENT_NAMES.get(key, key)} ({e.get('n_points', '?')} runs)"
        if quasistatic and "delta_phi_window" in e:  # decades: say which
            lo, hi = e["delta_phi_window"]
            label = (
                f"{EXPONENT_NAMES.get(key, key)} ({e['n_points']} states, Δφ {lo:.0e} to {hi:.0e})"
            )
        report = e.get("report")
        rows.append([label, _pm(e["value"], e["stderr"]), "—" if report is None else f"{report}"])
    for rho, d in fits.get("delta_g", {}).items():
        rows.append(
            [
                f"d⟨δ⟩_G/dφ below φ_c, ρ = {rho}",
                _pm(d["slope"], d["slope_stderr"]),
                f"{d['report_slope']}",
            ]
        )
    return rows


def force_rows(fits: dict) -> list[list[str]]:
    rows = []
    ff = fits.get("force_fit", {})
    for rho, d in ff.items():
        if "A0" not in d:
            rows.append([f"P(f*) fit, ρ = {rho}", d.get("note", ""), ""])
            continue
        for k in forcefit.PARAMS:
            report = f"{forcefit.REPORT_FORCE_FIT[k]}" if rho == "1.4" else "—"
            rows.append([f"{k} (Eq. 15), ρ = {rho}", _pm(d[k]["value"], d[k]["stderr"]), report])
    near = _nearest(ff, 1.4)
    if near is not None and "curve" in ff[near]:
        for f_star, c in ff[near]["curve"].items():
            rows.append(
                [f"P(f* = {f_star}) from the fit, ρ = {near}", _pm(c["ours"]), _pm(c["report"])]
            )
    fc = fits.get("force_coefficients", {})
    # b1 = a1 / <f> has no scale to measure where the pooled a1 is consistent with zero
    a1_zero = [r for r, d in ff.items() if "a1" in d and d["a1"]["value"] < 2 * d["a1"]["stderr"]]
    for key, e in fc.get("exponents", {}).items():
        caveat = f" (a1 ≈ 0 at ρ = {', '.join(a1_zero)})" if key == "b1" and a1_zero else ""
        rows.append(
            [
                f"{key} ∝ Δφ^x (Eq. 16-21), {e['n_points']} runs{caveat}",
                _pm(e["value"], e["stderr"]),
                f"{e['report']:.2f}",
            ]
        )
    for rho, e in fc.get("B1", {}).items():
        rows.append(
            [
                f"B1 ∝ Δφ^x (Eq. 18), ρ = {rho}, {e['n_points']} runs",
                _pm(e["value"], e["stderr"]),
                f"-(1 + a0) = {e['predicted']:.2f}",
            ]
        )
    for rho, d in fc.get("b0", {}).items():
        rows.append(
            [
                f"b0 (Eq. 19: = a0), ρ = {rho}",
                _pm(d["mean"], d["stderr"]),
                f"a0 = {_pm(d['pooled_a0'])}",
            ]
        )
    return rows


def _nearest(d: dict, rho: float) -> str | None:
    keys = [k for k in d if "A0" in d[k]]
    return min(keys, key=lambda k: abs(float(k) - rho)) if keys else None


def amplitude_rows(fits: dict) -> tuple[list[str], list[list[str]]]:
    amps = fits.get("amplitudes", {})
    names = sorted({a for d in amps.values() for a in d})
    rows = [
        [rho] + [_pm_sig(d[a]["value"], d[a]["stderr"]) if a in d else "—" for a in names]
        for rho, d in amps.items()
    ]
    return ["ρ"] + names, rows


def summary(fits: dict) -> str:
    """The whole summary of a reduction, as `jamsweep reduce` prints it.

    Parameters
    ----------
    fits
        `Reduced.fits`, or a campaign's `fits.json` read back.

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
    c = fits.get("counts", {})
    out = [
        f"{c.get('complete', 0)} complete runs ({fits.get('observables', '')}); "
        f"{c.get('failed', 0)} failed, {c.get('unreadable', 0)} unreadable"
        + (
            f", {c['left_out']} left out ({'; '.join(fits['selection']['left_out'])})"
            if c.get("left_out")
            else ""
        ),
        "",
    ]
    out += _table(["quantity", "jamsweep", "report"], main_rows(fits))
    g = fits.get("g_plus_convergence", {})
    if g:
        out += [
            "",
            f"η+ against the g(ξ) bin width ({g['n_resolved']} of {g['n_window']} runs resolved):",
        ]
        rows = [
            [k, _pm(v["value"], v["stderr"])]
            for k, v in {
                **g.get("eta_plus_matched_bins", {}),
                **g.get("eta_plus_fixed_bins", {}),
            }.items()
        ]
        out += _table(["bin width", "η+"], rows)
    rows = force_rows(fits)
    if rows:
        out += [""] + _table(["force distribution", "jamsweep", "report"], rows)
    header, rows = amplitude_rows(fits)
    if rows:
        out += ["", "critical amplitudes per ρ (report: smallest near ρ = 1.8):"]
        out += _table(header, rows)
    out += relation_lines(fits.get("relations", []))
    out += per_n_lines(fits.get("per_n", {}))
    out += collapse_lines(fits.get("collapse", {}))
    out += window_lines(fits)
    out += correction_lines(fits.get("corrections", {}))
    out += mechanics_lines(fits.get("mechanics", {}))
    return "\n".join(out)


def _window_label(w: dict) -> str:
    where = f"{w['delta_phi_from']:.0e} ≤ Δφ ≤ {w['delta_phi_to']:.0e}"
    where += f", p N²/k_n > {w['pn2_above']:g}" if w["pn2_above"] else ""
    return where + (" (the rule)" if w.get("rule") else "")


def _exponent_cells(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    """The exponents of window rows as columns, in the order they first appear."""
    keys = list(dict.fromkeys(k for w in rows for k in w["exponents"]))
    cells = [
        [
            _pm(w["exponents"][k]["value"], w["exponents"][k]["stderr"])
            if k in w["exponents"]
            else "—"
            for k in keys
        ]
        for w in rows
    ]
    return [EXPONENT_NAMES.get(k, k) for k in keys], cells


def window_scan_rows(
    scan: list[dict], fitted: tuple[str, str] | None = None
) -> tuple[list[str], list[list[str]]]:
    """The window scan as a table; `fitted` = (exponent, header) adds the count of states that
    exponent's fit used (e.g. those with G > 0), where it differs from the window's."""
    names, cells = _exponent_cells(scan)
    rows = []
    for w, c in zip(scan, cells, strict=True):
        counts = [str(w["n_states"])]
        if fitted:
            counts.append(str(w["exponents"].get(fitted[0], {}).get("n_points", 0)))
        rows.append([_window_label(w)] + counts + c)
    return ["window", "states"] + ([fitted[1]] if fitted else []) + names, rows


def window_lines(fits: dict) -> list[str]:
    """The exponents against the fit window, and their slopes decade by decade."""
    out = []
    scan = fits.get("window_scan", [])
    if scan:
        out += ["", "the exponents against the fit window (bootstrap errors):"]
        out += _table(*window_scan_rows(scan))
    local = fits.get("local_exponents", [])
    if local:
        names, cells = _exponent_cells(local)
        rows = [
            [f"{w['delta_phi_from']:.0e}–{w['delta_phi_to']:.0e}", str(w["n_states"])]
            + [f"{w['pn2_median']:.3g}"]
            + c
            for w, c in zip(local, cells, strict=True)
        ]
        out += ["", "local exponents, one decade of Δφ each (every jammed state, no p N² cut):"]
        out += _table(["Δφ", "states", "median p N²/k_n"] + names, rows)
    return out


def relation_lines(rows: list[dict]) -> list[str]:
    """Eqs. 17-21 against the fits, each consistent or rejected (σ: our error only)."""
    if not rows:
        return []
    cells = [
        [
            f"Eq. {r['equation']}: {r['relation']}" + (f", ρ = {r['rho']}" if r["rho"] else ""),
            r["against"],
            _pm(r["predicted"]),
            _pm(r["measured"], r["stderr"]),
            r["verdict"] + (f" ({r['sigma']:+.1f}σ)" if r["verdict"] != "untested" else ""),
        ]
        for r in rows
    ]
    out = ["", "the report's relations (Eqs. 17-21; σ is our error alone, the report gives none):"]
    return out + _table(["relation", "against", "predicted", "measured", "verdict"], cells)


def correction_lines(c: dict) -> list[str]:
    """psi - mu, lambda - mu and eta_plus split into measured factors (corrections module);
    errors from the same bootstrap resamplings for every exponent of a split."""

    def pm(d: dict) -> str:
        return _pm_sig(d["value"], d["stderr"])

    rows = []
    p = c.get("pressure", {})
    if p:
        rows.append(["ψ − μ (measured)", pm(p["minus_mu"])])
        rows.append(["  from z, 1 − f_r and φ (network growth)", _pm(p["network_growth"])])
        for k, e in p["factors"].items():
            rows.append([f"  e({k})", pm(e)])
    m = c.get("max_overlap", {})
    if m:
        rows.append(["λ − μ (measured) = e(f*_max)", pm(m["minus_mu"])])
        rows.append(["  Gaussian tail: e(√(ln C_nr / a2))", pm(m["predicted_minus_mu"])])
        rows.append(["  e(a2), a2 = b2 ⟨f⟩²", pm(m["a2"])])
        rows.append(
            [
                "  median f*_max: measured, √(ln C_nr / a2)",
                f"{m['median_f_star_max']:.2f}, {m['median_gaussian_tail']:.2f}",
            ]
        )
    g = c.get("g_plus", {})
    if g:
        rows.append(["η+ (measured)", pm(g["eta_plus"])])
        rows.append(["  μ", pm(g["mu"])])
        for k, e in g["factors"].items():
            rows.append([f"  − e({k})", _pm_sig(-e["value"], e["stderr"])])
    if not rows:
        return []
    n = ", ".join(f"{k} {d['n_states']}" for k, d in c.items() if isinstance(d, dict) and d)
    out = ["", f"corrections to scaling, exponents of measured factors (states: {n}):"]
    return out + _table(["exponent", "value"], rows)


def mechanics_rows(m: dict) -> list[list[str]]:
    """The mechanics table: exponents against the literature, B at jamming, unstable counts."""
    rows = []
    names = {
        "gamma": "γ: G ∝ Δφ^γ",
        "gamma_GB": "G/B ∝ Δφ^γ_GB",
        "omega_star_vs_delta_z": "ω* ∝ Δz^a",
        "omega_star_vs_delta_phi": "ω* ∝ Δφ^b",
    }
    exps = m.get("moduli", {}).get("exponents", {}) | m.get("omega_star", {})
    for key, label in names.items():
        if key in exps:
            e = exps[key]
            lo, hi = next(v for k, v in e.items() if k.endswith("_window"))
            rows.append(
                [
                    f"{label} ({e['n_points']} states, {lo:.0e}–{hi:.0e})",
                    _pm(e["value"], e["stderr"]),
                    f"{e['report']}",
                ]
            )
    for rho, b in m.get("bulk_modulus_at_jamming", {}).items():
        rows.append(
            [
                f"B/k_n(ρ = {rho}), Δφ ≤ {b['delta_phi_max']:.0e}, {b['n_states']} states",
                _pm(b["value"], b["stderr"]),
                "finite (jumps at J)",
            ]
        )
    return rows


def mechanics_lines(m: dict) -> list[str]:
    if not m.get("n_with"):
        return []  # `jamsweep reduce` says so in a line of its own
    out = ["", f"mechanics of {m['n_with']} runs ({m['n_without']} without):"]
    out += _table(["mechanics", "jamsweep", "literature"], mechanics_rows(m))
    windows = m.get("gamma_by_window", [])
    if windows:
        out += ["", "the G exponents against the fit window:"]
        out += _table(*window_scan_rows(windows, fitted=("gamma", "with G > 0")))
    unstable = m.get("instability", {}).get("by_delta_phi", [])
    if unstable:
        out += ["", "unstable to a volume-preserving strain of the box (by N and Δφ decade):"]
        rows = [
            [
                str(u["n_particles"]),
                f"{u['delta_phi_from']:.0e}",
                str(u["n_states"]),
                f"{u['strain_unstable']:.2f}",
                f"{u['mode_unstable']:.2f}",
            ]
            for u in unstable
        ]
        out += _table(["N", "Δφ from", "states", "strain-unstable", "mode-unstable"], rows)
    return out + mechanics_over_n_lines(m)
