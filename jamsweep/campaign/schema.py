"""The run file's root attributes, stated once: this table drives what store.write_run writes,
which of them are the run table's columns (store.read_row, reduce, --where), and the tables of
docs/hdf5.md (generated from it, the groups and datasets' from campaign.datasets and the /final
attributes' from sim.result.Measures: `python -m jamsweep.campaign.schema docs/hdf5.md`;
tests/test_schema.py fails when the page and the tables differ).

Adding a field is adding a row here (and a bump of nothing: a new field keeps schema 1). A value
of None is not written (the field belongs to another protocol). Old files, which lack the
fields added since, still read: readers take what is there.
"""

from __future__ import annotations

import dataclasses
import json
import platform
import re
import socket
import sys
import typing
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, NamedTuple

from jamsweep.campaign.datasets import datasets_table_markdown

SCHEMA_VERSION = 1


class Source(NamedTuple):
    """What one run file is written from."""

    result: Any  # sim.result.SceneResult
    config_yaml: str
    provenance: dict  # jamsweep._version.provenance()
    versions: dict  # of the libraries that wrote it (store: h5py's)


@dataclass(frozen=True)
class Attr:
    name: str
    kind: str  # int | float | str: its type in the file
    units: str
    meaning: str
    value: Callable[[Source], Any]  # None: not written for this run
    table: bool = False  # a column of the run table (store.read_row)
    row: str = ""  # docs: attributes with the same row label share one row of the page


def _spec(name: str) -> Callable[[Source], Any]:
    return lambda w: getattr(w.result.spec, name)


def _result(name: str) -> Callable[[Source], Any]:
    return lambda w: getattr(w.result, name)


def _extra(name: str) -> Callable[[Source], Any]:
    """A quasistatic state's own attribute (SceneResult.extra, a result.StateAttrs)."""
    return lambda w: None if w.result.extra is None else getattr(w.result.extra, name)


def _provenance(name: str) -> Callable[[Source], Any]:
    return lambda w: w.provenance[name]


def _pair(kind: str, pair: str) -> Callable[[Source], Any]:
    table = "restitutions" if kind == "e" else "contact_times"
    return lambda w: getattr(w.result, table)[pair]


