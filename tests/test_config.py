"""Config validation: bad input names the file and field and exits non-zero, creating nothing."""

from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel
from typer.testing import CliRunner

from jamsweep.campaign.config import Config, ConfigError, Range, load_config, parse_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.cli import app

ROOT = Path(__file__).resolve().parents[1]

# (yaml snippet, text that the error must contain)
BAD = [
    ({"system": {"n_particles": 7}}, "system.n_particles"),
    ({"system": {"n_particles": 0}}, "system.n_particles"),
    ({"system": {"n_atoms": 10}}, "system.n_atoms"),
    ({"grid": {"rho": [0.9]}}, "rho must be >= 1"),
    ({"grid": {"phi": [0.5, 1.2]}}, "phi must be in (0, 1)"),
    ({"grid": {"phi": [0.0]}}, "phi must be in (0, 1)"),
    ({"grid": {"phi": {"start": 0.8, "stop": 0.9}}}, "exactly one of 'num' or 'step'"),
    ({"grid": {"phi": {"start": 0.9, "stop": 0.8, "num": 3}}}, "stop"),
    ({"grid": {"phi": [0.8, 0.8]}}, "repeated"),
    ({"grid": {"seeds": [-1]}}, "grid.seeds"),
    ({"contact": {"k_n": 0}}, "contact.k_n"),
    ({"contact": {"k_n": -1e4}}, "contact.k_n"),
    ({"contact": {"eta_n": -1}}, "contact.eta_n"),
    ({"contact": {"k_n": 1.0, "eta_n": 100.0}}, "contact.eta_n"),
    ({"contact": {"eta_n": 100.0}}, "damping ratio"),
    ({"contact": {"k_n": float("inf")}}, "contact.k_n"),
    ({"grid": {"rho": [float("inf")]}}, "grid.rho"),
    ({"grid": {"phi": [float("nan")]}}, "grid.phi"),
    ({"grid": {"phi": [1.0]}}, "phi must be in (0, 1)"),
    ({"grid": {"rho": {"start": 0.5, "stop": 2.0, "num": 4}}}, "rho must be >= 1"),
    ({"grid": {"phi": {"start": 0.8, "stop": 0.9, "num": 1}}}, "num = 1"),
    ({"growth": {"initial_fraction": 1.5}}, "growth.initial_fraction"),
    ({"integration": {"skin": 0}}, "integration.skin"),
    ({"relax": {"damped_time": float("inf")}}, "relax.damped_time"),
    ({"relax": {"fire_dt_max": 5}}, "relax.fire_dt_max"),
    ({"integration": {"dt_fraction": 0.6}}, "integration.dt_fraction"),
    ({"integration": {"dt_fraction": 0}}, "integration.dt_fraction"),
    ({"growth": {"rate": 0}}, "growth.rate"),
    ({"growth": {"initial_fraction": 1.0}}, "growth.initial_fraction"),
    ({"growth": {"initial_fraction": 0}}, "growth.initial_fraction"),
    ({"growth": {"init": "lattice"}}, "growth.init"),
    ({"relax": {"method": "steepest"}}, "relax.method"),
    ({"relax": {"ke_threshold": 0}}, "relax.ke_threshold"),
    ({"relax": {"max_time": -5}}, "relax.max_time"),
    ({"relax": {"force_tolerance": 0}}, "relax.force_tolerance"),
    ({"colour": "blue"}, "colour"),
    ({"system": {"n_particles": "many"}}, "system.n_particles"),
]


@pytest.mark.parametrize("data,needle", BAD)
def test_bad_config_names_the_field(tmp_path, data, needle):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"output": str(tmp_path / "out"), **data}))
    with pytest.raises(ConfigError) as err:
        load_config(path)
    assert str(path) in str(err.value) and needle in str(err.value)


