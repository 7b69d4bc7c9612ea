"""The public API (`import jamsweep`) tells the truth for every protocol: each name is used on
a small campaign of each, and run_scene gives bitwise the run a campaign stores."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import jamsweep
from jamsweep.analysis.reduce import write_tables
from jamsweep.campaign.store import run_path
from jamsweep.campaign.task import make_tasks

PROTOCOLS = {
    "independent": {"grid": {"phi": [0.8, 0.84, 0.88], "seeds": [1, 2]}},
    "shared-growth": {
        "protocol": "shared-growth",
        "grid": {"phi": [0.8, 0.84, 0.88], "seeds": [1, 2]},
    },
    "quasistatic": {
        "protocol": "quasistatic",
        "grid": {"seeds": [1, 2], "delta_phi": [1e-4, 1e-3, 1e-2]},
    },
}


@pytest.fixture(scope="module", params=list(PROTOCOLS))
def campaign(request, tmp_path_factory):
    """(protocol, config path, its Config, its specs, output directory) after running it."""
    directory = tmp_path_factory.mktemp(request.param)
    data = {"name": request.param, "output": str(directory / "out"), "system": {"n_particles": 64}}
    path = directory / "c.yaml"
    path.write_text(yaml.safe_dump(data | PROTOCOLS[request.param]))
    cfg = jamsweep.load_config(path)
    specs = jamsweep.expand_grid(cfg)
    for task in make_tasks(specs):
        assert all(r.status.written for r in task.execute(cfg.output))
    return request.param, path, cfg, specs, directory / "out"


def test_load_and_parse_config_agree(campaign):
    protocol, path, cfg, specs, _ = campaign
    assert isinstance(cfg, jamsweep.Config) and cfg.protocol == protocol
    assert jamsweep.parse_config(yaml.safe_load(path.read_text())) == cfg
    assert all(isinstance(s, jamsweep.RunSpec) and s.protocol == protocol for s in specs)


def test_a_bad_config_is_a_config_error_naming_the_field(campaign):
    _, path, *_ = campaign
    data = yaml.safe_load(path.read_text())
    data["system"]["n_particles"] = 63
    with pytest.raises(jamsweep.ConfigError, match="n_particles"):
        jamsweep.parse_config(data)


def test_run_scene_gives_bitwise_the_stored_run(campaign):
    protocol, _, _, specs, out = campaign
    spec = max(specs, key=lambda s: (s.seed, s.phi, s.delta_phi or 0.0))  # a chain's top state
    res = jamsweep.run_scene(spec)
    assert isinstance(res, jamsweep.SceneResult) and res.spec == spec
    data = jamsweep.read_run(run_path(out, spec.run_id))
    assert data["attrs"]["protocol"] == protocol == res.spec.protocol
    assert res.status == data["attrs"]["status"] == "complete"
    np.testing.assert_array_equal(res.final_positions, data["final/positions"])
    assert res.box_length == data["attrs"]["box_length"]
    if protocol == "quasistatic":
        assert res.extra.delta_phi == spec.delta_phi
        assert res.extra.phi_j == data["attrs"]["phi_j"]


def test_mechanics_of_a_stored_static_state(campaign):
    """jamsweep.mechanics of a run file and of its arrays agree; a static state is stable to
    particle displacements with a positive bulk modulus."""
    _, _, _, specs, out = campaign
    spec = max(specs, key=lambda s: (s.seed, s.phi, s.delta_phi or 0.0))
    path = run_path(out, spec.run_id)
    from_file = jamsweep.mechanics(path)
    data = jamsweep.read_run(path)
    from_arrays = jamsweep.mechanics(
        data["final/positions"], data["final/diameters"], data["attrs"]["box_length"], spec.k_n
    )
    assert from_file["bulk_modulus"] == from_arrays["bulk_modulus"] > 0
    assert from_file["negative_modes"] == 0 and from_file["zero_modes"] == 2
    np.testing.assert_array_equal(from_file.arrays["omega2"], from_arrays.arrays["omega2"])


def test_reduce_and_summary(campaign, tmp_path):
    protocol, _, _, specs, out = campaign
    red = jamsweep.reduce(out)
    assert len(red.runs) == len(specs) and set(red.runs["protocol"]) == {protocol}
    assert isinstance(red.fits, jamsweep.Fits)
    assert red.fits.quasistatic == (protocol == "quasistatic")
    path = write_tables(tmp_path, red) / "fits.json"  # the tables beside, not in, the campaign
    assert jamsweep.summary(jamsweep.load_fits(path)) == jamsweep.summary(red.fits)
    path.write_text(path.read_text().replace('"n_runs"', '"n_run"', 1))
    with pytest.raises(jamsweep.FitsError, match="n_run"):
        jamsweep.load_fits(path)


def test_a_growth_scene_refuses_a_quasistatic_spec(campaign):
    from jamsweep.sim.scene import Scene

    protocol, _, _, specs, _ = campaign
    if protocol != "quasistatic":
        pytest.skip("only a quasistatic spec is not a growth run")
    with pytest.raises(ValueError, match="quasistatic state"):
        Scene(specs[0])


def test_every_public_name_is_used_here():
    import inspect

    text = inspect.getsource(inspect.getmodule(test_every_public_name_is_used_here))
    unused = [n for n in jamsweep.__all__ if n != "__version__" and f"jamsweep.{n}" not in text]
    assert not unused, f"public names not tested with every protocol: {unused}"
