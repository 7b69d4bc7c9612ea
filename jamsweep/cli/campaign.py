"""`jamsweep plan`, `run` and `status`: a campaign's grid, its execution, and where it stands."""

from __future__ import annotations

import os
import time
from collections import Counter
from pathlib import Path
from typing import Annotated

import typer

from jamsweep.campaign.grid import expand_grid
from jamsweep.cli.common import PLAN_RATE, ConfigArg, load_or_exit
from jamsweep.cli.execute import echo_runs, execute_all, stop_on_signals
from jamsweep.files import write_text_atomic


def plan(config: ConfigArg) -> None:
    """List the runs a config expands to, with their cost; runs nothing."""
    cfg = load_or_exit(config)
    specs = expand_grid(cfg)
    typer.echo(f"{cfg.name}: {len(specs)} runs -> {cfg.output}")
    typer.echo(
        f"{'run_id':16}  {'rho':>5}  {'phi':>7}  {'seed':>4}  {'N':>6}  {'h':>9}  "
        f"{'growth':>7}  {'particle-steps':>14}"
    )
    from jamsweep.campaign.runner import campaign_cost

    total = campaign_cost(specs)  # a shared growth path counted once
    for s in specs:
        cost = s.estimated_particle_steps(growth=s.shared_phi_end is None)
        typer.echo(
            f"{s.run_id:16}  {s.rho:5.3g}  {s.phi:7.5g}  {s.seed:4d}  {s.n_particles:6d}  "
            f"{s.h:9.3e}  {s.n_growth_steps:7d}  {cost:14.3e}"
        )
    hours = total / PLAN_RATE / 3600
    typer.echo(
        f"total {total:.3e} particle-steps ~ {hours:.2f} core-hours at "
        f"{PLAN_RATE:.0e} particle-steps/s (relax.method = {cfg.relax.method}, "
        f"protocol = {cfg.protocol})"
    )


def run(
    config: ConfigArg,
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="worker processes (0 = all cores)")] = 0,
    force: Annotated[bool, typer.Option(help="redo complete runs too")] = False,
    rerun_failed: Annotated[bool, typer.Option(help="redo runs that failed before")] = False,
    checkpoint_every: Annotated[
        str, typer.Option(help="wall time between restart points of a run (90s, 10m, ...)")
    ] = "10m",
    max_wall: Annotated[
        str | None,
        typer.Option(
            help="budget for this invocation (e.g. 3h): finish what fits, "
            "checkpoint the rest, exit 0"
        ),
    ] = None,
    shard_arg: Annotated[
        str | None, typer.Option("--shard", help="run only shard I/N of the grid (job arrays)")
    ] = None,
    slurm_array: Annotated[
        bool, typer.Option(help="take the shard from SLURM_ARRAY_TASK_ID / _COUNT")
    ] = False,
    backend: Annotated[
        str, typer.Option(help="loky (local processes) or dask (an existing cluster)")
    ] = "loky",
    scheduler: Annotated[
        str | None, typer.Option(help="dask scheduler address, e.g. tcp://host:8786")
    ] = None,
) -> None:
    """Run every pending point of the campaign's grid, one HDF5 file per run.

    Each run is written to OUTPUT/runs/<run_id>.h5. Complete runs are skipped unless --force,
    failed ones unless --rerun-failed; a run stopped by a signal or by --max-wall resumes from
    its checkpoint when the same command is run again."""
    from jamsweep.campaign.runner import CAMPAIGN_FILE, plan_runs
    from jamsweep.campaign.store import StoreError
    from jamsweep.campaign.task import Status
    from jamsweep.cli.parsing import parse_duration, select_shard, which_shard

    if backend not in ("loky", "dask") or (backend == "dask") != (scheduler is not None):
        typer.echo("error: --backend is loky, or dask with --scheduler ADDRESS", err=True)
        raise typer.Exit(2)
    try:
        every = parse_duration(checkpoint_every)
        budget = parse_duration(max_wall) if max_wall else None
        which = which_shard(shard_arg, slurm_array)
    except ValueError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    # from here a stop signal ends the command cleanly, with its summary (before: 143)
    with stop_on_signals() as invocation:
        cfg = load_or_exit(config)
        out = Path(cfg.output)
        specs = select_shard(expand_grid(cfg), which, typer.echo)
        try:
            out.mkdir(parents=True, exist_ok=True)
            (out / "runs").mkdir(exist_ok=True)
            if not os.access(out / "runs", os.W_OK):
                raise PermissionError(f"not writable: {out / 'runs'}")
            work = plan_runs(specs, out, force=force, rerun_failed=rerun_failed)
        except (OSError, StoreError) as err:
            typer.echo(f"error: output directory {out}: {err}", err=True)
            raise typer.Exit(2) from None
        import yaml

        write_text_atomic(out / CAMPAIGN_FILE, Path(config).read_text())  # tasks may write at once
        config_yaml = yaml.safe_dump(cfg.resolved(), sort_keys=False)
        typer.echo(
            f"{cfg.name}: {len(specs)} runs: {len(work.complete)} complete, "
            f"{len(work.failed)} failed before (not redone), {len(work.todo)} to run "
            f"-> {out / 'runs'}"
        )
        for spec, why in work.unreadable:
            typer.echo(f"  redoing {spec.run_id}: {why}", err=True)
        if (note := work.version_note()) and not force:
            typer.echo(f"note: {note}", err=True)
        if not work.todo:
            return
        deadline = None if budget is None else time.time() + budget  # counted from here
        rows = execute_all(
            [(spec, config_yaml) for spec in work.todo],
            out,
            cfg.name,
            jobs,
            every=every,
            deadline=deadline,
            force=force,
            backend=backend,
            scheduler=scheduler,
            invocation=invocation,
        )
        rows.sort(key=lambda r: (r.rho, r.seed, r.phi))
        echo_runs(rows)
        counts = Counter(r.status for r in rows)
        shown = list(Status)
        summary = ", ".join(f"{counts[k]} {k}" for k in shown if counts[k] or k.written)
        typer.echo(f"{summary} -> {out / 'runs'}")
        if counts[Status.CHECKPOINTED] or counts[Status.NOT_STARTED]:
            typer.echo("run the same command again to continue", err=True)
        for r in rows:
            if r.status == Status.FAILED:
                why = (r.message or r.stop_reason).splitlines()[0]
                typer.echo(f"  failed {r.run_id}: {why}", err=True)
        for r in rows:
            if r.status in (Status.WRITE_ERROR, Status.ERROR):
                typer.echo(f"  {r.status} {r.run_id}: {r.stop_reason} {r.message}", err=True)
        if counts[Status.WRITE_ERROR] or counts[Status.ERROR]:
            raise typer.Exit(1)


