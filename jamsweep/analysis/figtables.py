"""The small tables the figures are drawn from (DIR/tables/*.csv), so plots read tables only.

Per rho one *showcase sample* (the lowest seed with a phi_c bracket, of the largest N in a
campaign over N: the sizes are not pooled) stands for the curves the
report shows for single states: g(xi) (Figs. 7-8), P(f) and P(f*) (Figs. 10-11). Fig. 1's
network is one jammed run of it, preferably at the report's rho = 1.4 and delta_phi near 1e-2.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from jamsweep.analysis.forcefit import REPORT_RHO
from jamsweep.sim import observables

FORCE_BINS = 40
SCALED_FORCE_MAX = 5.0
NETWORK_DELTA_PHI = 1e-2


def build(runs: pd.DataFrame, per_rho: pd.DataFrame, arrays, pooled: dict) -> dict:
    """{table name: DataFrame}; `arrays(run_id)` gives a run's forces and g(xi),
    `arrays.final(run_id)` its final state, `pooled` the pooled f* per rho."""
    show = showcase_runs(runs)
    tables = {
        "gxi": _gxi_table(show, arrays),
        "force_pdf": _force_pdf_table(show, arrays, pooled),
    }
    pick = _network_run(show)
    if pick is not None:
        tables["network"], tables["network_disks"] = network_tables(arrays.final(pick.run_id))
        tables["network"]["run_id"] = pick.run_id
    return tables


def showcase_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of each rho's showcase sample, by phi."""
    with_bracket = largest_n(runs.dropna(subset=["delta_phi"]))
    first = with_bracket.groupby("rho")["seed"].min().rename("show_seed").reset_index()
    show = with_bracket.merge(first, on="rho")
    return (
        show[show["seed"] == show["show_seed"]]
        .drop(columns="show_seed")
        .sort_values(["rho", "phi"])
    )


def largest_n(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of the largest N of each rho: a campaign over N shows one size, not a mix."""
    if "n_particles" not in runs or runs.empty:
        return runs
    return runs[runs["n_particles"] == runs.groupby("rho")["n_particles"].transform("max")]


def _gxi_table(show: pd.DataFrame, arrays) -> pd.DataFrame:
    parts = []
    for r in show.itertuples():
        a = arrays(r.run_id)
        if "gxi/edges" not in a:
            continue
        e = a["gxi/edges"]
        parts.append(
            pd.DataFrame(
                dict(
                    run_id=r.run_id,
                    rho=r.rho,
                    phi=r.phi,
                    delta_phi=r.delta_phi,
                    xi_lo=e[:-1],
                    xi_hi=e[1:],
                    g=a["gxi/values"],
                )
            )
        )
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _histogram_rows(values, kind, edges_range, **labels) -> pd.DataFrame:
    density, edges = np.histogram(values, bins=FORCE_BINS, range=edges_range, density=True)
    return pd.DataFrame(dict(kind=kind, lo=edges[:-1], hi=edges[1:], density=density, **labels))


def _force_pdf_table(show: pd.DataFrame, arrays, pooled: dict) -> pd.DataFrame:
    parts = []
    for r in show[show["jammed"] == 1].itertuples():
        f = arrays(r.run_id).get("forces", np.empty(0))
        if f.size == 0:
            continue
        labels = dict(run_id=r.run_id, rho=r.rho, delta_phi=r.delta_phi)
        parts.append(_histogram_rows(f, "f", (0.0, float(f.max())), **labels))
        parts.append(_histogram_rows(f / f.mean(), "f*", (0.0, SCALED_FORCE_MAX), **labels))
    for rho, fs in pooled.items():
        labels = dict(run_id="", rho=float(rho), delta_phi=np.nan)
        parts.append(_histogram_rows(fs, "pooled f*", (0.0, SCALED_FORCE_MAX), **labels))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _network_run(show: pd.DataFrame):
    jammed = show[show["jammed"] == 1]
    if jammed.empty:
        return None
    rhos = jammed["rho"].unique()
    rho = rhos[np.argmin(np.abs(rhos - REPORT_RHO))]
    cand = jammed[jammed["rho"] == rho]
    return cand.iloc[int(np.argmin(np.abs(np.log(cand["delta_phi"] / NETWORK_DELTA_PHI))))]


def network_tables(final: dict) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fig. 1 of one static state: segments (real contacts with their force k_n delta, and the
    virtual contacts: Delaunay edges with delta < 0) from each particle to the nearest image of
    its partner, and the disks with their rattler flag."""
    pos = np.mod(final["positions"], final["box_length"])
    diam, L, k_n = final["diameters"], final["box_length"], final["k_n"]
    contacts = observables.find_contacts(pos, diam, L)
    non_rattler = observables.remove_rattlers(contacts)
    i_v, j_v, d_v = observables.periodic_delaunay_edges(pos, L)
    virtual = 0.5 * (diam[i_v] + diam[j_v]) - d_v < 0
    i = np.concatenate([contacts.i, i_v[virtual]])
    j = np.concatenate([contacts.j, j_v[virtual]])
    vec = pos[j] - pos[i]
    vec -= L * np.round(vec / L)
    n_real = len(contacts.i)
    segments = pd.DataFrame(
        dict(
            kind=np.where(np.arange(len(i)) < n_real, "contact", "virtual"),
            x0=pos[i, 0],
            y0=pos[i, 1],
            x1=pos[i, 0] + vec[:, 0],
            y1=pos[i, 1] + vec[:, 1],
            force=np.concatenate([k_n * contacts.overlap, np.zeros(int(virtual.sum()))]),
            box_length=L,
        )
    )
    disks = pd.DataFrame(dict(x=pos[:, 0], y=pos[:, 1], diameter=diam, rattler=~non_rattler))
    return segments, disks
