"""Command line: `jamsweep plan CONFIG`, `jamsweep run CONFIG`. Each command parses, calls one
library function, prints. Nothing imports this module."""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Annotated

import typer

from jamsweep import __version__
from jamsweep.config import Config, ConfigError, load_config
from jamsweep.files import write_text_atomic
from jamsweep.grid import expand_grid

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
    from jamsweep.runner import campaign_cost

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


def _loky_workers() -> list[int]:
    """Pids of this process's loky worker processes (its children running loky's popen), from
    /proc; empty where there is none (not Linux, or no workers)."""
    me, pids = os.getpid(), []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            if ppid == me and b"popen_loky_posix" in (d / "cmdline").read_bytes():
                pids.append(int(d.name))
        except (OSError, ValueError, IndexError):  # gone meanwhile, or not ours to read
            continue
    return pids


@contextlib.contextmanager
def _stop_on_signals():
    """SIGTERM / SIGINT / SIGUSR1 to this process: let the runs checkpoint at their next chunk
    end, start no new ones, and print the summary. A second SIGINT aborts at once. The signal
    is passed on to the loky workers: SLURM and Ctrl-C signal the whole process group, but
    `kill PID` and `timeout` signal only this process."""
    import signal

    from jamsweep.checkpoint import STOP, STOP_SIGNALS

    def handler(signum, frame):
        if STOP["requested"] and signum == signal.SIGINT:
            raise KeyboardInterrupt
        if not STOP["requested"]:
            for pid in _loky_workers():  # a second copy is harmless (restore_signal_handlers)
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signum)
        STOP["requested"] = True
        typer.echo(
            f"\n{signal.Signals(signum).name}: checkpointing the running runs, "
            "starting no new ones (Ctrl-C again to abort)",
            err=True,
        )

    old = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


@contextlib.contextmanager
def _backend(name: str, scheduler: str | None):
    """joblib's own process pool, or its dask backend on an existing dask.distributed cluster
    (pip install 'jamsweep[dask]'). Yields the n_jobs to use with dask (None for loky)."""
    if name == "loky":
        yield None
        return
    try:
        from dask.distributed import Client
    except ImportError:
        typer.echo(
            "error: --backend dask needs dask.distributed: pip install 'jamsweep[dask]'", err=True
        )
        raise typer.Exit(2) from None
    from joblib import parallel_config

    try:
        client = Client(scheduler, timeout=30)
    except (OSError, TimeoutError) as err:
        typer.echo(f"error: cannot reach dask scheduler {scheduler}: {err}", err=True)
        raise typer.Exit(2) from None
    with client, parallel_config(backend="dask"):
        yield -1


def _echo_runs(rows: list[dict]) -> None:
    typer.echo(
        f"{'rho':>5} {'phi':>7} {'seed':>4}  {'stop':<15} {'p':>10} {'z(all)':>7} "
        f"{'steps':>9} {'wall s':>7}"
    )
    for r in rows:
        p = "-" if r["pressure"] is None else f"{r['pressure']:.4g}"
        z = "-" if r["z_all"] is None else f"{r['z_all']:.3f}"
        typer.echo(
            f"{r['rho']:5.3g} {r['phi']:7.5g} {r['seed']:4d}  {r['stop_reason']:<15} "
            f"{p:>10} {z:>7} {r['steps']:9d} {r['wall_seconds']:7.1f}"
        )


