"""Quasi-static states: the minimiser, the jamming point of one packing, states above it."""

import math

import numpy as np
import pandas as pd
import pytest
from conftest import figures_draw_on_given_axes, make_spec
from test_schema import datasets_follow_the_table

from jamsweep.campaign.task import make_tasks
from jamsweep.sim import observables
from jamsweep.sim.quasistatic import (
    FLOOR,
    FORCES,
    JAMMED,
    UNJAMMED,
    Minimiser,
    Minimum,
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


class LinearLaw:
    """A stand-in for the decider with a known answer: p = slope (phi - phi_j) is jammed, and
    so is nothing else; `holes` are phi intervals that come out unjammed all the same (a
    network that unjams before its p reaches 0). It records the phi of every trial."""

    def __init__(self, phi_j: float, slope: float = 4000.0, holes=()):
        self.phi_j, self.slope, self.holes, self.trials = phi_j, slope, holes, []

    def __call__(self, packing: Packing) -> Minimum:
        phi = packing.phi
        self.trials.append(phi)
        p = self.slope * (phi - self.phi_j)
        jammed = p > 0 and not any(a < phi < b for a, b in self.holes)
        return Minimum(
            packing=packing,
            verdict=JAMMED if jammed else UNJAMMED,
            stop=FORCES if jammed else FLOOR,
            steps=1,
            energy=0.0,
            pressure=p if jammed else 0.0,
            max_overlap=0.0,
            residual=0.0,
            contacts=0,
        )


def start_at(phi: float) -> Packing:
    return square_lattice(2, 1.0).at(phi)


@pytest.mark.parametrize("above", [3e-4, 4e-3])
def test_the_search_finds_a_planted_jamming_point(above):
    """phi_J to round-off, an unjammed trial within a resolution below it, the lowest jammed
    minimum 2-3 resolutions above it, and no trial aimed into the marginal zone."""
    law = LinearLaw(0.8431234567)
    jp = find_jamming_point(start_at(law.phi_j + above), law, RESOLUTION)
    assert jp.phi_j == pytest.approx(law.phi_j, abs=1e-12)
    assert 0 < jp.phi_j - jp.phi_lo <= RESOLUTION
    assert 2 * RESOLUTION <= jp.phi_hi - jp.phi_j <= 3 * RESOLUTION
    zone = [x for x in law.trials if law.phi_j < x < law.phi_j + 2 * RESOLUTION]
    assert not zone, zone
    assert len(law.trials) <= 10


def test_a_network_that_unjams_above_its_zero_is_bracketed_not_extrapolated():
    """The packing unjams below phi_J + 1e-3 although the line through its minima reaches
    p = 0 only at phi_J: the jamming point is that top, bracketed to the resolution."""
    phi_j = 0.84
    top = phi_j + 1e-3
    law = LinearLaw(phi_j, holes=[(0.0, top)])
    jp = find_jamming_point(start_at(phi_j + 2.5e-3), law, RESOLUTION)
    assert jp.phi_lo <= top <= jp.phi_hi and jp.phi_hi - jp.phi_lo <= RESOLUTION
    assert jp.phi_lo < jp.phi_j < jp.phi_hi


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
    """An unjammed trial within a resolution below phi_J, the stable jammed minimum just above
    the marginal zone (2 resolutions), and nothing left unjudged between the two."""
    jp = jamming_point
    assert 0 < jp.phi_j - jp.phi_lo <= RESOLUTION
    assert 2 * RESOLUTION <= jp.phi_hi - jp.phi_j <= 3 * RESOLUTION
    verdicts = {e["verdict"] for e in jp.evaluations if jp.phi_lo < e["phi"] < jp.phi_hi}
    assert verdicts <= {"marginal"}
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


# -- as a campaign: config, run files, resume -----------------------------------------------

CAMPAIGN_DPHI = {"start": 1.0e-6, "stop": 0.1, "num": 6, "log": True}


def qs_campaign(tmp_path, name="qs", seeds=(1, 2), n=128, quasistatic=None, **grid):
    import yaml

    cfg = {
        "name": name,
        "output": str(tmp_path / name),
        "protocol": "quasistatic",
        "system": {"n_particles": n},
        "grid": {"rho": [1.4], "seeds": list(seeds), "delta_phi": CAMPAIGN_DPHI, **grid},
    }
    if quasistatic:
        cfg["quasistatic"] = quasistatic
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def run_cli(*args):
    from typer.testing import CliRunner

    from jamsweep.cli import app

    res = CliRunner().invoke(app, [*map(str, args)])
    assert res.exit_code == 0, res.output
    return res.output


def finals(directory):
    import h5py

    out = {}
    for p in sorted((directory / "runs").glob("*.h5")):
        with h5py.File(p) as f:
            out[p.name] = (f["final/positions"][()], float(f.attrs["box_length"]))
    return out


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("qs")
    cfg = qs_campaign(tmp)
    run_cli("run", cfg, "-j", "2")
    return cfg, tmp / "qs"


def test_a_quasistatic_campaign_writes_jammed_states_at_their_delta_phi(campaign):
    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.campaign.store import read_run, run_path

    cfg, out = campaign
    specs = expand_grid(load_config(cfg))
    assert len(specs) == 12 and {s.protocol for s in specs} == {"quasistatic"}
    for spec in specs:
        data = read_run(run_path(out, spec.run_id))
        a = data["attrs"]
        assert a["status"] == "complete" and a["protocol"] == "quasistatic"
        assert abs(a["phi"] - a["phi_j"] - spec.delta_phi) < 0.1 * spec.delta_phi
        q = spec.quasistatic
        assert 0 < a["phi_j"] - a["phi_j_lo"] <= q.resolution
        assert 0 < a["phi_j_hi"] - a["phi_j"] <= (q.marginal + 1) * q.resolution
        assert data["observables@attrs"]["jammed"] == 1, spec.delta_phi
        assert data["final@attrs"]["residual_force"] < 1.01 * spec.quasistatic.force_tolerance
        jp = data["snapshots/jamming_point@attrs"]
        assert jp["phi"] == a["phi_j_hi"] and jp["box_length"] > a["box_length"]
    seen = datasets_follow_the_table(run_path(out, specs[0].run_id))
    assert "snapshots/jamming_point/positions" in seen


def test_a_quasistatic_state_exports_each_frame_in_its_own_box(campaign, tmp_path):
    """The state, its jamming point and its start packing each have their own box and phi."""
    import ase.io

    from jamsweep.analysis.export import export
    from jamsweep.campaign.store import read_run

    _, out = campaign
    path = sorted((out / "runs").glob("*.h5"))[0]
    a = read_run(path)["attrs"]
    expected = {
        ("final", None): (a["box_length"], a["phi"]),
        ("snapshot", "jamming_point"): (None, a["phi_j_hi"]),
        ("snapshot", "growth_end"): (a["start_box_length"], a["start_phi"]),
    }
    # the growth start's run grows from initial_fraction^2 of its phi to it
    expected[("initial", None)] = (
        a["start_box_length"],
        a["initial_fraction"] ** 2 * a["start_phi"],
    )
    for (frame, snapshot), (box, phi) in expected.items():
        atoms = ase.io.read(export(path, tmp_path / "f.xyz", "extxyz", frame, snapshot))
        assert np.isclose(atoms.info["phi"], phi, rtol=1e-9), (frame, snapshot)
        if box is not None:
            assert atoms.cell.array[0, 0] == box


def test_a_quasistatic_chain_resumes_from_its_stored_states_bitwise(campaign, monkeypatch):
    """Remove the upper states of one chain and the last of the other (what a kill leaves: the
    files written so far); the re-run makes them again from the stored state below, without
    redoing the chain's start or phi_J, bitwise."""
    import shutil

    from jamsweep.sim import chain

    cfg, out = campaign
    before = finals(out)
    copy = out.parent / "copy"
    shutil.copytree(out, copy)
    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.campaign.store import run_path

    specs = expand_grid(load_config(cfg))
    lost = [s for s in specs if (s.seed == 1 and s.delta_phi > 1e-4) or s.delta_phi == 0.1]
    for s in lost:
        run_path(copy, s.run_id).unlink()

    def no_origin(spec):
        raise AssertionError("the chain's origin is in its stored states")

    monkeypatch.setattr(chain, "find_origin", no_origin)
    rows = [row for task in make_tasks(lost) for row in task.execute(copy)]
    assert all(r.status == "complete" for r in rows), rows
    after = finals(copy)
    assert after.keys() == before.keys()
    for name, (pos, box) in before.items():
        np.testing.assert_array_equal(after[name][0], pos)
        assert after[name][1] == box


def test_a_chain_stopped_before_its_first_state_keeps_its_origin(campaign, tmp_path, monkeypatch):
    """The origin (start bisection and phi_J search: minutes at N = 4096) is saved as soon as
    it is found. A chain that breaks off before any state is stored resumes from it without
    finding it again, with the same states, bitwise; the file goes once the states exist."""
    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.sim import chain

    cfg, out = campaign
    task = next(t for t in make_tasks(expand_grid(load_config(cfg))) if t.specs[0].seed == 1)
    fresh = tmp_path / "fresh"
    made = chain.state

    def broken(*args, **kwargs):
        raise RuntimeError("killed")

    monkeypatch.setattr(chain, "state", broken)
    rows = task.execute(fresh)
    assert rows[0].status == "error" and not list((fresh / "runs").glob("*.h5"))
    saved = chain.origin_path(fresh, chain.chain_id(task.specs[0]))
    assert saved.exists()

    def no_origin(spec, stop_check=None):
        raise AssertionError("the origin was saved")

    monkeypatch.setattr(chain, "state", made)
    monkeypatch.setattr(chain, "find_origin", no_origin)
    rows = task.execute(fresh)
    assert all(r.status == "complete" for r in rows), rows
    assert not saved.exists()
    before = finals(out)
    for name, (pos, box) in finals(fresh).items():
        np.testing.assert_array_equal(pos, before[name][0])
        assert box == before[name][1]


def test_a_stop_during_the_origin_is_honoured_between_its_branches(tmp_path, monkeypatch):
    """SIGTERM (the stop flag) while the start bisection runs: the chain stops before the next
    branch, instead of after its origin and a state (minutes at N = 4096); nothing written."""
    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.sim import shared, stopping

    branches = []
    branch = shared.SharedPath.branch

    def branch_then_stop(self, phi):
        branches.append(phi)
        stopping.PROCESS.request()  # what the signal handler does
        return branch(self, phi)

    monkeypatch.setattr(stopping.PROCESS, "requested", False)
    monkeypatch.setattr(shared.SharedPath, "branch", branch_then_stop)
    cfg = qs_campaign(tmp_path, seeds=(1,), quasistatic={"start": "bisection"})
    (task,) = make_tasks(expand_grid(load_config(cfg)))
    rows = task.execute(tmp_path / "qs")
    assert len(branches) == 1
    assert rows[0].status == "not started" and "within a chain" in rows[0].stop_reason
    assert {r.status for r in rows} == {"not started"}
    assert not list((tmp_path / "qs").rglob("*.h5")) and not list((tmp_path / "qs").rglob("*.npz"))


def test_a_stop_during_a_state_is_honoured_between_its_fire_chunks(tmp_path, monkeypatch):
    """The stop flag while a state minimises (up to minutes at N = 16384, longer than a
    cluster's grace after SIGTERM): the chain stops after that FIRE chunk, keeps its origin and
    writes no state; run again, it makes every state bitwise as a chain never stopped."""
    import dataclasses

    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.campaign.store import stored_numbers
    from jamsweep.sim import chain, stopping
    from jamsweep.sim.kernel import fire

    minimisers = chain.minimisers

    def small_chunks(spec):  # these states take ~2000 FIRE steps: several chunks of 500
        decide_, state_ = minimisers(spec)
        return decide_, dataclasses.replace(state_, chunk=500)

    monkeypatch.setattr(chain, "minimisers", small_chunks)
    monkeypatch.setattr(stopping.PROCESS, "requested", False)
    cfg = load_config(qs_campaign(tmp_path, seeds=(1,)))

    def execute(directory):
        (task,) = make_tasks(expand_grid(cfg))
        return task.execute(directory)

    execute(tmp_path / "reference")
    find, steps, state_chunks = chain.find_origin, fire.fire_steps, []

    def find_then_watch(spec, stop_check=None):
        origin = find(spec, stop_check)
        state_chunks.append(0)  # from here on every FIRE chunk is a state's
        return origin

    def steps_then_stop(*args):
        out = steps(*args)
        if state_chunks:
            state_chunks.append(out[0].steps)
            stopping.PROCESS.request()  # what the signal handler does
        return out

    monkeypatch.setattr(chain, "find_origin", find_then_watch)
    monkeypatch.setattr(fire, "fire_steps", steps_then_stop)
    stopped = tmp_path / "stopped"
    rows = execute(stopped)
    assert state_chunks == [0, 500]  # one chunk of the first state, then the stop
    assert rows[0].status == "not started" and "within a chain" in rows[0].stop_reason
    assert not list(stopped.rglob("*.h5")) and len(list(stopped.rglob("chain-*.npz"))) == 1
    monkeypatch.setattr(fire, "fire_steps", steps)
    stopping.PROCESS.requested = False
    execute(stopped)
    names = sorted(p.name for p in (tmp_path / "reference" / "runs").glob("*.h5"))
    assert len(names) == 6 and names == sorted(p.name for p in (stopped / "runs").glob("*.h5"))
    for name in names:
        assert stored_numbers(stopped / "runs" / name) == stored_numbers(
            tmp_path / "reference" / "runs" / name
        ), name


@pytest.mark.parametrize("finish", ["fire", "newton"])
def test_sigkill_mid_chain_and_resume_give_the_same_states(tmp_path, finish):
    """A real `jamsweep run` killed (SIGKILL) once its chain has stored two states, inside the
    minimisation (FIRE, or with finish: newton FIRE then Newton and the check) of the next: the
    re-run finishes the chain with the same states, bitwise, as one uninterrupted run."""
    import os
    import signal
    import subprocess
    import sys
    import time

    dphi = {"start": 1.0e-6, "stop": 0.1, "num": 11, "log": True}
    q = {"finish": finish}
    ref_cfg = qs_campaign(tmp_path, "ref", seeds=(3,), n=256, quasistatic=q, delta_phi=dphi)
    run_cli("run", ref_cfg, "-j", "1")
    cfg = qs_campaign(tmp_path, "killed", seeds=(3,), n=256, quasistatic=q, delta_phi=dphi)
    cmd = [sys.executable, "-m", "jamsweep.cli", "run", str(cfg), "-j", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs, t0 = tmp_path / "killed" / "runs", time.monotonic()
    while len(list(runs.glob("*.h5"))) < 2:
        assert proc.poll() is None and time.monotonic() - t0 < 120
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    stored = len(list(runs.glob("*.h5")))
    assert 2 <= stored < 11, "killed too late to test a resume"
    run_cli("run", cfg, "-j", "1")
    ref, got = finals(tmp_path / "ref"), finals(tmp_path / "killed")
    assert got.keys() == ref.keys()
    for name, (pos, box) in ref.items():
        np.testing.assert_array_equal(got[name][0], pos)
        assert got[name][1] == box
    if finish == "newton":  # every state, 1e-6 to 0.1 above phi_J, a verified minimum
        from jamsweep.campaign.store import read_row

        for path in runs.glob("*.h5"):
            row = read_row(path)
            assert row["status"] == "complete" and row["final_lowest_eigenvalue"] > 0
            assert row["final_residual_force"] <= 1e-11, row["delta_phi"]


@pytest.mark.parametrize(
    "change, message",
    [
        ({"grid": {"rho": [1.4]}}, "needs grid.delta_phi"),
        ({"grid": {"delta_phi": [1e-3], "phi": [0.85]}}, "grid.phi is not used"),
        ({"grid": {"delta_phi": [0.0, 1e-3]}}, "grid.delta_phi must be in (0, 0.5)"),
        ({"grid": {"delta_phi": {"start": 0.0, "stop": 0.1, "num": 3, "log": True}}}, "start > 0"),
        ({"quasistatic": {"start_lo": 0.9, "start_hi": 0.8}}, "start_lo"),
        ({"quasistatic": {"fire_dt_max": 0.3}}, "quasistatic.fire_dt_max"),  # past stability
        ({"quasistatic": {"start": "growth", "start_phi": 0.91}}, "start_phi (0.91)"),
        ({"quasistatic": {"start": "grown"}}, "quasistatic.start"),
    ],
)
def test_bad_quasistatic_configs_are_clear_errors(tmp_path, change, message):
    from jamsweep.campaign.config import ConfigError, parse_config

    base = {"protocol": "quasistatic", "grid": {"delta_phi": [1e-3]}}
    data = {**base, **change, "grid": {**change.get("grid", base["grid"])}}
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_config(data)


def test_delta_phi_belongs_to_the_quasistatic_protocol():
    from jamsweep.campaign.config import ConfigError, parse_config

    with pytest.raises(ConfigError, match="grid.delta_phi is for protocol: quasistatic"):
        parse_config({"grid": {"delta_phi": [1e-3]}})


def test_docs_schema_names_everything_in_a_quasistatic_file(campaign):
    import re
    from pathlib import Path

    import h5py

    doc = (Path(__file__).resolve().parents[1] / "docs" / "hdf5.md").read_text()
    names = set()
    for cell in re.findall(r"^\| ([^|]+) \|", doc, flags=re.M):
        names |= set(re.findall(r"`([^`]+)`", cell))
    _, out = campaign
    with h5py.File(next((out / "runs").glob("*.h5"))) as f:
        assert set(f.attrs) <= names, set(f.attrs) - names
        datasets = set()
        f.visititems(lambda n, obj: datasets.add("/" + n) if isinstance(obj, h5py.Dataset) else 0)
    assert datasets <= names, datasets - names


def test_reduce_fits_each_state_against_its_own_phi_j(campaign):
    from jamsweep.analysis import fit
    from jamsweep.analysis.reduce import reduce

    _, out = campaign
    red = reduce(out)
    assert set(red.samples["method"]) == {"quasistatic"}
    merged = red.runs.merge(red.samples[["rho", "seed", "phi_c"]], on=["rho", "seed"])
    np.testing.assert_array_equal(merged["phi_c"], merged["phi_j"])
    assert red.fits.quasistatic and red.fits.phi_c_method.startswith("quasistatic")
    assert "p N^2 / k_n > 10 (every protocol)" in red.fits.scaling_window
    exponents = red.fits.exponents
    above = red.runs[(red.runs["jammed"] == 1) & (fit.pn2(red.runs) > 10)]
    assert 3 <= exponents["mu"].n_points == len(above) < len(red.runs)  # the cut applies
    assert exponents["mu"].value == pytest.approx(1.0, abs=0.05)  # harmonic
    # psi - mu is what the growth of the network over the window makes it, exactly
    split = red.fits.corrections.pressure
    psi_minus_mu = exponents["psi"].value - exponents["mu"].value
    assert split.minus_mu.value == pytest.approx(psi_minus_mu, abs=1e-9)
    assert split.sum_of_factors == pytest.approx(psi_minus_mu, abs=1e-9)


def test_reduce_refuses_to_mix_quasistatic_states_with_other_runs(campaign, tmp_path):
    import shutil

    from jamsweep.analysis.reduce import reduce
    from jamsweep.campaign.store import StoreError
    from jamsweep.campaign.task import execute

    _, out = campaign
    mixed = tmp_path / "mixed"
    shutil.copytree(out, mixed)
    execute(make_spec(system={"n_particles": 16}, relax={"method": "fire"}), mixed)
    with pytest.raises(StoreError, match="reduce them apart"):
        reduce(mixed)


def test_a_chain_that_cannot_start_fails_every_state_once(tmp_path, monkeypatch):
    """A start bracket that does not hold (jammed at both ends): each state is stored as failed
    with the reason, and the start is tried once for the whole chain."""
    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.campaign.store import read_info, run_path
    from jamsweep.sim import chain

    cfg = qs_campaign(tmp_path, seeds=(1,), n=64)
    text = cfg.read_text().replace(
        "protocol: quasistatic",
        "protocol: quasistatic\nquasistatic: {start: bisection, start_lo: 0.88, start_hi: 0.9}",
    )
    cfg.write_text(text)
    specs = expand_grid(load_config(cfg))
    calls = []
    real = chain.find_origin
    monkeypatch.setattr(
        chain, "find_origin", lambda spec, *stop: calls.append(spec) or real(spec, *stop)
    )
    (task,) = make_tasks(specs)
    rows = task.execute(tmp_path / "qs")
    assert len(calls) == 1
    assert {r.status for r in rows} == {"failed"}
    for spec in specs:
        info = read_info(run_path(tmp_path / "qs", spec.run_id))
        assert info.status == "failed" and info.stop_reason == "failed:start"


def test_reduce_draws_the_collapse_of_quasistatic_states(campaign):
    _, out = campaign
    run_cli("reduce", out, "--figures")
    assert (out / "figures" / "decades_collapse.png").stat().st_size > 10_000
    assert len(pd.read_csv(out / "tables" / "collapse.csv")) == 12
    assert {"decades_collapse", "fig04_scalings"} <= set(figures_draw_on_given_axes(out / "tables"))


def test_shards_keep_each_chain_whole(tmp_path):
    from jamsweep.campaign import runner
    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid

    specs = expand_grid(load_config(qs_campaign(tmp_path, seeds=(1, 2, 3, 4, 5))))
    shards = [runner.shard(specs, k, 3) for k in range(3)]
    ids = [s.run_id for sh in shards for s in sh]
    assert sorted(ids) == sorted(s.run_id for s in specs)
    for sh in shards:
        seeds = {s.seed for s in sh}
        assert len(sh) == 6 * len(seeds)  # every state of each chain it holds


def test_a_growth_start_is_the_growth_run_at_start_phi_and_keeps_the_default_ids(tmp_path):
    """quasistatic.start: growth (the default) starts from one independent growth run at
    start_phi (bitwise that run's final state), falls back to start_hi when that run is not
    jammed, and is part of the run id; a bisection start's ids are those it had before the
    option existed (without its keys)."""
    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.sim import chain

    cfg = load_config(qs_campaign(tmp_path, n=64, seeds=(3,)))
    spec = expand_grid(cfg)[0]
    bisected = expand_grid(
        cfg.model_copy(
            update={"quasistatic": cfg.quasistatic.model_copy(update={"start": "bisection"})}
        )
    )[0]
    ident = bisected.identity()["quasistatic"]
    assert not {"start", "start_phi", "start_relax"} & set(ident)  # ids as before the option
    assert spec.quasistatic.start == "growth" and spec.run_id != bisected.run_id
    assert "start_lo" not in spec.identity()["quasistatic"]  # never read by a growth start
    origin = chain.find_origin(spec)
    run = run_scene(spec.sample_spec().model_copy(update={"phi": 0.86}))
    assert origin.start.phi == pytest.approx(0.86, rel=1e-12)
    np.testing.assert_array_equal(origin.start_initial, run.initial_positions)
    assert not np.array_equal(origin.start.positions, run.final_positions)  # FIRE, not hybrid
    assert origin.phi_lo < origin.phi_j < origin.phi_hi < 0.86
    # start_relax: fire (the default) minimises the growth's end by FIRE at once, to the
    # trials' tolerance: no damped phase, and the first trial has nothing left to do
    fired = run_scene(chain.start_sample(spec).model_copy(update={"phi": 0.86}))
    np.testing.assert_array_equal(origin.start.positions, fired.final_positions)
    assert fired.steps_relax == 0 and 0 < fired.steps_fire < run.steps_relax + run.steps_fire
    assert fired.stop_reason == "force_tolerance"
    # start_relax: relax is the growth run as relax: says, bitwise
    relaxed = spec.model_copy(
        update={"quasistatic": spec.quasistatic.model_copy(update={"start_relax": "relax"})}
    )
    assert relaxed.run_id != spec.run_id
    np.testing.assert_array_equal(chain.find_origin(relaxed).start.positions, run.final_positions)
    low = spec.model_copy(
        update={"quasistatic": spec.quasistatic.model_copy(update={"start_phi": 0.70})}
    )
    assert chain.find_origin(low).start.phi == pytest.approx(low.quasistatic.start_hi, rel=1e-12)


def test_n_as_a_grid_axis_gives_per_n_fits_and_the_collapse(tmp_path):
    """grid.n_particles: one campaign spans N; each task's cost knows its N; `reduce` fits per
    N beside the pooled fits and prints the collapse over N."""
    import json

    from jamsweep.campaign.config import load_config
    from jamsweep.campaign.grid import expand_grid

    cfg = qs_campaign(
        tmp_path,
        name="qsn",
        seeds=(1, 2),
        n=None,
        n_particles=[64, 128],
        delta_phi={"start": 1.0e-4, "stop": 0.1, "num": 4, "log": True},
    )
    import yaml

    data = yaml.safe_load(cfg.read_text())
    del data["system"]
    cfg.write_text(yaml.safe_dump(data))
    specs = expand_grid(load_config(cfg))
    assert sorted({s.n_particles for s in specs}) == [64, 128] and len(specs) == 16
    costs = {t.specs[0].n_particles: t.cost() for t in make_tasks(specs)}
    assert costs[128] == pytest.approx(2 * costs[64], rel=0.01)  # particle-steps: linear in N
    run_cli("run", cfg, "-j", "2")
    printed = run_cli("reduce", tmp_path / "qsn")
    fits = json.loads((tmp_path / "qsn" / "tables" / "fits.json").read_text())
    assert set(fits["per_n"]) == {"64", "128"}
    for d in fits["per_n"].values():
        assert d["phi_c"]["1.4"]["n_samples"] == 2
    assert set(fits["collapse"]["per_n"]) == {"64", "128"}
    assert "per N (the fits above pool every N):" in printed
    assert "finite-size collapse" in printed
    # the curves that one sample stands for (g(xi), P(f), the network) are of one size
    import pandas as pd

    from jamsweep.analysis.figtables import showcase_runs

    runs = pd.read_csv(tmp_path / "qsn" / "tables" / "runs.csv")
    assert set(runs["n_particles"]) == {64, 128}
    show = showcase_runs(runs)
    assert set(show["n_particles"]) == {128} and set(show["seed"]) == {1} and len(show) == 4


def test_reduce_leaves_out_states_that_stopped_at_the_fire_cap(tmp_path):
    """A state whose FIRE stopped at quasistatic.max_steps is not force-balanced: reduce counts
    it, says why, and fits without it (its chain's other states and phi_J stay)."""
    import json

    import yaml

    cfg = qs_campaign(tmp_path, name="capped", seeds=(1, 2), n=64)
    data = yaml.safe_load(cfg.read_text())
    # these states take ~600-2000 FIRE steps; the FIRE finish (Newton balances capped ones)
    data["quasistatic"] = {"max_steps": 800, "finish": "fire"}
    cfg.write_text(yaml.safe_dump(data))
    run_cli("run", cfg, "-j", "1")
    import h5py

    capped = 0
    for p in (tmp_path / "capped" / "runs").glob("*.h5"):
        with h5py.File(p) as f:
            capped += f.attrs["stop_reason"] == "fire_max_steps"
    assert 0 < capped < 12
    printed = run_cli("reduce", tmp_path / "capped")
    reason = "stopped at the FIRE step cap (forces not balanced)"
    assert f"left out: {capped} run{'s' * (capped != 1)} {reason}" in printed
    runs = pd.read_csv(tmp_path / "capped" / "tables" / "runs.csv")
    assert len(runs) == 12 - capped and (runs["stop_reason"] != "fire_max_steps").all()
    fits = json.loads((tmp_path / "capped" / "tables" / "fits.json").read_text())
    assert fits["counts"]["left_out"] == capped and fits["phi_c"]["1.4"]["n_samples"] == 2