_QS = "quasistatic only: "
ROOT: tuple[Attr, ...] = (
    Attr("schema_version", "int", "", "1", lambda w: SCHEMA_VERSION),
    Attr(
        "jamsweep_version", "str", "", "package version that wrote the file",
        _provenance("jamsweep_version"),
    ),
    Attr(
        "run_id", "str", "",
        "16 hex digits, SHA-256 of the resolved parameters (docs/protocol.md)",
        _spec("run_id"), table=True,
    ),
    Attr("rho", "float", "1", "size ratio σ_L/σ_S", _spec("rho"), table=True),
    Attr(
        "phi", "float", "1",
        "target area fraction (quasistatic: the state's own φ = `phi_j` + `delta_phi`)",
        _result("phi"), table=True,
    ),
    Attr("seed", "int", "", "replica index of the sample", _spec("seed"), table=True),
    Attr(
        "n_particles", "int", "", "N (N/2 large, N/2 small)", _spec("n_particles"), table=True
    ),
    Attr("k_n", "float", "m_u/t_u²", "spring constant (Eq. 1)", _spec("k_n"), table=True),
    Attr("eta_n", "float", "m_u/t_u", "dashpot coefficient (Eq. 1)", _spec("eta_n"), table=True),
    Attr("growth_rate", "float", "1/t_u", "g_r (Eq. 2)", _spec("growth_rate"), table=True),
    Attr(
        "initial_fraction", "float", "1", "σ_i(0)/σ_i(t_0)", _spec("initial_fraction"),
        table=True,
    ),
    Attr("init", "str", "", "`rsa` or `random`", _spec("init"), table=True),
    Attr(
        "relax_method", "str", "", "`damped`, `fire` or `hybrid`",
        lambda w: w.result.spec.relax.method, table=True,
    ),
    Attr(
        "protocol", "str", "",
        "`independent` (the report's: its own growth), `shared-growth` (a branch of its "
        "sample's path) or `quasistatic` (a state of its sample's chain above its own φ_J), "
        "docs/protocol.md; missing in older files = `independent`",
        _spec("protocol"), table=True,
    ),
    Attr(
        "shared_phi_end", "float", "1", "shared-growth only: the φ the sample's path grew to",
        _spec("shared_phi_end"), table=True,
    ),
    Attr(
        "delta_phi", "float", "1", _QS + "φ − φ_J of this state", _extra("delta_phi"),
        table=True,
    ),
    *(
        Attr(
            name, "float", "1",
            _QS + "the sample's jamming point (p → 0 extrapolation of the jammed minima) and "
            "its bracket: the highest unjammed trial (within `resolution` below `phi_j`) and "
            "the lowest stable jammed minimum (within `marginal` + 1 resolutions above)",
            _extra(name), table=True, row="phi_j",
        )
        for name in ("phi_j", "phi_j_lo", "phi_j_hi")
    ),
    Attr(
        "phi_j_trials", "int", "", _QS + "minimisations of the φ_J search",
        _extra("phi_j_trials"),
    ),
    Attr(
        "phi_j_hi_verified", "int", "",
        _QS + "with `finish: newton`: 1 if the minimum at `phi_j_hi` that the chain is "
        "compressed from is a verified minimum (every jammed trial of the φ_J search is "
        "minimised on to `force_tolerance`, finished by Newton and checked), 0 if it is not "
        "(FIRE's step cap, where Newton did not balance it either)",
        _extra("phi_j_hi_verified"), table=True,
    ),
    Attr(
        "origin_seconds", "float", "s",
        _QS + "wall time of the chain's start bisection and φ_J search (not in `wall_seconds`)",
        _extra("origin_seconds"),
    ),
    *(
        Attr(
            name, kind, units,
            _QS + "the start packing (the jammed end of its shared-path bisection), its box, "
            "its growth steps",
            _extra(name), row="start",
        )
        for name, kind, units in (
            ("start_phi", "float", "1"),
            ("start_box_length", "float", "l_u"),
            ("start_growth_steps", "int", ""),
        )
    ),
    Attr("dt", "float", "t_u", "time step h", _result("h"), table=True),
    Attr(
        "t_c", "float", "t_u", "contact time of the S–S pair (Eq. 5), h = dt_fraction · t_c",
        _pair("t_c", "ss"),
    ),
    *(
        Attr(f"t_c_{p}", "float", "t_u", "contact time per pair type", _pair("t_c", p), row="t_c_")
        for p in ("ss", "ls", "ll")
    ),
    *(
        Attr(
            f"restitution_{p}", "float", "1", "e per pair type (Eq. 6)", _pair("e", p),
            row="restitution",
        )
        for p in ("ss", "ls", "ll")
    ),
    Attr(
        "box_length", "float", "l_u", "L (Eq. 4 solved for L)", _result("box_length"),
        table=True,
    ),
    Attr("status", "str", "", "`complete` or `failed`", _result("status"), table=True),
    Attr(
        "stop_reason", "str", "",
        "`ke_threshold`, `force_tolerance`, `unjammed`, `max_time`, `fire_max_steps`, or "
        "`failed:<why>`",
        _result("stop_reason"), table=True,
    ),
    Attr(
        "message", "str", "", "for a failed run: what happened and when", _result("message")
    ),
    Attr("wall_seconds", "float", "s", "wall time of the run", _result("wall_seconds"), table=True),
    *(
        Attr(
            name, "int", "",
            "time steps in all and per phase (FIRE iterations); a shared-growth branch's "
            "`steps_growth` are its path's steps up to the branch point, shared with the "
            "sample's lower branches",
            value, table=name in ("steps", "steps_growth"), row="steps",
        )
        for name, value in (
            ("steps", lambda w: w.result.steps_growth + w.result.steps_relax + w.result.steps_fire),
            ("steps_growth", _result("steps_growth")),
            ("steps_relax", _result("steps_relax")),
            ("steps_fire", _result("steps_fire")),
        )
    ),
    Attr(
        "relax_time", "float", "t_u", "damped relaxation time after growth", _result("relax_time"),
        table=True,
    ),
    Attr("rebuilds", "int", "", "Verlet-list builds", _result("rebuilds")),
    Attr(
        "results_version", "int", "",
        "version of the stored numbers: changes whenever a code change can change one "
        "(CHANGELOG.md); missing in files before 0.2.0, read as 1",
        _provenance("results_version"), table=True,
    ),
    Attr(
        "git_commit", "str", "",
        "commit of the checkout that wrote the file (`+dirty`: with uncommitted changes to the "
        "package); empty outside a git checkout",
        _provenance("git_commit"), table=True,
    ),
    Attr(
        "config_yaml", "str", "",
        "the resolved campaign config: every key, defaults filled in (the file as given is "
        "`DIR/campaign.yaml`)",
        lambda w: w.config_yaml,
    ),
    Attr(
        "spec_json", "str", "", "the resolved run spec (JSON)",
        lambda w: json.dumps(w.result.spec.stored(), sort_keys=True),
    ),
    Attr(
        "identity_json", "str", "",
        "the parameters the run id hashes (JSON); a mismatch with the campaign's spec of the "
        "same id is reported as a collision",
        lambda w: json.dumps(w.result.spec.identity(), sort_keys=True),
    ),
    Attr(
        "created_utc", "str", "", "ISO 8601 time of writing",
        lambda w: datetime.now(UTC).isoformat(timespec="seconds"), table=True,
    ),
    Attr("host", "str", "", "machine name", lambda w: socket.gethostname()),
    *(
        Attr(f"{lib}_version", "str", "", "versions", value, row="versions")
        for lib, value in (
            ("python", lambda w: platform.python_version()),
            ("numpy", lambda w: w.versions["numpy"]),
            ("numba", lambda w: w.versions["numba"]),
            ("h5py", lambda w: w.versions["h5py"]),
        )
    ),
)  # fmt: skip

