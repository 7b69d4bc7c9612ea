"""The Newton finish and the stability check (sim.newton, sim.stability, sim.finish) against exact
answers: a crystal's sites, the dense spectrum, FIRE's own minimum, a planted saddle."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg
from conftest import make_spec

from jamsweep.sim import quasistatic as qs
from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.finish import lowest_energy_step, verified_minimum
from jamsweep.sim.mechanics.response import hessian
from jamsweep.sim.newton import (
    CONVERGED,
    NO_NETWORK,
    Geometry,
    candidate_pairs,
    energy,
    newton_finish,
)
from jamsweep.sim.run import run_scene
from jamsweep.sim.stability import MARGINAL, MINIMUM, SADDLE, escape_direction, stability

K_N = 1.0


def triangular(nx: int, ny: int, a: float) -> tuple[np.ndarray, np.ndarray]:
    """Sites of a triangular lattice of spacing a and its periodic box (Lx, Ly)."""
    sites = [
        ((i + 0.5 * (j % 2)) * a, j * a * np.sqrt(3) / 2) for j in range(ny) for i in range(nx)
    ]
    return np.array(sites), np.array([nx * a, ny * a * np.sqrt(3) / 2])


def square(n: int, a: float, noise: float = 1e-9) -> qs.Packing:
    """Unit disks on a square lattice of spacing a < 1 (compressed: a saddle), nudged by noise."""
    g = (np.arange(n) + 0.5) * a
    sites = np.array([(x, y) for x in g for y in g])
    sites += np.random.default_rng(0).normal(0.0, noise, sites.shape)
    return qs.Packing(sites, np.ones(n * n), n * a)


def energy_of(p: qs.Packing) -> float:
    """Total elastic energy of a packing from its own contacts."""
    pairs = candidate_pairs(p.positions, p.diameters, p.L)
    return energy(Geometry.of(pairs, np.zeros_like(p.positions)), K_N)


def off_translation(d: np.ndarray, box) -> np.ndarray:
    d = d - box * np.round(d / box)
    return d - d.mean(0)


def fire(tolerance: float = 1e-6, k_n: float = K_N, dt_max: float = 0.2) -> qs.Minimiser:
    return qs.Minimiser(
        k_n=k_n, dt_max=dt_max, tolerance=tolerance, energy_floor=1e-20, max_steps=10**6
    )


def test_newton_converges_quadratically_to_a_compressed_crystal():
    """A 5 % compressed triangular crystal nudged by 1e-3: the sites' error squares each
    iteration (e_k+1 <= 3 e_k^2 in units of the spacing) down to round-off."""
    sites, box = triangular(6, 6, 0.95)
    start = sites + np.random.default_rng(3).normal(0.0, 1e-3, sites.shape)
    errors = []
    for iterations in range(4):
        fin = newton_finish(start, np.ones(len(sites)), box, K_N, max_iterations=iterations)
        errors.append(np.abs(off_translation(fin.positions - sites, box)).max())
    assert fin.reason == CONVERGED and fin.residual <= 1e-12
    assert errors[-1] < 1e-14
    for before, after in zip(errors[:-1], errors[1:], strict=True):
        if before > 1e-7:  # above round-off
            assert after <= 3.0 * before**2, errors


def test_the_inertia_and_lowest_eigenvalues_are_the_dense_spectrums():
    """A stable crystal: a minimum, with the lowest non-trivial eigenvalue of H exactly; a
    compressed square lattice: a saddle with as many negative pivots as H has negative
    eigenvalues, and the pinned H's most negative eigenvalue with its mode."""
    sites, box = triangular(6, 6, 0.95)
    fin = newton_finish(sites, np.ones(len(sites)), box, K_N)
    st = stability(fin.network, fin.factor)
    dense = scipy.linalg.eigvalsh(hessian(fin.network).toarray())
    assert st.verdict == MINIMUM and st.negative == 0 and st.mode is None
    np.testing.assert_allclose(st.lowest, dense[2], rtol=1e-9)
    p = square(6, 0.95)
    fin = newton_finish(p.positions, p.diameters, p.L, K_N)
    st = stability(fin.network, fin.factor)
    h = hessian(fin.network).toarray()
    dense, pinned = scipy.linalg.eigvalsh(h), scipy.linalg.eigh(h[2:, 2:])
    assert st.verdict == SADDLE and st.negative == int(np.sum(dense < -1e-9)) == 10
    np.testing.assert_allclose(st.lowest, pinned[0][0], rtol=1e-9)
    mode = st.mode[2:] / np.linalg.norm(st.mode[2:])  # an eigenvector of that eigenvalue
    assert np.linalg.norm(h[2:, 2:] @ mode - st.lowest * mode) < 1e-8 * abs(st.lowest)


