"""`jamsweep run` end to end on a tiny campaign, through typer's CliRunner."""

import csv

import yaml
from typer.testing import CliRunner

from jamsweep.cli import app


def test_run_writes_a_summary(tmp_path):
    out = tmp_path / "out"
    cfg = {
        "name": "tiny",
        "output": str(out),
        "system": {"n_particles": 32},
        "grid": {"phi": [0.6, 0.9], "seeds": [1]},
        "relax": {"method": "hybrid", "damped_time": 1.0},
    }
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg))
    res = CliRunner().invoke(app, ["run", str(path), "-j", "1"])
    assert res.exit_code == 0, res.output
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["phi"] for r in rows] == ["0.6", "0.9"]
    assert rows[0]["stop_reason"] == "unjammed"
    assert rows[1]["stop_reason"] == "force_tolerance" and float(rows[1]["pressure"]) > 0
    assert "2 complete, 0 failed" in res.output
    assert not list(out.glob("*.tmp"))


def test_version():
    res = CliRunner().invoke(app, ["--version"])
    assert res.exit_code == 0 and "jamsweep" in res.output
