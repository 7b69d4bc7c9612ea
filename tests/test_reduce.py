"""reduce beyond phi_c and the power laws: the g_plus bin-width machinery, the Eq. 16-21
coefficients, --recompute, the summary and the figures, on planted data and a real campaign."""

import json

import numpy as np
import pandas as pd
import pytest
from conftest import figures_draw_on_given_axes, random_disks, write_campaign
from scipy.optimize import curve_fit
from typer.testing import CliRunner

from jamsweep.analysis import fit, forcefit
from jamsweep.analysis.summary import summary
from jamsweep.cli import app
from jamsweep.sim import observables as obs


def test_merged_g_plus_equals_a_direct_coarser_binning():
    """Merging k fine bins is binning at k times the width (the maximum over the fine range)."""
    pos, diam, L = random_disks(600, 0.84, 1.4, seed=3)
    e1, g1 = obs.gxi(pos, diam, L, obs.GxiBinning(fine_width=2e-3))
    for k in (1, 2, 4):
        ek, gk = obs.gxi(pos, diam, L, obs.GxiBinning(fine_width=k * 2e-3))
        fine = (ek[:-1] >= 0.95 - 1e-9) & (ek[1:] <= 1.0 + 1e-12)
        assert obs.g_plus_merged(e1, g1, k) == pytest.approx(gk[fine].max(), rel=1e-12)


def test_merged_g_plus_is_the_shell_weighted_mean():
    edges = np.array([0.5, 0.9, 0.99, 0.995, 1.0, 1.01])
    g = np.array([1.0, 1.0, 4.0, 2.0, 1.0])
    shell = edges[3:5] ** 2 - edges[2:4] ** 2
    assert obs.g_plus_merged(edges, g, 2) == pytest.approx(np.dot(g[2:4], shell) / shell.sum())
    assert obs.g_plus_merged(edges, g, 1) == 4.0
    assert np.isnan(obs.g_plus_merged(edges, g, 4))  # fewer fine bins than one group


# a well-conditioned Eq. 15 (the report's A0 is barely determined: A1 f*^0.23 mimics it)
INTERIOR = (0.4, 0.8, 1.0, 0.5, 0.3)


REPORT_LAW = tuple(forcefit.REPORT_FORCE_FIT.values())


def _eq15_sample(rng, n, scale, params=REPORT_LAW):
    """n forces drawn from Eq. 15 with `params` (by rejection), times `scale`."""
    out = []
    while sum(map(len, out)) < n:
        f = rng.random(4 * n) * 6.0
        out.append(f[rng.random(f.size) < forcefit.force_law(f, *params)])
    return np.concatenate(out)[:n] * scale


def test_unscaled_coefficients_are_the_direct_fit_of_eq16():
    f = _eq15_sample(np.random.default_rng(4), 100_000, 3.7e-3, INTERIOR)
    got = forcefit.unscaled_coefficients(f)
    mean_f = f.mean()
    counts, edges = np.histogram(f, bins=40, range=(0.0, 4.0 * mean_f))
    width = np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    p0 = [got["B0"], got["B1"], got["b0"], got["b1"], got["b2"]]
    popt, _ = curve_fit(
        forcefit.force_law,
        mid,
        counts / (f.size * width),
        p0=[1.1 * p for p in p0],
        sigma=np.sqrt(np.maximum(counts, 1)) / (f.size * width),
        bounds=(0, np.inf),
        x_scale=np.abs(p0),
        maxfev=20000,
    )
    for name, direct in zip(("B0", "B1", "b0", "b1", "b2"), popt, strict=True):
        assert got[name] == pytest.approx(direct, rel=1e-4), name
    # and it is the planted law: forces c f with f ~ law(f) / Z have P(F) = law(F / c) / (c Z)
    from scipy.integrate import quad

    c = 3.7e-3
    A0, A1, a0, a1, a2 = INTERIOR
    Z = quad(lambda x: forcefit.force_law(x, *INTERIOR), 0, np.inf)[0]
    B0, B1, b0, b1, b2 = p0  # compared in units of c: B1 alone swings with b0 as c^-b0
    got_scaled = [B0 * c, B1 * c ** (1 + b0), b0, b1 * c, b2 * c**2]
    np.testing.assert_allclose(got_scaled, [A0 / Z, A1 / Z, a0, a1, a2], rtol=0.15)