def test_a_network_in_two_pieces_is_marginal_not_a_minimum():
    """Two triangular strips out of each other's reach: four zero modes, not two, so the pinned
    Hessian is singular and the verdict is MARGINAL (a finish fails it, never stores it)."""
    a = 0.95
    h = a * np.sqrt(3) / 2
    rows = [0.0, h, 3 * h, 4 * h]
    sites = np.array([((i + 0.5 * (j % 2)) * a, y) for j, y in enumerate(rows) for i in range(6)])
    fin = newton_finish(sites, np.ones(len(sites)), np.array([6 * a, 6 * h]), K_N)
    assert fin.factor.zero > 0
    st = stability(fin.network, fin.factor)
    assert st.verdict == MARGINAL and not st.is_minimum and st.mode is None


@pytest.fixture(scope="module")
def jammed():
    """A jammed 64-disk packing at phi = 0.87 balanced by FIRE to 1e-6 (k_n = 1e4)."""
    res = run_scene(make_spec(system={"n_particles": 64}, grid={"phi": [0.88]}))
    start = qs.Packing(res.final_positions, res.diameters, res.box_length).at(0.87)
    minimise = fire(1e-6, res.spec.k_n, dt_max=0.05)
    return minimise, minimise(start)


def test_newton_reaches_the_minimum_fire_reaches(jammed):
    """From FIRE's state at 1e-6, two or three Newton steps land on the minimum FIRE reaches at
    1e-13, to 1e-10 sigma over the network (a rattler is free in its cage; the pinned disk
    and FIRE differ by a translation)."""
    minimise, m = jammed
    fin = newton_finish(m.packing.positions, m.packing.diameters, m.packing.L, minimise.k_n)
    assert fin.reason == CONVERGED and fin.iterations <= 3 and fin.residual <= 1e-12
    tight = fire(1e-13, minimise.k_n, dt_max=0.05)(m.packing)
    assert tight.stop == qs.FORCES
    kept = fin.network.kept
    d = off_translation((fin.positions - tight.packing.positions)[kept], m.packing.L)
    assert np.abs(d).max() < 1e-10


def first_newton_stops_at_once(monkeypatch) -> tuple[list, object]:
    """sim.finish's newton_finish made to stop at once (max_iterations 0) on its first call
    and to run as usual after: (the calls so far, the real newton_finish)."""
    from jamsweep.sim import finish

    calls = []
    real = finish.newton_finish

    def first_stops_at_once(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs, max_iterations=0 if len(calls) == 1 else 30)

    monkeypatch.setattr(finish, "newton_finish", first_stops_at_once)
    return calls, real