def status(directory: Annotated[Path, typer.Argument(help="campaign output directory")]) -> None:
    """Show where a campaign stands: runs complete, failed, checkpointed and pending.

    Counts are given per rho, with the failures and the remaining cost. Only the files'
    attributes are read, so it is quick on a large campaign."""
    from jamsweep.campaign.runner import CAMPAIGN_FILE, campaign_cost, plan_runs
    from jamsweep.campaign.store import StoreError, read_info, run_path
    from jamsweep.sim.checkpoint import checkpoint_path

    campaign = directory / CAMPAIGN_FILE
    if not campaign.exists():
        typer.echo(
            f"error: {directory}: no {CAMPAIGN_FILE} (not a jamsweep run directory)", err=True
        )
        raise typer.Exit(2)
    cfg = load_or_exit(campaign)
    specs = expand_grid(cfg)
    try:
        work = plan_runs(specs, directory)
    except StoreError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    state = {s.run_id: "complete" for s in work.complete}
    state |= {s.run_id: "failed" for s in work.failed}
    for s in work.todo:
        resumable = checkpoint_path(directory, s.run_id).exists()
        state[s.run_id] = "checkpointed" if resumable else "pending"
    groups = ("complete", "failed", "checkpointed", "pending")
    counts = Counter(state.values())
    remaining = campaign_cost(work.todo)
    typer.echo(f"{cfg.name}: {len(specs)} runs: " + ", ".join(f"{counts[g]} {g}" for g in groups))
    for rho in sorted({s.rho for s in specs}):
        c = Counter(state[s.run_id] for s in specs if s.rho == rho)
        typer.echo(f"  rho = {rho:g}: " + ", ".join(f"{c[g]} {g}" for g in groups))
    total = campaign_cost(specs)
    typer.echo(f"total: {total:.3e} particle-steps ~ {total / PLAN_RATE / 3600:.2f} core-hours")
    typer.echo(
        f"remaining: {remaining:.3e} particle-steps ~ {remaining / PLAN_RATE / 3600:.2f} "
        f"core-hours at {PLAN_RATE:.0e} particle-steps/s (an estimate, see plan)"
    )
    for s in work.failed:
        info = read_info(run_path(directory, s.run_id))
        why = info.message.splitlines()[0] if info.message else ""
        typer.echo(
            f"  failed {s.run_id} rho={s.rho:g} phi={s.phi:g} seed={s.seed}: "
            f"{info.stop_reason} {why}"
        )
    for spec, why in work.unreadable:
        typer.echo(f"  unreadable {spec.run_id}: {why}")
    if note := work.version_note():
        typer.echo(note)
