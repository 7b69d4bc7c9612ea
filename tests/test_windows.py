"""The window rule, the window scans and local exponents, the corrections-to-scaling splits and the
relation verdicts, on planted data with known answers."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from jamsweep.analysis import corrections, fit, relations, summary, windows
from jamsweep.analysis.results import parse_fits

ROOT = Path(__file__).resolve().parents[1]

N = 256  # small, so that the decades below Delta phi ~ 1e-5 are in the finite-size regime


def planted_states(rng, plateau=True):
    """Quasistatic-like states of two rho, 8 samples, delta_phi 1e-6 ... 1e-1: p = 0.3 dphi,
    z - z_iso = 4.4 sqrt(p / k_n) above the crossover and 2 / N below it (the finite-size
    plateau N dZ ~ 2 at p N^2 << 1, as measured), mean overlap = 0.5 dphi; 1 % noise."""
    rows = []
    for rho in (1.4, 2.4):
        for seed in range(8):
            for dphi in np.geomspace(1e-6, 1e-1, 16):
                noise = np.exp(0.01 * rng.standard_normal(2))
                p = 0.3 * dphi * noise[0]
                dz_iso = 4.4 * math.sqrt(p)
                if plateau:
                    dz_iso = max(dz_iso, 2.0 / N)
                n_rattlers = 10
                z_iso = 4 - 4 / (N - n_rattlers)
                rows.append(
                    dict(
                        rho=rho,
                        seed=seed,
                        n_particles=N,
                        k_n=1.0,
                        jammed=1,
                        delta_phi=dphi,
                        pressure=p,
                        n_rattlers=n_rattlers,
                        z=z_iso + dz_iso,
                        delta_z=z_iso + dz_iso - 4,
                        mean_overlap=0.5 * dphi * noise[1],
                    )
                )
    runs = pd.DataFrame(rows)
    return runs.assign(delta_z_iso=fit.isostatic_excess(runs))


def test_isostatic_excess_by_hand():
    runs = pd.DataFrame(dict(n_particles=[100, 100], n_rattlers=[20, 100], z=[4.0, 0.0]))
    dz = fit.isostatic_excess(runs)
    assert dz[0] == pytest.approx(4.0 - (4.0 - 4.0 / 80))
    assert math.isnan(dz[1])  # no network


def test_the_rule_cuts_at_p_n2_and_keeps_the_top_of_a_log_grid():
    runs = planted_states(np.random.default_rng(0))
    runs.loc[runs["delta_phi"] == runs["delta_phi"].max(), "delta_phi"] = 0.1 * (1 + 1e-12)
    window = fit.scaling_window(runs)
    assert (fit.pn2(window) > fit.MIN_PN2).all()
    assert (fit.pn2(runs.drop(window.index)) <= fit.MIN_PN2).all()
    assert window["delta_phi"].max() > 0.1  # 0.1 up to rounding is inside


def test_the_cut_recovers_the_planted_zeta_and_the_uncut_fit_does_not():
    runs = planted_states(np.random.default_rng(1))
    scan = windows.scan(runs)
    rule = next(w for w in scan if w["rule"])
    zeta = rule["exponents"]["zeta_iso"]
    assert zeta["value"] == pytest.approx(0.5, abs=3 * zeta["stderr"] + 0.005)
    uncut = next(w for w in scan if w["pn2_above"] == 0 and w["delta_phi_from"] == 1e-6)
    flat = uncut["exponents"]["zeta_iso"]
    assert flat["value"] < 0.5 - 10 * flat["stderr"]  # the plateau flattens it
    assert uncut["exponents"]["mu"]["value"] == pytest.approx(1.0, abs=0.01)
    # no two rows of the scan select the same states
    assert len({(w["n_states"], w["delta_phi_from"], w["pn2_above"]) for w in scan}) == len(scan)


def test_local_exponents_show_the_crossover_decade_by_decade():
    runs = planted_states(np.random.default_rng(2))
    local = windows.local_exponents(runs)
    centres = [w["delta_phi_centre"] for w in local]
    assert centres == sorted(centres) and len(local) >= 8
    for w in local:
        zeta = w["exponents"]["zeta_iso"]["value"]
        if w["pn2_median"] > 1e3:  # far above the crossover: the planted 1/2
            assert zeta == pytest.approx(0.5, abs=0.03), w
        if w["delta_phi_to"] < 1e-5:  # p N^2 < 3: the plateau, no slope
            assert abs(zeta) < 0.05, w
        assert w["exponents"]["mu"]["value"] == pytest.approx(1.0, abs=0.05)


def pressure_states(rng):
    """States whose p is built from planted factors: p = k C <delta> x_w / (2 L^2)."""
    rows = []
    for rho in (1.4, 2.4):
        for seed in range(6):
            for dphi in np.geomspace(1e-3, 1e-1, 8):
                noise = np.exp(0.01 * rng.standard_normal(5))
                z = (4.02 + 3.0 * math.sqrt(dphi)) * noise[0]
                f_r = 0.06 * (1 - 3 * dphi) * noise[1]
                phi = 0.84 + dphi
                delta = 0.4 * dphi * noise[2]
                c = 0.5 * z * (1 - f_r) + 0.01 * noise[3]
                x_w = 0.85 * (1 - 0.3 * delta) * noise[4]
                L = math.sqrt(math.pi * N * 0.75 / (4 * phi))
                rows.append(
                    dict(
                        rho=rho,
                        seed=seed,
                        n_particles=N,
                        k_n=1.0,
                        delta_phi=dphi,
                        z=z,
                        rattler_fraction=f_r,
                        phi=phi,
                        mean_overlap=delta,
                        n_contacts=c * N,
                        box_length=L,
                        pressure=c * N * delta * x_w / (2 * L**2),
                    )
                )
    return pd.DataFrame(rows)


def test_psi_minus_mu_is_the_sum_of_its_factors_exactly():
    split = corrections.pressure(pressure_states(np.random.default_rng(3)), n_boot=20)
    assert split["minus_mu"]["value"] == pytest.approx(split["sum_of_factors"], abs=1e-10)
    assert 0 < split["minus_mu"]["stderr"] < 0.01  # paired: far below each exponent's own error
    assert split["factors"]["x_w"]["value"] < 0  # x_w planted falling
    growth = sum(split["factors"][k]["value"] for k in ("z", "1 - f_r", "phi"))
    assert split["network_growth"] == pytest.approx(growth)
    assert split["network_growth"] > 0.01  # planted: z grows as sqrt(dphi) above 4.02


def test_the_gaussian_tail_predicts_the_largest_force():
    """f* (mean 1) drawn as a mixture: weak forces uniform on [0, 0.1) and a half-normal tail of
    scale s = 1.3 (dphi / 0.1)^-0.05, so a2 = 1 / (2 s^2) grows as dphi^0.1: f*_max falls as
    sqrt(ln C / a2) predicts, and lambda - mu is the exponent of f*_max."""
    rng = np.random.default_rng(4)
    rows, coefficients = [], []
    n_contacts = 2000
    for seed in range(6):
        for dphi in np.geomspace(1e-4, 1e-1, 7):
            s = 1.3 * (dphi / 0.1) ** -0.05
            tail_mean = s * math.sqrt(2 / math.pi)
            q = (tail_mean - 1) / (tail_mean - 0.05)  # the weak fraction that makes <f*> = 1
            weak = rng.random(n_contacts) < q
            f_star = np.where(
                weak, rng.uniform(0, 0.1, n_contacts), np.abs(rng.normal(0, s, n_contacts))
            )
            mean_f = 0.5 * dphi
            run = f"{seed}-{dphi:g}"
            rows.append(
                dict(
                    run_id=run,
                    rho=1.4,
                    seed=seed,
                    n_particles=N,
                    n_rattlers=N - n_contacts // 2,
                    z=4.0,
                    delta_phi=dphi,
                    mean_overlap=mean_f,
                    max_overlap=f_star.max() * mean_f,
                )
            )
            a2 = 1 / (2 * s**2)  # the tail exp(-a2 f*^2), as a run's Eq. 16 fit would give it
            coefficients.append(dict(run_id=run, b2=a2 / mean_f**2, mean_force=mean_f))
    split = corrections.largest_overlap(pd.DataFrame(rows), pd.DataFrame(coefficients), n_boot=50)
    assert split["minus_mu"]["value"] == pytest.approx(split["f_star_max"]["value"], abs=1e-10)
    assert split["a2"]["value"] == pytest.approx(0.1, abs=1e-9)
    predicted = split["predicted_minus_mu"]["value"]
    assert predicted == pytest.approx(-0.05, abs=1e-9)
    assert split["f_star_max"]["value"] == pytest.approx(predicted, abs=0.02)
    assert split["median_f_star_max"] == pytest.approx(split["median_gaussian_tail"], rel=0.25)


def test_relations_are_marked_rejected_with_their_sigma():
    """Planted exponents in the committed demo fits: Eq. 17 within 1 sigma of the report, Eq. 21
    10 sigma off, Eq. 19 (b0 against a0) with both errors combined."""
    data = json.loads((ROOT / "docs/reproduction/demo-fits.json").read_text())
    data["exponents"]["mu"] |= {"value": 1.0, "stderr": 0.004}
    fc = data["force_coefficients"]
    fc["exponents"] = {
        "B0": fc["exponents"]["B0"] | {"value": -1.01, "stderr": 0.02},
        "b2": fc["exponents"]["b2"] | {"value": -1.80, "stderr": 0.02},
    }
    fc["B1"] = {}
    fc["b0"] = {"1.4": {"mean": 0.945, "stderr": 0.042, "pooled_a0": 0.536}}
    data["force_fit"]["1.4"]["a0"] = {"value": 0.536, "stderr": 0.03}
    rows = relations.relations(parse_fits(data))
    verdict = {(r.equation, r.against): r for r in rows}
    assert verdict[("17", "report (μ = 1)")].verdict == "consistent"
    assert verdict[("21", "report (μ = 1)")].verdict == "rejected"
    assert verdict[("21", "report (μ = 1)")].sigma == pytest.approx(10.0)
    b0 = verdict[("19", "pooled a0")]
    assert b0.verdict == "rejected"
    assert b0.sigma == pytest.approx((0.945 - 0.536) / math.hypot(0.042, 0.03))
    printed = summary.relation_lines(rows)
    assert any(
        "Eq. 19: b0 = a0, ρ = 1.4" in line and "rejected (+7.9σ)" in line for line in printed
    )
