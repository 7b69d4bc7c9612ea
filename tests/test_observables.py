"""Observables on states with known answers (docs/physics.md section 6)."""

import numpy as np
import pytest
from conftest import random_disks
from scipy.spatial import Delaunay

from jamsweep.sim import observables as obs

K_N = 1e4


def square_lattice(n_side: int, spacing: float):
    g = (np.arange(n_side) + 0.5) * spacing
    xx, yy = np.meshgrid(g, g)
    return np.stack([xx.ravel(), yy.ravel()], axis=1), n_side * spacing


def test_square_lattice_z4_and_pressure():
    a, sigma = 0.98, 1.0
    pos, L = square_lattice(8, a)
    diam = np.full(len(pos), sigma)
    scal, _ = obs.compute(pos, diam, L, K_N)
    n = len(pos)
    assert scal["n_contacts"] == 2 * n and scal["z"] == 4.0 and scal["delta_z"] == 0.0
    assert scal["n_rattlers"] == 0 and scal["jammed"] == 1
    delta = sigma - a
    assert scal["mean_overlap"] == pytest.approx(delta) and scal["max_overlap"] == pytest.approx(
        delta
    )
    assert scal["pressure"] == pytest.approx(2 * n * a * K_N * delta / (2 * L**2))
    assert scal["elastic_energy"] == pytest.approx(0.5 * K_N * delta**2 * 2)


def test_triangular_lattice_z6_and_pressure():
    """8 columns x 10 rows in a square box: horizontal spacing a = L/8, row spacing b = L/10,
    every other row shifted by a/2: six neighbours at distances a (2) and sqrt(a^2/4 + b^2) (4)."""
    L = 8.0
    nc, nr = 8, 10
    a, b = L / nc, L / nr
    pos = np.array([((c + 0.5 * (r % 2)) * a, r * b) for r in range(nr) for c in range(nc)])
    diag = np.hypot(a / 2, b)
    sigma = 1.02  # touches all six (a = 1, diag = 0.943), not the next shell (2b = 1.6)
    scal, _ = obs.compute(pos, np.full(len(pos), sigma), L, K_N)
    n = len(pos)
    assert scal["n_contacts"] == 3 * n and scal["z"] == 6.0 and scal["jammed"] == 1
    p = n * (a * K_N * (sigma - a) + 2 * diag * K_N * (sigma - diag)) / (2 * L**2)
    assert scal["pressure"] == pytest.approx(p)
    assert scal["max_overlap"] == pytest.approx(sigma - diag)


def test_rattler_cascade():
    """K4 core {0,1,2,3}; 4 touches 0, 1 and 5; 5 touches 4 and 6; 6 touches 5 only.
    Removing 6 and 5 (fewer than 3) drops 4 to 2 contacts: it goes too."""
    edges = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3), (0, 4), (1, 4), (4, 5), (5, 6)]
    i, j = np.array(edges).T
    c = obs.Contacts(i=i, j=j, distance=np.ones(len(i)), overlap=np.full(len(i), 0.01), n=7)
    assert obs.remove_rattlers(c).tolist() == [True] * 4 + [False] * 3
    m = obs.network_measures(c, L=10.0, k_n=K_N)
    assert m["n_rattlers"] == 3 and m["z"] == 3.0 and len(m["forces"]) == 6
    assert m["jammed"] == 0  # 6 contacts < 2 * 4 - 1


def test_known_overlaps_by_hand():
    """Three disks in a row in a big box: overlaps 0.01 and 0.03."""
    pos = np.array([[5.0, 5.0], [5.99, 5.0], [6.96, 5.0]])
    diam = np.ones(3)
    scal, arrays = obs.compute(pos, diam, 20.0, K_N)
    assert scal["n_contacts"] == 2
    assert scal["mean_overlap"] == pytest.approx(0.02) and scal["max_overlap"] == pytest.approx(
        0.03
    )
    assert scal["pressure"] == pytest.approx((0.99 * K_N * 0.01 + 0.97 * K_N * 0.03) / 800)
    assert scal["n_rattlers"] == 3 and scal["jammed"] == 0 and arrays["forces"].size == 0


