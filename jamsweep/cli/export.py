"""`jamsweep export`: one frame of a run file as GSD or extended XYZ, for OVITO, HOOMD or ASE."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def export(
    run_file: Annotated[Path, typer.Argument(help="a run file, DIR/runs/<run_id>.h5")],
    fmt: Annotated[str, typer.Option("--format", "-f", help="gsd or extxyz")] = "gsd",
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="file to write (default: <run_id>-<frame>.gsd/.xyz)"),
    ] = None,
    frame: Annotated[str, typer.Option(help="final, initial or snapshot")] = "final",
    snapshot: Annotated[
        str | None,
        typer.Option(help="with --frame snapshot: its number, or growth_end / jamming_point"),
    ] = None,
) -> None:
    """Write one frame of a run as a packing that viewers open: GSD (OVITO, HOOMD-blue) or
    extended XYZ (OVITO, ASE).

    Box, positions (z = 0), velocities, diameters, masses, types L and S, and the contacts: in
    GSD as bonds with their spring forces, in both formats as each disk's net contact force and
    contact count. Nothing is written on an error (exit 2)."""
    from jamsweep.analysis.export import ExportError
    from jamsweep.analysis.export import export as write

    if (frame == "snapshot") != (snapshot is not None):
        typer.echo("error: --frame snapshot and --snapshot K go together", err=True)
        raise typer.Exit(2)
    try:
        out = write(run_file, output, fmt, frame, snapshot)
    except ExportError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    except OSError as err:
        typer.echo(f"error: {output or 'output'} not written: {err}", err=True)
        raise typer.Exit(1) from None
    typer.echo(f"{out}")
