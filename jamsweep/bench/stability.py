"""`jamsweep bench stability`: where the time step goes unstable, per size ratio.

Each (rho, dt_fraction) is one ordinary run (hybrid relaxation, dense phi so overlaps are large)
written to DIR/runs, and read back: a run either completes with every stored number finite or
fails with a reason (the failure detector: overlap beyond max_overlap_fraction * sigma_S, or a
non-finite value), and a failed run stores no observables. The table says which, per cell.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from jamsweep.campaign.config import parse_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.campaign.store import read_run, run_path
from jamsweep.sim.spec import RunSpec

FRACTIONS = (0.01, 0.02, 0.04, 0.08, 0.12, 0.16, 0.2, 0.3, 0.5)
RHOS = (1.0, 1.4, 2.4, 4.0)


def specs(rhos=RHOS, fractions=FRACTIONS, n: int = 256, phi: float = 0.9, seed: int = 1):
    out = []
    for f in fractions:
        cfg = parse_config(
            {
                "system": {"n_particles": n},
                "grid": {"rho": list(rhos), "phi": [phi], "seeds": [seed]},
                "integration": {"dt_fraction": f},
                "relax": {"method": "hybrid", "max_time": 50.0},
            }
        )
        out += expand_grid(cfg)
    return out


def finite_file(path: Path, data: dict | None = None) -> bool:
    """Every float stored in a run file (or its read_run contents) is finite, aside from the
    NaN placeholders a failed run stores for the states it never reached (final and
    end-of-growth positions and velocities, docs/hdf5.md)."""
    data = read_run(path) if data is None else data
    failed = data["attrs"]["status"] == "failed"
    for name, value in data.items():
        if failed and name.startswith(("final/", "snapshots/growth_end/")):
            continue
        values = value.values() if isinstance(value, dict) else [value]
        for v in values:
            arr = np.asarray(v)
            if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
                return False
    return True


def table(directory: Path, spec_list: list[RunSpec]) -> pd.DataFrame:
    """One row per run: rho, dt_fraction, status, stop_reason, steps, all-finite."""
    rows = []
    for s in spec_list:
        path = run_path(directory, s.run_id)
        data = read_run(path)  # once per file
        attrs = data["attrs"]
        rows.append(
            dict(
                rho=s.rho,
                dt_fraction=s.integration.dt_fraction,
                status=attrs["status"],
                stop_reason=attrs["stop_reason"],
                steps=attrs.get("steps", 0),
                finite=finite_file(path, data),
                has_observables="jammed" in data.get("observables@attrs", {}),
            )
        )
    return pd.DataFrame(rows)


def markdown(rows: pd.DataFrame) -> str:
    """rho down, dt_fraction across: the stop reason of each run (ok = completed)."""
    cells = rows.assign(
        cell=np.where(rows["status"] == "complete", "ok", rows["stop_reason"].astype(str))
    )
    grid = cells.pivot(index="rho", columns="dt_fraction", values="cell")
    head = "| ρ \\ h/t_c | " + " | ".join(f"{c:g}" for c in grid.columns) + " |"
    lines = [head, "|" + "---|" * (len(grid.columns) + 1)]
    for rho, r in grid.iterrows():
        lines.append(f"| {rho:g} | " + " | ".join(str(v) for v in r) + " |")
    return "\n".join(lines)
