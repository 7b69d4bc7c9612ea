"""The run store: one self-describing HDF5 file per run, `DIR/runs/<run_id>.h5`.

The only module that imports h5py. A file is built in memory and its bytes are written with plain
I/O under a temporary name in the same directory, then renamed (files.write_bytes_atomic): a file
with the final name is always whole, and a failed write (a full disk, a file-size limit) is an
ordinary OSError that leaves no HDF5 handle on a broken file behind.
The root attributes are stated once, in campaign.schema (which also writes their table in
docs/hdf5.md); SCHEMA_VERSION changes only when a field changes meaning or disappears (adding
fields keeps it).
"""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import h5py
import numba
import numpy as np

from jamsweep._version import provenance
from jamsweep.campaign.datasets import attributes
from jamsweep.campaign.schema import (
    SCHEMA_VERSION,
    TABLE_ATTRS,
    Source,
    final_column,
    root_values,
)
from jamsweep.files import write_bytes_atomic
from jamsweep.sim.spec import RunSpec

RUNS = "runs"


class StoreError(RuntimeError):
    """A run file that cannot be read or trusted; the message names the file."""


def run_path(directory: Path, run_id: str) -> Path:
    return Path(directory) / RUNS / f"{run_id}.h5"


def _dataset(group: h5py.Group, name: str, data, units: str, meaning: str) -> None:
    ds = group.create_dataset(name, data=np.asarray(data))
    ds.attrs["units"] = units
    ds.attrs["meaning"] = meaning


def _put(f: h5py.File, row: str, data, **fields) -> h5py.Dataset:
    """The dataset of `row` of campaign.datasets (its fields filled in), with its units and
    meaning."""
    name, units, meaning = attributes(row, **fields)
    _dataset(f, name, data, units, meaning)
    return f[name]


def write_run(
    directory: Path, result, config_yaml: str = "", observables: tuple[dict, dict] | None = None
) -> Path:
    """Write a SceneResult (and its observables: scalars, arrays) atomically to
    DIR/runs/<run_id>.h5 and return the path."""
    spec: RunSpec = result.spec
    final = run_path(directory, spec.run_id)
    image = io.BytesIO()
    with h5py.File(image, "w") as f:
        _write_contents(f, result, config_yaml)
        if observables is not None:
            _write_observables(f, *observables)
    write_bytes_atomic(final, image.getbuffer())
    return final


def _write_contents(f: h5py.File, result, config_yaml: str) -> None:
    spec: RunSpec = result.spec
    versions = {"numpy": np.__version__, "numba": numba.__version__, "h5py": h5py.__version__}
    f.attrs.update(root_values(Source(result, config_yaml, provenance(), versions)))

    _put(f, "initial/positions", result.initial_positions)
    _put(f, "initial/diameters", result.diameters * spec.initial_fraction)
    _put(f, "final/positions", result.final_positions)
    _put(f, "final/velocities", result.final_velocities)
    _put(f, "final/diameters", result.diameters)
    if result.final is not None:
        f["final"].attrs.update(result.final.stored())
    f.create_group("series")  # empty for a quasistatic state
    for key, val in result.series.arrays().items():
        _put(f, f"series/{key}", val, interval=spec.series_interval)
    g = f.create_group("snapshots/growth_end")
    g.attrs["time"] = result.steps_growth * result.h
    _put(f, "snapshots/growth_end/positions", result.growth_positions)
    _put(f, "snapshots/growth_end/velocities", result.growth_velocities)
    if (jp := result.jamming_point) is not None:
        g = f.create_group("snapshots/jamming_point")
        g.attrs.update({"box_length": jp.box_length, "phi": jp.phi})
        _put(f, "snapshots/jamming_point/positions", jp.positions)
    for k, (t, pos, vel) in enumerate(result.snapshots):
        g = f.create_group(f"snapshots/{k}")
        g.attrs["time"] = t
        _put(f, "snapshots/{k}/positions", pos, k=k)
        _put(f, "snapshots/{k}/velocities", vel, k=k)
    f.create_group("observables")  # filled by the analysis step