def test_coefficient_scalings_recover_eqs_17_to_21():
    """Forces of each run drawn from one Eq. 15 law scaled by <f> = c(rho) delta_phi: Eq. 16's
    coefficients scale as B0 ~ dphi^-1, B1 ~ dphi^-(1 + a0), b1 ~ dphi^-1, b2 ~ dphi^-2."""
    rng = np.random.default_rng(8)
    rows = []
    for rho, c in ((1.4, 0.3), (2.4, 0.2)):
        for seed in range(4):
            for dphi in np.geomspace(1e-3, 5e-2, 5):
                forces = _eq15_sample(rng, 30_000, c * dphi, INTERIOR)
                coeffs = forcefit.unscaled_coefficients(forces, a0=INTERIOR[2])
                rows.append(dict(rho=rho, seed=seed, n_particles=1024, delta_phi=dphi, **coeffs))
    res = fit.power_laws(pd.DataFrame(rows), laws=forcefit.COEFFICIENT_LAWS)
    want = {"B0": -1.0, "B1": -(1.0 + INTERIOR[2]), "b1": -1.0, "b2": -2.0}
    for name, exponent in want.items():
        got = res["exponents"][name]
        assert abs(got["value"] - exponent) < 4 * got["stderr"], (name, got)
        assert got["stderr"] < 0.1, (name, got)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A real small campaign across phi_c: N = 128, rho = 1.4, 2 seeds."""
    tmp = tmp_path_factory.mktemp("reduce")
    path, out = write_campaign(
        tmp,
        system={"n_particles": 128},
        grid={"rho": [1.4], "phi": [0.78, 0.80, 0.82, 0.86, 0.88, 0.90], "seeds": [1, 2]},
    )
    res = CliRunner().invoke(app, ["run", str(path), "-j", "1"])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(app, ["reduce", str(out), "--figures"])
    assert res.exit_code == 0, res.output
    return out, res.output


def test_reduce_prints_ours_beside_the_report(campaign):
    out, printed = campaign
    fits = json.loads((out / "tables" / "fits.json").read_text())
    assert "| w1 (Eq. 8)" not in printed  # one rho: no weighted sum row
    assert "φ_c(ρ = 1.4), z jump, 2 samples" in printed
    assert "0.962" in printed and "0.076" in printed  # report's eta_plus and A0
    assert summary(fits) in printed
    assert fits["force_coefficients"]["n_fitted"] >= 1
    assert set(fits["g_plus_convergence"]) >= {"n_window", "n_resolved", "eta_plus_fixed_bins"}


def test_reduce_writes_every_figure_and_its_tables(campaign):
    out, _ = campaign
    from jamsweep.analysis.plots import FIGURES

    for name in FIGURES:
        if name.startswith("decades_"):  # quasistatic states only (tests/test_quasistatic.py)
            continue
        if name.startswith("mech"):  # after `jamsweep mechanics` (test_mechanics_campaign.py)
            continue
        png = out / "figures" / f"{name}.png"
        assert png.stat().st_size > 10_000, name
    for table in ("phi_c", "gxi", "force_pdf", "network", "network_disks", "force_coefficients"):
        assert len(pd.read_csv(out / "tables" / f"{table}.csv")) > 0, table


def test_fits_json_is_the_typed_reduction_and_the_figures_read_it(campaign, tmp_path):
    """What reduce returns is what fits.json holds, read back through the same models; figures
    of a fits.json whose field was renamed fail with the field's name instead of leaving a
    curve out."""
    import shutil

    from jamsweep.analysis import plots
    from jamsweep.analysis.reduce import reduce
    from jamsweep.analysis.results import FitsError, load_fits

    out, _ = campaign
    assert reduce(out).fits.to_json() == load_fits(out / "tables" / "fits.json").to_json()
    tables = tmp_path / "tables"
    shutil.copytree(out / "tables", tables)
    data = json.loads((tables / "fits.json").read_text())
    data["exponents"]["eta_plus"]["val"] = data["exponents"]["eta_plus"].pop("value")
    (tables / "fits.json").write_text(json.dumps(data))
    with pytest.raises(FitsError, match="exponents.eta_plus.val"):
        plots.draw_all(tables, tmp_path / "figures")


def test_every_figure_draws_on_the_axes_it_is_given(campaign):
    out, _ = campaign
    drawn = figures_draw_on_given_axes(out / "tables")
    assert len(drawn) >= 12  # every figure of a growth campaign (not the quasistatic, mechanics)


def test_recompute_reproduces_the_stored_observables(campaign):
    out, _ = campaign
    stored = pd.read_parquet(out / "tables" / "runs.parquet").sort_values("run_id")
    res = CliRunner().invoke(app, ["reduce", str(out), "--recompute"])
    assert res.exit_code == 0, res.output
    again = pd.read_parquet(out / "tables" / "runs.parquet").sort_values("run_id")
    assert "recomputed from /final" in res.output
    for col in list(obs.SCALARS) + ["g_plus_w2", "g_plus_r0.25", "delta_phi"]:
        np.testing.assert_array_equal(stored[col].to_numpy(), again[col].to_numpy(), err_msg=col)


def test_recompute_with_finer_bins_changes_only_g(campaign):
    out, _ = campaign
    stored = pd.read_parquet(out / "tables" / "runs.parquet").sort_values("run_id")
    res = CliRunner().invoke(app, ["reduce", str(out), "--recompute", "--gxi-fine-width", "1e-4"])
    assert res.exit_code == 0, res.output
    finer = pd.read_parquet(out / "tables" / "runs.parquet").sort_values("run_id")
    np.testing.assert_array_equal(stored["z"].to_numpy(), finer["z"].to_numpy())
    # the 2x merge of 1e-4 bins is the stored 2e-4 binning
    np.testing.assert_allclose(finer["g_plus_w2"], stored["g_plus_w1"], rtol=1e-12)
    CliRunner().invoke(app, ["reduce", str(out)])  # leave the stored tables for other tests


@pytest.mark.parametrize(
    "args, message",
    [
        (["--gxi-fine-width", "1e-4"], "need --recompute"),
        (["--recompute", "--gxi-fine-width", "-1"], "gxi_fine_width"),
    ],
)
def test_reduce_bad_options_are_clear_errors(campaign, args, message):
    out, _ = campaign
    res = CliRunner().invoke(app, ["reduce", str(out), *args])
    assert res.exit_code == 2 and message in res.output


def test_readings_script_reproduces_reduce_on_our_reading(campaign, tmp_path):
    """benchmarks/readings.py over a reduced campaign: every reading has a row, and our own
    reading (all Delaunay edges, sigma_L) gives reduce's <delta>_G slope exactly."""
    import subprocess
    import sys
    from pathlib import Path

    from jamsweep.analysis import readings

    out, _ = campaign
    script = Path(__file__).parents[1] / "benchmarks" / "readings.py"
    md = tmp_path / "readings.md"
    done = subprocess.run(
        [sys.executable, str(script), str(out), "--out", str(md)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    text = md.read_text()
    fits = json.loads((out / "tables" / "fits.json").read_text())
    slope = fits["delta_g"]["1.4"]
    row = next(line for line in text.splitlines() if line.startswith("| all edges (ours) |"))
    assert row.split("|")[2].strip() == f"{slope['slope']:.3f} ± {slope['slope_stderr']:.3f}"
    pos, diam, L = random_disks(50, 0.5, 1.4, seed=1)
    for name in readings.delta_g_readings(pos, diam, L, 1.4):
        assert f"| {name} |" in text
    assert "| **report** |" in text and "network, f / <f> per run (ours)" in text
    missing = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "nothing")], capture_output=True, text=True
    )
    assert missing.returncode != 0 and "jamsweep reduce" in missing.stderr
