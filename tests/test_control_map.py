"""benchmarks/control_map.py and benchmarks/growth_agitation.py: the fits recover planted
answers, the agitation is the kinetic energy by hand, and the committed page is what the saved
tables give."""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def control_map():
    return _load("control_map")


def test_the_plane_fit_recovers_planted_slopes(control_map):
    rng = np.random.default_rng(3)
    lg, lp = np.repeat([-1.4, -0.4, 0.6], 3), np.tile([-4.4, -3.4, -2.9], 3)
    err = np.full(9, 2e-4)
    y = 0.84 + 0.002 * lg - 0.001 * lp + rng.normal(0, 2e-4, 9)
    f = control_map.linear_fit(np.column_stack([np.ones(9), lg, lp]), y, err)
    assert f["coef"][1] == pytest.approx(0.002, abs=3 * f["stderr"][1])
    assert f["coef"][2] == pytest.approx(-0.001, abs=3 * f["stderr"][2])
    assert f["dof"] == 6 and f["chi2"] < 20


def test_the_extrapolation_recovers_a_planted_phi_inf(control_map, tmp_path, monkeypatch):
    import pandas as pd

    x = control_map.FINITE_SIZE_EXPONENTS[0]
    for n, name in control_map.FINITE_SIZE["nearly elastic (η_n = 0.01)"].items():
        phi = 0.848 - 0.05 * n**-x
        rows = [dict(rho=1.4, seed=s, n_particles=n, phi_c=phi, stderr=1e-5) for s in range(5)]
        pd.DataFrame(rows).to_csv(tmp_path / f"{name}.csv", index=False)
    monkeypatch.setattr(control_map.protocol_map, "SAVED", tmp_path)
    row = control_map.finite_size()[1]
    form = next(f for f in row["forms"] if f["exponent"] == x)
    assert form["phi_inf"] == pytest.approx(0.848, abs=1e-8)
    assert form["gap"] == pytest.approx(0.848 - control_map.reproduction.eq8(1.4), abs=1e-8)


def test_a_one_sample_size_borrows_the_scaled_spread_of_the_largest_sampled_size(
    control_map, tmp_path, monkeypatch
):
    import pandas as pd

    names = {256: "a-N256", 4096: "a-N4096", 16384: "a-N16384"}
    spread4096 = None
    for n, name in names.items():
        k = 1 if n == 16384 else 4
        phi = 0.847 + np.array([-3e-4, -1e-4, 1e-4, 3e-4])[:k]
        rows = [dict(rho=1.4, seed=s, phi_c=v, stderr=4.5e-5) for s, v in enumerate(phi)]
        pd.DataFrame(rows).to_csv(tmp_path / f"{name}.csv", index=False)
        spread4096 = np.std(phi, ddof=1) if n == 4096 else spread4096
    monkeypatch.setattr(control_map.protocol_map, "SAVED", tmp_path)
    pts = {p["n"]: p for p in control_map.size_points(names)}
    assert pts[16384]["spread_from"] == 4096 and pts[4096]["spread_from"] is None
    assert pts[16384]["stderr"] == pytest.approx(math.hypot(4.5e-5, spread4096 * 0.5))
    assert "(1†)" in "\n".join(
        control_map.finite_size_markdown([dict(setting="a", points=list(pts.values()), forms=[])])
    )


def test_the_agitation_is_the_kinetic_energy_per_particle_by_hand():
    agitation = _load("growth_agitation")
    v = np.array([[1.0, 0.0], [0.0, 2.0]])
    d = np.array([1.0, 1.0 / 1.4])
    expected = 0.5 * (1.0 * 1.0 + (1 / 1.4) ** 2 * 4.0) / 2
    assert agitation.kinetic_per_particle(v, d) == pytest.approx(expected)
    assert math.isclose(expected, 0.5 * np.mean(d**2 * (v**2).sum(1)))


def test_committed_control_map_is_what_the_saved_tables_give(control_map):
    text, _, _ = control_map.page()
    assert (ROOT / "docs" / "reproduction" / "control-map.md").read_text() == text
