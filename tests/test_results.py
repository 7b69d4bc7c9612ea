"""The typed results (jamsweep.analysis.results): every committed fits.json loads and is written
back as it was; a missing, renamed or mistyped field is an error that names it."""

import json
import math
from pathlib import Path

import pytest

from jamsweep.analysis.results import FitsError, load_fits, load_mechanics, parse_fits
from jamsweep.analysis.summary import summary

REPRODUCTION = Path(__file__).resolve().parents[1] / "docs" / "reproduction"
COMMITTED = sorted(p for p in REPRODUCTION.glob("*-fits.json") if p.name != "mechanics-fits.json")


@pytest.mark.parametrize("path", COMMITTED, ids=lambda p: p.name)
def test_committed_fits_load_and_are_written_back_unchanged(path):
    """Old files too: laptop-fits.json predates the window scan, the corrections, the
    mechanics and the collapse, and loads with those sections None."""
    fits = load_fits(path)
    assert json.loads(fits.to_json()) == json.loads(path.read_text())
    assert "NaN" not in fits.to_json()  # JSON, not Python's json: NaN is written as null


def test_the_old_laptop_file_has_no_newer_sections():
    fits = load_fits(REPRODUCTION / "laptop-fits.json")
    assert fits.window_scan is fits.mechanics is fits.collapse is fits.per_n is None
    assert fits.exponents["mu"].delta_phi_window is None and not fits.quasistatic


def test_the_mechanics_section_saved_alone_loads():
    path = REPRODUCTION / "mechanics-fits.json"
    m = load_mechanics(path)
    assert m.n_with > 0 and m.moduli.exponents["gamma"].report == 0.5
    assert json.loads(m.to_json()) == json.loads(path.read_text())


def _demo() -> dict:
    return json.loads((REPRODUCTION / "demo-fits.json").read_text())


def test_a_renamed_section_is_an_error_naming_it():
    data = _demo()
    data["scan"] = data.pop("window_scan")  # optional section: renamed, not silently dropped
    with pytest.raises(FitsError, match=r"scan: extra inputs are not permitted"):
        parse_fits(data, "renamed.json")


def test_a_missing_field_is_an_error_naming_its_path():
    data = _demo()
    del data["exponents"]["mu"]["stderr"]
    with pytest.raises(FitsError, match=r"missing\.json: exponents\.mu\.stderr: field required"):
        parse_fits(data, "missing.json")


def test_a_renamed_nested_field_and_a_wrong_type_are_errors():
    data = _demo()
    data["collapse"] = {"large_pn2": 100.0, "small_pn2": 0.1, "per_n": {}, "all": {}}
    data["collapse"]["all"] = {"n_states": 3, "meet": 0.2}
    data["n_runs"] = "many"
    with pytest.raises(FitsError) as err:
        parse_fits(data)
    assert "collapse.all.meet: extra inputs are not permitted" in str(err.value)
    assert "n_runs: input should be a valid integer" in str(err.value)


def test_summary_of_a_dict_validates_it():
    data = _demo()
    data["exponents"]["mu"]["n_point"] = data["exponents"]["mu"].pop("n_points")
    with pytest.raises(FitsError, match="exponents.mu.n_point"):
        summary(data)


def test_a_file_that_is_not_json_names_the_file(tmp_path):
    bad = tmp_path / "fits.json"
    bad.write_text('{"phi_c": ')
    with pytest.raises(FitsError, match=str(bad)):
        load_fits(bad)


def test_a_nan_is_written_as_null_and_read_back_as_nan():
    """As the reduction holds it, so a reloaded Fits draws and prints as the reduction's: the
    decades file has a single-sample eta_plus error in its local exponents."""
    fits = load_fits(REPRODUCTION / "decades-fits.json")
    errors = [
        w.exponents["eta_plus"].stderr for w in fits.local_exponents if "eta_plus" in w.exponents
    ]
    assert any(math.isnan(e) for e in errors)
    assert '"stderr": null' in fits.to_json() and "NaN" not in fits.to_json()


def test_a_selection_from_python_is_described_in_strings():
    from jamsweep.analysis.results import SelectionUsed
    from jamsweep.analysis.selection import Selection

    used = Selection(where={"rho": 1.4}, config=Path("c.yaml")).describe() | {"left_out": []}
    assert SelectionUsed.model_validate(used).where == {"rho": "1.4"}
