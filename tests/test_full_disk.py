"""A full disk is a clean error: real `jamsweep` subprocesses under a file-size limit
(RLIMIT_FSIZE, what `ulimit -f` sets; writes past it fail with EFBIG as on a full disk).

Each case checks the exit status (1, not a crash), the message, that no temporary is left, and
that nothing written before is lost."""

from __future__ import annotations

import resource
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml

KIB = 1024


def _jamsweep(args: list[str], limit: int | None = None) -> subprocess.CompletedProcess:
    def set_limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return subprocess.run(
        [sys.executable, "-m", "jamsweep.cli", *args],
        preexec_fn=set_limit if limit is not None else None,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _config(tmp_path: Path, name: str) -> Path:
    cfg = {
        "name": name,
        "output": str(tmp_path / name),
        "system": {"n_particles": 64},
        "grid": {"rho": [1.4], "phi": [0.84, 0.85], "seeds": [1]},
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The two runs written without a limit (this also fills numba's cache, which the limited
    processes could not write)."""
    tmp = tmp_path_factory.mktemp("reference")
    done = _jamsweep(["run", str(_config(tmp, "ref")), "-j", "1"])
    assert done.returncode == 0, done.stdout + done.stderr
    return tmp / "ref"


def _temporaries(directory: Path) -> list[Path]:
    return list(directory.rglob("*.tmp"))


def _same_run(a: Path, b: Path) -> None:
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        for group in ("initial", "final"):
            for name in fa[group]:
                assert np.array_equal(fa[group][name][()], fb[group][name][()]), (group, name)


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_run_past_the_file_size_limit_is_a_write_error(tmp_path, reference, jobs):
    """Both runs are write errors, exit 1 (with -j 1 this was a segfault at exit, status 139,
    from h5py handles on the broken file), no temporary; without the limit they complete."""
    cfg = _config(tmp_path, "limited")
    done = _jamsweep(["run", str(cfg), "-j", jobs], limit=40 * KIB)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "0 complete, 0 failed, 2 write error" in done.stdout
    assert "File too large" in done.stdout + done.stderr
    assert "decrement id ref count" not in done.stderr  # no HDF5 handle left on a broken file
    out = tmp_path / "limited"
    assert not list((out / "runs").iterdir()) and not _temporaries(out)
    again = _jamsweep(["run", str(cfg), "-j", jobs])
    assert again.returncode == 0 and "2 to run" in again.stdout, again.stdout + again.stderr
    for path in (reference / "runs").glob("*.h5"):
        _same_run(path, out / "runs" / path.name)


def test_checkpoints_past_the_limit_warn_and_the_run_goes_on(tmp_path, reference):
    """Restart points that cannot be written are reported and the run continues; its result
    (too large as well) is a write error, and nothing is left in checkpoints/."""
    cfg = _config(tmp_path, "limited")
    done = _jamsweep(["run", str(cfg), "-j", "1", "--checkpoint-every", "0.01s"], limit=8 * KIB)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "could not write checkpoint" in done.stderr and "File too large" in done.stderr
    assert "2 write error" in done.stdout
    out = tmp_path / "limited"
    assert not _temporaries(out)
    checkpoints = out / "checkpoints"
    assert not (checkpoints.exists() and any(checkpoints.iterdir()))


def test_reduce_past_the_limit_keeps_the_previous_tables(tmp_path, reference):
    """The tables of a reduction are replaced together: when one cannot be written (here
    runs.parquet, about 32 KiB, under a 20 KiB limit that the CSV files fit in), the previous
    set stays, whole and unmixed, and reduce exits 1 naming the tables directory."""
    out = tmp_path / "ref"
    (out / "runs").mkdir(parents=True)
    first, second = sorted((reference / "runs").glob("*.h5"))
    shutil.copy(first, out / "runs")
    assert _jamsweep(["reduce", str(out)]).returncode == 0
    before = {p.name: p.read_bytes() for p in (out / "tables").iterdir()}
    shutil.copy(second, out / "runs")
    done = _jamsweep(["reduce", str(out)], limit=20 * KIB)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "tables not written" in done.stderr and "File too large" in done.stderr
    assert {p.name: p.read_bytes() for p in (out / "tables").iterdir()} == before
    assert len(pd.read_csv(out / "tables" / "runs.csv")) == 1
    assert not _temporaries(out)
    assert _jamsweep(["reduce", str(out)]).returncode == 0
    assert len(pd.read_csv(out / "tables" / "runs.csv")) == 2
