"""Which runs of a directory one reduction takes: a campaign config's runs, `--where` filters on
the run table, and the rule that one fit never silently mixes protocols.

A directory can hold runs of several configs (an edited config re-run into the same output).
`reduce` then takes only what was asked for, says what it left out and why, and refuses a
selection whose runs differ in protocol or relaxation method, or whose samples differ in any
protocol parameter, unless mixing is asked for explicitly.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from jamsweep.analysis import fit
from jamsweep.campaign.config import Config
from jamsweep.campaign.store import TABLE_ATTRS, StoreError

# the run-table columns --where may test
WHERE_KEYS = tuple(k for k in TABLE_ATTRS if k not in ("run_id", "message"))
KIND = ("protocol", "relax_method", "results_version")  # never in one fit by default


class SelectionError(StoreError):
    """A selection that cannot be made or would mix protocols; the message says what to do."""


@dataclass
class Selection:
    """run_ids: the runs of a campaign config (None: every run); where: column -> value, all of
    which must hold; allow_mixed: reduce runs of different protocols together anyway."""

    run_ids: frozenset[str] | None = None
    config: str = ""
    where: dict[str, str] = field(default_factory=dict)
    allow_mixed: bool = False

    @classmethod
    def from_config(cls, config: Config, path: Path, **kwargs) -> Selection:
        """The runs of campaign `config` (loaded from `path`, which names it in messages)."""
        from jamsweep.campaign.grid import expand_grid

        ids = frozenset(s.run_id for s in expand_grid(config))
        return cls(run_ids=ids, config=str(path), **kwargs)

    def reason_left_out(self, row: dict) -> str | None:
        """Why this run (a read_row dict) is not selected, or None if it is."""
        if self.run_ids is not None and row["run_id"] not in self.run_ids:
            return f"not in {self.config}"
        for key, wanted in self.where.items():
            if not _matches(row.get(key), wanted):
                return f"{key}={_show(row.get(key))} (not {wanted})"
        return None

    def describe(self) -> dict:
        return {
            "config": str(self.config) if self.config else None,
            "where": {k: str(v) for k, v in self.where.items()},
            "allow_mixed": self.allow_mixed,
        }


def parse_where(items: list[str]) -> dict[str, str]:
    """['protocol=independent', 'rho=1.4'] -> {'protocol': 'independent', 'rho': '1.4'}."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise SelectionError(f"--where {item!r}: use KEY=VALUE, e.g. protocol=independent")
        if key not in WHERE_KEYS:
            raise SelectionError(
                f"--where {key}: not a run-table column; one of {', '.join(WHERE_KEYS)}"
            )
        out[key] = value
    return out


def _matches(value, wanted: str) -> bool:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return False
    if isinstance(value, bool | int | float):
        try:
            return math.isclose(float(value), float(wanted), rel_tol=1e-12, abs_tol=0.0)
        except ValueError:
            return False
    return str(value) == wanted


def _show(value) -> str:
    return "(none)" if value is None else f"{value:g}" if isinstance(value, float) else str(value)


def summarise_left_out(left_out: list[tuple[str, str]]) -> list[str]:
    """'12 runs not in configs/x.yaml' lines, one per reason, largest first."""
    counts = Counter(reason for _, reason in left_out)
    return [f"{n} run{'s' * (n != 1)} {reason}" for reason, n in counts.most_common()]


def check_not_mixed(directory: Path, runs: pd.DataFrame, selection: Selection) -> list[str]:
    """The sample-level protocol warnings; raises SelectionError when the selected runs mix
    protocols or relaxation methods, or a sample's runs differ in a protocol parameter, and
    mixing was not allowed. Quasistatic states are never mixed with other runs (their delta_phi
    is against each sample's own phi_J): reduce raises for that even when allowed."""
    warnings = fit.mixed_protocols(runs)
    cols = [c for c in KIND if c in runs]
    kinds = runs[cols].fillna("(none)").astype(str).value_counts()
    if selection.allow_mixed or (len(kinds) <= 1 and not warnings):
        return warnings
    lines = [f"{directory}: the selected runs mix protocols, which one fit must not do:"]
    lines += [
        f"  {n} runs with " + ", ".join(f"{c}={v}" for c, v in zip(cols, key, strict=True))
        for key, n in kinds.items()
    ]
    lines += [f"  {w}" for w in warnings[:5]]
    if len(warnings) > 5:
        lines.append(f"  ... and {len(warnings) - 5} more samples like these")
    first = dict(zip(cols, kinds.index[0], strict=True))
    lines.append(
        "select one: --config CONFIG (the runs of that campaign), or --where "
        + " --where ".join(f"{c}={v}" for c, v in first.items())
        + "; or reduce them together with --allow-mixed"
    )
    raise SelectionError("\n".join(lines))
