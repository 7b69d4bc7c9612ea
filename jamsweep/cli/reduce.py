"""`jamsweep reduce`: a campaign directory's runs collapsed into tables, fits and figures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def reduce(
    directory: Annotated[
        Path | None,
        typer.Argument(help="campaign output directory (default: the --config's output)"),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option("--config", "-c", help="reduce only the runs of this campaign config"),
    ] = None,
    where: Annotated[
        list[str] | None,
        typer.Option(
            help="reduce only runs with KEY=VALUE (repeatable), e.g. protocol=independent"
        ),
    ] = None,
    allow_mixed: Annotated[
        bool, typer.Option(help="fit runs of different protocols or relax methods together")
    ] = False,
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
    """Collapse a campaign's runs into tables and fits, printed beside the report's values.

    The fits are phi_c per sample and per rho, the weighted-sum model (Eq. 8), the critical
    exponents shared by all rho with per-rho amplitudes, <delta>_G, the P(f*) fit (Eq. 15) and
    the Eq. 16-21 coefficient scalings. Tables go to DIR/tables, figures to DIR/figures.

    A directory may hold runs of several configs. --config and --where take only those asked
    for, and the runs left out are counted by reason. Runs that differ in protocol or relax
    method, or samples whose runs differ in any protocol parameter, are refused (exit 2) unless
    --allow-mixed."""
    from rich.progress import track

    from jamsweep.analysis import reduce as red_mod
    from jamsweep.analysis.selection import Selection, SelectionError, parse_where
    from jamsweep.analysis.summary import summary
    from jamsweep.campaign.config import Observables
    from jamsweep.campaign.store import StoreError
    from jamsweep.cli.common import load_or_exit
    from jamsweep.sim.observables import GxiBinning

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

    try:
        filters = parse_where(where or [])
    except SelectionError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    if config is not None:
        cfg = load_or_exit(config)  # read once: the selection and the default directory
        selection = Selection.from_config(cfg, config, where=filters, allow_mixed=allow_mixed)
        directory = cfg.output if directory is None else directory
    elif directory is None:
        typer.echo("error: give the campaign directory, or --config CONFIG", err=True)
        raise typer.Exit(2)
    else:
        selection = Selection(where=filters, allow_mixed=allow_mixed)

    def progress(items, total, what):
        return track(items, total=total, description=what, transient=True) if total > 50 else items

    try:
        red = red_mod.reduce(directory, binning, track=progress, selection=selection)
    except StoreError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    try:
        out = red_mod.write_tables(directory, red)
    except OSError as err:  # a full disk: the previous tables are kept whole
        typer.echo(f"error: tables not written in {Path(directory) / 'tables'}: {err}", err=True)
        raise typer.Exit(1) from None
    for r in red.failed:
        typer.echo(f"  failed {r['run_id']} rho={r['rho']:g} phi={r['phi']:g}: {r['stop_reason']}")
    for why in red.unreadable:
        typer.echo(f"  unreadable: {why}")
    for line in red.fits.selection.left_out if red.fits.selection else []:
        typer.echo(f"  left out: {line}")
    warnings = red.fits.warnings
    for w in warnings[:10]:
        typer.echo(f"warning: {w}", err=True)
    if len(warnings) > 10:
        typer.echo(f"warning: ... and {len(warnings) - 10} more samples like these", err=True)
    if warnings:
        typer.echo("warning: runs of different protocols share samples (--allow-mixed)", err=True)
    typer.echo(summary(red.fits))
    m = red.fits.mechanics
    if m and m.n_without:
        stale = f", {m.n_stale} of them stale" if m.n_stale else ""
        typer.echo(
            f"mechanics: {m.n_without} of {m.n_with + m.n_without} runs have none"
            f"{stale} (empty cells in the tables; `jamsweep mechanics {directory}` computes them)"
        )
    typer.echo(f"tables: {out}")
    if figures:
        from jamsweep.analysis import plots

        figures_dir = Path(directory) / "figures"
        try:
            written = plots.draw_all(out, figures_dir)
        except OSError as err:  # the previous figures are kept whole
            typer.echo(f"error: figures not written in {figures_dir}: {err}", err=True)
            raise typer.Exit(1) from None
        typer.echo(f"figures: {len(written)} in {figures_dir}")
