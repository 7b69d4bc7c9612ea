"""The run file's groups and datasets, stated once: store.write_run writes each dataset with the
`units` and `meaning` of its row here, and docs/hdf5.md's table of groups and datasets is
generated from the same rows (campaign.schema writes the page; tests/test_schema.py checks that a
written file holds only datasets of this table, with their units, dtypes and meanings).

A row's path may hold fields in braces ({k}: a snapshot's index, {name}: a named snapshot,
{interval}: the series interval); the file's name and meaning attribute are the row's with the
fields filled in, the page shows the path with <k>. `page` is what the docs add to the file's own
meaning (e.g. that a failed run stores NaN), so that the file's strings stay what they were.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Dataset:
    path: str  # under the root, without the leading '/'
    dtype: str  # f8 | i8
    shape: str  # as the page shows it
    units: str  # the `units` attribute
    meaning: str  # the `meaning` attribute (a template of the path's fields)
    page: str = ""  # the page's text, where it says more than `meaning`

    def markdown(self) -> str:
        name = "/" + self.path.replace("{", "<").replace("}", ">")
        text = self.page or self.meaning
        return f"| `{name}` | {self.dtype} | {self.shape} | {self.units} | {text} |"


@dataclass(frozen=True)
class GroupAttrs:
    """A group whose attributes are measures (their own tables: /final, /observables)."""

    path: str
    dtype: str
    page: str

    def markdown(self) -> str:
        return f"| `/{self.path}` attributes | {self.dtype} | | | {self.page} |"


# /series: name -> (units, what the page says); sampled every record.series_interval
SERIES: dict[str, tuple[str, str]] = {
    "time": ("t_u", "sampling times (every `record.series_interval`, rounded to check intervals)"),
    "kinetic_energy": ("m_u l_u^2/t_u^2 per particle", "K_p, per particle"),
    "elastic_energy": ("m_u l_u^2/t_u^2 per particle", "Σ k_n δ²/2 per particle"),
    "phi": ("1", "φ(t)"),
    "pressure": ("m_u/t_u^2 (2D)", "elastic virial pressure"),
    "contacts": ("pairs", "overlapping pairs"),
}


def _observables_page() -> str:
    from jamsweep.sim.observables import SCALARS

    names = ", ".join(f"`{k}`" for k in SCALARS)
    return (
        "observables of the final state (`jamsweep/sim/observables.py`, "
        f"[physics.md §6](physics.md)), each with a `<name>.units` attribute: {names}; and "
        "`n_delaunay_edges` (the Delaunay edges counted, no units attribute)"
    )


_FAILED_NAN = "; NaN for a failed run"
LAYOUT: tuple[Dataset | GroupAttrs, ...] = (
    Dataset("initial/positions", "f8", "(N, 2)", "l_u", "positions at t = 0, id order"),
    Dataset(
        "initial/diameters", "f8", "(N,)", "l_u", "sigma_i(0)",
        "σ_i(0) = initial_fraction · σ_i(t_0)",
    ),
    Dataset(
        "final/positions", "f8", "(N, 2)", "l_u", "static state, wrapped into [0, L)",
        "the static state, wrapped into [0, L)" + _FAILED_NAN,
    ),
    Dataset(
        "final/velocities", "f8", "(N, 2)", "l_u/t_u", "velocities of the final state",
        "velocities of the final state (zero after FIRE)",
    ),
    Dataset(
        "final/diameters", "f8", "(N,)", "l_u", "sigma_i(t_0): 1 (large) or 1/rho (small)",
        "σ_i(t_0): 1 or 1/ρ",
    ),
    GroupAttrs("final", "f8, i8", "measures of the final state (the table below)"),
    *(
        Dataset(
            f"series/{key}", "i8" if key == "contacts" else "f8", "(S,)", units,
            f"{key} sampled every {{interval}} t_u", page,
        )
        for key, (units, page) in SERIES.items()
    ),
    Dataset(
        "snapshots/growth_end/positions", "f8", "(N, 2)", "l_u", "state at the end of growth",
        "positions when growth ends (group attribute `time`, t_u); NaN for a run that failed "
        "during growth",
    ),
    Dataset(
        "snapshots/growth_end/velocities", "f8", "(N, 2)", "l_u/t_u", "state at the end of growth",
        "velocities when growth ends (NaN likewise)",
    ),
    Dataset(
        "snapshots/{k}/positions", "f8", "(N, 2)", "l_u", "snapshot {k}, wrapped into [0, L)",
        "snapshot k = 0, 1, … every `record.snapshot_interval` t_u (off by default; group "
        "attribute `time`)",
    ),
    Dataset(
        "snapshots/{k}/velocities", "f8", "(N, 2)", "l_u/t_u", "snapshot {k}",
        "velocities of snapshot k",
    ),
    Dataset(
        "snapshots/jamming_point/positions", "f8", "(N, 2)", "l_u",
        "jamming_point state, wrapped into [0, L)",
        "quasistatic only: the minimum at `phi_j_hi` the chain was compressed from (group "
        "attributes `box_length`, `phi`)",
    ),
    GroupAttrs("observables", "f8/i8", ""),  # its text: _observables_page (imports sim)
    Dataset(
        "observables/forces", "f8", "(C_nr,)", "m_u l_u/t_u^2",
        "contact forces k_n delta of the non-rattler network",
        "contact forces k_n δ of the non-rattler network",
    ),
    Dataset(
        "observables/gxi/edges", "f8", "(B+1,)", "1", "bin edges in xi = |x_ij| / (r_i + r_j)",
        "bin edges of g(ξ), ξ = r_ij/(r_i + r_j)",
    ),
    Dataset(
        "observables/gxi/values", "f8", "(B,)", "1", "g(xi), per-pair-type ideal-gas normalised",
        "g(ξ), per-pair-type ideal-gas normalised",
    ),
)  # fmt: skip

DATASETS = {d.path: d for d in LAYOUT if isinstance(d, Dataset)}


def attributes(path: str, **fields) -> tuple[str, str, str]:
    """(name in the file, units, meaning) of the dataset of row `path` with `fields` filled in;
    KeyError for a dataset that is not a row of the table."""
    d = DATASETS[path]
    return d.path.format(**fields), d.units, d.meaning.format(**fields)


def datasets_table_markdown() -> str:
    """The table of groups and datasets of docs/hdf5.md."""
    lines = ["| name | dtype | shape | units | meaning |", "|---|---|---|---|---|"]
    for row in LAYOUT:
        if isinstance(row, GroupAttrs) and row.path == "observables":
            row = GroupAttrs(row.path, row.dtype, _observables_page())
        lines.append(row.markdown())
    return "\n".join(lines)
