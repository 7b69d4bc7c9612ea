"""The `jamsweep` command line (its app: cli.commands). `main` is the command's entry point.

The package itself imports nothing, so that `main` runs before the command's modules load:
while they load (typer, pydantic, numba: a second or more on a busy node) a SIGINT ends the
command silently with the signal's status, as SIGTERM and SIGUSR1 do, instead of a
KeyboardInterrupt traceback from the middle of an import. From the command's start a Ctrl-C is
exit 130, and from the parse of its config on, `run` and `mechanics` stop cleanly
(cli.execute.stop_on_signals). Once the command has returned, the stop signals are ignored: a
signal in the last moments of a finished command (a job step's `scancel` just after the end)
leaves its exit status 0.
"""

from __future__ import annotations


def main() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
    from jamsweep.cli.commands import app
    from jamsweep.cli.execute import LISTEN_UNTIL_EXIT

    signal.signal(signal.SIGINT, signal.default_int_handler)
    LISTEN_UNTIL_EXIT["on"] = True  # this process is the command: its stop handlers stay
    try:
        app()
    except KeyboardInterrupt:  # a Ctrl-C while typer builds the command, before it runs
        raise SystemExit(130) from None
    finally:
        # The command is over and what it made is stored: a stop signal now (while loky's
        # workers shut down, or once CPython's finalisation has put the default actions back)
        # must not turn a finished command into a killed one.
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1):
            signal.signal(sig, signal.SIG_IGN)


def __getattr__(name: str):
    """`from jamsweep.cli import app` (tests, notebooks): the app, loaded on first use."""
    if name in ("app", "help_text"):
        from jamsweep.cli import commands

        return getattr(commands, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
