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
