"""benchmarks/protocol_map.py: bisect campaigns into saved tables, and the committed verdict
table is exactly what those saved tables give."""

import importlib.util
from pathlib import Path

import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def protocol_map():
    spec = importlib.util.spec_from_file_location(
        "protocol_map", ROOT / "benchmarks" / "protocol_map.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_committed_table_is_what_the_saved_tables_give(protocol_map, tmp_path):
    text = protocol_map.table(None, tmp_path)
    assert (ROOT / "docs" / "reproduction" / "protocol-map.md").read_text() == text
    assert (tmp_path / "protocol-map.png").stat().st_size > 0
    # every committed campaign has its saved table, and every table its campaign
    saved = {p.stem for p in protocol_map.SAVED.glob("*.csv")} - {"laptop-p0", "agitation"}
    saved = {s for s in saved if not s.endswith("-evaluations")}
    assert saved == set(protocol_map.campaign_names())


def test_run_bisects_each_campaign_once(protocol_map, tmp_path, capsys):
    campaigns = tmp_path / "campaigns"
    campaigns.mkdir()
    cfg = {
        "name": "tiny",
        "output": str(tmp_path / "out"),
        "system": {"n_particles": 64},
        "grid": {"rho": [1.4], "phi": [0.70, 0.92], "seeds": [1]},
    }
    (campaigns / "tiny.yaml").write_text(yaml.safe_dump(cfg))
    saved = tmp_path / "saved"
    assert protocol_map.run([], 1, campaigns, saved) == 0
    table = pd.read_csv(saved / "tiny.csv")
    assert len(table) == 1 and 0.70 < table["phi_c"].iloc[0] < 0.92
    assert table["phi_hi"].iloc[0] - table["phi_lo"].iloc[0] <= 2e-4
    assert (saved / "tiny.txt").read_text().startswith("$ jamsweep bisect ")
    assert protocol_map.run([], 1, campaigns, saved) == 0
    assert "tiny: saved, skipped" in capsys.readouterr().out
    (campaigns / "bad.yaml").write_text(yaml.safe_dump(cfg | {"grid": {"rho": [0.5]}}))
    assert protocol_map.run(["bad"], 1, campaigns, saved) == 1  # rho < 1: a config error
    assert not (saved / "bad.csv").exists()


def test_reproduction_doc_quotes_the_saved_outputs():
    """docs/reproduction.md's tables are copies of the saved outputs under docs/reproduction/,
    except three assembled from several of them, whose every "x ± y" must be in one of them."""
    import re

    doc = (ROOT / "docs" / "reproduction.md").read_text().splitlines()
    saved = "\n".join(p.read_text() for p in (ROOT / "docs" / "reproduction").glob("*.md"))
    assembled = (
        "| difference from the report |",
        "| quantity | η_n = 1 (default) |",
        "| part | runs |",
    )
    table, checked = None, 0
    for line in doc:
        if not line.startswith("|"):
            table = None
            continue
        table = table or line
        if set(line) <= set("|-: "):
            continue
        if table.startswith(assembled):
            for token in re.findall(r"\d\.\d+ ± \d\.\d+", line):
                assert token in saved, (token, line)
        elif table != line:  # a header row may be reworded; data rows are copies
            assert line in saved, line
        checked += 1
    assert checked > 60
