"""The protocol map's arithmetic (jamsweep.analysis.reproduction) and the readings of the report's
<delta>_G and P(f*) definitions (jamsweep.analysis.readings), on planted data and known states."""

import math

import numpy as np
import pandas as pd
import pytest

from jamsweep.analysis import readings, reproduction
from jamsweep.campaign.config import parse_config


def planted_samples(phi_c_of_rho, rhos=(1.4, 2.4), seeds=5, scatter=5e-4, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for rho in rhos:
        for s in range(1, seeds + 1):
            rows.append(
                dict(
                    rho=rho,
                    seed=s,
                    n_particles=1024,
                    phi_c=phi_c_of_rho(rho) + scatter * rng.standard_normal(),
                    stderr=5.8e-5,
                    note=np.nan,
                )
            )
    return pd.DataFrame(rows)


def test_eq8_is_the_report_model():
    # by hand: phi_1(1.4) = (pi/2) 2.96 / 5.76; 0.1213 phi_1 + 0.955 pi/4
    assert reproduction.eq8(1.4) == pytest.approx(
        0.1213 * math.pi / 2 * 2.96 / 5.76 + 0.955 * math.pi / 4, rel=1e-12
    )
    assert reproduction.eq8(1.4) == pytest.approx(0.8480, abs=5e-5)
    assert reproduction.eq8(2.4) == pytest.approx(0.8615, abs=5e-5)


def test_summary_recovers_planted_weights_and_verdicts():
    on = reproduction.summarise("on", planted_samples(reproduction.eq8))
    assert on["w1"] == pytest.approx(0.1213, abs=3 * on["w1_stderr"])
    assert on["w2"] == pytest.approx(0.9550, abs=3 * on["w2_stderr"])
    assert on["w1_stderr"] < 0.02
    assert on["verdict"] == "reproduces Eq. 8"
    low = reproduction.summarise("low", planted_samples(lambda r: reproduction.eq8(r) - 0.005))
    assert low["verdict"].startswith("ruled out: -0.00")
    half = reproduction.summarise(
        "half", planted_samples(lambda r: reproduction.eq8(r) - (0.005 if r > 2 else 0.0))
    )
    assert half["verdict"].startswith("matches at 1 of 2 rho; ruled out")
    assert "rho = 2.4" in half["verdict"]
    one = planted_samples(lambda r: reproduction.eq8(r) - 0.001, scatter=0.0)
    one = one[(one["seed"] == one["seed"].min()) | (one["rho"] > 2)]
    single = reproduction.summarise("one", one)  # one sample at 1.4: its bracket is no spread
    assert "one sample, no sigma: -0.0010 at rho = 1.4" in single["verdict"]
    assert single["verdict"].startswith("ruled out") and single["n_samples(1.4)"] == 1


def test_first_jammed_point_on_a_grid():
    s = pd.DataFrame(
        dict(
            rho=[1.4, 1.4, 1.4],
            seed=[1, 2, 3],
            n_particles=1024,
            phi_c=[0.8433, 0.8450, 0.8501],
            stderr=1e-4,
        )
    )
    first = reproduction.first_jammed_on_grid(s, 0.01)
    assert first["phi_c"].tolist() == pytest.approx([0.85, 0.85, 0.86])
    assert reproduction.first_jammed_on_grid(s, 0.005)["phi_c"].tolist() == pytest.approx(
        [0.845, 0.845, 0.855]
    )
    mid = reproduction.first_jammed_on_grid(s, 0.01, midpoint=True)
    assert mid["phi_c"].tolist() == pytest.approx([0.845, 0.845, 0.855])
    assert s["phi_c"].tolist() == [0.8433, 0.8450, 0.8501]  # input untouched
    # the grid's offset is shared by every sample: it is not averaged down by their number
    one = reproduction.per_rho(first, reproduction.grid_error(0.01))
    sem = np.std([0.85, 0.85, 0.86], ddof=1) / math.sqrt(3)
    assert one["stderr"].iloc[0] == pytest.approx(math.hypot(sem, 0.01 / math.sqrt(12)))


def test_trend_recovers_a_planted_saturation():
    gam = np.array([0.004, 0.01, 0.04, 0.08, 0.16, 0.4, 1.3, 4.0])
    planted = (0.8415, 0.8472, 0.15, 1.3)
    rng = np.random.default_rng(2)
    pts = pd.DataFrame(
        dict(
            rho=1.4,
            gamma=gam,
            stderr=2e-4,
            phi_c=reproduction.logistic(gam, *planted) + 2e-4 * rng.standard_normal(8),
        )
    )
    t = reproduction.trend(pts)["1.4"]
    for k, v in zip(("phi_low", "phi_high", "gamma_half", "n"), planted, strict=True):
        assert t[k] == pytest.approx(v, abs=4 * t[f"{k}_stderr"]), k
    assert t["phi_high_stderr"] < 5e-4
    assert t["high_sigmas_from_eq8"] < -2  # 0.8472 is below 0.8480 by more than 2 sigma
    assert reproduction.trend(pts.iloc[:4]) == {}  # too few points


def test_setting_rates_and_restitution():
    s = reproduction.setting(parse_config({"grid": {"rho": [1.4, 2.4]}}))
    assert s["gamma"] == pytest.approx(0.04)
    assert s["gamma_elastic"] == pytest.approx(0.04 / 100)
    assert s["e_min"] == pytest.approx(0.948, abs=1e-3)  # S-S at rho = 2.4
    assert s["e_max"] == pytest.approx(0.978, abs=1e-3)  # L-L
    soft = reproduction.setting(parse_config({"contact": {"eta_n": 0.19}, "grid": {"rho": [2.4]}}))
    assert soft["gamma"] == pytest.approx(0.04 / 0.19)
    assert soft["e_min"] == pytest.approx(0.99, abs=1e-3)


def triangular(nc=8, nr=10, L=8.0):
    a, b = L / nc, L / nr
    return np.array([((c + 0.5 * (r % 2)) * a, r * b) for r in range(nr) for c in range(nc)]), L


def test_delta_g_readings_on_a_lattice():
    """Triangular lattice, no contacts: every Delaunay edge is one of the six neighbours, at
    distances a = 1 (2) and sqrt(1/4 + 0.64) (4), so each reading is known by hand."""
    pos, L = triangular()
    sigma = 0.9
    out = readings.delta_g_readings(pos, np.full(len(pos), sigma), L, rho=1.4)
    d = np.array([1.0] * 2 + [math.hypot(0.5, 0.8)] * 4)
    delta = sigma - d
    assert out["all edges (ours)"] == pytest.approx(delta.mean(), rel=1e-12)
    assert out["virtual edges only"] == pytest.approx(delta.mean(), rel=1e-12)
    assert math.isnan(out["contacts only"])  # no contacts: undefined, not 0
    assert out["all edges / sigma_S"] == pytest.approx(1.4 * delta.mean(), rel=1e-12)
    assert out["all edges / mean diameter (1 + 1/rho)/2"] == pytest.approx(
        delta.mean() / (0.5 * (1 + 1 / 1.4)), rel=1e-12
    )
    assert out["per edge delta_ij / (r_i + r_j)"] == pytest.approx(delta.mean() / sigma, rel=1e-12)
    # first shell: xi = d / sigma = 1.11 (a) and 1.05 (diagonals) are both below 1.25
    assert out["first-shell edges (xi < 1.25)"] == pytest.approx(delta.mean(), rel=1e-12)
    # with contacts on the short diagonals only, the edge sets split
    sigma = 1.0
    out = readings.delta_g_readings(pos, np.full(len(pos), sigma), L, rho=1.4)
    assert out["contacts only"] == pytest.approx(sigma - math.hypot(0.5, 0.8), rel=1e-12)
    assert out["virtual edges only"] == pytest.approx(0.0, abs=1e-12)  # a = 1 = sigma: touching
    assert out["mean over contacts + mean over virtual edges"] == pytest.approx(
        out["contacts only"] + out["virtual edges only"]
    )


def test_force_readings_normalise_as_named():
    """A jammed random packing (overlapping random disks relaxed by nothing: its contacts are
    what they are): each reading's scaled forces have mean 1 where it says so."""
    rng = np.random.default_rng(3)
    n, L = 200, 10.0
    pos = rng.uniform(0, L, (n, 2))
    diam = np.where(np.arange(n) % 2 == 0, 1.0, 1 / 1.4) * 1.15
    s = readings.force_samples(pos, diam, L, k_n=1e4)
    assert np.mean(s["network, f / <f> per run (ours)"]) == pytest.approx(1.0)
    assert np.mean(s["all contacts with rattlers, f / <f> per run"]) == pytest.approx(1.0)
    assert (
        s["all contacts with rattlers, f / <f> per run"].size
        > s["network, f / <f> per run (ours)"].size
    )  # rattlers' contacts are in
    # per pair type: mean 1 within each type
    from jamsweep.sim import observables

    c = observables.find_contacts(pos, diam, L)
    nr = observables.remove_rattlers(c)
    live = nr[c.i] & nr[c.j]
    types = readings._pair_types(diam, c.i, c.j)[live]
    by_type = s["network, f / <f> per run and pair type"]
    for t in (0, 1, 2):
        assert np.mean(by_type[types == t]) == pytest.approx(1.0)
    assert (
        np.ptp([np.mean(s["network, f / <f> per run (ours)"][types == t]) for t in (0, 1, 2)])
        > 0.05
    )
    np.testing.assert_allclose(
        s["network, f / k_n (unscaled, pooled)"] * 1e4,
        s["network, f / <f> per run (ours)"] * (1e4 * c.overlap[live]).mean(),
    )


def test_force_reading_fits_recover_a_planted_curve():
    """f* drawn from Eq. 15 with the report's parameters (rejection sampling): the fitted curve
    is the planted one at every bin width; the unscaled reading is divided by its pooled mean."""
    law = readings.forcefit.force_law
    report = tuple(readings.forcefit.REPORT_FORCE_FIT.values())
    rng = np.random.default_rng(5)
    f = rng.uniform(0, 4, 400_000)
    keep = rng.uniform(0, law(np.linspace(0, 4, 4001), *report).max(), f.size) < law(f, *report)
    forces = f[keep][:60_000]
    ours = "network, f / <f> per run (ours)"
    unscaled = "network, f / k_n (unscaled, pooled)"
    samples = [
        {ours: forces[:30_000], unscaled: 7.0 * forces[:30_000]},
        {ours: forces[30_000:], unscaled: 7.0 * forces[30_000:]},
    ]
    rows = readings.force_reading_fits(samples, bin_widths=(0.1, 0.05))
    assert [(r["reading"], r["bin_width"]) for r in rows] == [
        (ours, 0.1),
        (ours, 0.05),
        (unscaled, 0.1),
        (unscaled, 0.05),
    ]
    assert all(r["n_forces"] == 60_000 for r in rows)
    for r in rows[:2]:
        for at in (0.25, 0.5, 1.0, 1.5, 2.0):
            assert r[f"P({at:g})"] == pytest.approx(law(at, *report), rel=0.05)
    rescaled = readings.forcefit.force_fit(forces / forces.mean())
    for at, v in rescaled["curve"].items():
        assert rows[2][f"P({at})"] == pytest.approx(v["ours"], rel=1e-6)


def test_report_box_phi_and_first_bin():
    # the report's L = sqrt(pi N / 4 phi') for our box L = sqrt(N pi (1 + 1/rho^2) / (8 phi))
    from jamsweep.sim.units import box_length

    L = box_length(1024, 0.84, 1.4)
    assert readings.report_box_phi(0.84, 1.4) == pytest.approx(math.pi * 1024 / (4 * L**2))
    assert readings.report_box_phi(0.84, 1.0) == pytest.approx(0.84)
    f = np.array([0.01, 0.02, 0.03, 0.2, 1.0, 2.0, 3.0, 0.5])
    assert readings.first_bin_density(f, 0.025) == pytest.approx(2 / 8 / 0.025)


def test_chi2_of_the_planted_curve_is_about_one():
    """Forces drawn from a smooth Eq. 15 (no cusp, so bin midpoints are fair): the planted curve
    has chi^2/dof near 1 (no parameter fitted: 40 degrees of freedom), a wrong one far above."""
    law = readings.forcefit.force_law
    planted = (0.4, 0.8, 1.0, 0.5, 0.3)
    rng = np.random.default_rng(8)
    f = rng.uniform(0, 4, 200_000)
    keep = rng.uniform(0, law(np.linspace(0, 4, 4001), *planted).max(), f.size) < law(f, *planted)
    forces = f[keep]
    grid = np.linspace(0, 4, 40001)
    norm = np.trapezoid(law(grid, *planted), grid)  # the sample is normalised on [0, 4)
    scaled = (planted[0] / norm, planted[1] / norm, *planted[2:])
    assert 0.5 < readings.chi2_per_dof(forces, scaled, 40, 4.0, n_free=0) < 1.6
    assert readings.chi2_per_dof(forces, (0.5, 0.6, 0.9, 0.2, 0.5), 40, 4.0, n_free=0) > 5
    assert readings.chi2_per_dof(forces, scaled, 40, 4.0, n_free=5) == pytest.approx(
        readings.chi2_per_dof(forces, scaled, 40, 4.0, n_free=0) * 40 / 35
    )
