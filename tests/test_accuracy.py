"""The accuracy bench: its pieces on planted data, and the command end to end on a tiny case."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
from typer.testing import CliRunner

from jamsweep.bench import accuracy
from jamsweep.cli import app


def test_pareto_front():
    t = np.array([1.0, 2.0, 3.0, 4.0, 0.5])
    err = np.array([0.1, 0.05, 0.2, 0.01, 0.3])
    assert list(accuracy._pareto(t, err)) == [4, 0, 1, 3]


def test_phi_c_by_pressure_extrapolates_a_linear_p_to_zero():
    rows = []
    for variant, pc in (("reference", 0.8431), ("x", 0.8437)):
        for d in accuracy.DELTA_PHI:
            phi = 0.843 + d
            jammed = int(phi > pc)
            rows.append(
                dict(
                    variant=variant,
                    rho=1.4,
                    n_particles=1024,
                    seed=1,
                    phi=phi,
                    delta_phi_nominal=d,
                    jammed=jammed,
                    pressure=2e3 * (phi - pc) if jammed else 0.0,
                )
            )
    pc = accuracy.phi_c_by_pressure(pd.DataFrame(rows)).set_index("variant")["phi_c_p"]
    np.testing.assert_allclose(pc[["reference", "x"]], [0.8431, 0.8437], atol=1e-12)


def test_shared_growth_costs_are_spread_over_the_branches():
    rows = [
        dict(
            variant="v",
            rho=1.4,
            n_particles=10,
            seed=1,
            run_id=k,
            wall_seconds=w,
            particle_steps=10 * (g + r),
            steps_growth=g,
        )
        for k, w, g, r in (("a", 9.0, 100, 50), ("b", 1.0, 300, 70))
    ]
    accuracy._share_path_costs(rows, [])
    assert rows[0]["wall_seconds"] == 9.0  # not shared-growth runs: untouched
    fake = [SimpleNamespace(run_id=k, shared_phi_end=0.9) for k in ("a", "b")]
    accuracy._share_path_costs(rows, fake)
    assert [r["wall_seconds"] for r in rows] == [5.0, 5.0]  # the sum is kept
    # growth once (the longest branch's 300 steps), shared by two branches; own relaxation
    assert [r["particle_steps"] for r in rows] == [10 * (150 + 50), 10 * (150 + 70)]


def test_every_variant_is_a_valid_config(tmp_path):
    items = accuracy.entries(tmp_path, sizes=(64,), rhos=(1.4,), seeds=(1,), delta_phi=(0.01,))
    assert {e.variant.name for e in items} == {
        v.name for v in accuracy.REFERENCES + accuracy.VARIANTS
    }
    assert {e.variant.reference for e in items} <= {"", "reference", "reference dt/400"}


def test_bench_accuracy_command(tmp_path):
    out = tmp_path / "bench"
    args = ["bench", "accuracy", "--out", str(out), "--size", "64", "--rho", "1.4"]
    args += ["--seed", "1", "--seed", "2", "--delta-phi", "0.01", "--delta-phi", "0.03"]
    args += ["--variant", "hybrid 8 t_u", "--variant", "dt/50", "--variant", "shared growth"]
    args += ["-j", "1"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    summary = pd.read_csv(out / "accuracy-summary.csv").set_index("variant")
    assert {"sample-to-sample spread", "reference", "hybrid 8 t_u", "dt/50"} <= set(summary.index)
    # a short damped phase on the same growth path lands in the reference's basin here
    assert summary.loc["hybrid 8 t_u", "same_basin"] == "4/4"
    assert summary.loc["hybrid 8 t_u", "pressure_err"] < 1e-6
    scenes = pd.read_csv(out / "accuracy-scenes.csv")
    sg = scenes[scenes["variant"] == "shared growth"]
    assert len(sg) == 4 and sg["rms_displacement"].isna().all()  # another path: no basin check
    assert summary.loc["shared growth", "p_steps"] < summary.loc["reference", "p_steps"]
    assert (out / "accuracy.png").stat().st_size > 10_000
    bad = CliRunner().invoke(app, ["bench", "accuracy", "--out", str(out), "--variant", "nope"])
    assert bad.exit_code == 2 and "unknown variant" in bad.output