def test_ideal_gas_gxi_is_one():
    rng = np.random.default_rng(5)
    n, L = 20000, 155.0
    diam = np.where(np.arange(n) < n // 2, 1.0, 1 / 1.4)
    edges, g = obs.gxi(rng.random((n, 2)) * L, diam, L)
    full = np.isclose(np.diff(edges), obs.GxiBinning().coarse_width)  # ~400 pairs per bin
    assert full.sum() > 100
    assert np.mean(g[full]) == pytest.approx(1.0, abs=0.01)
    assert np.all(np.abs(g[full] - 1) < 0.25)  # > 4 sigma of the Poisson noise


def _brute_periodic_delaunay(pos, L, tiles=2):
    """Delaunay of a (2 tiles + 1)^2 tiling; edges with an end in the central tile, canonical."""
    n = len(pos)
    sh = [(sx, sy) for sx in range(-tiles, tiles + 1) for sy in range(-tiles, tiles + 1)]
    pts = np.concatenate([pos + L * np.array(s) for s in sh])
    centre = sh.index((0, 0))
    out = set()
    for simplex in Delaunay(pts).simplices:
        for u, v in ((0, 1), (1, 2), (2, 0)):
            a, b = simplex[u], simplex[v]
            if a // n != centre and b // n != centre:
                continue
            ia, ib = a % n, b % n
            rel = np.subtract(sh[b // n], sh[a // n])
            if ia > ib or (ia == ib and (rel[0] < 0 or (rel[0] == 0 and rel[1] < 0))):
                ia, ib, rel = ib, ia, -rel
            out.add((ia, ib, int(rel[0]), int(rel[1])))
    return out


@pytest.mark.parametrize("n,L", [(30, 7.0), (400, 20.0)])  # all images; a margin only
def test_periodic_delaunay_matches_brute_force(n, L):
    rng = np.random.default_rng(11)
    pos = rng.random((n, 2)) * L
    i, j, d = obs.periodic_delaunay_edges(pos, L)
    brute = _brute_periodic_delaunay(pos, L)
    assert len(i) == len(brute)
    assert {(a, b) for a, b, _, _ in brute} == set(zip(i.tolist(), j.tolist(), strict=True))
    # Euler: a periodic (toroidal) triangulation has exactly 3 N edges
    assert len(i) == 3 * len(pos)


def test_delaunay_overlaps_split_into_contacts_and_virtual():
    pos, L = square_lattice(6, 0.98)
    rng = np.random.default_rng(2)
    pos = pos + rng.normal(0, 0.01, pos.shape)  # break the co-circular degeneracy
    d = obs.delaunay_measures(pos, np.ones(len(pos)), L)
    i, j, dist = obs.periodic_delaunay_edges(pos, L)
    delta = 1.0 - dist
    assert d["mean_overlap_g"] == pytest.approx(delta.mean())
    assert d["mean_overlap_neg"] == pytest.approx(delta[delta < 0].sum() / len(delta))
    assert d["mean_overlap_neg"] < 0 < d["mean_overlap_g"] - d["mean_overlap_neg"]


def test_jammed_packing_from_the_kernel():
    """A FIRE-relaxed packing at phi = 0.9: jammed, z > 4, rattlers few, forces positive, and the
    pressure agrees with the kernel's own virial."""
    from conftest import make_spec

    from jamsweep.sim.run import run_scene

    res = run_scene(
        make_spec(system={"n_particles": 256}, grid={"phi": [0.9]}, relax={"method": "fire"})
    )
    scal, arrays = obs.compute(res.final_positions, res.diameters, res.box_length, 1e4)
    assert scal["jammed"] == 1 and scal["z"] > 4.0 and scal["rattler_fraction"] < 0.1
    assert scal["pressure"] == pytest.approx(res.final.pressure, rel=1e-9)
    assert scal["n_contacts"] == res.final.contacts
    assert np.all(arrays["forces"] > 0) and 1.0 < scal["g_plus"]
    fd = obs.force_distribution(arrays["forces"])
    widths = np.diff(fd["pfs_edges"])
    assert np.sum(fd["pfs"] * widths) == pytest.approx(1.0)


def test_explicit_images_equal_the_kdtree_pairs():
    """The small-box path (every image) finds the kd-tree's minimum-image pairs where both
    apply, and pairs across several images beyond L/2."""
    pos, diam, L = random_disks(40, 0.8, 1.4, seed=9)
    a, b, d = obs._pair_distances(pos, L, 0.45 * L)
    k = int(np.ceil(0.45)) + 1
    shifts = L * np.array([(x, y) for x in range(-k, k + 1) for y in range(-k, k + 1)])
    i, j = np.triu_indices(40, 1)
    dv = (pos[i] - pos[j])[:, None, :] - shifts[None]
    brute = np.sort(np.hypot(dv[..., 0], dv[..., 1])[np.hypot(dv[..., 0], dv[..., 1]) < 0.45 * L])
    np.testing.assert_allclose(np.sort(d), brute, rtol=1e-12)
    _, _, d2 = obs._pair_distances(pos[:2], L, 2.2 * L)  # one pair, many images
    k = int(np.ceil(2.2)) + 1
    lattice = L * np.array([(x, y) for x in range(-k, k + 1) for y in range(-k, k + 1)])
    images = np.hypot(*(pos[0] - pos[1] - lattice).T)
    np.testing.assert_allclose(np.sort(d2), np.sort(images[images < 2.2 * L]), rtol=1e-12)
    assert len(d2) > 9


@pytest.mark.parametrize("n", [2, 4, 8, 16])
def test_observables_are_finite_in_tiny_boxes(n):
    pos, diam, L = random_disks(n, 0.9, 1.4, seed=n)
    scalars, arrays = obs.compute(pos, diam, L, 1e4)
    bad = {k: v for k, v in scalars.items() if not np.isfinite(v)}
    assert not bad, bad
    assert np.all(np.isfinite(arrays["gxi/values"]))
