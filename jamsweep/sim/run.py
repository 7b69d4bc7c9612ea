"""Run one spec end to end, whatever its protocol: the entry point for notebooks, tests and
benchmarks (campaigns go through jamsweep.campaign.runner, which also checkpoints and stores)."""

from __future__ import annotations

from collections.abc import Callable

from jamsweep.sim.scene import Scene, SceneResult
from jamsweep.sim.shared import lazy_start
from jamsweep.sim.spec import RunSpec


def run_scene(spec: RunSpec, progress: Callable[[str, float], None] | None = None) -> SceneResult:
    """Run one scene end to end. A shared-growth spec grows its own path to the branch point
    first (jamsweep.sim.shared); campaigns share one path between the runs of a sample."""
    start = None if spec.shared_phi_end is None else lazy_start(spec, {})
    return Scene(spec, progress, start).run()