BY_NAME = {a.name: a for a in ROOT}
TABLE_ATTRS = tuple(a.name for a in ROOT if a.table)


def final_column(name: str) -> str:
    """The run table's column of a /final attribute: `final_<name>`, since /observables has
    scalars of the same names (pressure, max_overlap, elastic_energy) computed by its own
    definitions (docs/reduce.md)."""
    return f"final_{name}"


def root_values(source: Source) -> dict[str, Any]:
    """The root attributes of the run file written from `source`, by the table."""
    values = {a.name: a.value(source) for a in ROOT}
    return {k: v for k, v in values.items() if v is not None}


def root_table_markdown() -> str:
    """The root-attribute table of docs/hdf5.md."""
    rows: list[list[Attr]] = []
    for a in ROOT:
        if rows and a.row and rows[-1][0].row == a.row:
            rows[-1].append(a)
        else:
            rows.append([a])
    lines = ["| name | type | units | meaning |", "|---|---|---|---|"]
    for group in rows:
        names = ", ".join(f"`{a.name}`" for a in group)
        kinds = _joined([a.kind for a in group])
        units = _joined([a.units for a in group])
        lines.append(f"| {names} | {kinds} | {units} | {group[0].meaning} |")
    return "\n".join(lines)


def _joined(values: list[str]) -> str:
    """One value if all are the same, else all of them (`float, float, int`)."""
    return values[0] if len(set(values)) == 1 else ", ".join(values)


def measure_kind(hint) -> str:
    """'int' or 'float': the type of a Measures field in the file (int | None: int)."""
    return "int" if hint is int or int in typing.get_args(hint) else "float"


def final_table_markdown() -> str:
    """The table of the /final attributes, from the fields of sim.result.Measures."""
    from jamsweep.sim.result import Measures

    hints = typing.get_type_hints(Measures)
    lines = ["| name | type | units | meaning |", "|---|---|---|---|"]
    for f in dataclasses.fields(Measures):
        kind = measure_kind(hints[f.name])
        lines.append(f"| `{f.name}` | {kind} | {f.metadata['units']} | {f.metadata['meaning']} |")
    return "\n".join(lines)


TABLES = {
    "root attributes": root_table_markdown,
    "groups and datasets": datasets_table_markdown,
    "/final attributes": final_table_markdown,
}
END = "<!-- end of generated table -->"


def begin(name: str) -> str:
    return f"<!-- {name}: generated from jamsweep/campaign/schema.py -->"


def with_generated_tables(page: str) -> str:
    """The page with each generated table made current (between its begin marker and END)."""
    for name, table in TABLES.items():
        pattern = re.compile(re.escape(begin(name)) + ".*?" + re.escape(END), re.S)
        if not pattern.search(page):
            raise ValueError(f"no {begin(name)} ... {END} section in the page")
        page = pattern.sub(lambda m, n=name, t=table: f"{begin(n)}\n{t()}\n{END}", page)
    return page


if __name__ == "__main__":  # python -m jamsweep.campaign.schema docs/hdf5.md
    page = Path(sys.argv[1])
    page.write_text(with_generated_tables(page.read_text()))
