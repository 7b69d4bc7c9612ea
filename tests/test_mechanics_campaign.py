"""`jamsweep mechanics DIR` over a campaign's static runs, and the mechanics in reduce: files
beside the runs (the run files untouched), resume, --force, stops, the run table's columns,
and fits that recover planted laws."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import figures_draw_on_given_axes
from typer.testing import CliRunner

from jamsweep.analysis import mechanics as mech_fits
from jamsweep.campaign.mechanics import mechanics_path, read_mechanics
from jamsweep.cli import app


def cli(*args):
    return CliRunner().invoke(app, [*map(str, args)])


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A quasistatic campaign (N = 64, two samples, four states) and a growth one (N = 64,
    unjammed and jammed runs), run."""
    tmp = tmp_path_factory.mktemp("mech")
    configs = {
        "qs": {
            "protocol": "quasistatic",
            "grid": {
                "seeds": [1, 2],
                "delta_phi": {"start": 1e-4, "stop": 1e-1, "num": 4, "log": True},
            },
        },
        "growth": {"grid": {"phi": [0.75, 0.88], "seeds": [1]}},
    }
    out = {}
    for name, changes in configs.items():
        cfg = {"name": name, "output": str(tmp / name), "system": {"n_particles": 64}} | changes
        path = tmp / f"{name}.yaml"
        path.write_text(yaml.safe_dump(cfg))
        assert cli("run", path, "-j", "1").exit_code == 0
        out[name] = tmp / name
    return out


def test_every_static_run_gets_its_mechanics_and_the_runs_are_untouched(campaign):
    out = campaign["qs"]
    before = {p.name: p.read_bytes() for p in (out / "runs").glob("*.h5")}
    done = cli("mechanics", out, "-j", "2")
    assert done.exit_code == 0, done.output
    assert "8 static (jammed): 0 with mechanics, 8 to compute" in done.output
    files = sorted((out / "mechanics").glob("*.h5"))
    assert {p.name for p in files} == set(before)
    assert {p.name: p.read_bytes() for p in (out / "runs").glob("*.h5")} == before
    m = read_mechanics(files[0])
    assert m.scalars["run_results_version"] >= 2 and m.scalars["zero_modes"] == 2
    assert len(m.arrays["omega2"]) == 2 * m.scalars["n_network"]
    again = cli("mechanics", out)
    assert "8 with mechanics, 0 to compute" in again.output
    stamp = files[0].stat().st_mtime_ns
    assert cli("mechanics", out, "--force", "-j", "1").exit_code == 0
    assert files[0].stat().st_mtime_ns != stamp


def test_only_jammed_runs_have_mechanics(campaign):
    out = campaign["growth"]
    done = cli("mechanics", out, "-j", "1")
    assert done.exit_code == 0 and "2 complete, 1 static (jammed)" in done.output, done.output
    assert len(list((out / "mechanics").glob("*.h5"))) == 1


def test_a_run_redone_makes_its_mechanics_stale(campaign, tmp_path):
    """`jamsweep run --force` writes the run file again: its mechanics file no longer belongs to
    it, so reduce leaves it out (and says so) and `jamsweep mechanics` recomputes it."""
    import shutil

    out = tmp_path / "growth"
    shutil.copytree(campaign["growth"], out)
    cfg = tmp_path / "growth.yaml"
    cfg.write_text(
        (campaign["growth"].parent / "growth.yaml")
        .read_text()
        .replace(str(campaign["growth"]), str(out))
    )
    assert cli("mechanics", out).exit_code == 0
    assert "1 with mechanics, 0 to compute" in cli("mechanics", out).output
    assert cli("run", cfg, "--force", "-j", "1").exit_code == 0
    done = cli("reduce", out)
    assert "mechanics: 2 of 2 runs have none, 1 of them stale" in done.output, done.output
    again = cli("mechanics", out)
    assert "0 with mechanics, 1 to compute" in again.output, again.output
    assert "mechanics of 1 runs (1 without)" in cli("reduce", out).output


def test_a_spent_budget_starts_nothing_and_says_to_continue(campaign, tmp_path):
    import shutil

    out = tmp_path / "qs"
    shutil.copytree(campaign["qs"], out, ignore=shutil.ignore_patterns("mechanics"))
    done = cli("mechanics", out, "--max-wall", "0s")
    assert done.exit_code == 0 and "8 not started" in done.output, done.output
    assert not list((out / "mechanics").glob("*.h5"))


