"""The finite-size collapse: N dZ against p N^2 / k_n with the finite-N isostatic count."""

import numpy as np
import pandas as pd
import pytest

from jamsweep.analysis.collapse import collapse_table, crossover


def _runs(n, n_nr, contacts, pressure, k_n=1e4):
    return pd.DataFrame(
        dict(
            rho=1.4,
            n_particles=n,
            seed=1,
            delta_phi=1e-3,
            jammed=1,
            n_rattlers=n - n_nr,
            z=2 * contacts / n_nr,
            pressure=pressure,
            k_n=k_n,
        ),
        index=[0],
    )


def test_one_contact_above_isostatic_gives_n_dz_2n_over_n_nr():
    """C_nr = 2 N_nr - 1: one contact more than 2 N_nr - 2, so dZ = 2 / N_nr."""
    t = collapse_table(_runs(n=1024, n_nr=1000, contacts=2 * 1000 - 1, pressure=1e-3))
    assert t["n_dz"].iloc[0] == pytest.approx(2 * 1024 / 1000, rel=1e-12)
    assert t["pn2"].iloc[0] == pytest.approx(1e-3 * 1024**2 / 1e4, rel=1e-12)


def test_crossover_recovers_planted_branches():
    rng = np.random.default_rng(0)
    rows = []
    for n in (256, 1024):
        for pn2 in np.geomspace(1e-3, 1e5, 40):
            n_dz = 2.0 if pn2 < 1 else 1.3 * pn2**0.5 * np.exp(rng.normal(0, 0.01))
            rows.append(dict(n_particles=n, pn2=pn2, n_dz=max(n_dz, 2.0)))
    out = crossover(pd.DataFrame(rows))
    assert out["all"]["slope"] == pytest.approx(0.5, abs=0.01)
    assert out["all"]["amplitude"] == pytest.approx(1.3, rel=0.05)
    assert out["per_n"]["256"]["plateau"] == pytest.approx(2.0)


def test_the_branches_meet_where_the_planted_plateau_meets_the_square_root():
    """N dZ = 2 below, 1.3 (p N^2)^1/2 above: they meet at p N^2 = (2 / 1.3)^2 = 2.37, and
    the bootstrap over samples gives a small error for a clean planted collapse."""
    rng = np.random.default_rng(1)
    rows = []
    for n in (256, 1024):
        for seed in range(6):
            for pn2 in np.geomspace(1e-3, 1e5, 25):
                n_dz = max(2.0, 1.3 * pn2**0.5) * np.exp(rng.normal(0, 0.02))
                rows.append(dict(n_particles=n, seed=seed, pn2=pn2, n_dz=n_dz))
    out = crossover(pd.DataFrame(rows))
    a = out["all"]
    assert a["n_samples"] == 12
    assert a["meet_pn2"] == pytest.approx((2 / 1.3) ** 2, rel=0.1)
    assert 0 < a["meet_log10_stderr"] < 0.05
    assert out["per_n"]["1024"]["meet_pn2"] == pytest.approx((2 / 1.3) ** 2, rel=0.15)


def test_the_meeting_error_needs_three_samples_and_counts_each_rho_apart():
    rows = []
    for rho in (1.4, 2.4):
        for seed in (1, 2):
            for pn2 in np.geomspace(1e-3, 1e5, 25):
                rows.append(
                    dict(
                        rho=rho, n_particles=256, seed=seed, pn2=pn2, n_dz=max(2.0, 1.3 * pn2**0.5)
                    )
                )
    t = pd.DataFrame(rows)
    out = crossover(t)
    assert out["all"]["n_samples"] == 4  # (rho, seed, N): the same seed at two rho is two
    assert "meet_log10_stderr" in out["all"]
    one = crossover(t[(t["rho"] == 1.4) & (t["seed"] == 1)])["all"]
    assert "meet_pn2" in one and "meet_log10_stderr" not in one  # one sample: no error
