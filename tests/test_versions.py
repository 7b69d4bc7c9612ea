"""Versions that mean something: the stored numbers of a fixed set of small runs, one campaign
per protocol and relaxation method, are fingerprinted, and the fingerprint is recorded with the
results version (tests/data/results-fingerprint.json). A change of code that changes a stored
number fails here until RESULTS_VERSION is raised (jamsweep/_version.py), CHANGELOG.md says what
changed, and the new fingerprint is recorded:

    .venv/bin/python tests/test_versions.py --write

Numba compiles for the host CPU, so bitwise equality is promised per CPU model: the record keeps
one fingerprint per CPU it was written on (`--write` adds this one), and on another CPU the
comparison is skipped (and says so)."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import pytest

from jamsweep._version import RESULTS_VERSION, __version__, git_commit, provenance
from jamsweep.campaign.config import parse_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.campaign.mechanics import mechanics_path
from jamsweep.campaign.store import read_info, read_run, run_path, stored_numbers
from jamsweep.campaign.task import MechanicsTask, make_tasks

RECORD = Path(__file__).parent / "data" / "results-fingerprint.json"
ROOT = Path(__file__).resolve().parents[1]

SMALL = {"system": {"n_particles": 32}, "growth": {"rate": 0.4}}
CAMPAIGNS = {
    "independent-hybrid": {"grid": {"phi": [0.8, 0.88]}, "relax": {"method": "hybrid"}},
    "independent-damped": {"grid": {"phi": [0.88]}, "relax": {"method": "damped", "max_time": 5}},
    "independent-fire": {"grid": {"phi": [0.88]}, "relax": {"method": "fire"}},
    "shared-growth": {"protocol": "shared-growth", "grid": {"phi": [0.8, 0.88]}},
    "quasistatic": {
        "protocol": "quasistatic",
        "grid": {"delta_phi": [1e-3, 1e-2]},
        "quasistatic": {"resolution": 1e-5},
    },
}


def host_cpu() -> str:
    from llvmlite import binding

    return binding.get_host_cpu_name()


def fingerprint(directory: Path) -> dict[str, str]:
    """campaign name -> SHA-256 over the stored numbers of its run files, in run-id order."""
    out = {}
    for name, changes in CAMPAIGNS.items():
        cfg = parse_config({"name": name, "output": str(directory / name)} | SMALL | changes)
        specs = expand_grid(cfg)
        for task in make_tasks(specs):
            rows = task.execute(directory / name)
            assert all(r.status.written for r in rows), rows
        h = hashlib.sha256()
        for spec in sorted(specs, key=lambda s: s.run_id):
            h.update(
                json.dumps(
                    stored_numbers(run_path(directory / name, spec.run_id)), sort_keys=True
                ).encode()
            )
        out[name] = h.hexdigest()
    # the mechanics of the quasistatic states (jamsweep mechanics)
    qs = directory / "quasistatic"
    specs = expand_grid(parse_config({"output": str(qs)} | SMALL | CAMPAIGNS["quasistatic"]))
    rows = MechanicsTask(specs).execute(qs)
    assert all(r.status == "complete" for r in rows), rows
    h = hashlib.sha256()
    for spec in sorted(specs, key=lambda s: s.run_id):
        h.update(
            json.dumps(stored_numbers(mechanics_path(qs, spec.run_id)), sort_keys=True).encode()
        )
    out["quasistatic-mechanics"] = h.hexdigest()
    return out


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    directory = tmp_path_factory.mktemp("fingerprint")
    return directory, fingerprint(directory)


def test_stored_numbers_change_only_with_the_results_version(made):
    record = json.loads(RECORD.read_text())
    redo = "then record it: .venv/bin/python tests/test_versions.py --write"
    assert record["results_version"] == RESULTS_VERSION, (
        f"RESULTS_VERSION is {RESULTS_VERSION} but the fingerprint is of results version "
        f"{record['results_version']}: {redo}"
    )
    recorded = record["cpus"].get(host_cpu())
    if recorded is None:
        pytest.skip(
            f"fingerprint recorded on {', '.join(record['cpus'])} CPUs, this is {host_cpu()}"
        )
    changed = [k for k, v in made[1].items() if recorded.get(k) != v]
    assert not changed, (
        f"stored numbers changed ({', '.join(changed)}) under results version "
        f"{RESULTS_VERSION}: raise RESULTS_VERSION in jamsweep/_version.py, say what changed "
        f"in CHANGELOG.md, {redo}"
    )


def test_every_file_records_its_versions_and_commit(made):
    directory, _ = made
    for path in sorted(directory.rglob("runs/*.h5")):
        attrs = read_run(path)["attrs"]
        assert attrs["results_version"] == read_info(path).results_version == RESULTS_VERSION
        assert attrs["jamsweep_version"] == __version__
        assert attrs["git_commit"] == git_commit()
    if (ROOT / ".git").exists():  # a checkout: the commit is a 40-digit hash
        assert len(git_commit().removesuffix("+dirty")) == 40


def test_the_changelog_names_this_version():
    text = (ROOT / "CHANGELOG.md").read_text()
    assert f"## {__version__} (results version {RESULTS_VERSION})" in text
    assert provenance()["results_version"] == RESULTS_VERSION


def test_runs_of_another_results_version_are_named_and_not_mixed(tmp_path):
    """A directory where half the runs say they were made by results version 1 (as files from
    before 0.2.0 are read): status and run name it, reduce refuses the mix (exit 2) unless told,
    and --where results_version=N reduces one version's runs."""
    import h5py
    from conftest import write_campaign
    from typer.testing import CliRunner

    from jamsweep.cli import app

    def cli(*args):
        return CliRunner().invoke(app, [*map(str, args)])

    cfg, out = write_campaign(tmp_path, "v", relax={"method": "hybrid", "damped_time": 1.0})
    assert cli("run", cfg, "-j", "1").exit_code == 0
    files = sorted((out / "runs").glob("*.h5"))
    assert len(files) >= 2
    for path in files[: len(files) // 2]:
        with h5py.File(path, "r+") as f:
            del f.attrs["results_version"]  # a file written before results versions
    old, new = len(files) // 2, len(files) - len(files) // 2
    note = f"{old} of results version 1, {new} of results version {RESULTS_VERSION} (this one)"
    assert note in cli("status", out).output
    assert note in cli("run", cfg, "-j", "1").output
    done = cli("reduce", out)
    assert done.exit_code == 2 and "results_version=1" in done.output, done.output
    assert cli("reduce", out, "--allow-mixed").exit_code == 0
    done = cli("reduce", out, "--where", f"results_version={RESULTS_VERSION}")
    assert done.exit_code == 0 and f"left out: {old} run" in done.output, done.output


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        prints = fingerprint(Path(tmp))
    record = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    if record.get("results_version") != RESULTS_VERSION:  # a new version: other CPUs' go
        record = dict(results_version=RESULTS_VERSION, cpus={})
    record["cpus"][host_cpu()] = prints
    RECORD.write_text(json.dumps(record, indent=2) + "\n")
    print(f"recorded {RECORD}: results version {RESULTS_VERSION} on {host_cpu()}")
