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


def test_help_texts_flow_and_name_no_source_files():
    """Each command's help is for the user: paragraphs without hard line breaks (they reflow to
    the terminal), no source-file paths."""
    from typer.main import get_command

    from jamsweep.cli import app

    def commands(group):
        for name, cmd in group.commands.items():
            if hasattr(cmd, "commands"):
                yield from commands(cmd)
            else:
                yield name, cmd

    seen = dict(commands(get_command(app)))
    assert {"plan", "run", "submit", "status", "reduce", "bisect", "accuracy", "stability"} <= set(
        seen
    )
    for name, cmd in seen.items():
        paragraphs = cmd.help.split("\n\n")
        assert all("\n" not in p for p in paragraphs), name
        texts = [cmd.help] + [p.help or "" for p in cmd.params]
        assert not any(".py" in t or "jamsweep/" in t for t in texts), name
