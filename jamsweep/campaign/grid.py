"""Expand a campaign Config into its run specs: the (N x) rho x phi (x seed) grid."""

from __future__ import annotations

from jamsweep.campaign.config import Config
from jamsweep.sim.spec import RunSpec


def expand_grid(config: Config) -> list[RunSpec]:
    """Every run of a campaign: one resolved RunSpec per (N, rho, seed, phi) of its grid.

    Parameters
    ----------
    config
        The campaign (`load_config`, `parse_config`).

    Returns
    -------
    list[RunSpec]
        Ordered by N, then rho, then seed, then phi (quasistatic: delta_phi, the state's
        distance to its sample's phi_J, instead of phi).

    Examples
    --------
    >>> import jamsweep
    >>> specs = jamsweep.expand_grid(jamsweep.load_config("configs/demo.yaml"))
    >>> len(specs), specs[0].rho, specs[0].seed, specs[0].phi
    (44, 1.4, 1, 0.83)
    """
    return [spec for n in config.n_values() for spec in _expand(config, n)]


def _expand(config: Config, n_particles: int) -> list[RunSpec]:
    common = dict(
        n_particles=n_particles,
        k_n=config.contact.k_n,
        eta_n=config.contact.eta_n,
        growth_rate=config.growth.rate,
        initial_fraction=config.growth.initial_fraction,
        init=config.growth.init,
        integration=config.integration,
        relax=config.relax,
        series_interval=config.record.series_interval,
        snapshot_interval=config.record.snapshot_interval,
        observables=config.observables,
    )
    phis = config.grid.phi_values()
    if config.protocol == "shared-growth":
        common["shared_phi_end"] = max(phis)
    if config.protocol == "quasistatic":
        q, chain = config.quasistatic, tuple(sorted(config.grid.delta_phi_values()))
        return [
            RunSpec(
                rho=rho,
                phi=q.start_hi,
                seed=seed,
                delta_phi=d,
                quasistatic=q,
                chain=chain,
                **common,
            )
            for rho in config.grid.rho_values()
            for seed in config.grid.seed_values()
            for d in chain
        ]
    return [
        RunSpec(rho=rho, phi=phi, seed=seed, **common)
        for rho in config.grid.rho_values()
        for seed in config.grid.seed_values()
        for phi in phis
    ]
