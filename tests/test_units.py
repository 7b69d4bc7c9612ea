"""Eqs. 4-6 against the table of docs/physics.md, and the report's box-size slip pinned down."""

import math

import pytest

from jamsweep.sim import units

# docs/physics.md section 2: rho, t_c(S-S), h, growth steps (ceil(t_0 / h): the last step is cut
# to land on s = 1), e(S-S), e(L-S), e(L-L)
TABLE = [
    (1.2, 0.018513, 1.8513e-4, 57_876, 0.974, 0.976, 0.978),
    (1.4, 0.015868, 1.5868e-4, 67_521, 0.969, 0.973, 0.978),
    (1.8, 0.012342, 1.2342e-4, 86_810, 0.961, 0.968, 0.978),
    (2.4, 0.009257, 9.257e-5, 115_739, 0.948, 0.960, 0.978),
]


@pytest.mark.parametrize("rho,tc,h,steps,e_ss,e_ls,e_ll", TABLE)
def test_time_step_and_restitution_table(rho, tc, h, steps, e_ss, e_ls, e_ll):
    t = units.contact_time(1e4, 1.0, units.pair_mass(rho, "ss"))
    assert t == pytest.approx(tc, rel=5e-5)
    assert units.time_step(1e4, 1.0, rho, 0.01) == pytest.approx(h, rel=5e-5)
    assert units.growth_steps(0.04, 0.7, units.time_step(1e4, 1.0, rho, 0.01)) == steps
    for pair, e in (("ss", e_ss), ("ls", e_ls), ("ll", e_ll)):
        assert units.restitution(1e4, 1.0, units.pair_mass(rho, pair)) == pytest.approx(e, abs=6e-4)


def test_restitution_is_not_the_reports_099():
    """The report claims e ~ 0.99 for all pairs; its own Eqs. 5-6 give 0.948-0.978."""
    es = [
        units.restitution(1e4, 1.0, units.pair_mass(r, p))
        for r in (1.2, 2.4)
        for p in units.PAIR_TYPES
    ]
    assert max(es) < 0.98 and min(es) > 0.94


@pytest.mark.parametrize("rho", [1.0, 1.2, 1.4, 2.4, 4.0])
@pytest.mark.parametrize("phi", [0.5, 0.84, 0.9])
def test_box_length_gives_target_phi(rho, phi):
    n = 1024
    L = units.box_length(n, phi, rho)
    area = n / 2 * math.pi * (0.5**2 + (0.5 / rho) ** 2)
    assert area / L**2 == pytest.approx(phi, rel=1e-14)


def test_report_box_formula_only_right_for_rho_1():
    n, phi = 1024, 0.85
    report_L = math.sqrt(math.pi * n / (4 * phi))
    assert units.box_length(n, phi, 1.0) == pytest.approx(report_L, rel=1e-14)
    # with the report's L, rho = 1.4 would end at phi (1 + 1/rho^2) / 2, not phi
    area = n / 2 * math.pi * (0.25 + 0.25 / 1.4**2)
    assert area / report_L**2 == pytest.approx(phi * (1 + 1 / 1.4**2) / 2, rel=1e-14)


def test_growth_time():
    assert units.growth_time(0.04, 0.7) == pytest.approx(10.714285714, rel=1e-9)


def test_overdamped_contact_is_an_error():
    with pytest.raises(ValueError, match="overdamped"):
        units.contact_time(1.0, 10.0, 0.5)
