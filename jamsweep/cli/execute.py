"""Executing runs in parallel: joblib workers (loky, or dask on an existing cluster), the numba
cache warmed before they start, stop signals passed on to them, and a progress bar."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import typer

from jamsweep.campaign.config import parse_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.cli.watch import RunFileWatcher, Tally


def warm_numba_cache() -> None:
    """Compile (or load) the kernels once before workers start, so they never compile at once."""
    from jamsweep.sim.run import run_scene

    tiny = parse_config(
        {
            "system": {"n_particles": 8},
            "grid": {"phi": [0.5]},
            "relax": {"method": "hybrid", "max_time": 0.2, "damped_time": 0.1},
        }
    )
    run_scene(expand_grid(tiny)[0])


# True in the `jamsweep` command's own process (cli.main): the stop handlers stay until it exits
LISTEN_UNTIL_EXIT = {"on": False}


@dataclass
class Invocation:
    """One command: its id (a stop holds for its own tasks only) and, once it knows its output
    directory, the file that tells its tasks to stop (campaign.stop)."""

    id: str
    stop_file: Path | None = None
    over: bool = False  # its work is done: a signal now changes nothing
    keep_stop_file: bool = False  # its dask pool ended early: tasks may run on there

    def writes_to(self, directory: Path) -> None:
        """Tasks into `directory` from here on: a stop is told them through its stop file."""
        from jamsweep.campaign.stop import request_stop, stop_file
        from jamsweep.sim.stopping import PROCESS

        self.stop_file = stop_file(directory, self.id)
        if PROCESS.requested:  # none is handed out then (cli.pool); said all the same
            request_stop(self.stop_file)

    def abandon(self) -> None:
        """Its dask pool ended before its tasks did: tell any task still running on the cluster
        to stop, for good (the file stays, named by this invocation alone)."""
        from jamsweep.campaign.stop import request_stop

        if self.stop_file is not None:
            request_stop(self.stop_file)
            self.keep_stop_file = True


@contextlib.contextmanager
def stop_on_signals() -> Iterator[Invocation]:
    """From here to the end of the command, SIGTERM / SIGINT / SIGUSR1 to this process or to
    its group: the running runs checkpoint at their next chunk end, no new ones start, and the
    summary is printed; a second SIGINT aborts at once. The first signal sets this process's
    flag and writes the invocation's stop file, through which its workers (deaf to the
    signals, cli.pool) hear of it; later ones change nothing. In the command's own process the
    handler stays after the work (LISTEN_UNTIL_EXIT): a signal while Python exits (loky joining
    its workers) must not turn a finished command into one killed by it."""
    import signal
    import uuid

    from jamsweep.campaign.stop import clear_stop, request_stop
    from jamsweep.sim.stopping import PROCESS, STOP_SIGNALS

    invocation = Invocation(uuid.uuid4().hex)
    PROCESS.begin(invocation.id)  # an earlier command's stop in this process is not ours

    def handler(signum, frame):
        if PROCESS.requested:
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            return
        PROCESS.request()
        if invocation.over:
            return
        path = invocation.stop_file
        problem = None if path is None else request_stop(path)
        typer.echo(
            f"\n{signal.Signals(signum).name}: checkpointing the running runs, "
            "starting no new ones (Ctrl-C again to abort)"
            + (f"\nwarning: {problem}: workers will not hear of the stop" if problem else ""),
            err=True,
        )

    handler.sets_stop_flag = True  # tasks run in this process (-j 1) keep it (catch_stop_signals)
    old = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    try:
        yield invocation
    finally:
        invocation.over = True
        if not LISTEN_UNTIL_EXIT["on"]:
            for sig, h in old.items():
                signal.signal(sig, h)
        if invocation.stop_file is not None and not invocation.keep_stop_file:
            clear_stop(invocation.stop_file)


@contextlib.contextmanager
def parallel_backend(name: str, scheduler: str | None):
    """joblib's own process pool, or its dask backend on an existing dask.distributed cluster
    (pip install 'jamsweep[dask]'): connected here, used by cli.pool. Yields the n_jobs to use
    with dask (None for loky)."""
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
    try:
        client = Client(scheduler, timeout=30)
    except (OSError, TimeoutError) as err:
        typer.echo(f"error: cannot reach dask scheduler {scheduler}: {err}", err=True)
        raise typer.Exit(2) from None
    with client:
        yield -1


def echo_runs(rows: list) -> None:
    typer.echo(
        f"{'rho':>5} {'phi':>7} {'seed':>4}  {'stop':<15} {'p':>10} {'z(all)':>7} "
        f"{'steps':>9} {'wall s':>7}"
    )
    for r in rows:
        p = "-" if r.pressure is None else f"{r.pressure:.4g}"
        z = "-" if r.z_all is None else f"{r.z_all:.3f}"
        typer.echo(
            f"{r.rho:5.3g} {r.phi:7.5g} {r.seed:4d}  {r.stop_reason:<15} "
            f"{p:>10} {z:>7} {r.steps:9d} {r.wall_seconds:7.1f}"
        )


def execute_all(
    todo: list[tuple],
    out: Path,
    label: str,
    jobs: int,
    every: float = 600.0,
    deadline: float | None = None,
    force: bool = False,
    backend: str = "loky",
    scheduler: str | None = None,
    show_bar: bool | None = None,
    invocation: Invocation | None = None,
) -> list:
    """Run (spec, config_yaml) pairs into out/runs in parallel, task by task (campaign.task: a
    shared growth path or a quasistatic chain is one task); see execute_tasks."""
    from jamsweep.campaign.task import make_tasks

    texts = {spec.run_id: text for spec, text in todo}
    work = make_tasks([spec for spec, _ in todo])
    options = dict(checkpoint_every=every, deadline=deadline, force=force)
    return execute_tasks(
        work, out, label, jobs, options, texts, backend, scheduler, show_bar, invocation
    )


def execute_tasks(
    work: list,
    out: Path,
    label: str,
    jobs: int,
    options: dict,
    texts: dict[str, str] | None = None,
    backend: str = "loky",
    scheduler: str | None = None,
    show_bar: bool | None = None,
    invocation: Invocation | None = None,
) -> list:
    """Execute campaign.task Tasks in parallel, longest first, with a progress bar that advances
    per run, also inside a task (or one line per run when stderr is not a terminal: `show_bar`
    None); `options`: campaign.task.Options fields, `texts`: the config stored per run id;
    `invocation`: the command's, when it already listens for stops (stop_on_signals), else
    one of its own. Returns one campaign.task.RunRow per run: a stop at any moment, here or in
    a worker, leaves 'checkpointed' and 'not started' rows, never an exception (cli.pool)."""
    from jamsweep.campaign.task import Options

    with contextlib.ExitStack() as stack:
        invocation = invocation or stack.enter_context(stop_on_signals())
        invocation.writes_to(out)
        return _execute_tasks(
            work, out, label, jobs, Options(**options), texts or {}, backend, scheduler,
            show_bar, invocation,
        )  # fmt: skip


def _execute_tasks(work, out, label, jobs, common, texts, backend, scheduler, show_bar, invocation):
    """execute_tasks once its stop handlers are in place; `common`: the Options of every task."""
    import dataclasses

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from jamsweep.cli.pool import task_rows
    from jamsweep.sim.stopping import PROCESS

    work = sorted(work, key=lambda t: -t.cost())  # long first
    total = sum(len(t.specs) for t in work)
    n_jobs = min(jobs if jobs > 0 else (os.cpu_count() or 1), len(work))
    os.environ["NUMBA_NUM_THREADS"] = "1"  # parallelism comes from the sweep
    if not PROCESS.requested:  # a stop while it compiles: nothing starts (cli.pool)
        warm_numba_cache()
    rows: list = []
    columns = (
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} failed"),
        TimeRemainingColumn(),
    )
    show_bar = sys.stderr.isatty() if show_bar is None else show_bar
    # runs of multi-run tasks (shared paths, chains) end long before their task returns
    inside = {i for t in work if len(t.specs) > 1 and t.kind != "mechanics" for i in t.run_ids}
    with (
        parallel_backend(backend, scheduler) as dask_jobs,
        Progress(*columns, disable=not show_bar, transient=False) as bar,
    ):
        task = bar.add_task(label, total=total, failed=0)
        n_failed = 0

        def advance(run_id: str, failed: bool) -> None:
            nonlocal n_failed
            n_failed += failed
            bar.update(task, advance=1, failed=n_failed)

        tally = Tally(advance)
        watching = RunFileWatcher(out, inside, tally) if show_bar and inside else None
        lines = not show_bar
        # a shared path's task can take hours: its worker logs each run as it ends (loky workers
        # share our stderr; dask workers log elsewhere, so then we log them after the task)
        in_worker = lines and backend == "loky"
        common = dataclasses.replace(
            common, invocation=invocation.id, parent_pid=os.getpid(), stop_file=invocation.stop_file
        )

        def options_of(t):
            return dataclasses.replace(
                common,
                config_yaml={i: texts.get(i, "") for i in t.run_ids},
                echo=in_worker and len(t.specs) > 1,
            )

        # a pool ended early: its loky workers are killed, tasks on a dask cluster told to stop
        abort = invocation.abandon if backend == "dask" else (lambda: None)
        results = task_rows(work, out, options_of, dask_jobs or n_jobs, backend, abort)
        with watching or contextlib.nullcontext():
            for rows_of_task in results:
                logged = in_worker and len(rows_of_task) > 1
                for row in rows_of_task:
                    rows.append(row)
                    tally.count(row.run_id, row.status == "failed", "row")
                    if lines and not logged:
                        typer.echo(f"[{len(rows)}/{total}] {row.line()}", err=True)
    return rows
