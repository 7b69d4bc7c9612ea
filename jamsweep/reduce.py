"""Campaign directory -> tidy tables -> fits: DIR/tables/runs.{csv,parquet}, DIR/tables/fits.json.

One row per complete run (spec fields, final measures, observables); failed and unreadable files
are counted and listed, never silently dropped. The fits are in jamsweep.fit.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep import fit
from jamsweep.files import write_text_atomic
from jamsweep.store import RUNS, StoreError, read_forces, read_row, run_path

TABLES = "tables"


@dataclass
class Reduced:
    runs: pd.DataFrame
    samples: pd.DataFrame
    per_rho: pd.DataFrame
    fits: dict
    failed: list[dict] = field(default_factory=list)
    unreadable: list[str] = field(default_factory=list)


def collect(directory: Path) -> tuple[pd.DataFrame, list[dict], list[str]]:
    """(complete runs, failed runs, unreadable files) of DIR/runs/*.h5."""
    rows, failed, unreadable = [], [], []
    for path in sorted((Path(directory) / RUNS).glob("*.h5")):
        try:
            row = read_row(path)
        except StoreError as err:
            unreadable.append(str(err))
            continue
        (rows if row.get("status") == "complete" else failed).append(row)
    return pd.DataFrame(rows), failed, unreadable


def reduce(directory: Path) -> Reduced:
    runs, failed, unreadable = collect(directory)
    if runs.empty or "jammed" not in runs:
        raise StoreError(f"{directory}: no complete runs with observables to reduce")
    samples = fit.phi_c_per_sample(runs)
    runs = fit.add_delta_phi(runs, samples)
    per_rho = fit.phi_c_per_rho(samples)
    fits = {
        "phi_c": {
            f"{r.rho:g}": {"value": r.phi_c, "stderr": r.stderr, "n_samples": int(r.n_samples)}
            for r in per_rho.itertuples()
        },
        "phi_c_method": "z_jump: midpoint of the bracket between the highest unjammed and the "
        "lowest jammed phi of each sample; stderr = bracket / sqrt(12)",
        "weighted_sum": fit.weighted_sum(per_rho),
        **fit.power_laws(fit.scaling_window(runs)),
        "delta_g": fit.delta_g_below(runs),
        "force_fit": _force_fits(directory, runs),
        "scaling_window": "jammed runs with 0 < delta_phi <= 0.1 and p N^2 / k_n > 10; "
        "log-log least squares, exponent shared by all rho, amplitude per rho; "
        "stderr from 200 bootstrap resamplings of samples within each rho",
        "counts": {"complete": len(runs), "failed": len(failed), "unreadable": len(unreadable)},
    }
    return Reduced(runs, samples, per_rho, fits, failed, unreadable)


def _force_fits(directory: Path, runs: pd.DataFrame, max_delta_phi: float = 0.1) -> dict:
    """Eq. 15 per rho over the collapsed runs (jammed, 0 < delta_phi < 0.1): f* = f / <f> of
    each run, pooled."""
    out = {}
    sel = runs[
        (runs["jammed"] == 1) & (runs["delta_phi"] > 0) & (runs["delta_phi"] < max_delta_phi)
    ]
    for rho, g in sel.groupby("rho"):
        pooled = []
        for run_id in g["run_id"]:
            f = read_forces(run_path(directory, run_id))
            if f.size:
                pooled.append(f / f.mean())
        if pooled:
            try:
                out[f"{rho:g}"] = fit.force_fit(np.concatenate(pooled)) | {"n_runs": len(pooled)}
            except RuntimeError as err:  # curve_fit did not converge: say so, keep the rest
                out[f"{rho:g}"] = {"note": f"fit failed: {err}"}
    return out


def _clean(obj):
    """JSON without NaN (null instead)."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_tables(directory: Path, red: Reduced) -> Path:
    out = Path(directory) / TABLES
    out.mkdir(exist_ok=True)
    write_text_atomic(out / "runs.csv", red.runs.to_csv(index=False))
    red.runs.to_parquet(out / "runs.parquet", index=False)
    write_text_atomic(out / "samples.csv", red.samples.to_csv(index=False))
    write_text_atomic(out / "fits.json", json.dumps(_clean(red.fits), indent=1))
    return out
