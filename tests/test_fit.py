"""Fits recover planted values; reduce turns a campaign directory into tables."""

import json

import numpy as np
import pandas as pd
import pytest
from conftest import write_campaign
from typer.testing import CliRunner

from jamsweep.analysis import fit, forcefit
from jamsweep.cli import app


def synthetic_runs(phi_c_by_sample: dict, grid: np.ndarray) -> pd.DataFrame:
    rows = []
    for (rho, seed), pc in phi_c_by_sample.items():
        for phi in grid:
            rows.append(dict(rho=rho, seed=seed, n_particles=1024, phi=phi, jammed=int(phi > pc)))
    return pd.DataFrame(rows)


def test_phi_c_per_sample_brackets_the_planted_value():
    rng = np.random.default_rng(3)
    grid = np.round(np.arange(0.80, 0.90, 0.002), 6)
    planted = {(1.4, s): 0.84 + rng.normal(0, 0.004) for s in range(8)}
    samples = fit.phi_c_per_sample(synthetic_runs(planted, grid))
    for r in samples.itertuples():
        truth = planted[(r.rho, r.seed)]
        assert r.phi_lo < truth <= r.phi_hi and r.phi_hi - r.phi_lo == pytest.approx(0.002)
        assert abs(r.phi_c - truth) <= 0.001 + 1e-12
    per = fit.phi_c_per_rho(samples)
    mean = np.mean(list(planted.values()))
    assert abs(per.phi_c.iloc[0] - mean) < 3 * per.stderr.iloc[0]
    runs = fit.add_delta_phi(synthetic_runs(planted, grid), samples)
    assert np.all(np.sign(runs.delta_phi) == np.where(runs.jammed == 1, 1, -1))


def test_sample_without_bracket_is_reported_not_guessed():
    runs = synthetic_runs({(1.4, 1): 0.95}, np.array([0.8, 0.85]))
    s = fit.phi_c_per_sample(runs)
    assert np.isnan(s.phi_c.iloc[0]) and "unjammed" in s.note.iloc[0]


def test_weighted_sum_recovers_planted_weights():
    rng = np.random.default_rng(7)
    rho = np.array([1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4])
    w1, w2, err = 0.1213, 0.9550, 5e-4
    phi_c = w1 * fit.phi_1(rho) + w2 * fit.PHI_2 + rng.normal(0, err, rho.size)
    res = fit.weighted_sum(pd.DataFrame(dict(rho=rho, phi_c=phi_c, stderr=err, n_samples=4)))
    assert abs(res["w1"] - w1) < 3 * res["w1_stderr"]
    assert abs(res["w2"] - w2) < 3 * res["w2_stderr"]
    assert res["dof"] == 5 and len(res["residuals"]) == 7


def test_reduce_a_campaign_directory(tmp_path):
    path, out = write_campaign(tmp_path, seeds=(1, 2))
    assert CliRunner().invoke(app, ["run", str(path), "-j", "1"]).exit_code == 0
    res = CliRunner().invoke(app, ["reduce", str(out)])
    assert res.exit_code == 0, res.output
    runs = pd.read_parquet(out / "tables" / "runs.parquet")
    assert len(runs) == 4 and {"z", "pressure", "delta_phi", "final_contacts"} <= set(runs)
    fits = json.loads((out / "tables" / "fits.json").read_text())
    assert fits["phi_c"]["1.4"]["value"] == pytest.approx(0.75)  # bracket (0.6, 0.9)
    assert fits["counts"] == {"complete": 4, "failed": 0, "unreadable": 0, "left_out": 0}
    assert pd.read_csv(out / "tables" / "runs.csv").shape[0] == 4


def test_reduce_empty_directory_is_a_clear_error(tmp_path):
    res = CliRunner().invoke(app, ["reduce", str(tmp_path)])
    assert res.exit_code == 2 and "no complete runs" in res.output


def test_power_laws_recover_planted_exponents_and_amplitudes():
    """Planted: shared exponents, per-rho amplitudes, 2 % log-normal noise, 6 samples per rho."""
    rng = np.random.default_rng(11)
    planted = {
        "mean_overlap": (1.0, {1.4: 0.30, 2.4: 0.22}),
        "delta_z": (0.5, {1.4: 3.5, 2.4: 3.0}),
        "pressure": (1.0, {1.4: 1200.0, 2.4: 900.0}),
        "max_overlap": (0.97, {1.4: 1.4, 2.4: 1.1}),
        "g_plus": (-0.96, {1.4: 2.0, 2.4: 1.6}),
    }
    rows = []
    for rho in (1.4, 2.4):
        for seed in range(6):
            for dphi in np.geomspace(1e-3, 5e-2, 8):
                row = dict(
                    rho=rho,
                    seed=seed,
                    n_particles=1024,
                    k_n=1e4,
                    jammed=1,
                    delta_phi=dphi,
                    phi=0.84 + dphi,
                )
                for obs, (e, amp) in planted.items():
                    row[obs] = amp[rho] * dphi**e * np.exp(rng.normal(0, 0.02))
                rows.append(row)
    window = fit.scaling_window(pd.DataFrame(rows))
    assert len(window) == len(rows)
    res = fit.power_laws(window)
    for obs, (e, amp) in planted.items():
        ename, aname, sign = fit.POWER_LAWS[obs]
        got = res["exponents"][ename]
        assert abs(got["value"] - sign * e) < 4 * got["stderr"], (obs, got)
        assert got["stderr"] < 0.02
        for rho, a in amp.items():
            ga = res["amplitudes"][f"{rho:g}"][aname]
            assert abs(ga["value"] - a) < 4 * ga["stderr"], (obs, rho, ga)


def test_delta_g_slope_and_jump():
    rng = np.random.default_rng(5)
    rows = []
    for seed in range(4):
        pc = 0.84 + rng.normal(0, 0.002)
        for phi in np.round(np.arange(0.78, 0.88, 0.004), 6):
            jammed = int(phi > pc)
            value = 0.357 * (phi - 0.84) - 0.05 + (0.01 if jammed else 0.0) + rng.normal(0, 2e-4)
            rows.append(
                dict(
                    rho=1.4,
                    seed=seed,
                    n_particles=1024,
                    phi=phi,
                    jammed=jammed,
                    delta_phi=phi - pc,
                    mean_overlap_g=value,
                )
            )
    res = fit.delta_g_below(pd.DataFrame(rows))["1.4"]
    assert abs(res["slope"] - 0.357) < 4 * res["slope_stderr"]
    assert res["jump"] == pytest.approx(0.01, abs=0.002)


def test_force_fit_recovers_the_planted_law():
    """Forces drawn from Eq. 15 with the report's rho = 1.4 parameters, by rejection sampling."""
    rng = np.random.default_rng(2)
    truth = forcefit.REPORT_FORCE_FIT
    f = rng.random(2_000_000) * 6.0
    keep = rng.random(f.size) * 1.0 < forcefit.force_law(f, *truth.values())
    res = forcefit.force_fit(f[keep])
    for k, v in truth.items():
        assert abs(res[k]["value"] - v) < 4 * res[k]["stderr"], (k, res[k], v)
