"""What every command shares: the config argument, loading a config with a clean exit on bad
input, and the throughput assumed for cost estimates."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from jamsweep.campaign.config import Config, ConfigError, load_config

ConfigArg = Annotated[Path, typer.Argument(help="campaign config (YAML)", show_default=False)]

# Single-core particle-steps per second used for `plan`'s wall-time estimate
# (benchmarks/kernel.py measures the real number on your machine).
PLAN_RATE = 4.0e7


def load_or_exit(path: Path) -> Config:
    try:
        return load_config(path)
    except ConfigError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
