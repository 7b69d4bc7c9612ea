"""Shared helpers: small specs and random states (tests use small N so `make test` stays fast)."""

from __future__ import annotations

import numpy as np
import pytest

from jamsweep.config import parse_config
from jamsweep.grid import RunSpec, expand_grid


def make_spec(**sections) -> RunSpec:
    """One RunSpec from config sections, e.g. make_spec(system={"n_particles": 64})."""
    data = {"system": {"n_particles": 64}, "grid": {"rho": [1.4], "phi": [0.86], "seeds": [1]}}
    for key, val in sections.items():
        data[key] = {**data.get(key, {}), **val} if isinstance(val, dict) else val
    specs = expand_grid(parse_config(data))
    assert len(specs) == 1
    return specs[0]


def random_disks(n: int, phi: float, rho: float, seed: int):
    """(positions (n, 2), diameters (n,), L) for a 50:50 mixture placed uniformly (overlaps)."""
    from jamsweep.units import box_length

    rng = np.random.default_rng(seed)
    L = box_length(n, phi, rho)
    diam = np.where(np.arange(n) < n // 2, 1.0, 1.0 / rho)
    return rng.random((n, 2)) * L, diam, L


@pytest.fixture
def spec_factory():
    return make_spec