def _execute_all(
    todo: list[tuple],
    out: Path,
    label: str,
    jobs: int,
    every: float = 600.0,
    deadline: float | None = None,
    force: bool = False,
    backend: str = "loky",
    scheduler: str | None = None,
) -> list[dict]:
    """Run (spec, config_yaml) pairs into out/runs in parallel, task by task (runner.tasks: a
    shared growth path is one task), with a progress bar (or one line per run when stderr is
    not a terminal); returns runner.execute's rows."""
    from joblib import Parallel, delayed
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from jamsweep.runner import execute_task, run_line, task_cost, tasks

    texts = {spec.run_id: text for spec, text in todo}
    work = sorted(tasks([spec for spec, _ in todo]), key=lambda t: -task_cost(t))  # long first
    n_jobs = min(jobs if jobs > 0 else (os.cpu_count() or 1), len(work))
    os.environ["NUMBA_NUM_THREADS"] = "1"  # parallelism comes from the sweep
    _warm_numba_cache()
    rows: list[dict] = []
    columns = (
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} failed"),
        TimeRemainingColumn(),
    )
    with (
        _stop_on_signals(),
        _backend(backend, scheduler) as dask_jobs,
        Progress(*columns, disable=not sys.stderr.isatty(), transient=False) as bar,
    ):
        task = bar.add_task(label, total=len(todo), failed=0)
        lines = not sys.stderr.isatty()
        # a shared path's task can take hours: its worker logs each run as it ends (loky workers
        # share our stderr; dask workers log elsewhere, so then we log them after the task)
        in_worker = lines and backend == "loky"
        results = Parallel(n_jobs=dask_jobs or n_jobs, return_as="generator_unordered")(
            delayed(execute_task)(
                t,
                out,
                {s.run_id: texts[s.run_id] for s in t},
                every,
                deadline,
                force,
                echo=in_worker and len(t) > 1,
            )
            for t in work
        )
        for task_rows in results:
            logged = in_worker and len(task_rows) > 1
            for row in task_rows:
                rows.append(row)
                n_failed = sum(r["status"] == "failed" for r in rows)
                bar.update(task, advance=1, failed=n_failed)
                if lines and not logged:
                    typer.echo(f"[{len(rows)}/{len(todo)}] {run_line(row)}", err=True)
    return rows


@app.command()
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
    """Run every pending point of the grid into OUTPUT/runs/<run_id>.h5.

    Complete runs (read from their files) are skipped unless --force; failed ones unless
    --rerun-failed."""
    from jamsweep import runner
    from jamsweep.runner import CAMPAIGN_FILE, parse_duration, plan_runs
    from jamsweep.store import StoreError

    if backend not in ("loky", "dask") or (backend == "dask") != (scheduler is not None):
        typer.echo("error: --backend is loky, or dask with --scheduler ADDRESS", err=True)
        raise typer.Exit(2)
    try:
        every = parse_duration(checkpoint_every)
        budget = parse_duration(max_wall) if max_wall else None
        which = runner.slurm_shard() if slurm_array else None
        which = runner.parse_shard(shard_arg) if shard_arg else which
    except ValueError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    cfg = _load(config)
    specs = expand_grid(cfg)
    if which is not None:
        specs = runner.shard(specs, *which)
        typer.echo(f"shard {which[0]}/{which[1]}: {len(specs)} runs")
    out = Path(cfg.output)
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
    config_yaml = yaml.safe_dump(cfg.model_dump(mode="json"), sort_keys=False)  # resolved
    typer.echo(
        f"{cfg.name}: {len(specs)} runs: {len(work.complete)} complete, "
        f"{len(work.failed)} failed before (not redone), {len(work.todo)} to run "
        f"-> {out / 'runs'}"
    )
    for spec, why in work.unreadable:
        typer.echo(f"  redoing {spec.run_id}: {why}", err=True)
    if not work.todo:
        return
    deadline = None if budget is None else time.time() + budget  # counted from here
    rows = _execute_all(
        [(spec, config_yaml) for spec in work.todo],
        out,
        cfg.name,
        jobs,
        every=every,
        deadline=deadline,
        force=force,
        backend=backend,
        scheduler=scheduler,
    )
    rows.sort(key=lambda r: (r["rho"], r["seed"], r["phi"]))
    _echo_runs(rows)
    counts = Counter(r["status"] for r in rows)
    failed = [r for r in rows if r["status"] == "failed"]
    shown = ("complete", "failed", "checkpointed", "not started", "locked", "write error", "error")
    summary = ", ".join(f"{counts[k]} {k}" for k in shown if counts[k] or k in shown[:2])
    typer.echo(f"{summary} -> {out / 'runs'}")
    if counts["checkpointed"] or counts["not started"]:
        typer.echo("run the same command again to continue", err=True)
    for r in failed:
        typer.echo(f"  failed {r['run_id']}: {r['message'].splitlines()[0]}", err=True)
    for r in rows:
        if r["status"] in ("write error", "error"):
            typer.echo(
                f"  {r['status']} {r['run_id']}: {r['stop_reason']} {r['message']}", err=True
            )
    if counts["write error"] or counts["error"]:
        raise typer.Exit(1)


