"""The typed mechanics section of the results (jamsweep.analysis.mechanics.fits): moduli power
laws, omega*, B at jamming, the unstable fractions and the G N branch per N."""

from __future__ import annotations

from jamsweep.analysis.results_base import Exponent, PowerLaws, Real, StrictModel, WindowRow


class BulkAtJamming(StrictModel):
    value: Real
    stderr: Real
    n_states: int
    delta_phi_max: float


class UnstableFraction(StrictModel):
    """The fraction of states unstable to a strain of the box (or with an unstable mode), per N
    and decade of delta_phi (or of p N^2 / k_n)."""

    n_particles: int
    delta_phi_from: float | None = None
    pn2_from: float | None = None
    n_states: int
    strain_unstable: Real
    undefined: int
    mode_unstable: Real


class Instability(StrictModel):
    by_delta_phi: list[UnstableFraction]
    by_pn2: list[UnstableFraction]


class GnBranch(StrictModel):
    n_states: int
    n_samples: int
    n_g_nonpositive: int
    slope: float | None = None
    amplitude: float | None = None


class GnCollapse(StrictModel):
    large_pn2: float
    per_n: dict[str, GnBranch]


class Mechanics(StrictModel):
    """The mechanics fits (jamsweep.analysis.mechanics); only the counts where fewer than three
    states have mechanics."""

    n_with: int
    n_without: int
    n_stale: int
    moduli: PowerLaws | None = None
    gamma_by_window: list[WindowRow] | None = None
    omega_star: dict[str, Exponent] | None = None
    bulk_modulus_at_jamming: dict[str, BulkAtJamming] | None = None
    instability: Instability | None = None
    collapse: GnCollapse | None = None
    window: str | None = None
