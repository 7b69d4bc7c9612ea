"""`jamsweep reduce` reduces what you mean: a config's runs or `--where` filters, and no silent
mix of protocols (analysis/selection.py)."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from conftest import write_campaign
from typer.testing import CliRunner

from jamsweep.cli import app


def _cli(*args: str):
    return CliRunner().invoke(app, [*map(str, args)])


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """An edited config re-run into the same directory: one sample, hybrid runs then damped."""
    tmp = tmp_path_factory.mktemp("mixed")
    hybrid, out = write_campaign(tmp, "hybrid", relax={"method": "hybrid", "damped_time": 1.0})
    assert _cli("run", hybrid, "-j", "1").exit_code == 0
    damped, _ = write_campaign(tmp, "damped", relax={"method": "damped", "max_time": 2.0})
    assert _cli("run", damped, "-j", "1").exit_code == 0
    return hybrid, damped, out


def _tables(out):
    runs = pd.read_csv(out / "tables" / "runs.csv")
    return runs, json.loads((out / "tables" / "fits.json").read_text())


def test_a_bare_directory_that_mixes_relax_methods_is_refused(mixed):
    """Before, this reduced all four runs into one table with only a warning."""
    _, _, out = mixed
    fits = out / "tables" / "fits.json"
    before = fits.read_bytes() if fits.exists() else None
    done = _cli("reduce", out)
    assert done.exit_code == 2, done.output
    assert "mix protocols" in done.output
    assert "2 runs with protocol=independent, relax_method=hybrid" in done.output
    assert "2 runs with protocol=independent, relax_method=damped" in done.output
    assert "runs differ in relax_method" in done.output and "--allow-mixed" in done.output
    assert (fits.read_bytes() if fits.exists() else None) == before  # nothing written


def test_allow_mixed_reduces_everything_and_says_so(mixed, tmp_path):
    _, _, out = mixed
    done = _cli("reduce", out, "--allow-mixed")
    assert done.exit_code == 0, done.output
    assert "runs differ in relax_method" in done.output
    runs, fits = _tables(out)
    assert len(runs) == 4 and set(runs["relax_method"]) == {"hybrid", "damped"}
    assert fits["warnings"] == ["sample rho=1.4 seed=1 N=32: runs differ in relax_method"]
    assert fits["selection"]["allow_mixed"] is True


@pytest.mark.parametrize("how", ["config", "where"])
def test_a_config_or_a_filter_reduces_only_its_runs(mixed, how):
    hybrid, damped, out = mixed
    stale = out / "tables" / "collapse.csv"  # as a quasistatic selection would have left
    stale.parent.mkdir(exist_ok=True)
    stale.write_text("delta_phi\n")
    if how == "config":
        done = _cli("reduce", "--config", damped)  # the directory is the config's output
        reason = f"2 runs not in {damped}"
    else:
        done = _cli("reduce", out, "--where", "relax_method=damped", "--where", "rho=1.4")
        reason = "2 runs relax_method=hybrid (not damped)"
    assert done.exit_code == 0, done.output
    assert f"left out: {reason}" in done.output
    runs, fits = _tables(out)
    assert len(runs) == 2 and set(runs["relax_method"]) == {"damped"}
    assert fits["counts"]["left_out"] == 2 and fits["selection"]["left_out"] == [reason]
    assert fits["warnings"] == []
    assert not stale.exists()  # no table of an earlier reduction is left beside these


@pytest.mark.parametrize(
    "args, message",
    [
        (["--where", "colour=red"], "--where colour: not a run-table column"),
        (["--where", "relax_method"], "use KEY=VALUE"),
        (["--where", "relax_method=fire"], "no complete runs with observables"),
    ],
)
def test_bad_selections_are_clean_errors(mixed, args, message):
    _, _, out = mixed
    done = _cli("reduce", out, *args)
    assert done.exit_code == 2 and message in done.output, done.output


def test_a_bad_config_or_no_directory_is_a_clean_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: {rho: [0.5]}\n")
    done = _cli("reduce", "--config", bad)
    assert done.exit_code == 2 and "bad.yaml" in done.output, done.output
    done = _cli("reduce")
    assert done.exit_code == 2 and "--config" in done.output
