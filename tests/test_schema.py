"""The run file's root attributes are stated once (campaign.schema): what is written, the run
table's columns and docs/hdf5.md all follow that table."""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import make_spec

from jamsweep.campaign import schema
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
    """A FIRE-relaxed run (the default hybrid) has every field of result.Measures."""
    with h5py.File(run_file) as f:
        attrs = dict(f["final"].attrs)
    hints = typing.get_type_hints(Measures)
    assert list(attrs) == sorted(f.name for f in dataclasses.fields(Measures))
    for name, value in attrs.items():
        assert isinstance(value, KINDS["int" if hints[name] is int else "float"]), name


def test_the_run_table_row_is_the_tables_columns(run_file):
    row = read_row(run_file)
    assert [k for k in row if k in schema.BY_NAME] == [
        k for k in schema.TABLE_ATTRS if k != "shared_phi_end" and k not in _quasistatic()
    ]


def _quasistatic() -> set[str]:
    return {a.name for a in schema.ROOT if a.meaning.startswith("quasistatic")}


def test_every_series_has_its_units():
    assert list(schema.SERIES) == [f.name for f in dataclasses.fields(Series)]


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
