"""Numerical stress tests. The unmarked ones run in `make test`; those
marked `stress` (minutes: wide sweeps, long undamped runs, N = 131072) in `make stress`."""

import numpy as np
import pandas as pd
import pytest
from conftest import make_spec, write_campaign
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from jamsweep.bench import stability
from jamsweep.campaign.config import ConfigError
from jamsweep.campaign.store import read_run, run_path
from jamsweep.campaign.task import execute
from jamsweep.cli import app
from jamsweep.sim import observables
from jamsweep.sim.run import run_scene

stress = pytest.mark.stress


def run_file(spec, out):
    """Run one spec through the campaign task executor; returns the stored file's contents."""
    row = execute(spec, out)
    assert row.status in ("complete", "failed"), row
    path = run_path(out, spec.run_id)
    assert stability.finite_file(path), f"non-finite numbers stored: {row}"
    return read_run(path)


def check_clean(data):
    """A complete run has finite observables; a failed one says why and stores none."""
    status = data["attrs"]["status"]
    if status == "failed":
        assert data["attrs"]["stop_reason"].startswith("failed:")
        assert "observables@attrs" not in data
    else:
        assert status == "complete"
        obs = data["observables@attrs"]
        assert all(np.isfinite(v) for k, v in obs.items() if not k.endswith(".units"))


@pytest.mark.parametrize("rho, fraction", [(1.0, 0.5), (1.4, 0.5), (2.4, 0.3), (4.0, 0.5)])
def test_time_steps_up_to_half_tc_complete_finite_or_fail_cleanly(tmp_path, rho, fraction):
    spec = stability.specs(rhos=(rho,), fractions=(fraction,), n=64)[0]
    data = run_file(spec, tmp_path)
    check_clean(data)
    if fraction == 0.5 and rho < 4:  # measured unstable (docs/accuracy.md)
        assert data["attrs"]["status"] == "failed"


CAPS = {"max_time": 30.0, "fire_max_steps": 200_000, "damped_time": 4.0}
EXTREMES = {
    "rho 1.0 (monodisperse)": dict(grid={"rho": [1.0], "phi": [0.86]}),
    "rho 4.0": dict(grid={"rho": [4.0], "phi": [0.86]}),
    "phi 0.95 (large overlaps)": dict(grid={"phi": [0.95]}),
    "k_n 1e6": dict(contact={"k_n": 1.0e6}),
    "eta_n 0 (no damping)": dict(contact={"eta_n": 0.0}),
    "N 2": dict(system={"n_particles": 2}, grid={"phi": [0.9]}),
    "N 4": dict(system={"n_particles": 4}, grid={"phi": [0.6]}),
    "N 8": dict(system={"n_particles": 8}, grid={"phi": [0.9]}),
    "N 16": dict(system={"n_particles": 16}, grid={"phi": [0.9]}),
}


@pytest.mark.parametrize("case", list(EXTREMES))
def test_extreme_but_valid_parameters_run_or_fail_cleanly(tmp_path, case):
    sections = EXTREMES[case]
    spec = make_spec(**sections, relax={"method": "hybrid", **CAPS})
    check_clean(run_file(spec, tmp_path))


def test_tiny_boxes_leave_no_nan_in_the_reduced_tables(tmp_path):
    path, out = write_campaign(
        tmp_path,
        system={"n_particles": 8},
        grid={"phi": [0.3, 0.5, 0.7, 0.9], "seeds": [1, 2]},
        relax={"method": "hybrid", **CAPS},
    )
    assert CliRunner().invoke(app, ["run", str(path), "-j", "1"]).exit_code == 0
    res = CliRunner().invoke(app, ["reduce", str(out)])
    assert res.exit_code == 0, res.output
    runs = pd.read_parquet(out / "tables" / "runs.parquet")
    measured = [c for c in runs if c in observables.SCALARS or c.startswith("final_")]
    assert set(observables.SCALARS) <= set(measured)
    # the only gaps: FIRE's measures of runs that never reached FIRE (stopped unjammed)
    fire_only = ("final_fire_max_force", "final_fire_mean_contact_force", "final_residual_force")
    for col in measured:
        gaps = runs[runs[col].isna()]
        assert gaps.empty or (col in fire_only and set(gaps["stop_reason"]) == {"unjammed"}), col