def _makespan(costs: list[int], cpus: int) -> int:
    """Longest-first onto the least-loaded CPU: the wall time of one array task, in cost units."""
    loads = [0] * cpus
    for c in sorted(costs, reverse=True):
        loads[loads.index(min(loads))] += c
    return max(loads)


@app.command()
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
    """Write OUTPUT/submit.sbatch, a SLURM job array over the campaign; --now submits it."""
    import re
    import shlex
    import shutil
    import subprocess
    from importlib.resources import files

    from jamsweep import runner

    cfg = _load(config)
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
        _makespan(
            [runner.task_cost(t) for t in runner.tasks(runner.shard(specs, k, n_tasks))], cpus
        )
        for k in range(n_tasks)
    )
    try:  # default: twice the estimate at PLAN_RATE per core, plus 10 minutes
        seconds = runner.parse_duration(time_limit) if time_limit else 2 * worst / PLAN_RATE + 600
    except ValueError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    seconds = int(max(seconds, 120))
    max_wall = max(60, seconds - min(600, seconds // 10))  # checkpoint before SLURM's kill
    mem = mem_mb or int(cpus * (400 + 0.004 * cfg.system.n_particles))
    extra = "\n".join(
        f"#SBATCH --{k}={shlex.quote(v)}"
        for k, v in (("partition", partition), ("account", account))
        if v
    )
    (out / "logs").mkdir(parents=True, exist_ok=True)
    snapshot = out / "submitted.yaml"
    write_text_atomic(snapshot, Path(config).read_text())
    text = (
        files("jamsweep")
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


@app.command()
def status(directory: Annotated[Path, typer.Argument(help="campaign output directory")]) -> None:
    """Count the runs of a campaign directory by state, by rho; list failures; remaining cost.

    Reads only file attributes (and which checkpoints exist)."""
    from jamsweep.checkpoint import checkpoint_path
    from jamsweep.runner import CAMPAIGN_FILE, campaign_cost, plan_runs
    from jamsweep.store import StoreError, read_info, run_path

    campaign = directory / CAMPAIGN_FILE
    if not campaign.exists():
        typer.echo(
            f"error: {directory}: no {CAMPAIGN_FILE} (not a jamsweep run directory)", err=True
        )
        raise typer.Exit(2)
    cfg = _load(campaign)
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


@app.command()
def reduce(
    directory: Annotated[Path, typer.Argument(help="campaign output directory")],
    recompute: Annotated[
        bool,
        typer.Option(help="recompute every observable from /final instead of reading /observables"),
    ] = False,
    gxi_fine_width: Annotated[
        float | None,
        typer.Option(help="with --recompute: fine g(xi) bin width below xi = 1 (default 2e-4)"),
    ] = None,
    gxi_fine_range: Annotated[
        float | None, typer.Option(help="with --recompute: range of the fine bins below 1")
    ] = None,
    figures: Annotated[
        bool, typer.Option(help="also draw DIR/figures/*.png from the tables (extra 'plot')")
    ] = False,
) -> None:
    """Collapse all runs into tables (DIR/tables) and fits: phi_c per sample and per rho, the
    weighted-sum model, shared exponents and per-rho amplitudes, <delta>_G, the P(f*) fit and
    the Eq. 16-21 coefficient scalings; print them beside the report's values."""
    from rich.progress import track

    from jamsweep import reduce as red_mod
    from jamsweep.config import Observables
    from jamsweep.observables import GxiBinning
    from jamsweep.store import StoreError
    from jamsweep.summary import summary

    binning = None
    if recompute:
        overrides = {
            k: v
            for k, v in (("gxi_fine_width", gxi_fine_width), ("gxi_fine_range", gxi_fine_range))
            if v is not None
        }
        try:
            binning = GxiBinning.from_config(Observables(**overrides))
        except ValueError as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(2) from None
    elif gxi_fine_width is not None or gxi_fine_range is not None:
        typer.echo("error: --gxi-fine-width/--gxi-fine-range need --recompute", err=True)
        raise typer.Exit(2)
    if figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            typer.echo("error: --figures needs matplotlib: pip install 'jamsweep[plot]'", err=True)
            raise typer.Exit(2) from None

    def progress(items, total, what):
        return track(items, total=total, description=what, transient=True) if total > 50 else items

    try:
        red = red_mod.reduce(directory, binning, track=progress)
    except StoreError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    out = red_mod.write_tables(directory, red)
    for r in red.failed:
        typer.echo(f"  failed {r['run_id']} rho={r['rho']:g} phi={r['phi']:g}: {r['stop_reason']}")
    for why in red.unreadable:
        typer.echo(f"  unreadable: {why}")
    warnings = red.fits["warnings"]
    for w in warnings[:10]:
        typer.echo(f"warning: {w}", err=True)
    if len(warnings) > 10:
        typer.echo(f"warning: ... and {len(warnings) - 10} more samples like these", err=True)
    if warnings:
        typer.echo(
            "warning: runs of different protocols share samples; reduce them apart", err=True
        )
    typer.echo(summary(red.fits))
    typer.echo(f"tables: {out}")
    if figures:
        from jamsweep import plots

        written = plots.draw_all(out, Path(directory) / "figures")
        typer.echo(f"figures: {len(written)} in {Path(directory) / 'figures'}")


@app.command()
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
    """phi_c of every sample (rho, seed) of CONFIG by bisection on its shared growth path
    (jamsweep/shared.py), with the config's relax settings. Writes OUTPUT/bisect.csv and
    OUTPUT/bisect-evaluations.csv."""
    import numpy as np
    import pandas as pd
    from joblib import Parallel, delayed

    from jamsweep import shared

    cfg = _load(config)
    phis = cfg.grid.phi_values()
    lo = min(phis) if lo is None else lo
    hi = max(phis) if hi is None else hi
    if not (0 < lo < hi < 1) or resolution <= 0 or (phi_end is not None and not hi <= phi_end < 1):
        typer.echo("error: need 0 < lo < hi <= phi_end < 1 and resolution > 0", err=True)
        raise typer.Exit(2)
    samples = {(s.rho, s.seed): s for s in expand_grid(cfg)}
    os.environ["NUMBA_NUM_THREADS"] = "1"
    _warm_numba_cache()
    n_jobs = min(jobs if jobs > 0 else (os.cpu_count() or 1), len(samples))
    typer.echo(f"{cfg.name}: bisecting {len(samples)} samples in [{lo}, {hi}] to {resolution:g}")
    found = Parallel(n_jobs=n_jobs)(
        delayed(shared.bisect)(s, lo, hi, resolution, phi_end) for s in samples.values()
    )
    rows = [
        dict(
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
        )
        for b in found
    ]
    table = pd.DataFrame(rows).sort_values(["rho", "seed"])
    evals = pd.DataFrame([dict(rho=b.rho, seed=b.seed, **e) for b in found for e in b.evaluations])
    out = Path(cfg.output)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "bisect.csv", table.to_csv(index=False))
    write_text_atomic(out / "bisect-evaluations.csv", evals.to_csv(index=False))
    typer.echo(f"{'rho':>5} {'seed':>5} {'phi_c':>10} {'+-':>8} {'evals':>5} {'wall s':>7}  note")
    for r in table.itertuples():
        typer.echo(
            f"{r.rho:5.3g} {r.seed:5d} {r.phi_c:10.6f} {r.stderr:8.1e} {r.evaluations:5d} "
            f"{r.wall_seconds:7.1f}  {r.note}"
        )
    for rho, g in table.dropna(subset=["phi_c"]).groupby("rho"):
        sem = g["phi_c"].std(ddof=1) / np.sqrt(len(g)) if len(g) > 1 else float("nan")
        typer.echo(
            f"rho = {rho:g}: phi_c = {g['phi_c'].mean():.5f} +- {sem:.5f} ({len(g)} samples)"
        )
    typer.echo(f"-> {out / 'bisect.csv'}")


bench_app = typer.Typer(help="Benchmarks that measure jamsweep itself.", no_args_is_help=True)
app.add_typer(bench_app, name="bench")


@bench_app.command("accuracy")
def bench_accuracy(
    out: Annotated[Path, typer.Option(help="where the bench's runs and tables go")] = Path(
        "results/bench-accuracy"
    ),
    sizes: Annotated[list[int], typer.Option("--size", help="N (repeat)")] = [1024],  # noqa: B006
    rhos: Annotated[list[float], typer.Option("--rho", help="size ratio (repeat)")] = [1.4, 2.4],  # noqa: B006
    seeds: Annotated[list[int], typer.Option("--seed", help="sample seed (repeat)")] = [1, 2, 3],  # noqa: B006
    delta_phi: Annotated[
        list[float] | None,
        typer.Option("--delta-phi", help="phi - nominal phi_c of the scenes (repeat)"),
    ] = None,
    only: Annotated[
        list[str] | None,
        typer.Option("--variant", help="run only these variants (and the references)"),
    ] = None,
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="worker processes (0 = all)")] = 0,
) -> None:
    """Run time against error: every variant of the numerics on fixed scenes, against the
    references, beside the sample-to-sample spread (jamsweep/accuracy.py). Resumable: runs are
    ordinary run files in OUT/runs. Writes OUT/accuracy-scenes.csv, accuracy.md, accuracy.png."""
    from jamsweep import accuracy
    from jamsweep.runner import plan_runs

    known = {v.name for v in accuracy.VARIANTS}
    if only and (bad := [v for v in only if v not in known]):
        typer.echo(f"error: unknown variant(s) {bad}; known: {sorted(known)}", err=True)
        raise typer.Exit(2)
    try:
        items = accuracy.entries(
            out, tuple(sizes), tuple(rhos), tuple(seeds), tuple(delta_phi or accuracy.DELTA_PHI)
        )
    except ConfigError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    if only:
        items = [e for e in items if e.variant.group == "reference" or e.variant.name in only]
    (out / "runs").mkdir(parents=True, exist_ok=True)
    unique = {e.spec.run_id: e for e in items}
    work = plan_runs([e.spec for e in unique.values()], out)
    typer.echo(
        f"accuracy bench: {len(items)} (variant, scene) pairs, {len(unique)} distinct runs, "
        f"{len(work.todo)} to run -> {out / 'runs'}"
    )
    if work.todo:
        rows = _execute_all(
            [(s, unique[s.run_id].config_yaml) for s in work.todo], out, "accuracy", jobs
        )
        if bad := [r for r in rows if r["status"] not in ("complete", "failed")]:
            typer.echo(f"{len(bad)} runs did not finish (e.g. {bad[0]['status']}); run again")
            raise typer.Exit(1)
    scenes = accuracy.scene_table(out, items)
    summary = accuracy.summary_table(scenes)
    write_text_atomic(out / "accuracy-scenes.csv", scenes.to_csv(index=False))
    write_text_atomic(out / "accuracy-summary.csv", summary.to_csv(index=False))
    table = accuracy.markdown(summary)
    write_text_atomic(out / "accuracy.md", table + "\n")
    typer.echo(table)
    try:
        accuracy.plot(summary, out / "accuracy.png")
        typer.echo(f"plot: {out / 'accuracy.png'}")
    except ImportError:
        typer.echo("no plot: matplotlib missing (pip install 'jamsweep[plot]')", err=True)


