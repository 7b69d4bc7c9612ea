"""`jamsweep bisect`: phi_c of every sample by bisection on its shared growth path."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Annotated

import typer

from jamsweep.campaign.grid import expand_grid
from jamsweep.cli.common import ConfigArg, load_or_exit
from jamsweep.cli.execute import warm_numba_cache
from jamsweep.files import write_text_atomic


def bisect(
    config: ConfigArg,
    resolution: Annotated[float, typer.Option(help="stop when the bracket is this narrow")] = 1e-4,
    lo: Annotated[
        float | None, typer.Option(help="unjammed end (default: lowest grid phi)")
    ] = None,
    hi: Annotated[float | None, typer.Option(help="jammed end (default: highest grid phi)")] = None,
    phi_end: Annotated[
        float | None, typer.Option(help="where the shared growth path ends (default: hi)")
    ] = None,
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="worker processes (0 = all)")] = 0,
) -> None:
    """Find the jamming point phi_c of every sample by bisection on its growth path.

    Each sample (N, rho, seed) grows once; runs branch off its growth at trial phi and relax with
    the config's settings until the jammed/unjammed bracket is narrower than --resolution.
    Writes OUTPUT/bisect.csv and OUTPUT/bisect-evaluations.csv. Each sample's result is also
    kept in OUTPUT/bisect-samples/ as soon as it is found, so a killed bisection, run again,
    redoes only the samples it had not finished."""
    import numpy as np
    import pandas as pd
    from joblib import Parallel, delayed

    cfg = load_or_exit(config)
    phis = cfg.grid.phi_values()
    lo = min(phis) if lo is None else lo
    hi = max(phis) if hi is None else hi
    if not (0 < lo < hi < 1) or resolution <= 0 or (phi_end is not None and not hi <= phi_end < 1):
        typer.echo("error: need 0 < lo < hi <= phi_end < 1 and resolution > 0", err=True)
        raise typer.Exit(2)
    samples = {(s.n_particles, s.rho, s.seed): s for s in expand_grid(cfg)}
    os.environ["NUMBA_NUM_THREADS"] = "1"
    warm_numba_cache()
    n_jobs = jobs if jobs > 0 else (os.cpu_count() or 1)
    typer.echo(f"{cfg.name}: bisecting {len(samples)} samples in [{lo}, {hi}] to {resolution:g}")
    out = Path(cfg.output)
    kept = out / "bisect-samples"
    files = {k: kept / sample_file_name(s, lo, hi, resolution, phi_end) for k, s in samples.items()}
    found = {k: row for k, f in files.items() if (row := _read_kept(f)) is not None}
    if found:
        typer.echo(f"  {len(found)} samples found before, in {kept}: kept")
    pending = [k for k in samples if k not in found]
    kept.mkdir(parents=True, exist_ok=True)
    n_jobs = max(1, min(n_jobs, len(pending)))
    done = Parallel(n_jobs=n_jobs)(
        delayed(bisect_and_keep)(samples[k], lo, hi, resolution, phi_end, files[k]) for k in pending
    )
    found |= dict(zip(pending, done, strict=True))
    rows = [{c: v for c, v in found[k].items() if c != "evaluations_table"} for k in samples]
    table = pd.DataFrame(rows).sort_values(["n_particles", "rho", "seed"])
    evals = pd.DataFrame(
        [
            dict(n_particles=k[0], rho=k[1], seed=k[2], **e)
            for k in samples
            for e in found[k]["evaluations_table"]
        ]
    )
    write_text_atomic(out / "bisect.csv", table.to_csv(index=False))
    write_text_atomic(out / "bisect-evaluations.csv", evals.to_csv(index=False))
    several_n = table["n_particles"].nunique() > 1
    n_head = f"{'N':>6} " if several_n else ""
    typer.echo(
        f"{n_head}{'rho':>5} {'seed':>5} {'phi_c':>10} {'+-':>8} {'evals':>5} {'wall s':>7}  note"
    )
    for r in table.itertuples():
        typer.echo(
            (f"{r.n_particles:6d} " if several_n else "")
            + f"{r.rho:5.3g} {r.seed:5d} {r.phi_c:10.6f} {r.stderr:8.1e} {r.evaluations:5d} "
            f"{r.wall_seconds:7.1f}  {r.note}"
        )
    for (n, rho), g in table.dropna(subset=["phi_c"]).groupby(["n_particles", "rho"]):
        sem = g["phi_c"].std(ddof=1) / np.sqrt(len(g)) if len(g) > 1 else float("nan")
        typer.echo(
            (f"N = {n}, " if several_n else "")
            + f"rho = {rho:g}: phi_c = {g['phi_c'].mean():.5f} +- {sem:.5f} ({len(g)} samples)"
        )
    typer.echo(f"-> {out / 'bisect.csv'}")


def sample_file_name(sample, lo: float, hi: float, resolution: float, phi_end: float | None) -> str:
    """Where one sample's bisection is kept: named by everything that decides it (the sample's
    parameters without its grid phi, the bracket, the resolution, the path's end, the results
    version), so a changed setting never reuses it."""
    from jamsweep._version import RESULTS_VERSION

    ident = {k: v for k, v in sample.identity().items() if k != "phi"}
    key = [ident, lo, hi, resolution, phi_end, RESULTS_VERSION]
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    return f"N-{sample.n_particles}-rho-{sample.rho:g}-seed-{sample.seed}-{digest}.json"


def _read_kept(path: Path) -> dict | None:
    """A kept sample, or None if it is missing or unreadable (then it is bisected again)."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def bisect_and_keep(sample, lo, hi, resolution, phi_end, path: Path) -> dict:
    """One sample's bisection (in a worker), written atomically to `path` as soon as found."""
    from jamsweep.sim import shared

    b = shared.bisect(sample, lo, hi, resolution, phi_end)
    row = dict(
        rho=b.rho,
        seed=b.seed,
        n_particles=b.n_particles,
        phi_c=b.phi_c,
        phi_lo=b.phi_lo,
        phi_hi=b.phi_hi,
        stderr=b.stderr,
        evaluations=len(b.evaluations),
        wall_seconds=b.wall_seconds,
        note=b.note,
        evaluations_table=b.evaluations,
    )
    write_text_atomic(path, json.dumps(row, indent=1))
    return row