def test_jobs_1_and_jobs_2_give_bitwise_identical_runs(tmp_path):
    finals = []
    for jobs in ("1", "2"):
        (tmp_path / jobs).mkdir()
        path, out = write_campaign(tmp_path / jobs, grid={"phi": [0.6, 0.8, 0.9], "seeds": [1]})
        assert CliRunner().invoke(app, ["run", str(path), "-j", jobs]).exit_code == 0
        files = sorted((out / "runs").glob("*.h5"))
        finals.append({f.name: read_run(f)["final/positions"] for f in files})
    assert finals[0].keys() == finals[1].keys() and len(finals[0]) == 3
    for name in finals[0]:
        assert np.array_equal(finals[0][name], finals[1][name]), name


def _fuzz_spec(draw, wide: bool):
    method = draw(st.sampled_from(["damped", "fire", "hybrid"]))
    n = 2 * draw(st.integers(1, 24 if wide else 12))
    data = {
        "system": {"n_particles": n},
        "grid": {
            "rho": [draw(st.floats(1.0, 4.0))],
            "phi": [draw(st.floats(0.2, 0.95))],
            "seeds": [draw(st.integers(0, 1000))],
        },
        "contact": {
            "k_n": draw(st.floats(1e2, 1e6 if wide else 1e5)),
            "eta_n": draw(st.floats(0.0, 5.0)),
        },
        "growth": {"rate": draw(st.floats(0.02, 0.5))},
        "integration": {"dt_fraction": draw(st.floats(0.01 if not wide else 0.002, 0.5))},
        "relax": {"method": method, **CAPS, "early_stop_unjammed": draw(st.booleans())},
    }
    try:
        return make_spec(**data)
    except ConfigError:  # e.g. a damping ratio above 0.5: rejected with a message, fine
        assume(False)


@st.composite
def specs_narrow(draw):
    return _fuzz_spec(draw, wide=False)


@st.composite
def specs_wide(draw):
    return _fuzz_spec(draw, wide=True)


def _runs_or_fails_cleanly(spec):
    res = run_scene(spec)
    assert res.status in ("complete", "failed"), res.status
    assert res.stop_reason
    if res.status == "complete":
        assert all(np.isfinite(v) for v in res.final.stored().values()), res.final
        scalars, _ = observables.compute(
            res.final_positions, res.diameters, res.box_length, spec.k_n
        )
        assert all(np.isfinite(v) for v in scalars.values()), scalars
    else:
        assert res.stop_reason.startswith("failed:")


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(specs_narrow())
def test_any_valid_config_runs_or_fails_cleanly(spec):
    _runs_or_fails_cleanly(spec)


@stress
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(specs_wide())
def test_any_valid_config_runs_or_fails_cleanly_wide(spec):
    _runs_or_fails_cleanly(spec)


@stress
def test_stability_sweep(tmp_path):
    """The whole rho x dt_fraction table of docs/accuracy.md: nothing non-finite is stored and
    no failed run has results."""
    res = CliRunner().invoke(app, ["bench", "stability", "--out", str(tmp_path), "-j", "2"])
    assert res.exit_code == 0, res.output
    assert "failed:overlap" in res.output


@stress
def test_long_undamped_runs_drift_is_bounded_and_second_order():
    """eta_n = 0 for 20 t_u (10^5 steps and more) from a jammed N = 256 packing given random
    velocities: the energy error stays bounded and falls ~4x per halving of h."""
    from test_conservation import energy_error

    errs = [energy_error(f, t_total=20.0, n=256) for f in (0.02, 0.01)]
    assert errs[1] < 1e-4, errs
    assert 3.0 < errs[0] / errs[1] < 5.0, errs


@stress
def test_n_131072_runs(tmp_path):
    spec = make_spec(system={"n_particles": 131072}, relax={"method": "hybrid"})
    check_clean(run_file(spec, tmp_path))
