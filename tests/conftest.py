"""Shared helpers: small specs and random states (tests use small N so `make test` stays fast)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from jamsweep.campaign.config import parse_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.sim.spec import RunSpec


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
    from jamsweep.sim.units import box_length

    rng = np.random.default_rng(seed)
    L = box_length(n, phi, rho)
    diam = np.where(np.arange(n) < n // 2, 1.0, 1.0 / rho)
    return rng.random((n, 2)) * L, diam, L


@pytest.fixture
def spec_factory():
    return make_spec


@njit(cache=True)
def brute_force_pairs(x, y, r, L):
    """Reference list of every overlapping image pair, O(N^2 images^2): an (M, 4) int64 array of
    (i, j, sx, sy), i <= j, with |x_i - x_j + s L| < r_i + r_j (a self-image bond listed once)."""
    n = x.shape[0]
    nimg = int(math.ceil(2.0 * r.max() / L)) + 1
    out = []
    for i in range(n):
        for j in range(i, n):
            for sx in range(-nimg, nimg + 1):
                for sy in range(-nimg, nimg + 1):
                    if j == i and not (sx > 0 or (sx == 0 and sy > 0)):
                        continue
                    dx = x[i] - x[j] + sx * L
                    dy = y[i] - y[j] + sy * L
                    cut = r[i] + r[j]
                    if dx * dx + dy * dy < cut * cut:
                        out.append((i, j, sx, sy))
    res = np.empty((len(out), 4), np.int64)
    for k in range(len(out)):
        for c in range(4):
            res[k, c] = out[k][c]
    return res


def write_campaign(tmp_path, name: str = "tiny", seeds=(1,), **sections):
    """A tiny hybrid campaign (N = 32, phi 0.6 and 0.9) written to tmp_path/<name>.yaml.

    Returns (config path, output directory); sections override the defaults."""
    import yaml

    out = tmp_path / "out"
    cfg = {
        "name": name,
        "output": str(out),
        "system": {"n_particles": 32},
        "grid": {"phi": [0.6, 0.9], "seeds": list(seeds)},
        "relax": {"method": "hybrid", "damped_time": 1.0},
        **sections,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path, out


def _line_data(axes) -> list:
    return [
        (ax.get_title(), line.get_label(), line.get_xydata().tolist())
        for ax in np.asarray(axes, dtype=object).flat
        for line in ax.get_lines()
    ]


def figures_draw_on_given_axes(tables_dir) -> list[str]:
    """A notebook's axes: each figure that DIR/tables can draw returns the axes it was given,
    with the same curves it draws on a figure of its own, and too few axes for its panels is
    an error saying how many. Returns the names of the figures drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jamsweep.analysis.plots import FIGURES, Tables

    t = Tables(tables_dir)
    drawn = []
    for name, draw in FIGURES.items():
        own = draw(t)
        if own is None:
            continue
        drawn.append(name)
        n = np.asarray(own, dtype=object).size
        _, axes = plt.subplots(1, n, squeeze=False)
        given = axes[0] if n > 1 else axes[0, 0]
        assert draw(t, ax=given) is given, name
        assert _line_data(given) == _line_data(own), name
        if n > 1:
            with pytest.raises(ValueError, match=f"draws {n} panels, got {n - 1} axes"):
                draw(t, ax=axes[0][:-1])
        plt.close("all")
    return drawn
