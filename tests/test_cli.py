"""`jamsweep run` end to end on a tiny campaign, through typer's CliRunner."""

from conftest import write_campaign
from typer.testing import CliRunner

from jamsweep.campaign.store import read_info
from jamsweep.cli import app


def test_run_writes_run_files(tmp_path):
    path, out = write_campaign(tmp_path, "tiny", seeds=(1,))
    res = CliRunner().invoke(app, ["run", str(path), "-j", "1"])
    assert res.exit_code == 0, res.output
    infos = sorted((read_info(f) for f in (out / "runs").glob("*.h5")), key=lambda i: i.phi)
    assert [i.phi for i in infos] == [0.6, 0.9]
    assert infos[0].stop_reason == "unjammed" and infos[1].stop_reason == "force_tolerance"
    assert "2 complete, 0 failed" in res.output
    assert not list((out / "runs").glob("*.tmp"))
    assert (out / "campaign.yaml").read_text() == path.read_text()


def test_version():
    res = CliRunner().invoke(app, ["--version"])
    assert res.exit_code == 0 and "jamsweep" in res.output
