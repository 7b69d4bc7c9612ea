"""The `jamsweep` command line's typer app: one module per command group, assembled here.

Each command parses its options, calls the library (jamsweep.campaign, .analysis, .bench), and
prints. Help texts are the commands' docstrings with single line breaks joined, so they can be
wrapped in the source and still flow in a terminal of any width.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Annotated

import typer

from jamsweep._version import __version__
from jamsweep.cli import bench, bisect, campaign, export, mechanics, reduce, submit

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Size-ratio x area-fraction campaigns of DEM jamming runs of 2D bidisperse disks.",
)


def help_text(command: Callable) -> str:
    """A command's docstring as help: paragraphs kept, line breaks inside them joined."""
    paragraphs = re.split(r"\n\s*\n", (command.__doc__ or "").strip())
    return "\n\n".join(" ".join(line.strip() for line in p.splitlines()) for p in paragraphs)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"jamsweep {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="print the version"),
    ] = False,
) -> None:
    """Plan, run, reduce and benchmark jamming campaigns (see README.md)."""


for name, command in (
    ("plan", campaign.plan),
    ("run", campaign.run),
    ("submit", submit.submit),
    ("status", campaign.status),
    ("mechanics", mechanics.mechanics),
    ("reduce", reduce.reduce),
    ("bisect", bisect.bisect),
    ("export", export.export),
):
    app.command(name, help=help_text(command))(command)

bench_app = typer.Typer(help="Benchmarks that measure jamsweep itself.", no_args_is_help=True)
for name, command in (("accuracy", bench.bench_accuracy), ("stability", bench.bench_stability)):
    bench_app.command(name, help=help_text(command))(command)
app.add_typer(bench_app, name="bench")
