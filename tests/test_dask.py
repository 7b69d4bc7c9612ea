"""`jamsweep run --backend dask` on a dask.distributed LocalCluster (joblib's dask backend)."""

import pytest
import yaml
from conftest import write_campaign
from typer.testing import CliRunner

from jamsweep.campaign.runner import CAMPAIGN_FILE
from jamsweep.campaign.store import read_info
from jamsweep.cli import app

distributed = pytest.importorskip("dask.distributed")


def test_dask_local_cluster_runs_the_campaign(tmp_path):
    path, out = write_campaign(tmp_path, "dask", seeds=(1, 2))
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        res = CliRunner().invoke(
            app, ["run", str(path), "--backend", "dask", "--scheduler", cluster.scheduler_address]
        )
    assert res.exit_code == 0, res.output
    infos = [read_info(f) for f in (out / "runs").glob("*.h5")]
    assert len(infos) == 4 and all(i.status == "complete" for i in infos)
    assert (out / CAMPAIGN_FILE).exists()


def test_dask_needs_a_scheduler(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({"output": str(tmp_path / "o")}))
    res = CliRunner().invoke(app, ["run", str(path), "--backend", "dask"])
    assert res.exit_code == 2 and "--scheduler" in res.output


def test_a_stop_reaches_tasks_on_dask_workers_through_the_stop_file(tmp_path):
    """SIGTERM to the command (the cluster is not in its process group): the tasks running on
    the dask workers hear of it through the stop file, checkpoint and return; exit 0, and the
    same command again completes the campaign bitwise as an uninterrupted loky run."""
    import signal
    import subprocess
    import sys

    from stop_trials import busy, numbers, reference, wait_for, write_config

    (tmp_path / "ref").mkdir()
    ref, _ = reference(tmp_path / "ref", "single")
    cfg, out = write_config(tmp_path, "single"), tmp_path / "out"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        args = ["--backend", "dask", "--scheduler", cluster.scheduler_address]
        cmd = [sys.executable, "-m", "jamsweep.cli", "run", str(cfg), "--checkpoint-every", "0.2s"]
        proc = subprocess.Popen(
            cmd + args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        wait_for(proc, lambda: busy(out, "single", 2), "busy")
        proc.send_signal(signal.SIGTERM)
        text = proc.communicate(timeout=600)[0]
        assert proc.returncode == 0 and "Traceback" not in text, text
        assert "2 checkpointed" in text and "run the same command again" in text, text
        res = subprocess.run(cmd + args, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    assert numbers(out) == ref
    assert not list(out.glob("locks/*.stop"))
