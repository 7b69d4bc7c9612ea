"""`jamsweep submit`: a SLURM job array over a campaign, each task one shard of the grid."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from jamsweep.campaign.grid import expand_grid
from jamsweep.cli.common import PLAN_RATE, ConfigArg, load_or_exit
from jamsweep.files import write_text_atomic


def _makespan(costs: list[int], cpus: int) -> int:
    """Longest-first onto the least-loaded CPU: the wall time of one array task, in cost units."""
    loads = [0] * cpus
    for c in sorted(costs, reverse=True):
        loads[loads.index(min(loads))] += c
    return max(loads)


def submit(
    config: ConfigArg,
    tasks: Annotated[int, typer.Option(help="array tasks (0: runs / cpus, at most 100)")] = 0,
    concurrency: Annotated[int, typer.Option(help="tasks running at once (0: no cap)")] = 0,
    time_limit: Annotated[
        str | None, typer.Option("--time", help="per task, e.g. 4h (default: from plan's cost)")
    ] = None,
    mem_mb: Annotated[int, typer.Option("--mem", help="MB per task (0: from N)")] = 0,
    cpus: Annotated[int, typer.Option(help="CPUs (joblib workers) per task")] = 1,
    partition: Annotated[str | None, typer.Option(help="SLURM partition")] = None,
    account: Annotated[str | None, typer.Option(help="SLURM account")] = None,
    now: Annotated[bool, typer.Option(help="call sbatch on the script")] = False,
) -> None:
    """Write a SLURM job array that runs the campaign on a cluster; --now submits it.

    The script is OUTPUT/submit.sbatch; each array task runs one shard of the grid and
    checkpoints before its time limit, so resubmitting continues the campaign."""
    import re
    import shlex
    import shutil
    import subprocess
    from importlib.resources import files

    from jamsweep.campaign import runner
    from jamsweep.campaign.task import make_tasks
    from jamsweep.cli.parsing import parse_duration

    cfg = load_or_exit(config)
    if not re.fullmatch(r"[A-Za-z0-9._-]+", cfg.name):
        typer.echo(
            f"error: {config}: name {cfg.name!r}: use letters, digits, . _ - for a job", err=True
        )
        raise typer.Exit(2)
    specs = expand_grid(cfg)
    workdir = Path.cwd()
    out = (workdir / cfg.output).resolve()
    n_tasks = min(tasks or min(-(-len(specs) // cpus), 100), len(specs))
    worst = max(
        _makespan([t.cost() for t in make_tasks(part)], cpus)
        for part in runner.shards(specs, n_tasks)
    )
    try:  # default: twice the estimate at PLAN_RATE per core, plus 10 minutes
        seconds = parse_duration(time_limit) if time_limit else 2 * worst / PLAN_RATE + 600
    except ValueError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    seconds = int(max(seconds, 120))
    max_wall = max(60, seconds - min(600, seconds // 10))  # checkpoint before SLURM's kill
    mem = mem_mb or int(cpus * (400 + 0.004 * max(cfg.n_values())))
    extra = "\n".join(
        f"#SBATCH --{k}={shlex.quote(v)}"
        for k, v in (("partition", partition), ("account", account))
        if v
    )
    (out / "logs").mkdir(parents=True, exist_ok=True)
    snapshot = out / "submitted.yaml"
    write_text_atomic(snapshot, Path(config).read_text())
    text = (
        files("jamsweep.campaign")
        .joinpath("templates/array.sbatch")
        .read_text()
        .format(
            name=cfg.name,
            n_runs=len(specs),
            n_tasks=n_tasks,
            job_name=f"jamsweep-{cfg.name}",
            last_task=n_tasks - 1,
            throttle=f"%{concurrency}" if concurrency else "",
            time=f"{seconds // 3600:d}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}",
            mem_mb=mem,
            cpus=cpus,
            workdir=str(workdir),
            log_dir=str(out / "logs").replace("%", "%%"),
            extra=extra,
            python=shlex.quote(sys.executable),
            config=shlex.quote(str(snapshot)),
            max_wall=max_wall,
        )
    )
    script = out / "submit.sbatch"
    write_text_atomic(script, text)
    typer.echo(
        f"wrote {script}: {n_tasks} tasks for {len(specs)} runs, --time {seconds} s, --mem {mem} MB"
    )
    if now:
        if shutil.which("sbatch") is None:
            typer.echo("error: sbatch not found (is SLURM installed here?)", err=True)
            raise typer.Exit(2)
        res = subprocess.run(
            ["sbatch", "--parsable", str(script)], capture_output=True, text=True, cwd=workdir
        )
        if res.returncode != 0:
            typer.echo(f"error: sbatch failed: {res.stderr.strip()}", err=True)
            raise typer.Exit(res.returncode or 1)
        typer.echo(f"submitted job {res.stdout.strip()}")
