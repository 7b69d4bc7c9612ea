"""Command line: `jamsweep plan CONFIG`, `jamsweep run CONFIG`. Each command parses, calls one
library function, prints. Nothing imports this module."""

from __future__ import annotations

import csv
import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from jamsweep import __version__
from jamsweep.config import Config, ConfigError, load_config
from jamsweep.grid import RunSpec, expand_grid

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Size-ratio x area-fraction campaigns of 2D bidisperse DEM jamming runs.",
)

ConfigArg = Annotated[Path, typer.Argument(help="campaign config (YAML)", show_default=False)]

# Single-core particle-steps per second used for `plan`'s wall-time estimate
# (benchmarks/kernel.py measures the real number on your machine).
PLAN_RATE = 4.0e7


def _load(path: Path) -> Config:
    try:
        return load_config(path)
    except ConfigError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None


def _version(value: bool) -> None:
    if value:
        typer.echo(f"jamsweep {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True)] = False,
) -> None:
    """jamsweep: DEM jamming campaigns (see README.md)."""


@app.command()
def plan(config: ConfigArg) -> None:
    """Print the expanded grid and its cost; runs nothing."""
    cfg = _load(config)
    specs = expand_grid(cfg)
    typer.echo(f"{cfg.name}: {len(specs)} runs -> {cfg.output}")
    typer.echo(
        f"{'run_id':16}  {'rho':>5}  {'phi':>7}  {'seed':>4}  {'N':>6}  {'h':>9}  "
        f"{'growth':>7}  {'particle-steps':>14}"
    )
    total = 0
    for s in specs:
        cost = s.estimated_particle_steps()
        total += cost
        typer.echo(
            f"{s.run_id:16}  {s.rho:5.3g}  {s.phi:7.5g}  {s.seed:4d}  {s.n_particles:6d}  "
            f"{s.h:9.3e}  {s.n_growth_steps:7d}  {cost:14.3e}"
        )
    hours = total / PLAN_RATE / 3600
    typer.echo(
        f"total {total:.3e} particle-steps ~ {hours:.2f} core-hours at "
        f"{PLAN_RATE:.0e} particle-steps/s (relax.method = {cfg.relax.method})"
    )


def _run_one(spec: RunSpec) -> dict:
    from jamsweep.protocol import run_scene

    res = run_scene(spec)
    f = res.final
    n = spec.n_particles
    return dict(
        run_id=spec.run_id,
        rho=spec.rho,
        phi=spec.phi,
        seed=spec.seed,
        n_particles=n,
        status=res.status,
        stop_reason=res.stop_reason,
        message=res.message,
        steps_growth=res.steps_growth,
        steps_relax=res.steps_relax,
        steps_fire=res.steps_fire,
        wall_seconds=round(res.wall_seconds, 3),
        kinetic_energy=f.get("kinetic_energy"),
        elastic_energy=f.get("elastic_energy"),
        pressure=f.get("pressure"),
        z_all=2 * f["contacts"] / n if "contacts" in f else None,
        **{f"restitution_{p}": round(e, 6) for p, e in res.restitutions.items()},
    )


def _warm_numba_cache() -> None:
    """Compile (or load) the kernels once before workers start, so they never compile at once."""
    from jamsweep.config import parse_config
    from jamsweep.protocol import run_scene

    tiny = parse_config(
        {
            "system": {"n_particles": 8},
            "grid": {"phi": [0.5]},
            "relax": {"method": "hybrid", "max_time": 0.2, "damped_time": 0.1},
        }
    )
    run_scene(expand_grid(tiny)[0])


@app.command()
def run(
    config: ConfigArg,
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="worker processes (0 = all cores)")] = 0,
) -> None:
    """Run every point of the grid; write OUTPUT/summary.csv and print a summary."""
    from joblib import Parallel, delayed
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    cfg = _load(config)
    specs = expand_grid(cfg)
    n_jobs = jobs if jobs > 0 else (os.cpu_count() or 1)
    n_jobs = min(n_jobs, len(specs))
    os.environ["NUMBA_NUM_THREADS"] = "1"  # parallelism comes from the sweep
    _warm_numba_cache()
    rows: list[dict] = []
    columns = (
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, disable=not sys.stderr.isatty(), transient=False) as bar:
        task = bar.add_task(f"{cfg.name}", total=len(specs))
        results = Parallel(n_jobs=n_jobs, return_as="generator_unordered")(
            delayed(_run_one)(s) for s in specs
        )
        for row in results:
            rows.append(row)
            bar.advance(task)
            if not sys.stderr.isatty():
                typer.echo(
                    f"[{len(rows)}/{len(specs)}] {row['run_id']} rho={row['rho']} "
                    f"phi={row['phi']} seed={row['seed']}: {row['stop_reason']} "
                    f"({row['wall_seconds']:.1f} s)",
                    err=True,
                )
    rows.sort(key=lambda r: (r["rho"], r["seed"], r["phi"]))
    out = Path(cfg.output)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "summary.csv.tmp"
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(out / "summary.csv")
    failed = [r for r in rows if r["status"] != "complete"]
    typer.echo(
        f"{'rho':>5} {'phi':>7} {'seed':>4}  {'stop':<15} {'p':>10} {'z(all)':>7} "
        f"{'steps':>9} {'wall s':>7}"
    )
    for r in rows:
        p = "-" if r["pressure"] is None else f"{r['pressure']:.4g}"
        z = "-" if r["z_all"] is None else f"{r['z_all']:.3f}"
        typer.echo(
            f"{r['rho']:5.3g} {r['phi']:7.5g} {r['seed']:4d}  {r['stop_reason']:<15} "
            f"{p:>10} {z:>7} {r['steps_growth'] + r['steps_relax'] + r['steps_fire']:9d} "
            f"{r['wall_seconds']:7.1f}"
        )
    typer.echo(f"{len(rows) - len(failed)} complete, {len(failed)} failed -> {out / 'summary.csv'}")
    for r in failed:
        typer.echo(f"  failed {r['run_id']}: {r['message']}", err=True)
