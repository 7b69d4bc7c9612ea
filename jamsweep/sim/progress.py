"""A running scene's resumable state besides its arrays (sim.state.State): one record per protocol
stage, gathered in SceneProgress, which the scene owns and a checkpoint saves and restores whole.

A new piece of state is a new field here and nothing else: `flatten` and `unflatten` walk the
fields (dataclasses.fields and the type hints), so the checkpoint cannot forget one. Values are
scalars or None (stored as JSON, which round-trips a float exactly), arrays, lists (stored as
one stacked array), NamedTuples of scalars (kernel.records.FireState) or nested records.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field

import numpy as np

from jamsweep.sim.kernel.records import FireState


@dataclass
class Series:
    """The time series sampled every record.series_interval (store: /series)."""

    time: list = field(default_factory=list)  # t_u
    kinetic_energy: list = field(default_factory=list)  # per particle
    elastic_energy: list = field(default_factory=list)  # per particle
    phi: list = field(default_factory=list)
    pressure: list = field(default_factory=list)
    contacts: list = field(default_factory=list, metadata={"dtype": np.int64})

    def append(self, time: float, phi: float, measures) -> None:
        """One sample: the time, phi and a result.Measures of the state."""
        self.time.append(time)
        self.phi.append(phi)
        for key in ("kinetic_energy", "elastic_energy", "pressure", "contacts"):
            getattr(self, key).append(getattr(measures, key))

    def arrays(self) -> dict[str, np.ndarray]:
        """The series as arrays of their stored dtypes (an empty one too: a quasistatic state's
        or a shared-growth branch's)."""
        return {
            f.name: np.asarray(getattr(self, f.name), dtype=f.metadata.get("dtype", np.float64))
            for f in dataclasses.fields(self)
        }


@dataclass
class Snapshots:
    """Full snapshots every record.snapshot_interval (store: /snapshots)."""

    times: list = field(default_factory=list)  # t_u
    positions: list = field(default_factory=list)  # (N, 2) each, id order
    velocities: list = field(default_factory=list)

    def append(self, time: float, positions: np.ndarray, velocities: np.ndarray) -> None:
        self.times.append(time)
        self.positions.append(positions)
        self.velocities.append(velocities)

    def __len__(self) -> int:
        return len(self.times)

    def __iter__(self):
        return zip(self.times, self.positions, self.velocities, strict=True)


@dataclass
class GrowthProgress:
    """The growth stage: its end state, once reached."""

    steps: int | None = None  # set for a start handed over by a shared growth path
    end_positions: np.ndarray | None = None  # (N, 2) at the end of growth
    end_velocities: np.ndarray | None = None


@dataclass
class DampedProgress:
    """Damped relaxation after growth."""

    start: int | None = None  # step at which it began
    unjammed_since: float | None = None  # the unjammed watch's open window (sim.stops)


@dataclass
class FireProgress:
    """FIRE minimisation at the final diameters."""

    steps: int = 0
    state: FireState | None = None  # once started


@dataclass
class SceneProgress:
    """Everything a scene's trajectory depends on besides the State arrays."""

    phase: str = "growth"  # growth -> damped -> fire (by relax.method)
    step: int = 0  # MD steps so far, growth included
    checks: int = 0  # chunk ends so far (series and snapshot sampling count them)
    wall_before: float = 0.0  # seconds spent before the last resume
    initial_positions: np.ndarray | None = None  # (N, 2), id order
    diameters: np.ndarray | None = None  # (N,) final diameters, l_u
    series: Series = field(default_factory=Series)
    snapshots: Snapshots = field(default_factory=Snapshots)
    growth: GrowthProgress = field(default_factory=GrowthProgress)
    damped: DampedProgress = field(default_factory=DampedProgress)
    fire: FireProgress = field(default_factory=FireProgress)


def flatten(record, prefix: str = "") -> tuple[dict, dict[str, np.ndarray]]:
    """(JSON-able scalars, arrays) of a record's fields, keyed by dotted field path."""
    meta: dict = {}
    arrays: dict[str, np.ndarray] = {}
    for f in dataclasses.fields(record):
        key, value = prefix + f.name, getattr(record, f.name)
        if dataclasses.is_dataclass(value):
            m, a = flatten(value, key + ".")
            meta |= m
            arrays |= a
        elif isinstance(value, np.ndarray | list):
            arrays[key] = np.asarray(value)
        elif isinstance(value, tuple):  # a NamedTuple of scalars
            meta[key] = list(value)
        else:
            meta[key] = value
    return meta, arrays


def unflatten(cls, meta: dict, arrays: dict[str, np.ndarray], prefix: str = ""):
    """The record of type cls that `flatten` gave (meta, arrays) for. KeyError if incomplete."""
    hints = typing.get_type_hints(cls)
    values = {}
    for f in dataclasses.fields(cls):
        key, kind = prefix + f.name, _optional_of(hints[f.name])
        if dataclasses.is_dataclass(kind):
            values[f.name] = unflatten(kind, meta, arrays, key + ".")
        elif kind is list:
            values[f.name] = list(arrays[key])
        elif kind is np.ndarray:
            values[f.name] = arrays[key] if key in arrays else meta[key]
        elif isinstance(kind, type) and issubclass(kind, tuple):
            values[f.name] = None if meta[key] is None else kind(*meta[key])
        else:
            values[f.name] = meta[key]
    return cls(**values)


def _optional_of(hint):
    """X from X | None (or X itself)."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        (kind,) = [a for a in typing.get_args(hint) if a is not type(None)]
        return kind
    return hint