@bench_app.command("stability")
def bench_stability(
    out: Annotated[Path, typer.Option(help="where the runs and the table go")] = Path(
        "results/bench-stability"
    ),
    size: Annotated[int, typer.Option(help="N")] = 256,
    phi: Annotated[float, typer.Option(help="target phi (dense: large overlaps)")] = 0.9,
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="worker processes (0 = all)")] = 0,
) -> None:
    """Time step against stability: rho x dt_fraction up to 1/2, each run completed (every
    stored number finite) or stopped by the failure detector. Writes OUT/stability.md."""
    from jamsweep import stability
    from jamsweep.runner import plan_runs

    specs = stability.specs(n=size, phi=phi)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    work = plan_runs(specs, out, rerun_failed=False)
    if work.todo:
        _execute_all([(s, "") for s in work.todo], out, "stability", jobs)
    rows = stability.table(out, specs)
    text = stability.markdown(rows)
    write_text_atomic(out / "stability.md", text + "\n")
    typer.echo(text)
    bad = rows[~rows["finite"] | ((rows["status"] == "failed") & rows["has_observables"])]
    if len(bad):
        typer.echo(f"error: {len(bad)} runs stored non-finite numbers or failed with results")
        raise typer.Exit(1)


if __name__ == "__main__":
    app()
