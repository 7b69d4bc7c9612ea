"""Campaign directory -> tidy tables -> fits: DIR/tables/runs.{csv,parquet}, DIR/tables/fits.json
and the small tables the figures are drawn from (analysis.figtables, analysis.plots).

One row per complete run (spec fields, final measures, observables); failed and unreadable files
are counted and listed, never silently dropped. With `binning` (reduce --recompute) every
observable is computed afresh from /final instead of read from /observables. The fits are in
jamsweep.analysis.fit and jamsweep.analysis.forcefit.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep.analysis import (
    collapse,
    corrections,
    figtables,
    fit,
    forcefit,
    mechanics,
    relations,
    windows,
)
from jamsweep.analysis.results import Fits, parse_fits
from jamsweep.analysis.selection import Selection, check_not_mixed, summarise_left_out
from jamsweep.campaign.store import RUNS, StoreError, read_arrays, read_final, read_row, run_path
from jamsweep.files import write_files_atomic
from jamsweep.sim import observables
from jamsweep.sim.stops import FIRE_MAX_STEPS

TABLES = "tables"
# g_plus (docs/physics.md section 6). Its stored value uses the run's fixed fine bins, which are too
# wide once <delta> is small (the peak is unresolved, g_plus too low) and too narrow far above
# phi_c (few contacts per bin: the maximum of noisy bins is biased high); both flatten the fitted
# eta_plus. reduce therefore also computes g_plus at a bin width that is a fixed fraction of the
# contacts' spread in xi, <delta> / s (s = r_i + r_j, mean (1 + 1/rho) / 2 for 50:50 pairs):
# the same relative resolution, and so the same bias, at every delta_phi. The width is the
# recorded fine width merged by a power of two; runs whose fine width is coarser than the target
# are marked unresolved and left out of the eta_plus fit. GPLUS_RESOLUTIONS are the fractions
# tried (the first is used), so the fit's dependence on the choice is shown, not assumed.
GPLUS_RESOLUTIONS = (0.25, 0.125, 0.5)
GPLUS_FACTORS = (1, 2, 4, 8)  # fixed merges of the fine bins, for the convergence table
COLLAPSE_MAX_DELTA_PHI = 0.1  # report: P(f*) collapses for delta_phi < 1e-1

Track = Callable[[Iterable, int, str], Iterable]


def _no_track(items: Iterable, total: int, what: str) -> Iterable:
    return items


@dataclass
class Reduced:
    runs: pd.DataFrame
    samples: pd.DataFrame
    per_rho: pd.DataFrame
    fits: Fits
    failed: list[dict] = field(default_factory=list)
    unreadable: list[str] = field(default_factory=list)
    figure_tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    left_out: list[tuple[str, str]] = field(default_factory=list)  # (run_id, why), not selected


class RunArrays:
    """The per-run arrays (forces, g(xi)) of a campaign: read from each run file, or, when
    recomputed, kept from the recomputation (memory: one copy of every run's forces)."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)
        self.recomputed: dict[str, dict] = {}

    def __call__(self, run_id: str) -> dict:
        if run_id in self.recomputed:
            return self.recomputed[run_id]
        return read_arrays(run_path(self.directory, run_id))

    def final(self, run_id: str) -> dict:
        return read_final(run_path(self.directory, run_id))


def g_plus_columns(arrays: dict, row: dict) -> dict:
    """g_plus at fixed merges of the fine bins, and at the resolution-matched widths."""
    out = {f"g_plus_w{k}": float("nan") for k in GPLUS_FACTORS}
    for kappa in GPLUS_RESOLUTIONS:
        out[f"g_plus_r{kappa:g}"] = float("nan")
    out |= {"g_plus_bin": float("nan"), "g_plus_resolved": 0}
    if "gxi/edges" not in arrays:
        return out
    e, g = arrays["gxi/edges"], arrays["gxi/values"]
    out |= {f"g_plus_w{k}": observables.g_plus_merged(e, g, k) for k in GPLUS_FACTORS}
    fine = float(np.diff(e)[np.flatnonzero(e[1:] <= 1.0 + 1e-12)[-1]])
    spread = row.get("mean_overlap", 0.0) / (0.5 * (1.0 + 1.0 / row["rho"]))
    for kappa in GPLUS_RESOLUTIONS:
        target = kappa * spread
        factor = 2 ** int(np.floor(np.log2(target / fine))) if target >= fine else 1
        out[f"g_plus_r{kappa:g}"] = observables.g_plus_merged(e, g, factor)
        if kappa == GPLUS_RESOLUTIONS[0]:
            out["g_plus_bin"] = factor * fine
            out["g_plus_resolved"] = int(target >= fine)
    return out


def collect(
    directory: Path,
    binning: observables.GxiBinning | None = None,
    track: Track = _no_track,
    selection: Selection | None = None,
) -> tuple[pd.DataFrame, list[dict], list[str], RunArrays, list[tuple[str, str]]]:
    """(complete runs, failed runs, unreadable files, their arrays, (run id, why) of the runs
    the selection leaves out) of DIR/runs/*.h5."""
    rows, failed, unreadable, left_out = [], [], [], []
    selection = selection or Selection()
    arrays = RunArrays(directory)
    paths = sorted((Path(directory) / RUNS).glob("*.h5"))
    verb = "recomputing observables" if binning else "reading runs"
    for path in track(paths, len(paths), verb):
        try:
            row = read_row(path)
            if why := selection.reason_left_out(row) or _not_balanced(row):
                left_out.append((row["run_id"], why))
                continue
            if row.get("status") != "complete":
                failed.append(row)
                continue
            if binning is not None:
                st = read_final(path)
                scalars, arr = observables.compute(
                    st["positions"], st["diameters"], st["box_length"], st["k_n"], binning
                )
                row |= scalars
                arrays.recomputed[row["run_id"]] = arr
            else:
                arr = read_arrays(path)
        except (StoreError, OSError, KeyError) as err:
            unreadable.append(str(err) if isinstance(err, StoreError) else f"{path}: {err}")
            continue
        rows.append(row | g_plus_columns(arr, row) | mechanics.columns(directory, row))
    return pd.DataFrame(rows), failed, unreadable, arrays, left_out


def _not_balanced(row: dict) -> str:
    """Why a quasistatic state is not a static state ('' if it is): FIRE stopped at its step
    cap before the forces balanced (seen at N = 16384 and delta_phi = 1e-6)."""
    capped = row.get("protocol") == "quasistatic" and row.get("stop_reason") == FIRE_MAX_STEPS
    return "stopped at the FIRE step cap (forces not balanced)" if capped else ""


def reduce(
    directory: Path | str,
    binning: observables.GxiBinning | None = None,
    track: Track = _no_track,
    selection: Selection | None = None,
) -> Reduced:
    """The runs of a campaign directory reduced into tables and fits, as `jamsweep reduce`
    writes and prints them (docs/reduce.md).

    Parameters
    ----------
    directory
        The campaign's output directory (holding `runs/`).
    binning
        Recompute the observables from each run's final state with these g(xi) bins instead
        of reading the stored ones.
    track
        Called with each run as it is read (a progress bar).
    selection
        Which runs to take (a config's runs, `--where` filters); all by default. Runs that mix
        protocols or results versions are refused unless the selection allows it.

    Returns
    -------
    Reduced
        `.runs` (one row per run), `.samples` (phi_c per sample), `.per_rho`, `.fits` (what
        `fits.json` holds), and the failed, unreadable and left-out runs.

    Examples
    --------
    >>> import jamsweep
    >>> red = jamsweep.reduce("results/demo")  # after `make demo`
    >>> list(red.samples.columns[:5])
    ['rho', 'seed', 'n_particles', 'n_runs', 'method']
    >>> red.fits.phi_c_method.split(":")[0]
    'z_jump'
    """
    directory = Path(directory)
    selection = selection or Selection()
    runs, failed, unreadable, arrays, left_out = collect(directory, binning, track, selection)
    if runs.empty or "jammed" not in runs:
        why = f" ({'; '.join(summarise_left_out(left_out))} left out)" if left_out else ""
        raise StoreError(f"{directory}: no complete runs with observables to reduce{why}")
    quasistatic = _one_kind(directory, runs)
    warnings = check_not_mixed(directory, runs, selection)
    if quasistatic:  # each state against its own sample's phi_J
        samples = fit.phi_j_per_sample(runs)
    else:
        samples = fit.phi_c_per_sample(runs)
        runs = fit.add_delta_phi(runs, samples)
    runs = runs.assign(delta_z_iso=fit.isostatic_excess(runs))
    window = fit.scaling_window(runs)  # one rule for every protocol
    states = windows.jammed_states(runs)
    matched_states = _matched_g_plus(states)  # eta_plus uses g_plus at the matched bin width
    matched = matched_states.loc[window.index]
    per_rho = fit.phi_c_per_rho(samples)
    forces = _collapsed_forces(arrays, runs)
    force_fits, pooled = _force_fits(forces, runs)
    coefficients = _force_coefficients(forces, runs, force_fits)
    fits = {
        "phi_c": _phi_c_by_rho(per_rho),
        "phi_c_method": (
            "quasistatic: each sample's phi_J (p -> 0 of its jammed minima under affine "
            "decompression); stderr = bracket / sqrt(12)"
            if quasistatic
            else "z_jump: midpoint of the bracket between the highest unjammed and the "
            "lowest jammed phi of each sample; stderr = bracket / sqrt(12)"
        ),
        "weighted_sum": fit.weighted_sum(per_rho),
        **fit.power_laws(matched),
        "g_plus_convergence": _g_plus_convergence(window),
        "delta_g": fit.delta_g_below(runs),
        "force_fit": force_fits,
        "force_coefficients": _coefficient_scalings(coefficients, force_fits),
        "scaling_window": (
            f"jammed {'states' if quasistatic else 'runs'} with 0 < delta_phi <= "
            f"{fit.MAX_DELTA_PHI:g} and p N^2 / k_n > {fit.MIN_PN2:g} (every protocol); "
            "log-log least squares, exponent shared by all rho, amplitude per rho; "
            "stderr from 200 bootstrap resamplings of samples within each rho; eta_plus from "
            f"g_plus at bin width {GPLUS_RESOLUTIONS[0]:g} <delta>/s, resolved runs only"
        ),
        "window_scan": windows.scan(matched_states),
        "local_exponents": windows.local_exponents(matched_states),
        "corrections": corrections.corrections(window, matched, coefficients),
        "observables": "recomputed from /final" if binning else "as stored in /observables",
        "counts": {
            "complete": len(runs),
            "failed": len(failed),
            "unreadable": len(unreadable),
            "left_out": len(left_out),
        },
        "selection": selection.describe() | {"left_out": summarise_left_out(left_out)},
        "warnings": warnings,
        "mechanics": mechanics.fits(runs, states),
    }
    if runs["n_particles"].nunique() > 1:  # N is an axis: the pooled fits, and these per N
        fits["per_n"] = per_n_fits(samples, matched)
    tables = figtables.build(runs, per_rho, arrays, pooled) | {"force_coefficients": coefficients}
    if fits["mechanics"]["n_with"]:
        tables["mechanics_collapse"] = mechanics.collapse_table(runs)
        tables["mechanics_dos"] = mechanics.dos_table(directory, runs)
    if quasistatic:  # each state against its own phi_J: the finite-size collapse
        tables["collapse"] = collapse.collapse_table(runs)
        fits["collapse"] = collapse.crossover(tables["collapse"])
    typed = parse_fits(fits, f"{directory}: the reduction's fits")  # a builder's slip fails here
    typed.relations = relations.relations(typed)
    return Reduced(runs, samples, per_rho, typed, failed, unreadable, tables, left_out)


def _phi_c_by_rho(per_rho: pd.DataFrame) -> dict:
    """fits.json's phi_c: a fit.phi_c_per_rho table keyed by rho."""
    return {
        f"{r.rho:g}": {"value": r.phi_c, "stderr": r.stderr, "n_samples": int(r.n_samples)}
        for r in per_rho.itertuples()
    }


def per_n_fits(samples: pd.DataFrame, matched: pd.DataFrame) -> dict:
    """Per N (a campaign with N as a grid axis): phi_c (or phi_J) per rho and the power laws
    over that N's runs in the window, as the pooled fits make them."""
    out = {}
    for n, g in samples.groupby("n_particles"):
        rows = matched[matched["n_particles"] == n]
        out[str(int(n))] = {
            "phi_c": _phi_c_by_rho(fit.phi_c_per_rho(g)),
            **(fit.power_laws(rows) if len(rows) else {"exponents": {}, "n_runs": 0}),
        }
    return out


def _matched_g_plus(runs: pd.DataFrame) -> pd.DataFrame:
    """g_plus at the resolution-matched bin width, NaN where that width is not resolved."""
    resolved = runs["g_plus_resolved"] == 1
    return runs.assign(g_plus=runs[f"g_plus_r{GPLUS_RESOLUTIONS[0]:g}"].where(resolved))


def _one_kind(directory: Path, runs: pd.DataFrame) -> bool:
    """True for a directory of quasistatic states. Their delta_phi is against each sample's own
    phi_J, the other protocols' against a z-jump phi_c: one fit must never mix the two."""
    kinds = runs["protocol"].fillna("independent")
    quasistatic = kinds == "quasistatic"
    if quasistatic.any() and not quasistatic.all():
        others = ", ".join(sorted(set(kinds[~quasistatic])))
        raise StoreError(
            f"{directory}: {int(quasistatic.sum())} quasistatic states and "
            f"{int((~quasistatic).sum())} runs of protocol {others} in one directory: "
            "reduce them apart (--where protocol=quasistatic, or --config CONFIG)"
        )
    return bool(quasistatic.all())


def _g_plus_convergence(window: pd.DataFrame) -> dict:
    """eta_plus against the bin width: fixed merges of the recorded fine bins (every run), and
    resolution-matched widths (resolved runs)."""

    def eta(column, rows):
        res = fit.power_laws(rows.assign(g_plus=rows[column]), laws=_ETA_ONLY)
        return res["exponents"].get("eta_plus")

    resolved = window[window["g_plus_resolved"] == 1]
    fixed = {f"{k}x fine width": eta(f"g_plus_w{k}", window) for k in GPLUS_FACTORS}
    matched = {f"{r:g} <delta>/s": eta(f"g_plus_r{r:g}", resolved) for r in GPLUS_RESOLUTIONS}
    return {
        "n_window": int(len(window)),
        "n_resolved": int(len(resolved)),
        "eta_plus_fixed_bins": {k: v for k, v in fixed.items() if v},
        "eta_plus_matched_bins": {k: v for k, v in matched.items() if v},
    }


_ETA_ONLY = {"g_plus": fit.POWER_LAWS["g_plus"]}


def _collapsed(runs: pd.DataFrame) -> pd.DataFrame:
    """Jammed runs in the P(f*) collapse range 0 < delta_phi < 0.1."""
    return runs[
        (runs["jammed"] == 1)
        & (runs["delta_phi"] > 0)
        & (runs["delta_phi"] < COLLAPSE_MAX_DELTA_PHI)
    ]


def _collapsed_forces(arrays: RunArrays, runs: pd.DataFrame) -> dict[str, np.ndarray]:
    """run_id -> network forces of every collapsed run, each file read once."""
    return {r: arrays(r).get("forces", np.empty(0)) for r in _collapsed(runs)["run_id"]}


def _force_fits(
    forces: dict[str, np.ndarray], runs: pd.DataFrame
) -> tuple[dict, dict[str, np.ndarray]]:
    """Eq. 15 per rho over the collapsed runs, f* = f / <f> of each run, pooled; and the
    pooled f* per rho (for the figures)."""
    out, pooled_by_rho = {}, {}
    for rho, g in _collapsed(runs).groupby("rho"):
        pooled = []
        for run_id in g["run_id"]:
            f = forces[run_id]
            if f.size:
                pooled.append(f / f.mean())
        if not pooled:
            continue
        key = f"{rho:g}"
        pooled_by_rho[key] = np.concatenate(pooled)
        try:
            out[key] = forcefit.force_fit(pooled_by_rho[key]) | {"n_runs": len(pooled)}
        except RuntimeError as err:  # curve_fit did not converge: say so, keep the rest
            out[key] = {"note": f"fit failed: {err}"}
    return out, pooled_by_rho


def _force_coefficients(
    forces_of: dict[str, np.ndarray], runs: pd.DataFrame, force_fits: dict
) -> pd.DataFrame:
    """Eq. 16 per collapsed run, one row each (NaN where a fit did not converge): b0 from the
    free fit; B0, B1, b1, b2 from the fit with b0 held at the pooled a0 of the run's rho."""
    rows = []
    for r in _collapsed(runs).itertuples():
        forces = forces_of[r.run_id]
        pooled = force_fits.get(f"{r.rho:g}", {})
        start = [pooled[k]["value"] for k in forcefit.PARAMS] if "A0" in pooled else None
        free = forcefit.unscaled_coefficients(forces, start=start) or {}
        held = {}
        if start is not None:
            held = forcefit.unscaled_coefficients(forces, a0=start[2], start=start) or {}
        row = dict(run_id=r.run_id, rho=r.rho, seed=r.seed, n_particles=r.n_particles)
        row |= dict(delta_phi=r.delta_phi, b0=free.get("b0", np.nan))
        row |= {k: held.get(k, np.nan) for k in ("B0", "B1", "b1", "b2", "mean_force")}
        rows.append(row)
    return pd.DataFrame(rows)


def _coefficient_scalings(coefficients: pd.DataFrame, force_fits: dict) -> dict:
    """Eqs. 17-21: power laws of B0, B1, b1, b2 in delta_phi (shared exponents, amplitudes per
    rho) and b0 against the pooled a0 (Eq. 19)."""
    if coefficients.empty:
        return {"note": "no jammed runs with 0 < delta_phi < 0.1"}
    ok = coefficients.dropna(subset=["b2"])  # the fit converged (NaN elsewhere: at a bound)
    laws = {k: forcefit.COEFFICIENT_LAWS[k] for k in forcefit.SHARED_COEFFICIENTS}
    out = fit.power_laws(ok, laws=laws, report=forcefit.REPORT_COEFFICIENT_EXPONENTS)
    out["n_fitted"], out["n_failed"] = int(len(ok)), int(len(coefficients) - len(ok))
    out["note"] = (
        "B0, B1, b1, b2 with b0 held at the pooled a0 of each rho; b0 from free fits; B1's "
        "exponent per rho (Eq. 18: -(1 + a0) depends on rho); b1 > 0 only counted, so where "
        "the pooled a1 is consistent with 0 its exponent has nothing to measure"
    )
    out["B1"], out["b0"] = {}, {}
    for rho, g in coefficients.dropna(subset=["b0"]).groupby("rho"):
        key = f"{rho:g}"
        a0 = force_fits.get(key, {}).get("a0", {}).get("value", float("nan"))
        b1 = fit.power_laws(g.dropna(subset=["B1"]), laws={"B1": forcefit.COEFFICIENT_LAWS["B1"]})[
            "exponents"
        ].get("B1")
        if b1:
            out["B1"][key] = b1 | {"predicted": -(1.0 + a0), "report": None}
        out["b0"][key] = {
            "mean": float(g["b0"].mean()),
            "stderr": float(g["b0"].std(ddof=1) / math.sqrt(len(g))) if len(g) > 1 else math.nan,
            "pooled_a0": a0,
        }
    return out


def write_tables(directory: Path, red: Reduced) -> Path:
    """All tables of a reduction, replaced together (a failed write keeps the previous set),
    and none left from an earlier one."""
    out = Path(directory) / TABLES
    parquet = io.BytesIO()
    red.runs.to_parquet(parquet, index=False)
    csv = {"runs": red.runs, "samples": red.samples, "phi_c": red.per_rho} | red.figure_tables
    files = {out / f"{name}.csv": table.to_csv(index=False).encode() for name, table in csv.items()}
    files[out / "runs.parquet"] = parquet.getvalue()
    files[out / "fits.json"] = red.fits.to_json().encode()
    # tables an earlier reduction wrote and this one has not (e.g. collapse.csv) would mislead
    stale = [p for p in out.glob("*") if p.suffix in (".csv", ".parquet", ".json")]
    write_files_atomic(files, stale)
    return out
