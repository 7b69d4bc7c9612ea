"""The README's reproduction tables are what `jamsweep reduce` prints for the committed fits."""

import json
from pathlib import Path

from jamsweep.summary import summary

ROOT = Path(__file__).resolve().parents[1]


def test_readme_laptop_tables_are_what_reduce_prints():
    fits = json.loads((ROOT / "docs/reproduction/laptop-fits.json").read_text())
    readme = (ROOT / "README.md").read_text()
    table_lines = [line for line in summary(fits).splitlines() if line.startswith("|")]
    assert len(table_lines) > 40
    missing = [line for line in table_lines if line not in readme]
    assert not missing, "README out of date with docs/reproduction/laptop-fits.json:\n" + "\n".join(
        missing
    )


def test_summary_survives_json_nulls():
    fits = json.loads((ROOT / "docs/reproduction/laptop-fits.json").read_text())
    fits["exponents"]["mu"]["stderr"] = None  # NaN is written as null
    fits["amplitudes"]["1.4"]["A_z"]["stderr"] = None
    assert "| μ (352 runs)" in summary(fits)