def test_a_newton_finish_stopped_far_above_its_tolerance_goes_back_to_fire(jammed, monkeypatch):
    """Where Newton stops far above its tolerance (as at a kink: its step closes a pair at a
    gap of ~1e-11 of the mean overlap, 4 of 1,120 states at N <= 4096), FIRE takes its point
    on to 1e-9 and Newton finishes from there. Here the first finish is made to stop at once
    (no iteration: MAX_ITERATIONS at FIRE's 1e-6): the fallback's FIRE steps are counted, the
    state ends balanced to 1e-12 and verified, on the minimum of a plain Newton finish."""
    from jamsweep.sim import finish

    minimise, m = jammed
    calls, real = first_newton_stops_at_once(monkeypatch)
    fin, steps = finish.newton_with_fallback(minimise, m.packing, 1e-12)
    assert len(calls) == 2 and steps > 0
    assert fin.reason == CONVERGED and fin.residual <= 1e-12
    calls.clear()
    v = verified_minimum(minimise, m, 1e-12, max_escapes=5)
    assert len(calls) == 2 and v.steps > m.steps and v.verified.escapes == 0
    assert v.verified.newton_iterations == fin.iterations and v.residual == fin.residual
    direct = real(m.packing.positions, m.packing.diameters, m.packing.L, minimise.k_n)
    kept = direct.network.kept
    d = off_translation((fin.positions - direct.positions)[kept], m.packing.L)
    assert np.abs(d).max() < 1e-10
    monkeypatch.undo()
    untouched, none = finish.newton_with_fallback(minimise, m.packing, 1e-12)  # no kink
    assert none == 0 and np.array_equal(untouched.positions, direct.positions)


def test_a_newton_stopped_far_from_balance_where_h_is_indefinite_goes_back_to_fire(monkeypatch):
    """Newton made to stop at once on the square lattice nudged off its saddle by 1e-4 (force
    ratio 9e-3, 10 negative pivots): far from balance, so no saddle to step off; FIRE
    takes the point on (its steps counted) and Newton finishes a verified minimum. Before,
    only a positive-definite point went back to FIRE, and at N = 8192 such a state was taken
    for a saddle and failed ("no step along the negative mode lowers the energy")."""
    from jamsweep.sim import finish

    p = square(6, 0.93, noise=1e-4)
    calls, real = first_newton_stops_at_once(monkeypatch)
    first = real(p.positions, p.diameters, p.L, K_N, max_iterations=0)
    assert first.factor.shift > 0 and first.factor.negative > 0 and first.residual > 1e-6
    fin, steps = finish.newton_with_fallback(fire(), p, 1e-12)
    assert len(calls) == 2 and steps > 0
    assert fin.reason == CONVERGED and fin.residual <= 1e-12
    assert stability(fin.network, fin.factor).verdict == MINIMUM


def test_a_saddle_is_escaped_into_a_minimum_and_counted():
    """The compressed square lattice is balanced (FIRE stops at once) but a saddle with 10
    unstable directions: stepped off along one, it is minimised into a verified minimum of
    lower energy."""
    p = square(6, 0.93)
    minimise = fire()
    m = minimise(p)
    assert m.stop == qs.FORCES and m.steps == 0  # balanced: FIRE alone would keep it
    v = verified_minimum(minimise, m, 1e-12, max_escapes=5)
    assert v.verified.escapes >= 1 and v.verified.lowest_eigenvalue > 0
    assert v.energy < 0.5 * m.energy and v.residual <= 1e-12 and v.steps > 0
    # the escape's step: the lowest energy along the mode, scored with its own contacts
    fin = newton_finish(m.packing.positions, p.diameters, p.L, K_N)
    st = stability(fin.network, fin.factor)
    step = escape_direction(fin.network, st.mode, len(p.diameters))
    escaped = lowest_energy_step(fin.positions, p, step, K_N)
    moved = escaped.positions - fin.positions
    moved -= p.L * np.round(moved / p.L)
    assert 0 < np.abs(moved).max() <= 0.5 + 1e-12
    assert energy_of(escaped) < energy_of(qs.Packing(fin.positions, p.diameters, p.L))
    with pytest.raises(SimulationFailure, match="unstable directions"):
        verified_minimum(minimise, m, 1e-12, max_escapes=0)


def test_the_check_leaves_a_verified_minimum_bitwise_unchanged(jammed):
    """The check never moves a state: a verified minimum (phi = 0.87, where its stored
    positions balance to ~1e-15, so the finish has nothing to do) comes back bitwise. Near
    phi_J the stored positions' round-off (eps L / delta ~ 1e-8) would give Newton a step."""
    minimise, m = jammed
    v = verified_minimum(minimise, m, 1e-12, max_escapes=5)
    again = verified_minimum(minimise, v, 1e-12, max_escapes=5)
    assert again.verified.newton_iterations == 0 and again.verified.escapes == 0
    assert np.array_equal(again.packing.positions, v.packing.positions)
    assert again.energy == v.energy and again.pressure == v.pressure


