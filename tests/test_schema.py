"""The run file's root attributes are stated once (campaign.schema): what is written, the run
table's columns and docs/hdf5.md all follow that table."""

from __future__ import annotations

import dataclasses
import json
import re
import typing
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import make_spec

from jamsweep.campaign import datasets, schema
from jamsweep.campaign.store import RunInfo, read_info, read_row, write_run
from jamsweep.sim.progress import Series
from jamsweep.sim.result import Measures, StateAttrs
from jamsweep.sim.run import run_scene

DOCS = Path(__file__).resolve().parents[1] / "docs" / "hdf5.md"
DATA = Path(__file__).parent / "data"
KINDS = {"int": (int, np.integer), "float": (float, np.floating), "str": (str, bytes)}


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    result = run_scene(make_spec(system={"n_particles": 32}, grid={"phi": [0.88]}))
    return write_run(tmp_path_factory.mktemp("schema"), result, "name: x\n")


def test_the_page_shows_the_table():
    """Regenerate with `python -m jamsweep.campaign.schema docs/hdf5.md`."""
    page = DOCS.read_text()
    assert schema.with_generated_tables(page) == page


def test_a_run_file_holds_what_the_table_states_with_its_types(run_file):
    with h5py.File(run_file) as f:
        attrs = dict(f.attrs)
    assert set(attrs) <= set(schema.BY_NAME), set(attrs) - set(schema.BY_NAME)
    # an independent run has every field but those of other protocols
    others = {a.name for a in schema.ROOT if a.meaning.startswith(("quasistatic", "shared"))}
    assert set(schema.BY_NAME) - set(attrs) == others
    for name, value in attrs.items():
        assert isinstance(value, KINDS[schema.BY_NAME[name].kind]), name


def test_the_final_attributes_are_the_fields_of_measures(run_file):
    """A FIRE-relaxed run (the default hybrid) has every field of result.Measures but those of
    a quasistatic state's Newton finish (test_finish checks those)."""
    with h5py.File(run_file) as f:
        attrs = dict(f["final"].attrs)
    assert list(attrs) == sorted(
        f.name
        for f in dataclasses.fields(Measures)
        if not f.metadata["meaning"].startswith("after a Newton finish")
    )
    assert_measure_types(attrs)


def assert_measure_types(attrs: dict) -> None:
    hints = typing.get_type_hints(Measures)
    for name, value in attrs.items():
        assert isinstance(value, KINDS[schema.measure_kind(hints[name])]), name


def test_the_run_table_row_is_the_tables_columns(run_file):
    row = read_row(run_file)
    assert [k for k in row if k in schema.BY_NAME] == [
        k for k in schema.TABLE_ATTRS if k != "shared_phi_end" and k not in _quasistatic()
    ]


def _quasistatic() -> set[str]:
    return {a.name for a in schema.ROOT if a.meaning.startswith("quasistatic")}


def test_every_series_has_its_units():
    assert list(datasets.SERIES) == [f.name for f in dataclasses.fields(Series)]


def datasets_follow_the_table(path: Path) -> set[str]:
    """Every dataset of the file is a row of campaign.datasets (its fields filled in) with that
    row's dtype, units and meaning; the rows seen."""
    seen: set[str] = set()

    def check(name: str, obj) -> None:
        if not isinstance(obj, h5py.Dataset):
            return
        rows = [
            (d, m.groupdict())
            for d in datasets.DATASETS.values()
            if (m := re.fullmatch(re.escape(d.path).replace(r"\{k\}", r"(?P<k>\d+)"), name))
        ]
        assert len(rows) == 1, (name, rows)
        d, fields = rows[0]
        fields = {k: int(v) for k, v in fields.items()}  # {k}: a snapshot's index
        expected = datasets.attributes(d.path, **fields, interval=interval)
        assert (name, obj.attrs["units"], obj.attrs["meaning"]) == expected
        assert obj.dtype.str[1:] == d.dtype, name
        seen.add(d.path)

    with h5py.File(path) as f:
        interval = json.loads(f.attrs["spec_json"])["series_interval"]
        f.visititems(check)
    return seen


def test_a_files_datasets_are_the_rows_of_the_layout(tmp_path):
    """A hybrid run with snapshots and observables writes every row but the quasistatic one's
    (test_quasistatic checks that), each with the row's dtype, units and meaning."""
    from jamsweep.campaign.task.guard import measure

    spec = make_spec(
        system={"n_particles": 64},
        grid={"phi": [0.88]},
        relax={"method": "hybrid", "damped_time": 1.0},
        record={"snapshot_interval": 5.0},
    )
    result = run_scene(spec)
    seen = datasets_follow_the_table(write_run(tmp_path, result, "", measure(result)))
    assert set(datasets.DATASETS) - seen == {"snapshots/jamming_point/positions"}


def test_run_info_reads_fields_of_the_table():
    names = {f.name for f in dataclasses.fields(RunInfo)} - {"path", "identity"}
    assert names <= set(schema.BY_NAME), names - set(schema.BY_NAME)


def test_a_quasistatic_states_own_attributes_are_rows_of_the_table():
    """Each field of result.StateAttrs is written by a row (phi overrides the spec's)."""
    names = {f.name for f in dataclasses.fields(StateAttrs)}
    assert names == _quasistatic() | {"phi"}


def test_a_schema_1_file_from_before_the_table_still_reads():
    row = read_row(DATA / "run_schema1.h5")
    assert row["status"] == read_info(DATA / "run_schema1.h5").status == "complete"
    assert row["protocol"] == "independent" and row["results_version"] >= 1
