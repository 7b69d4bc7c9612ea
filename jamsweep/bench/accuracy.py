"""`jamsweep bench accuracy`: run time against error, beside the sample-to-sample spread.

Scenes: rho x N x seed x phi, with phi = nominal phi_c(rho) + DELTA_PHI (nominal phi_c from the
weighted-sum fit of the laptop campaign, README; each sample's own phi_c scatters around it by
~5e-4 at N = 1024, so the smallest Delta phi may be unjammed for some seeds, and is reported so).
Every variant is an ordinary campaign config (the base settings plus overrides), so its runs
are ordinary run files in DIR/runs: resumable, shared between variants with equal specs.

Two references:
- `reference`: the base time step, hybrid with a 100 t_u damped phase (6x the default) and
  FIRE to max|F| < 1e-12 <f>. Same growth path as every relaxation variant, so each of those
  is also checked for landing in the reference's basin (RMS displacement, shared contacts).
- `reference dt/400`: h = t_c/400 and FIRE to 1e-12. A different h gives a different growth
  trajectory (the dynamics is chaotic), so the time-step variants are compared with it in the
  observables only, where the error is to be read against the spread between samples.

phi_c per (variant, sample) is the p -> 0 extrapolation of a straight line through p(phi) of the
jammed scenes with 0 < Delta phi <= 1e-2 (p is linear in Delta phi there, psi ~ 1).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep.analysis import fit
from jamsweep.campaign.config import parse_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.campaign.store import read_arrays, read_final, read_row, run_path
from jamsweep.files import atomic_path
from jamsweep.sim import observables
from jamsweep.sim.spec import RunSpec

LAPTOP_W = (0.1061, 0.9645)  # README: weighted-sum fit of campaigns/laptop.yaml
DELTA_PHI = (-1e-2, 1e-3, 3e-3, 1e-2, 5e-2)
BASE = {"relax": {"method": "hybrid"}}  # the settings under test: the demo's and laptop's
# l_u: two FIRE-converged copies of one minimum agree to ~1e-9; a different minimum is 1e-4 to
# 1e-2 away. An unconverged state (damped to a K_p threshold) sits ~1e-4 from its minimum, so
# it counts as "same minimum" only once converged; its median RMS is shown beside.
SAME_MINIMUM_RMS = 1e-6


def nominal_phi_c(rho: float) -> float:
    return float(LAPTOP_W[0] * fit.phi_1(rho) + LAPTOP_W[1] * fit.PHI_2)


@dataclass(frozen=True)
class Variant:
    name: str
    group: str
    overrides: dict = field(default_factory=dict)
    reference: str = "reference"


REFERENCES = (
    Variant(
        "reference",
        "reference",
        {"relax": {"damped_time": 100.0, "force_tolerance": 1e-12}},
        "",
    ),
    Variant(
        "reference dt/400",
        "reference",
        {"integration": {"dt_fraction": 0.0025}, "relax": {"force_tolerance": 1e-12}},
        "",
    ),
)


def _variants() -> tuple[Variant, ...]:
    out = []
    for k in (25, 50, 100, 200):
        out.append(
            Variant(
                f"dt/{k}", "time step", {"integration": {"dt_fraction": 1 / k}}, "reference dt/400"
            )
        )
    for k in (1e-6, 1e-8, 1e-10):
        out.append(
            Variant(f"damped K<{k:g}", "damped", {"relax": {"method": "damped", "ke_threshold": k}})
        )
    for rel in (1e-4, 1e-6):  # energy-relative: K_p below a fraction of U_p per particle
        over = {"method": "damped", "ke_threshold": 1e-30, "ke_relative": rel}
        out.append(Variant(f"damped K<{rel:g} U", "damped", {"relax": over}))
    for t in (3.0, 8.0, 16.0, 48.0):
        out.append(Variant(f"hybrid {t:g} t_u", "hybrid", {"relax": {"damped_time": t}}))
    for tol in (1e-6, 1e-9, 1e-12):
        out.append(
            Variant(
                f"fire tol {tol:g}", "fire", {"relax": {"method": "fire", "force_tolerance": tol}}
            )
        )
    for dt_max in (1.0, 4.0):
        out.append(
            Variant(
                f"fire dt_max {dt_max:g}h",
                "fire",
                {"relax": {"method": "fire", "fire_dt_max": dt_max}},
            )
        )
    out.append(
        Variant("hybrid, no early stop", "early stop", {"relax": {"early_stop_unjammed": False}})
    )
    for gr in (0.01, 0.16):
        out.append(Variant(f"g_r {gr:g}", "growth rate (protocol)", {"growth": {"rate": gr}}))
    # one growth per sample to its highest scene phi (Delta phi = 5e-2), every phi a branch
    out.append(Variant("shared growth", "shared growth (protocol)", {"protocol": "shared-growth"}))
    return tuple(out)


VARIANTS = _variants()


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out.get(k, {}), v) if isinstance(v, dict) else v
    return out


@dataclass(frozen=True)
class Entry:
    variant: Variant
    spec: RunSpec
    config_yaml: str
    delta_phi: float  # nominal: phi - nominal_phi_c(rho)


def entries(
    out: Path, sizes=(1024,), rhos=(1.4, 2.4), seeds=(1, 2, 3), delta_phi=DELTA_PHI
) -> list[Entry]:
    """Every (variant, run) of the bench, references first."""
    import yaml

    result = []
    for v in REFERENCES + VARIANTS:
        for n in sizes:
            for rho in rhos:
                phis = {round(nominal_phi_c(rho) + d, 6): d for d in delta_phi}
                data = _merge(
                    _merge(BASE, v.overrides),
                    {
                        "name": f"accuracy {v.name}",
                        "output": str(out),
                        "system": {"n_particles": n},
                        "grid": {"rho": [rho], "phi": sorted(phis), "seeds": list(seeds)},
                    },
                )
                cfg = parse_config(data)
                text = yaml.safe_dump(cfg.model_dump(mode="json"), sort_keys=False)
                for spec in expand_grid(cfg):
                    result.append(Entry(v, spec, text, phis[spec.phi]))
    return result


# --- analysis ----------------------------------------------------------------------------------

ERRORS = ("z", "pressure", "mean_overlap", "max_overlap", "g_plus")


def _read(directory: Path, spec: RunSpec) -> dict | None:
    path = run_path(directory, spec.run_id)
    if not path.exists():
        return None
    row = read_row(path)
    if row.get("status") != "complete":
        return row
    from jamsweep.analysis.reduce import g_plus_columns

    row |= g_plus_columns(read_arrays(path), row)
    row["g_plus"] = row["g_plus_r0.25"]  # resolution-matched (docs/reduce.md)
    return row


def _basin(directory: Path, spec: RunSpec, ref: RunSpec) -> tuple[float, float]:
    """(RMS displacement of the reference's non-rattlers after removing the mean shift, fraction
    of the reference's contacts that are also contacts of the variant). Rattlers are left out:
    nothing holds them, so they end anywhere in their cages."""
    a, b = read_final(run_path(directory, spec.run_id)), read_final(run_path(directory, ref.run_id))
    L = a["box_length"]
    ca = observables.find_contacts(a["positions"], a["diameters"], L)
    cb = observables.find_contacts(b["positions"], b["diameters"], L)
    held = observables.remove_rattlers(cb)
    d = a["positions"][held] - b["positions"][held]
    d -= L * np.round(d / L)
    d -= d.mean(axis=0)
    rms = float(np.sqrt(np.mean(np.sum(d * d, axis=1)))) if held.any() else float("nan")
    sa, sb = set(zip(ca.i, ca.j, strict=True)), set(zip(cb.i, cb.j, strict=True))
    return rms, (len(sa & sb) / len(sb) if sb else 1.0)


def scene_table(directory: Path, items: list[Entry]) -> pd.DataFrame:
    """One row per (variant, run): cost, observables, errors against its reference."""
    by_key = {}
    rows = []
    for e in items:
        row = _read(directory, e.spec)
        if row is None:
            continue
        key = (e.spec.rho, e.spec.n_particles, e.spec.seed, e.spec.phi)
        rec = dict(
            variant=e.variant.name,
            group=e.variant.group,
            reference=e.variant.reference,
            rho=e.spec.rho,
            n_particles=e.spec.n_particles,
            seed=e.spec.seed,
            phi=e.spec.phi,
            delta_phi_nominal=e.delta_phi,
            status=row.get("status"),
            wall_seconds=row.get("wall_seconds", np.nan),
            particle_steps=row.get("steps", 0) * e.spec.n_particles,
            steps_growth=row.get("steps_growth", 0),
            jammed=row.get("jammed", np.nan),
            **{k: row.get(k, np.nan) for k in ERRORS},
            run_id=e.spec.run_id,
        )
        by_key[(e.variant.name, key)] = (rec, e.spec)
        rows.append(rec)
    _share_path_costs(rows, [e.spec for e in items])
    for rec in rows:
        key = (rec["rho"], rec["n_particles"], rec["seed"], rec["phi"])
        ref = by_key.get((rec["reference"], key))
        if ref is None:
            continue
        r, ref_spec = ref
        rec["jammed_agrees"] = int(rec["jammed"] == r["jammed"])
        rec["z_err"] = abs(rec["z"] - r["z"])
        for k in ERRORS[1:]:
            rec[f"{k}_err"] = abs(rec[k] / r[k] - 1.0) if r[k] and r[k] > 0 else np.nan
        same_path = rec["reference"] == "reference" and not rec["group"].endswith("(protocol)")
        if same_path and rec["jammed"] == 1 and r["jammed"] == 1 and rec["status"] == "complete":
            spec = by_key[(rec["variant"], key)][1]
            rec["rms_displacement"], rec["shared_contacts"] = _basin(directory, spec, ref_spec)
    return pd.DataFrame(rows)


def _share_path_costs(rows: list[dict], specs: list[RunSpec]) -> None:
    """Shared-growth branches: the path's growth is integrated once, but each branch's file
    counts its steps up to the branch point, and the first branch's wall time carries it. So
    spread both evenly over the sample's branches: particle-steps = own relaxation + the
    longest branch's growth / branches, wall = the sample's mean (its sum is kept)."""
    shared = {s.run_id for s in specs if s.shared_phi_end is not None}
    groups: dict[tuple, list[dict]] = {}
    for rec in rows:
        if rec["run_id"] in shared:
            key = (rec["variant"], rec["rho"], rec["n_particles"], rec["seed"])
            groups.setdefault(key, []).append(rec)
    for g in groups.values():
        n = g[0]["n_particles"]
        growth = max(r["steps_growth"] for r in g) * n / len(g)
        wall = float(np.mean([r["wall_seconds"] for r in g]))
        for r in g:
            r["particle_steps"] = r["particle_steps"] - r["steps_growth"] * n + growth
            r["wall_seconds"] = wall


def phi_c_by_pressure(scenes: pd.DataFrame, max_delta_phi: float = 1e-2) -> pd.DataFrame:
    """phi_c per (variant, rho, N, seed) where p(phi) of the jammed scenes with
    0 < Delta phi <= max_delta_phi extrapolates to 0 (at least 2 points)."""
    rows = []
    keep = (scenes["jammed"] == 1) & (scenes["delta_phi_nominal"] > 0)
    keep &= scenes["delta_phi_nominal"] <= max_delta_phi
    for (v, rho, n, seed), g in scenes[keep].groupby(["variant", "rho", "n_particles", "seed"]):
        if len(g) < 2:
            continue
        slope, icpt = np.polyfit(g["phi"], g["pressure"], 1)
        rows.append(dict(variant=v, rho=rho, n_particles=n, seed=seed, phi_c_p=-icpt / slope))
    return pd.DataFrame(rows, columns=["variant", "rho", "n_particles", "seed", "phi_c_p"])


def summary_table(scenes: pd.DataFrame) -> pd.DataFrame:
    """One row per variant: median cost, median errors (and the largest p error), basin
    agreement, phi_c shift against the variant's own reference; the sample-to-sample spread
    of the reference as the first row."""
    pc = phi_c_by_pressure(scenes)
    by_sample = pc.set_index(["variant", "rho", "n_particles", "seed"])["phi_c_p"]
    rows = [_spread_row(scenes, pc)]
    for name, g in scenes.groupby("variant", sort=False):
        jam = g[g["jammed"] == 1]
        row = dict(
            variant=name,
            group=g["group"].iloc[0],
            runs=len(g),
            failed=int((g["status"] != "complete").sum()),
            wall_s=float(g["wall_seconds"].median()),
            p_steps=float(g["particle_steps"].median()),
        )
        agrees = g["jammed_agrees"].dropna() if "jammed_agrees" in g else pd.Series(dtype=float)
        row["jammed_agrees"] = f"{int(agrees.sum())}/{len(agrees)}" if len(agrees) else None
        for k in ERRORS:
            col = f"{k}_err"
            row[col] = float(jam[col].median()) if col in jam and jam[col].notna().any() else np.nan
        if "pressure_err" in jam and jam["pressure_err"].notna().any():
            row["pressure_err_max"] = float(jam["pressure_err"].max())
        if "rms_displacement" in g and g["rms_displacement"].notna().any():
            rms = g["rms_displacement"].dropna()
            row["same_basin"] = f"{int((rms < SAME_MINIMUM_RMS).sum())}/{len(rms)}"
            row["rms_median"] = float(rms.median())
            row["shared_contacts"] = float(g["shared_contacts"].median())
        ref_name = g["reference"].iloc[0] or name  # a reference against itself: no shift
        mine = by_sample.xs(name, level="variant") if name in by_sample.index else None
        ref = by_sample.xs(ref_name, level="variant") if ref_name in by_sample.index else None
        shift = (mine - ref).dropna() if mine is not None and ref is not None else pd.Series()
        row["phi_c_shift"] = float(shift.mean()) if len(shift) else np.nan
        row["phi_c_shift_abs"] = float(shift.abs().median()) if len(shift) else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def _spread_row(scenes: pd.DataFrame, pc: pd.DataFrame) -> dict:
    """Median over (rho, N, phi) of the reference's standard deviation between seeds (relative
    for p, <delta>, delta_m, g_plus; absolute for z and phi_c)."""
    ref = scenes[(scenes["variant"] == "reference") & (scenes["jammed"] == 1)]
    row = dict(variant="sample-to-sample spread", group="(reference, between seeds)")
    groups = ref.groupby(["rho", "n_particles", "phi"])
    row["z_err"] = float(groups["z"].std().median())
    for k in ERRORS[1:]:
        row[f"{k}_err"] = float((groups[k].std() / groups[k].mean()).median())
    ref_pc = pc[pc["variant"] == "reference"]
    row["phi_c_shift_abs"] = float(ref_pc.groupby(["rho", "n_particles"])["phi_c_p"].std().median())
    return row


COLUMNS = [
    ("variant", "variant", "{}"),
    ("wall_s", "wall s/run", "{:.2f}"),
    ("p_steps", "particle-steps", "{:.3g}"),
    ("z_err", "|Δz|", "{:.2g}"),
    ("pressure_err", "p rel", "{:.2g}"),
    ("pressure_err_max", "p rel max", "{:.2g}"),
    ("mean_overlap_err", "⟨δ⟩ rel", "{:.2g}"),
    ("max_overlap_err", "δ_m rel", "{:.2g}"),
    ("g_plus_err", "g_+ rel", "{:.2g}"),
    ("phi_c_shift_abs", "|φ_c shift|", "{:.2g}"),
    ("same_basin", "same minimum", "{}"),
    ("rms_median", "RMS Δx", "{:.1e}"),
    ("jammed_agrees", "verdict", "{}"),
    ("failed", "failed", "{:.0f}"),
]


def markdown(summary: pd.DataFrame) -> str:
    """The summary as a Markdown table (medians over the jammed scenes)."""

    def cell(v, f):
        if v is None or (isinstance(v, float) and not np.isfinite(v)):
            return "—"
        return f.format(v)

    header = "| " + " | ".join(h for _, h, _ in COLUMNS) + " |"
    lines = [header, "|" + "|".join("---" for _ in COLUMNS) + "|"]
    for r in summary.to_dict("records"):
        lines.append("| " + " | ".join(cell(r.get(k), f) for k, _, f in COLUMNS) + " |")
    return "\n".join(lines)


def plot(summary: pd.DataFrame, path: Path) -> None:
    """Time-error plane: median wall time per run against the median p error and the phi_c
    shift, the sample-to-sample spread as a dashed line, the Pareto front drawn through."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spread = summary.iloc[0]
    rows = summary.iloc[1:]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    for ax, col, label in (
        (axes[0], "pressure_err", "median |p / p_ref - 1|"),
        (axes[1], "phi_c_shift_abs", "median |φ_c - φ_c,ref| (p → 0)"),
    ):
        ok = rows[np.isfinite(rows[col].astype(float)) & (rows[col].astype(float) > 0)]
        groups = sorted(ok["group"].unique())
        cmap = plt.get_cmap("tab10")
        for grp, g in ok.groupby("group"):
            ax.loglog(g["wall_s"], g[col], "o", color=cmap(groups.index(grp)), label=grp)
            for r in g.itertuples():
                ax.annotate(r.variant, (r.wall_s, getattr(r, col)), fontsize=6)
        front = _pareto(ok["wall_s"].to_numpy(float), ok[col].to_numpy(float))
        ax.loglog(ok["wall_s"].to_numpy()[front], ok[col].to_numpy()[front], "k-", lw=0.7)
        if np.isfinite(spread[col]):
            ax.axhline(spread[col], color="0.4", ls="--", lw=0.8, label="between samples")
        ax.set(xlabel="median wall time per run, s (one core)", ylabel=label)
        if len(ok):
            ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    plt.close(fig)


def _pareto(t: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Indices of the Pareto front (no other point both faster and more accurate), by time."""
    order = np.argsort(t)
    front, best = [], np.inf
    for i in order:
        if err[i] < best:
            front.append(i)
            best = err[i]
    return np.array(front, int)
