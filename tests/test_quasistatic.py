"""Quasi-static states: the minimiser, the jamming point of one packing, states above it."""

import math

import numpy as np
import pytest
from conftest import make_spec

from jamsweep.sim import observables
from jamsweep.sim.quasistatic import (
    FLOOR,
    FORCES,
    JAMMED,
    UNJAMMED,
    Minimiser,
    Packing,
    find_jamming_point,
    states_above,
)
from jamsweep.sim.run import run_scene

K_N = 1.0e4
H = 1.6e-4  # of the order of the runs' h at rho = 1.4
RESOLUTION = 1e-7


def decide(resolution=RESOLUTION):
    return Minimiser(
        k_n=K_N,
        dt_max=2 * H,
        tolerance=1e-3,
        energy_floor=1e-3 * resolution**2,
        max_steps=200_000,
        plateau=1e-4,
        chunk=1000,
    )


TIGHT = Minimiser(k_n=K_N, dt_max=2 * H, tolerance=1e-6, energy_floor=1e-21, max_steps=2_000_000)


def square_lattice(n: int, spacing: float) -> Packing:
    """n x n disks of diameter 1 on a square lattice: touching at spacing 1 (phi = pi / 4)."""
    g = (np.arange(n) + 0.5) * spacing
    xy = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return Packing(xy, np.ones(n * n), n * spacing)


def test_affine_dilation_lands_on_phi():
    p = square_lattice(4, 1.0)
    q = p.at(0.7)
    assert q.phi == pytest.approx(0.7, rel=1e-14)
    np.testing.assert_allclose(q.positions / q.L, p.positions / p.L, rtol=1e-14)


def test_compressed_square_lattice_is_balanced_with_its_energy_and_pressure():
    """Every disk has 4 contacts of overlap 1 - a: U/N = k_n (1 - a)^2, p = N a k_n (1 - a)/L^2
    (the 2D virial), and the lattice is already a minimum."""
    n, a = 6, 0.999
    m = TIGHT(square_lattice(n, a))
    assert m.stop == FORCES and m.verdict == JAMMED and m.steps == 0
    assert m.energy == pytest.approx(K_N * (1 - a) ** 2, rel=1e-9)
    assert m.pressure == pytest.approx(n * n * a * K_N * (1 - a) / (n * a) ** 2, rel=1e-9)


def test_square_lattice_jams_at_pi_over_4():
    jp = find_jamming_point(square_lattice(6, 0.999), decide(), RESOLUTION)
    # below phi_hi: unjammed, or balanced within 2 resolutions of p = 0 (marginal)
    assert jp.phi_lo < math.pi / 4 + 2 * RESOLUTION <= jp.phi_hi
    # p is linear in phi - phi_J to first order: the extrapolation is far inside the bracket
    assert jp.phi_j == pytest.approx(math.pi / 4, abs=1e-10)


def test_a_gas_loses_its_energy():
    rng = np.random.default_rng(1)
    gas = Packing(rng.random((64, 2)) * 20.0, np.ones(64), 20.0)  # phi = 0.13, a few overlaps
    m = decide()(gas)
    assert m.verdict == UNJAMMED and m.stop == FLOOR


@pytest.fixture(scope="module")
def jammed_start():
    """A packing made by the report's protocol a little above its phi_c (N = 128, rho = 1.4)."""
    spec = make_spec(system={"n_particles": 128}, grid={"phi": [0.86], "rho": [1.4]})
    res = run_scene(spec)
    return Packing(res.final_positions, res.diameters, res.box_length)


@pytest.fixture(scope="module")
def jamming_point(jammed_start):
    return find_jamming_point(jammed_start, decide(), RESOLUTION)


DELTA_PHI = [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1]


@pytest.fixture(scope="module")
def states(jamming_point):
    return states_above(jamming_point, DELTA_PHI, TIGHT)


def test_jamming_point_is_bracketed_to_the_resolution(jamming_point):
    jp = jamming_point
    assert 0 < jp.phi_hi - jp.phi_lo <= RESOLUTION
    assert jp.phi_j <= jp.phi_hi
    below = TIGHT(jp.minimum.packing.at(jp.phi_j - 2 * RESOLUTION))
    assert below.verdict == UNJAMMED


def test_states_are_jammed_at_their_delta_phi_down_to_1e_6(jamming_point, states):
    for dphi, m in zip(DELTA_PHI, states, strict=True):
        assert abs(m.packing.phi - jamming_point.phi_j - dphi) < 0.1 * dphi
        contacts = observables.find_contacts(m.packing.positions, m.packing.diameters, m.packing.L)
        assert observables.network_measures(contacts, m.packing.L, K_N)["jammed"] == 1, dphi
        assert m.stop == FORCES and m.residual < 1e-6, dphi  # balanced to 1e-6 of <f>


def test_pressure_is_linear_in_delta_phi_over_five_decades(states):
    slope = np.polyfit(np.log(DELTA_PHI), np.log([m.pressure for m in states]), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.1)  # psi = 1 for harmonic contacts


def test_a_resumed_chain_gives_bitwise_the_same_states(jamming_point, states):
    again = states_above(jamming_point, DELTA_PHI[3:], TIGHT, below=states[2].packing)
    for a, b in zip(again, states[3:], strict=True):
        np.testing.assert_array_equal(a.packing.positions, b.packing.positions)
        assert a.packing.L == b.packing.L