def test_reduce_carries_the_mechanics_into_its_tables(campaign):
    out = campaign["qs"]
    cli("mechanics", out)
    done = cli("reduce", out)
    assert done.exit_code == 0, done.output
    assert "mechanics of 8 runs (0 without)" in done.output
    runs = pd.read_csv(out / "tables" / "runs.csv")
    for column in mech_fits.REQUIRED:
        assert runs[column].notna().all(), column
    fits = json.loads((out / "tables" / "fits.json").read_text())["mechanics"]
    assert fits["n_with"] == 8 and "gamma" in fits["moduli"]["exponents"]
    b = fits["bulk_modulus_at_jamming"]["1.4"]["value"]
    assert 0.2 < b < 0.6  # B/k_n stays finite at jamming
    assert cli("reduce", out, "--figures").exit_code == 0
    for name in ("mech01_dos", "mech02_moduli", "mech03_collapse"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000, name
    drawn = figures_draw_on_given_axes(out / "tables")
    assert {"mech01_dos", "mech02_moduli", "mech03_collapse"} <= set(drawn)
    dos = pd.read_csv(out / "tables" / "mechanics_dos.csv")
    assert set(dos["n_states"]) == {2}  # two samples per delta_phi
    # over several N, D(omega) is of the largest N only (here: each state again as N/2)
    from jamsweep.analysis.mechanics import dos_table

    halves = runs.assign(n_particles=runs["n_particles"] // 2)
    mixed = dos_table(out, pd.concat([runs, halves], ignore_index=True))
    assert set(mixed["n_states"]) == {2}
    assert set(mixed["n_particles"]) == set(runs["n_particles"])
    mechanics_path(out, runs["run_id"][0]).unlink()
    done = cli("reduce", out)
    assert "mechanics of 7 runs (1 without)" in done.output
    runs = pd.read_csv(out / "tables" / "runs.csv")
    assert runs["bulk_modulus"].isna().sum() == 1


def test_a_growth_campaign_without_mechanics_has_empty_cells_and_says_so(campaign):
    out = campaign["growth"]
    for p in (out / "mechanics").glob("*.h5"):
        p.unlink()
    done = cli("reduce", out)
    assert done.exit_code == 0 and "mechanics: 2 of 2 runs have none" in done.output, done.output
    runs = pd.read_csv(out / "tables" / "runs.csv")
    assert "shear_modulus" in runs and runs["shear_modulus"].isna().all()


def test_the_fits_recover_planted_laws():
    """G = 0.3 k dphi^0.5, B = 0.35 k + 0.5 k dphi, omega* = 2 dz, dz = 3 dphi^0.5 with 2 %
    noise over 8 samples of two rho: gamma, gamma_GB, a, b and B at jamming come back."""
    rng = np.random.default_rng(7)
    rows = []
    for rho in (1.4, 2.4):
        for seed in range(8):
            for dphi in np.geomspace(1e-5, 1e-1, 9):
                noise = np.exp(0.02 * rng.standard_normal(3))
                dz = 3 * np.sqrt(dphi) * noise[2]
                rows.append(
                    dict(
                        rho=rho,
                        seed=seed,
                        n_particles=256,
                        k_n=1.0,
                        jammed=1,
                        delta_phi=dphi,
                        pressure=0.5 * dphi,
                        delta_z=dz,
                        shear_modulus=0.3 * np.sqrt(dphi) * noise[0],
                        bulk_modulus=0.35 + 0.5 * dphi * noise[1],
                        omega_star=2 * dz,
                        omega_star_resolved=1,
                        strain_stable=int(dphi > 1e-4),
                        negative_modes=0,
                        extra_zero_modes=0,
                    )
                )
    runs = pd.DataFrame(rows)
    fits = mech_fits.fits(runs, runs)
    e = fits["moduli"]["exponents"]
    assert e["gamma"]["value"] == pytest.approx(0.5, abs=0.01)
    assert e["gamma"]["stderr"] < 0.03
    assert e["gamma_GB"]["value"] == pytest.approx(0.5, abs=0.02)
    assert fits["omega_star"]["omega_star_vs_delta_z"]["value"] == pytest.approx(1.0, abs=0.01)
    assert fits["omega_star"]["omega_star_vs_delta_phi"]["value"] == pytest.approx(0.5, abs=0.01)
    assert fits["bulk_modulus_at_jamming"]["1.4"]["value"] == pytest.approx(0.35, abs=1e-3)
    unstable = {
        u["delta_phi_from"]: u["strain_unstable"] for u in fits["instability"]["by_delta_phi"]
    }
    assert unstable[1e-5] == 1.0 and unstable[1e-2] == 0.0
    # G N = 0.3 / sqrt(0.5) (p N^2)^(1/2) here, fitted above p N^2 = 100 (4 states a sample)
    branch = fits["collapse"]["per_n"]["256"]
    assert branch["slope"] == pytest.approx(0.5, abs=0.01)
    assert branch["amplitude"] == pytest.approx(0.3 / np.sqrt(0.5), rel=0.05)
    assert branch["n_samples"] == 16 and branch["n_g_nonpositive"] == 0
    # the same states as N = 1024: p N^2 x 16, G N x 4: on the same branch (that is the collapse)
    from jamsweep.analysis.results import Mechanics
    from jamsweep.analysis.summary import mechanics_over_n_lines

    both = pd.concat([runs, runs.assign(n_particles=1024)], ignore_index=True)
    over_n = Mechanics.model_validate(mech_fits.fits(both, both))
    assert over_n.collapse.per_n["1024"].amplitude == pytest.approx(branch["amplitude"], rel=0.05)
    assert mechanics_over_n_lines(Mechanics.model_validate(fits)) == []  # one N: no table
    lines = mechanics_over_n_lines(over_n)
    cells = [r.split("|")[1].strip() for r in lines if r.startswith("|")]
    assert [c for c in cells if c.isdigit()] == ["256", "1024"]


def test_docs_schema_names_everything_in_a_mechanics_file(campaign):
    """docs/hdf5.md's mechanics section: every attribute and dataset of a written file, and
    nothing else."""
    import re
    from pathlib import Path

    import h5py

    out = campaign["qs"]
    cli("mechanics", out)
    doc = (Path(__file__).resolve().parents[1] / "docs" / "hdf5.md").read_text()
    section = doc.split("## Mechanics files")[1]
    documented = set(re.findall(r"`([\w/]+)`", section))
    path = sorted((out / "mechanics").glob("*.h5"))[0]
    with h5py.File(path) as f:
        in_file = set(f.attrs)
        f.visititems(lambda name, obj: in_file.add(name) if isinstance(obj, h5py.Dataset) else None)
    assert in_file <= documented, in_file - documented
    table_names = set(re.findall(r"^\| `([\w/]+)`", section, flags=re.M))
    assert table_names <= in_file | {"dos/edges", "dos/values"}, table_names - in_file


def test_full_spectrum_max_n_keeps_the_stability_and_drops_only_the_full_spectrum(
    campaign, tmp_path
):
    """--full-spectrum-max-n below the networks' size: the lowest modes only, so the same
    stability verdicts and lowest eigenvalues, no D(omega) (a full spectrum is (2N)^3)."""
    import shutil

    out = tmp_path / "qs"
    shutil.copytree(campaign["qs"], out, ignore=shutil.ignore_patterns("mechanics"))
    full = tmp_path / "full"
    shutil.copytree(campaign["qs"], full, ignore=shutil.ignore_patterns("mechanics"))
    assert cli("mechanics", full).exit_code == 0
    done = cli("mechanics", out, "--full-spectrum-max-n", "8")
    assert done.exit_code == 0, done.output
    for path in sorted((out / "mechanics").glob("*.h5")):
        low, whole = read_mechanics(path), read_mechanics(full / "mechanics" / path.name)
        assert low.scalars["spectrum_complete"] == 0 and whole.scalars["spectrum_complete"] == 1
        for key in ("bulk_modulus", "shear_modulus", "strain_stable", "negative_modes"):
            assert low.scalars[key] == pytest.approx(whole.scalars[key], rel=1e-9), key
        k = len(low.arrays["omega2"])
        assert 0 < k < len(whole.arrays["omega2"])
        np.testing.assert_allclose(low.arrays["omega2"], whole.arrays["omega2"][:k], atol=1e-9)
    assert cli("reduce", out).exit_code == 0
    assert (out / "tables" / "mechanics_dos.csv").read_text().strip() == ""  # no D(omega)
