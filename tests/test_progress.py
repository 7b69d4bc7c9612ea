"""A scene's resumable state is saved and restored whole, field by field (sim.progress)."""

from __future__ import annotations

import dataclasses
import io
import json
import typing

import numpy as np

from jamsweep.sim.kernel.records import FireState
from jamsweep.sim.progress import SceneProgress, _optional_of, flatten, unflatten


def filled(cls, rng, depth=""):
    """An instance of record cls with a value that is not the default in every field."""
    values = {}
    for f in dataclasses.fields(cls):
        kind = _optional_of(typing.get_type_hints(cls)[f.name])
        if dataclasses.is_dataclass(kind):
            values[f.name] = filled(kind, rng, depth + f.name + ".")
        elif kind is np.ndarray:
            values[f.name] = rng.random((5, 2))
        elif kind is list and f.name in ("positions", "velocities"):  # Snapshots
            values[f.name] = [rng.random((5, 2)) for _ in range(3)]
        elif kind is list:  # a series of scalars: contacts are counts
            values[f.name] = [
                int(k) if f.name == "contacts" else float(rng.random()) for k in range(3)
            ]
        elif kind is FireState:
            values[f.name] = FireState.of(rng.random(), rng.random(), 7)
        elif kind is str:
            values[f.name] = "fire"
        elif kind is int:
            values[f.name] = int(rng.integers(1, 10**9))
        else:
            values[f.name] = float(rng.random())
    return cls(**values)


def round_trip(progress: SceneProgress) -> SceneProgress:
    """Through the checkpoint's own encodings: JSON for the scalars, npz for the arrays."""
    meta, arrays = flatten(progress)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    buffer.seek(0)
    with np.load(buffer) as z:
        return unflatten(SceneProgress, json.loads(json.dumps(meta)), {k: z[k] for k in z.files})


def same(a, b) -> bool:
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(
            same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, list | np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and np.array_equal(a, b)
    return type(a) is type(b) and a == b


def test_every_field_survives_a_checkpoint_bitwise():
    progress = filled(SceneProgress, np.random.default_rng(3))
    back = round_trip(progress)
    assert same(back, progress)
    assert back.fire.state == progress.fire.state and isinstance(back.fire.state.n_positive, int)


def test_a_fresh_scene_progress_survives_a_checkpoint():
    """Defaults: None arrays and records, empty series."""
    progress = SceneProgress()
    assert same(round_trip(progress), progress)


def test_a_changed_field_is_seen():
    """The comparison above can fail: a changed value in a nested record is a difference."""
    progress = filled(SceneProgress, np.random.default_rng(3))
    other = dataclasses.replace(
        progress, damped=dataclasses.replace(progress.damped, unjammed_since=0.5)
    )
    assert not same(round_trip(progress), other)