def test_a_quasistatic_state_with_the_newton_finish_is_a_stored_verified_minimum(tmp_path):
    """finish: newton: the state is complete, balanced to 1e-12 (or the round-off floor) and a
    minimum, its finish stored in /final, and the chain's base (the minimum at phi_j_hi) a
    verified minimum; made twice, bitwise the same. It is the default; the FIRE finish keeps
    the run ids of the files made before the option."""
    from jamsweep.campaign.store import read_run, write_run

    spec = quasistatic_spec(finish="newton")
    res = run_scene(spec)
    assert res.status == "complete", res.message
    f = res.final
    assert f.lowest_eigenvalue > 0 and f.escapes >= 0 and f.newton_iterations >= 1
    assert f.residual_force <= 1e-10
    assert res.extra.phi_j_hi_verified == 1  # the chain's base, a verified minimum too
    jp = res.jamming_point
    fin = newton_finish(jp.positions, res.diameters, jp.box_length, spec.k_n)
    assert stability(fin.network, fin.factor).verdict == MINIMUM
    a = read_run(write_run(tmp_path / "a", res))
    b = read_run(write_run(tmp_path / "b", run_scene(spec)))
    from jamsweep.sim.chain import origin_from_file

    assert origin_from_file(a).verified == 1 and a["attrs"]["phi_j_hi_verified"] == 1
    assert np.array_equal(a["final/positions"], b["final/positions"])
    assert a["final@attrs"] == b["final@attrs"]
    assert "finish" not in quasistatic_spec(finish="fire").identity()["quasistatic"]
    assert spec.identity()["quasistatic"]["finish"] == "newton"
    assert quasistatic_spec().run_id == spec.run_id  # the default since results version 3


def test_the_phi_j_searchs_jammed_trials_are_finished_verified_minima():
    """finish: newton in the phi_J search (sim.finish.finished_trials): every jammed trial is a
    minimum balanced to 1e-12, so phi_J, the zero of the p -> 0 line through the two lowest,
    is theirs: the same (to the resolution) when the trials' FIRE balance tightens 100-fold,
    since Newton finishes both into the same minima; the search's loose trials alone are not
    minima balanced to 1e-12 at all."""
    from jamsweep.sim import chain
    from jamsweep.sim.finish import finished_trials

    def search(spec):
        q = spec.quasistatic
        res = chain.grown_start(spec, None)
        start = qs.Packing(res.final_positions, res.diameters, res.box_length)
        decide, states = chain.minimisers(spec)
        trial = finished_trials(decide, states, q.finish_tolerance, q.max_escapes)
        seen = []

        def recorded(packing):
            seen.append(trial(packing))
            return seen[-1]

        return qs.find_jamming_point(start, recorded, q.resolution, q.first_step, q.marginal), seen

    jp, seen = search(quasistatic_spec(finish="newton"))
    assert [m.packing.phi for m in seen] == [e["phi"] for e in jp.evaluations]
    for m in seen:  # jammed by the decider: finished (the search may call it marginal)
        if m.verdict != qs.JAMMED:
            continue
        assert m.residual <= 1e-12 and m.verified is not None and m.verified.lowest_eigenvalue > 0
        fin = newton_finish(m.packing.positions, m.packing.diameters, m.packing.L, 1.0)
        assert stability(fin.network, fin.factor).verdict == MINIMUM
    jammed = [m for m, e in zip(seen, jp.evaluations, strict=True) if e["verdict"] == qs.JAMMED]
    assert len(jammed) >= 3 and len(seen) > len(jammed)  # decompressed until one unjammed
    assert jp.minimum is jammed[-1]
    a, b = sorted(jammed, key=lambda m: m.packing.phi)[:2]
    zero = a.packing.phi - a.pressure * (b.packing.phi - a.packing.phi) / (b.pressure - a.pressure)
    assert jp.phi_j == pytest.approx(zero, abs=1e-12)
    tighter, _ = search(quasistatic_spec(finish="newton", force_tolerance=1e-8))
    assert abs(tighter.phi_j - jp.phi_j) < 1e-7
    loose = chain.minimisers(quasistatic_spec())[0](jp.minimum.packing.at(jp.phi_hi + 1e-4))
    assert loose.residual > 1e-10


