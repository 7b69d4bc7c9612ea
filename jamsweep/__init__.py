"""jamsweep: size-ratio x area-fraction campaigns of DEM jamming runs of 2D bidisperse disks.

The few names a notebook needs (docs/guide/python.md; the API reference: docs/api.md):

    import jamsweep
    cfg = jamsweep.load_config("configs/demo.yaml")      # validated Config
    specs = jamsweep.expand_grid(cfg)                      # list[RunSpec], one per run
    result = jamsweep.run_scene(specs[0])                  # SceneResult: arrays of the packing
    data = jamsweep.read_run("results/demo/runs/<id>.h5")  # dict of arrays and attributes
    mech = jamsweep.mechanics("results/demo/runs/<id>.h5")  # moduli, stability, modes
    red = jamsweep.reduce("results/demo")                  # DataFrames (.runs, .samples, ...)
    print(jamsweep.summary(red.fits))                      # the tables `jamsweep reduce` prints
    fits = jamsweep.load_fits("results/demo/tables/fits.json")  # typed Fits, read back

Names are imported on first use, so `import jamsweep` (and the command line) stays quick.
The package is in wings that import one way: sim <- campaign <- analysis <- bench <- cli.
"""

from __future__ import annotations

import importlib

from jamsweep._version import __version__

# public name -> (module, attribute)
_API = {
    "Config": ("jamsweep.campaign.config", "Config"),
    "ConfigError": ("jamsweep.campaign.config", "ConfigError"),
    "load_config": ("jamsweep.campaign.config", "load_config"),
    "parse_config": ("jamsweep.campaign.config", "parse_config"),
    "expand_grid": ("jamsweep.campaign.grid", "expand_grid"),
    "RunSpec": ("jamsweep.sim.spec", "RunSpec"),
    "run_scene": ("jamsweep.sim.run", "run_scene"),
    "SceneResult": ("jamsweep.sim.result", "SceneResult"),
    "read_run": ("jamsweep.campaign.store", "read_run"),
    "mechanics": ("jamsweep.campaign.mechanics", "mechanics"),
    "reduce": ("jamsweep.analysis.reduce", "reduce"),
    "summary": ("jamsweep.analysis.summary", "summary"),
    "Fits": ("jamsweep.analysis.results", "Fits"),
    "FitsError": ("jamsweep.analysis.results", "FitsError"),
    "load_fits": ("jamsweep.analysis.results", "load_fits"),
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name not in _API:
        raise AttributeError(f"module 'jamsweep' has no attribute {name!r}")
    module, attr = _API[name]
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
