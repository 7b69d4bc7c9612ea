"""Run one spec end to end, whatever its protocol: the entry point for notebooks, tests and
benchmarks (campaigns go through jamsweep.campaign.task, which also checkpoints and stores)."""

from __future__ import annotations

from collections.abc import Callable

from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.result import SceneResult
from jamsweep.sim.scene import Scene
from jamsweep.sim.shared import lazy_start
from jamsweep.sim.spec import RunSpec


def run_scene(spec: RunSpec, progress: Callable[[str, float], None] | None = None) -> SceneResult:
    """Run one spec end to end and return its result, bitwise what a campaign stores for it.

    Parameters
    ----------
    spec
        The run (one of `expand_grid`'s).
    progress
        Called as `progress(phase, fraction)` while the run grows and relaxes (not for
        quasistatic states).

    Returns
    -------
    SceneResult
        The packing's arrays, its time series, the final observables and how the run ended
        (`status` "complete" or "failed", `stop_reason`).

    Notes
    -----
    - independent: growth from its own placement, then relaxation;
    - shared-growth: its sample's path is grown to the branch point first (jamsweep.sim.shared;
      campaigns share one path between the runs of a sample);
    - quasistatic: its chain's origin (start packing and phi_J) is found, then every state of
      the chain up to this one is made, each from the one below (jamsweep.sim.chain), since a
      state is defined by the states under it. `progress` is not called for these. Where the
      origin or a state below fails, the result is that failure (a campaign then stores the
      failed state below and never makes this one).

    Examples
    --------
    >>> import jamsweep
    >>> cfg = jamsweep.parse_config(
    ...     {"system": {"n_particles": 64}, "grid": {"rho": [1.4], "phi": [0.86], "seeds": [1]}}
    ... )
    >>> result = jamsweep.run_scene(jamsweep.expand_grid(cfg)[0])
    >>> result.status, result.final_positions.shape
    ('complete', (64, 2))
    """
    if spec.delta_phi is not None:
        return _chain_state(spec)
    start = None if spec.shared_phi_end is None else lazy_start(spec, {})
    return Scene(spec, progress, start).run()


def _chain_state(spec: RunSpec) -> SceneResult:
    """The state of `spec` as its chain makes it (a numerical failure: its failed result, as
    a campaign stores it)."""
    from jamsweep.sim import chain

    try:
        origin, below = chain.find_origin(spec), None
        for state_spec in chain.chain_specs(spec):
            res = chain.state(state_spec, origin, below)
            if state_spec.delta_phi == spec.delta_phi:
                return res
            below = chain.packing_from_result(res)
    except SimulationFailure as err:
        return chain.failed(spec, err)
    raise ValueError(f"delta_phi = {spec.delta_phi} is not on its chain {spec.chain}")