def _write_observables(f: h5py.File, scalars: dict, arrays: dict) -> None:
    from jamsweep.sim.observables import SCALARS

    g = f["observables"]
    for key, val in scalars.items():
        g.attrs[key] = val
        if key in SCALARS:
            g.attrs[f"{key}.units"] = SCALARS[key][0]
    for key, val in arrays.items():
        _put(f, f"observables/{key}", val)


@dataclass(frozen=True)
class RunInfo:
    """The attributes of a run file that status and resume need (no datasets are read)."""

    path: Path
    run_id: str
    status: str
    stop_reason: str
    rho: float
    phi: float
    seed: int
    message: str
    identity: dict | None  # the spec's identity (grid.RunSpec.identity); None in early files
    results_version: int  # of the code that wrote it (jamsweep._version); 1 before it was kept
    created_utc: str  # when it was written: what derived files (DIR/mechanics) check they follow


def _check_schema(attrs, path: Path) -> None:
    version = attrs.get("schema_version")
    if version is None:
        raise StoreError(f"{path}: not a jamsweep run file (no schema_version)")
    if int(version) > SCHEMA_VERSION:
        raise StoreError(
            f"{path}: schema {version} is newer than this jamsweep ({SCHEMA_VERSION}); "
            "upgrade jamsweep"
        )


def read_info(path: Path) -> RunInfo:
    """Root attributes of a run file; StoreError (naming the file) if it is not a valid one."""
    try:
        with h5py.File(path, "r") as f:
            a = f.attrs
            _check_schema(a, path)
            return RunInfo(
                path=Path(path),
                run_id=str(a["run_id"]),
                status=str(a["status"]),
                stop_reason=str(a["stop_reason"]),
                rho=float(a["rho"]),
                phi=float(a["phi"]),
                seed=int(a["seed"]),
                message=str(a.get("message", "")),
                identity=json.loads(str(a["identity_json"])) if "identity_json" in a else None,
                results_version=int(a.get("results_version", 1)),
                created_utc=str(a.get("created_utc", "")),
            )
    except (OSError, KeyError, ValueError) as err:
        raise StoreError(f"{path}: unreadable or incomplete run file ({err})") from None


def read_row(path: Path) -> dict:
    """One row of the tidy run table: root parameters (schema.TABLE_ATTRS), /final measures
    (schema.final_column) and /observables scalars. Reads attributes only."""
    try:
        with h5py.File(path, "r") as f:  # one open per file: reduce reads thousands
            _check_schema(f.attrs, path)
            row = {k: _plain(f.attrs[k]) for k in TABLE_ATTRS if k in f.attrs}
            row.setdefault("protocol", "independent")  # files from before shared growth
            row.setdefault("results_version", 1)  # files from before results versions
            row |= {final_column(k): _plain(v) for k, v in f["final"].attrs.items()}
            obs = f["observables"].attrs
            row |= {k: _plain(v) for k, v in obs.items() if not k.endswith(".units")}
    except (OSError, KeyError, ValueError) as err:
        raise StoreError(f"{path}: unreadable or incomplete run file ({err})") from None
    return row


# provenance that differs between two invocations of the same code by design
VOLATILE = frozenset(
    {
        "created_utc",
        "run_created_utc",
        "wall_seconds",
        "origin_seconds",
        "mechanics_seconds",
        "host",
        "python_version",
        "numpy_version",
        "numba_version",
        "h5py_version",
        "jamsweep_version",
        "git_commit",
    }
)


