"""The figures `reduce --figures` draws, and what they share. Each is a function
`(tables, ax=None) -> axes or None`, registered under its file name by @figure
(analysis.plots, analysis.scaling_plots, analysis.mechanics_plots): with `ax` it draws on the
axes given (a notebook's, to compose), without it on a new figure of its own; it returns the
axes it drew on, or None when the tables lack what it needs."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

FIGURES: dict[str, Callable] = {}


def figure(name: str):
    def register(fn):
        FIGURES[name] = fn
        return fn

    return register


def panels(ax, n: int, figsize: tuple[float, float], ncols: int | None = None) -> list:
    """The n axes a figure draws on: `ax` as given (one Axes for one panel, else a sequence or
    array of n), or, with `ax` None, a new figure of n panels in rows of `ncols` (one row by
    default), laid out when drawn (`finish`)."""
    if ax is None:
        import matplotlib.pyplot as plt

        ncols = ncols or n
        _, axes = plt.subplots(math.ceil(n / ncols), ncols, figsize=figsize, squeeze=False)
        return list(axes.flat)
    axes = list(np.asarray(ax, dtype=object).flat)
    if len(axes) != n:
        raise ValueError(f"this figure draws {n} panel{'s' * (n != 1)}, got {len(axes)} axes")
    return axes


def finish(axes: list, ax, layout: bool = True):
    """What a figure returns: `ax` as it was given, or the new figure's axes (one Axes, or an
    array of them), that figure laid out tight."""
    if ax is not None:
        return ax
    if layout:
        axes[0].figure.tight_layout()
    return axes[0] if len(axes) == 1 else np.array(axes, dtype=object)


def figure_of(axes):
    """The matplotlib Figure a figure function's return value is on."""
    return np.asarray(axes, dtype=object).flat[0].figure


def value_colors(values, cmap: str = "viridis") -> dict:
    """One colour per distinct value (a rho, a delta_phi, an N), evenly along `cmap`."""
    import matplotlib

    values = sorted(set(values))
    m = matplotlib.colormaps[cmap]
    return {v: m(i / max(len(values) - 1, 1)) for i, v in enumerate(values)}


def power_law(ax, amplitude: float, exponent: float, x_range, style: str = "-", **kw) -> None:
    """amplitude * x**exponent on log-log axes over x_range (20 points, geometric)."""
    x = np.geomspace(*x_range, kw.pop("points", 20))
    ax.loglog(x, amplitude * x**exponent, style, **kw)