def quasistatic_spec(**quasistatic):
    """The lowest state (delta_phi = 1e-3) of a 64-disk chain, started from one growth run."""
    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid

    data = {
        "protocol": "quasistatic",
        "system": {"n_particles": 64},
        "grid": {"rho": [1.4], "seeds": [1], "delta_phi": [1e-3]},
        "quasistatic": {"start": "growth", **quasistatic},
    }
    (spec,) = expand_grid(parse_config(data))
    return spec


def test_a_state_fire_left_at_its_step_cap_is_finished_by_newton(jammed):
    """FIRE capped at 100 steps (force ratio far above 1e-6) after a compression to 0.8705, well
    above phi_J: Newton balances it into the minimum the balanced route reaches, and its stop
    is FORCES."""
    minimise, m = jammed
    start = m.packing.at(0.8705)
    capped_fire = dataclasses.replace(minimise, max_steps=100, chunk=100)
    capped = capped_fire(start)
    assert capped.stop == qs.CAP and capped.residual > 1e-4
    v = verified_minimum(capped_fire, capped, 1e-12, max_escapes=5)
    assert v.stop == qs.FORCES and v.residual <= 1e-12 and v.verified.escapes == 0
    ref = verified_minimum(minimise, minimise(start), 1e-12, max_escapes=5)
    kept = newton_finish(ref.packing.positions, m.packing.diameters, m.packing.L, 1e4).network.kept
    d = off_translation((v.packing.positions - ref.packing.positions)[kept], m.packing.L)
    assert np.abs(d).max() < 1e-10


def test_a_growth_run_with_the_newton_finish_ends_in_a_verified_minimum():
    """relax.finish: newton after the hybrid relaxation: FIRE's 1e-10 taken to 1e-12 or below
    by Newton, a minimum; the same positions as FIRE's to 1e-9 sigma over the network; the
    default finish keeps the run id and spec of the files made before the option."""
    newton = run_scene(make_spec(relax={"finish": "newton"}, grid={"phi": [0.87]}))
    fire_only = run_scene(make_spec(grid={"phi": [0.87]}))
    assert newton.status == fire_only.status == "complete"
    f = newton.final
    assert f.newton_residual <= 1e-12 and f.lowest_eigenvalue > 0 and f.newton_iterations >= 1
    assert f.residual_force <= 1e-10  # from the stored positions, as after FIRE
    assert fire_only.final.newton_iterations is None
    kept = newton_finish(newton.final_positions, newton.diameters, newton.box_length, 1e4)
    d = newton.final_positions - fire_only.final_positions
    d = off_translation(d[kept.network.kept], newton.box_length)
    assert np.abs(d).max() < 1e-9
    spec = make_spec(grid={"phi": [0.87]})
    assert "finish" not in spec.identity()["relax"] and "finish" not in spec.stored()["relax"]
    assert newton.spec.identity()["relax"]["finish"] == "newton"


def test_the_damped_protocol_takes_no_newton_finish():
    with pytest.raises(ValueError, match="relax.finish: newton needs relax.method fire or hybrid"):
        make_spec(relax={"method": "damped", "finish": "newton"})


def test_a_balanced_state_without_a_load_bearing_network_is_left_as_it_is():
    """Two overlapping disks pushed apart to balance in a wide box: no particle has 3 contacts,
    so there is nothing to finish or check, and the state comes back as FIRE left it."""
    pos = np.array([[4.0, 4.0], [4.9, 4.0], [1.0, 1.0]])
    p = qs.Packing(pos, np.ones(3), 8.0)
    minimise = fire()
    m = dataclasses.replace(minimise(p), stop=qs.FORCES)
    assert newton_finish(pos, np.ones(3), 8.0, K_N).reason == NO_NETWORK
    assert verified_minimum(minimise, m, 1e-12, max_escapes=5) == m