@pytest.mark.parametrize("data,needle", BAD[:6])
@pytest.mark.parametrize("command", ["plan", "run"])
def test_cli_bad_config_exits_nonzero_and_writes_nothing(tmp_path, data, needle, command):
    out = tmp_path / "out"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"output": str(out), **data}))
    res = CliRunner().invoke(app, [command, str(path)])
    assert res.exit_code == 2
    assert needle in res.output
    assert not out.exists()


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.yaml")
    bad = tmp_path / "x.yaml"
    bad.write_text("grid: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_config(bad)


def _field_paths(model: type[BaseModel], prefix: str = "") -> set[str]:
    paths = set()
    for name, field in model.model_fields.items():
        ann = field.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            paths |= _field_paths(ann, f"{prefix}{name}.")
        else:
            paths.add(f"{prefix}{name}")
    return paths


def _yaml_paths(data: dict, prefix: str = "") -> set[str]:
    paths = set()
    for k, v in data.items():
        if isinstance(v, dict) and k not in ("phi", "rho", "seeds", "delta_phi"):
            paths |= _yaml_paths(v, f"{prefix}{k}.")
        else:
            paths.add(f"{prefix}{k}")
    return paths


def test_example_config_lists_every_key_with_its_default():
    data = yaml.safe_load((ROOT / "configs/example.yaml").read_text())
    assert _yaml_paths(data) == _field_paths(Config)
    assert load_config(ROOT / "configs/example.yaml") == Config()  # values are the defaults


def test_demo_and_campaign_configs_load():
    paths = [*(ROOT / "configs").glob("*.yaml"), *(ROOT / "campaigns").glob("*.yaml")]
    assert len(paths) >= 4
    for path in paths:
        assert expand_grid(load_config(path)), path


def test_an_axis_can_mix_values_and_ranges():
    cfg = parse_config({"grid": {"phi": [0.80, {"start": 0.84, "stop": 0.85, "step": 0.005}, 0.9]}})
    assert cfg.grid.phi_values() == [0.8, 0.84, 0.845, 0.85, 0.9]
    with pytest.raises(ConfigError, match="repeated"):  # overlapping ranges
        parse_config({"grid": {"phi": [0.8, {"start": 0.8, "stop": 0.81, "step": 0.01}]}})
    with pytest.raises(ConfigError, match="grid.phi"):
        parse_config({"grid": {"phi": [0.8, {"start": 0.9, "stop": 0.8, "step": 0.01}]}})


def test_ranges():
    assert Range(start=0.8, stop=0.9, num=3).values() == pytest.approx([0.8, 0.85, 0.9])
    assert Range(start=0.8, stop=0.9, step=0.05).values() == pytest.approx([0.8, 0.85, 0.9])
    cfg = parse_config(
        {
            "grid": {
                "phi": {"start": 0.82, "stop": 0.88, "num": 13},
                "rho": [1.2, 2.4],
                "seeds": {"start": 1, "stop": 3, "num": 3},
            }
        }
    )
    specs = expand_grid(cfg)
    assert len(specs) == 13 * 2 * 3
    assert {s.phi for s in specs} == {float(f"{0.82 + 0.005 * k:.12g}") for k in range(13)}


def test_run_id_is_stable_and_order_independent():
    a = expand_grid(parse_config({"grid": {"phi": [0.84, 0.86], "rho": [1.4, 2.0]}}))
    b = expand_grid(parse_config({"grid": {"phi": [0.86, 0.84], "rho": [2.0, 1.4]}}))
    assert {s.run_id for s in a} == {s.run_id for s in b}
    assert len({s.run_id for s in a}) == 4
    # a pure recording option does not change identity; a numerical one does
    c = expand_grid(parse_config({"grid": {"phi": [0.84]}, "record": {"series_interval": 2.0}}))
    d = expand_grid(parse_config({"grid": {"phi": [0.84]}, "integration": {"dt_fraction": 0.005}}))
    e = expand_grid(parse_config({"grid": {"phi": [0.84]}}))
    assert c[0].run_id == e[0].run_id != d[0].run_id
    # linspace round-off does not leak into the id
    f = expand_grid(parse_config({"grid": {"phi": {"start": 0.8, "stop": 0.85, "num": 6}}}))
    g = expand_grid(parse_config({"grid": {"phi": [0.8, 0.81, 0.82, 0.83, 0.84, 0.85]}}))
    assert [s.run_id for s in f] == [s.run_id for s in g]


def test_run_id_ignores_settings_the_method_never_reads():
    def rid(relax):
        return expand_grid(parse_config({"relax": relax}))[0].run_id

    assert rid({"method": "damped"}) == rid({"method": "damped", "force_tolerance": 1e-6})
    assert rid({"method": "fire"}) == rid({"method": "fire", "ke_threshold": 1e-6})
    assert rid({"method": "fire"}) != rid({"method": "fire", "force_tolerance": 1e-6})
    assert rid({"method": "hybrid"}) != rid({"method": "hybrid", "damped_time": 8.0})
    assert rid({"method": "damped"}) != rid({"method": "damped", "unjammed_ke": 1e-8})
    off = {"method": "damped", "early_stop_unjammed": False}
    assert rid(off) == rid({**off, "unjammed_ke": 1e-8})


def test_run_id_is_pinned():
    """The id is a hash of content: if this changes, every existing campaign's runs are redone."""
    spec = expand_grid(parse_config({}))[0]
    assert spec.run_id == PINNED_DEFAULT_ID


# changed once, on purpose: relax.method default damped -> hybrid (docs/accuracy.md)
PINNED_DEFAULT_ID = "344c2fd87adb9757"


def test_plan_prints_grid(tmp_path):
    res = CliRunner().invoke(app, ["plan", str(ROOT / "configs/demo.yaml")])
    assert res.exit_code == 0, res.output
    specs = expand_grid(load_config(ROOT / "configs/demo.yaml"))
    for s in specs:
        assert s.run_id in res.output
    assert "particle-steps" in res.output and "67521" in res.output


def test_the_resolved_config_loads_back_and_has_no_unused_new_keys():
    """Run files store cfg.resolved(): a default config's has none of the N axis keys, a
    bisection start's none of the growth start's and a FIRE finish none of Newton's (files as
    before them); the default growth start and Newton finish have theirs; a config with N as
    an axis loads back from it."""
    from jamsweep.campaign.config import parse_config

    plain = Config().resolved()
    assert "n_particles" not in plain["grid"] and plain["system"]["n_particles"] == 1024
    assert {"start", "start_phi", "start_relax", "finish"} <= set(plain["quasistatic"])
    older = parse_config({"quasistatic": {"start": "bisection", "finish": "fire"}}).resolved()
    assert not {"start", "start_phi", "start_relax", "finish", "max_escapes"} & set(
        older["quasistatic"]
    )
    axis = parse_config({"grid": {"n_particles": [64, 128]}, "quasistatic": {"start": "growth"}})
    back = parse_config(axis.resolved())
    assert back == axis and back.n_values() == [64, 128]
    with pytest.raises(ConfigError, match="N is given twice"):
        parse_config({"system": {"n_particles": 64}, "grid": {"n_particles": [64]}})
    for bad, msg in (([], "is empty"), ([64, 64], "repeated"), ([63], "even")):
        with pytest.raises(ConfigError, match=msg):
            parse_config({"grid": {"n_particles": bad}})
