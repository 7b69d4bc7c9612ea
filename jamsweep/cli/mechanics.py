"""`jamsweep mechanics DIR`: elastic constants, stability and vibrational modes of every complete
static run of a campaign, written beside the runs in DIR/mechanics/<run_id>.h5."""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path
from typing import Annotated

import typer

from jamsweep.cli.common import load_or_exit


def mechanics(
    directory: Annotated[Path, typer.Argument(help="campaign output directory")],
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="worker processes (0 = all cores)")] = 0,
    force: Annotated[bool, typer.Option(help="recompute existing mechanics files")] = False,
    shard_arg: Annotated[
        str | None, typer.Option("--shard", help="only the runs of shard I/N (as `run` splits)")
    ] = None,
    slurm_array: Annotated[
        bool, typer.Option(help="take the shard from SLURM_ARRAY_TASK_ID / _COUNT")
    ] = False,
    max_wall: Annotated[
        str | None, typer.Option(help="budget (e.g. 3h): finish what fits, start no more, exit 0")
    ] = None,
    full_spectrum_max_n: Annotated[
        int | None,
        typer.Option(
            min=2,
            help="every eigenvalue (D(omega), omega*) up to this many network particles, the "
            "lowest modes only above [default: 4096, sim.mechanics.modes.DENSE_LIMIT]; a full "
            "spectrum costs ~(2N)^3: 55 s at N = 4096",
        ),
    ] = None,
) -> None:
    """Compute the mechanics of every complete static run in DIR.

    Static runs are the jammed complete runs of the growth protocols and the quasistatic states.
    For each: the elastic constants after non-affine relaxation, B and the orientation-averaged G,
    the stability of the particles and of the box, the spectrum of the dynamical matrix with
    D(omega) and omega* (docs/physics.md, mechanics). Results go to DIR/mechanics/<run_id>.h5;
    the run files are only read. Existing results are skipped unless --force, so an interrupted
    invocation resumes; `jamsweep reduce DIR` then carries the numbers into its tables."""
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.campaign.mechanics import mechanics_done
    from jamsweep.campaign.runner import CAMPAIGN_FILE, plan_runs
    from jamsweep.campaign.store import StoreError, read_row, run_path
    from jamsweep.campaign.task import MechanicsTask, Status
    from jamsweep.cli.execute import execute_tasks, stop_on_signals
    from jamsweep.cli.parsing import parse_duration, select_shard, which_shard
    from jamsweep.sim.mechanics.modes import DENSE_LIMIT

    campaign = directory / CAMPAIGN_FILE
    if not campaign.exists():
        typer.echo(
            f"error: {directory}: no {CAMPAIGN_FILE} (not a jamsweep run directory)", err=True
        )
        raise typer.Exit(2)
    try:
        budget = parse_duration(max_wall) if max_wall else None
        which = which_shard(shard_arg, slurm_array)
    except ValueError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    # from here a stop signal ends the command cleanly, with its summary (before: 143)
    with stop_on_signals() as invocation:
        cfg = load_or_exit(campaign)
        specs = select_shard(expand_grid(cfg), which, typer.echo)
        try:
            complete = plan_runs(specs, directory).complete
            jammed = [
                s for s in complete if read_row(run_path(directory, s.run_id)).get("jammed") == 1
            ]
        except StoreError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(2) from None
        done = [] if force else [s for s in jammed if mechanics_done(directory, s.run_id)]
        todo = [s for s in jammed if s not in done]
        typer.echo(
            f"{cfg.name}: {len(specs)} runs, {len(complete)} complete, {len(jammed)} static "
            f"(jammed): {len(done)} with mechanics, {len(todo)} to compute "
            f"-> {directory / 'mechanics'}"
        )
        if not todo:
            return
        deadline = None if budget is None else time.time() + budget
        rows = execute_tasks(
            [MechanicsTask([s], full_spectrum_max_n or DENSE_LIMIT) for s in todo],
            directory,
            f"{cfg.name} mechanics",
            jobs,
            dict(deadline=deadline, force=force),
            invocation=invocation,
        )
        counts = Counter(r.status for r in rows)
        unstable = Counter(r.stop_reason for r in rows if r.status == Status.COMPLETE)
        typer.echo(", ".join(f"{n} {why}" for why, n in unstable.most_common()) or "none computed")
        summary = ", ".join(f"{counts[k]} {k}" for k in Status if counts[k])
        typer.echo(f"{summary} -> {directory / 'mechanics'}")
        if counts[Status.NOT_STARTED]:
            typer.echo("run the same command again to continue", err=True)
        for r in rows:
            if r.status in (Status.WRITE_ERROR, Status.ERROR):
                typer.echo(f"  {r.status} {r.run_id}: {r.stop_reason} {r.message}", err=True)
        if counts[Status.WRITE_ERROR] or counts[Status.ERROR]:
            raise typer.Exit(1)