def stored_numbers(path: Path) -> dict[str, str]:
    """A SHA-256 digest of every dataset and attribute of a run file, by name ('group/name' and
    'group@attr'), except the VOLATILE provenance and the output path inside the stored config:
    two files of the same run made by code of the same results version give the same dict."""

    def digest(value) -> str:
        if isinstance(value, np.ndarray):
            data = np.ascontiguousarray(value).tobytes()
        else:
            data = repr(_plain(value)).encode()
        return hashlib.sha256(data).hexdigest()

    out = {}
    with h5py.File(path, "r") as f:

        def attrs(name: str, obj) -> None:
            for key, value in obj.attrs.items():
                if key in VOLATILE:
                    continue
                if key == "config_yaml":
                    lines = _plain(value).splitlines()
                    value = "\n".join(x for x in lines if not x.startswith("output:"))
                out[f"{name}@{key}"] = digest(value)

        def visit(name: str, obj) -> None:
            if isinstance(obj, h5py.Dataset):
                out[name] = digest(obj[()])
            attrs(name, obj)

        attrs("", f)
        f.visititems(visit)
    return out


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The datasets under /observables (`forces`, `gxi/edges`, `gxi/values`; those stored)."""
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        g = f.get("observables")
        if g is not None:
            g.visititems(
                lambda name, obj: (
                    out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None
                )
            )
    return out


def read_final(path: Path) -> dict:
    """What the observables are computed from: /final positions and diameters, box_length and
    k_n."""
    with h5py.File(path, "r") as f:
        return dict(
            positions=f["final/positions"][()],
            diameters=f["final/diameters"][()],
            box_length=float(f.attrs["box_length"]),
            k_n=float(f.attrs["k_n"]),
        )


def read_run(path: Path | str) -> dict:
    """Everything in a run file as plain Python and numpy objects.

    Parameters
    ----------
    path
        A run file, `DIR/runs/<run_id>.h5` (its schema: docs/hdf5.md).

    Returns
    -------
    dict
        `"attrs"`: the file's attributes (spec, provenance, how the run ended); every dataset
        under its path (`"final/positions"`, `"series/pressure"`, ...); a group's attributes
        under `"<group>@attrs"` (`"final@attrs"`: the final state's measures,
        `"observables@attrs"`: its observables).

    Raises
    ------
    StoreError
        If the file is missing, unreadable or not a run file of a known schema.

    Examples
    --------
    >>> import glob, jamsweep
    >>> path = sorted(glob.glob("results/demo/runs/*.h5"))[0]  # after `make demo`
    >>> data = jamsweep.read_run(path)
    >>> data["attrs"]["status"], data["final/positions"].shape[1]
    ('complete', 2)
    """
    path = Path(path)
    read_info(path)
    out: dict = {}
    with h5py.File(path, "r") as f:
        out["attrs"] = {k: _plain(v) for k, v in f.attrs.items()}

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
            elif obj.attrs:
                out[f"{name}@attrs"] = {k: _plain(v) for k, v in obj.attrs.items()}

        f.visititems(visit)
    return out


def write_table_file(
    path: Path, attrs: dict, arrays: dict[str, np.ndarray], units: dict[str, tuple[str, str]]
) -> None:
    """A small self-describing HDF5 file of root attributes and datasets (each with `units` and
    `meaning` from `units`, by name), written atomically: the derived files beside the runs
    (DIR/mechanics/<run_id>.h5, campaign.mechanics)."""
    image = io.BytesIO()
    with h5py.File(image, "w") as f:
        f.attrs.update({k: v for k, v in attrs.items() if v is not None})
        for name, data in arrays.items():
            _dataset(f, name, data, *units.get(name, ("", "")))
    write_bytes_atomic(path, image.getbuffer())


def read_table_file(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(root attributes, datasets by name) of a write_table_file file; StoreError if unreadable."""
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: _plain(v) for k, v in f.attrs.items()}
            arrays: dict[str, np.ndarray] = {}
            f.visititems(
                lambda name, obj: (
                    arrays.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None
                )
            )
    except (OSError, KeyError, ValueError) as err:
        raise StoreError(f"{path}: unreadable ({err})") from None
    return attrs, arrays


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, bytes):
        return v.decode()
    return v
