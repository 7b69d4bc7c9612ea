"""Mechanics files beside the runs: DIR/mechanics/<run_id>.h5, one per static run, derived from
its run file (which is never rewritten), and `mechanics(...)`, the one call for notebooks.

A file holds the scalars of sim.mechanics.measure as root attributes (with the run id, the
provenance and the run's own identity), and its arrays: omega2 (eigenvalues of the dynamical
matrix), participation (of the lowest non-zero modes), dos/edges and dos/values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from jamsweep._version import RESULTS_VERSION, provenance
from jamsweep.campaign.store import (
    StoreError,
    read_final,
    read_info,
    read_table_file,
    run_path,
    write_table_file,
)

MECHANICS = "mechanics"
FORMAT = 1
ARRAYS = {
    "omega2": ("k_n/m_u", "eigenvalues of the dynamical matrix, ascending"),
    "participation": ("1", "participation ratio of the lowest non-zero modes, ascending omega"),
    "dos/edges": ("t_u^-1", "log-spaced bin edges in omega"),
    "dos/values": ("t_u", "D(omega), integrating to 1 over the non-zero modes"),
}


def mechanics_path(directory: Path, run_id: str) -> Path:
    return Path(directory) / MECHANICS / f"{run_id}.h5"


@dataclass
class Mechanics:
    """The mechanics of one static state: scalars (sim.mechanics.SCALARS) and arrays (ARRAYS)."""

    scalars: dict
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    def __getitem__(self, name: str):
        return self.scalars[name]


def mechanics(
    source, diameters=None, box=None, k_n: float | None = None, dense_limit: int | None = None
) -> Mechanics:
    """Elastic constants, stability and vibrational modes of a static state.

    Computed here, never read from a mechanics file (`jamsweep mechanics DIR` stores them).

    Parameters
    ----------
    source
        A run file (`DIR/runs/<run_id>.h5`: its final state), or the (N, 2) positions.
    diameters, box, k_n
        With positions only: the (N,) diameters, the periodic box (a side L or (Lx, Ly)) and
        the spring constant.
    dense_limit
        Every eigenvalue of the Hessian up to this many network particles, the lowest modes
        only above (default `jamsweep.sim.mechanics.DENSE_LIMIT`).

    Returns
    -------
    Mechanics
        `result["bulk_modulus"]`, `result["shear_modulus"]`, `result["strain_stable"]` and
        the other scalars of `result.scalars` (docs/physics.md, mechanics), and
        `result.arrays`: the squared frequencies `omega2` and their participation ratios, and
        with a complete spectrum (up to `dense_limit`) the density of states `dos/edges`,
        `dos/values`.

    Examples
    --------
    >>> import jamsweep
    >>> runs = jamsweep.reduce("results/demo").runs  # after `make demo`
    >>> densest = runs.sort_values("phi").run_id.iloc[-1]
    >>> result = jamsweep.mechanics(f"results/demo/runs/{densest}.h5")
    >>> bool(result["bulk_modulus"] > 0), result["n_network"] > 0
    (True, True)
    """
    from jamsweep.sim.mechanics import DENSE_LIMIT, measure

    if isinstance(source, str | Path):
        state = read_final(Path(source))
        args = (state["positions"], state["diameters"], state["box_length"], state["k_n"])
    else:
        if diameters is None or box is None or k_n is None:
            raise TypeError("mechanics(positions, diameters, box, k_n): all four are needed")
        args = (np.asarray(source, float), np.asarray(diameters, float), box, float(k_n))
    limit = DENSE_LIMIT if dense_limit is None else dense_limit
    return Mechanics(*measure(*args, dense_limit=limit))


def write_mechanics(directory: Path, run_id: str, result: Mechanics, source: dict) -> Path:
    """Store `result` for run `run_id` atomically; `source`: what it was computed from (the
    run's identity_json and results_version)."""
    path = mechanics_path(directory, run_id)
    attrs = dict(result.scalars) | dict(format=FORMAT, run_id=run_id) | provenance()
    attrs |= {f"run_{k}": v for k, v in source.items()}
    write_table_file(path, attrs, result.arrays, ARRAYS)
    return path


def read_mechanics(path: Path) -> Mechanics:
    attrs, arrays = read_table_file(path)
    if attrs.get("format") != FORMAT:
        raise StoreError(f"{path}: not a mechanics file of format {FORMAT}")
    return Mechanics(attrs, arrays)


def current(attrs: dict, run_id: str, run_created_utc: str) -> bool:
    """A mechanics file's attributes belong to this run file as it is now (not to an earlier
    file of the run, redone since with --force) and to this code's results version."""
    return (
        attrs.get("format") == FORMAT
        and attrs.get("run_id") == run_id
        and attrs.get("run_created_utc") == run_created_utc
        and attrs.get("results_version") == RESULTS_VERSION
    )


def mechanics_done(directory: Path, run_id: str) -> bool:
    """A whole, current mechanics file for this run exists."""
    path = mechanics_path(directory, run_id)
    try:
        if not path.exists():
            return False
        run = read_info(run_path(directory, run_id))
        return current(read_table_file(path)[0], run_id, run.created_utc)
    except StoreError:
        return False


def source_of(directory: Path, run_id: str) -> dict:
    """What a mechanics file records of its run: identity, results version, phi, write time."""
    import json

    info = read_info(run_path(directory, run_id))
    return dict(
        identity_json=json.dumps(info.identity, sort_keys=True),
        results_version=info.results_version,
        phi=info.phi,
        created_utc=info.created_utc,
    )
