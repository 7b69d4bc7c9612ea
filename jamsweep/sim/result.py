"""What a run gives: its outcome (SceneResult), the measures of its final state (Measures) and a
quasistatic state's own attributes (StateAttrs), as typed records that the store writes
(campaign.store, campaign.schema) and the campaign's rows read."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from jamsweep.sim.progress import Series, Snapshots
from jamsweep.sim.spec import RunSpec


def _about(units: str, meaning: str) -> dict:
    """A field's units and meaning, for the docs (campaign.schema writes docs/hdf5.md's table)."""
    return {"units": units, "meaning": meaning}


@dataclass(frozen=True)
class Measures:
    """Measures of a state (store: the /final attributes)."""

    contacts: int = field(metadata=_about("", "overlapping pairs"))
    elastic_energy: float = field(metadata=_about("m_u l_u²/t_u²", "Σ k_n δ²/2, per particle"))
    max_overlap: float = field(metadata=_about("l_u", "largest overlap δ"))
    pressure: float = field(metadata=_about("m_u/t_u²", "static virial, Σ r_ij k_n δ_ij / 2L²"))
    kinetic_energy: float = field(metadata=_about("m_u l_u²/t_u²", "K, per particle"))
    kinetic_energy_network: float = field(
        metadata=_about("m_u l_u²/t_u²", "K of the particles with a contact, per particle")
    )
    fire_max_force: float | None = field(
        default=None, metadata=_about("m_u l_u/t_u²", "after FIRE: its largest force, max_i ‖F_i‖")
    )
    fire_mean_contact_force: float | None = field(
        default=None, metadata=_about("m_u l_u/t_u²", "after FIRE: its mean contact force")
    )
    residual_force: float | None = field(
        default=None,
        metadata=_about(
            "1",
            "after FIRE: max_i ‖F_i‖ / mean contact force (a run's from the stored positions, a "
            "quasistatic state's in its minimiser's coordinates: FIRE's, or Newton's after a "
            "Newton finish)",
        ),
    )
    newton_iterations: int | None = field(
        default=None, metadata=_about("", "after a Newton finish: its iterations, over every try")
    )
    escapes: int | None = field(
        default=None,
        metadata=_about("", "after a Newton finish: saddles stepped off along a negative mode"),
    )
    newton_residual: float | None = field(
        default=None,
        metadata=_about(
            "1",
            "after a Newton finish: max_i ‖F_i‖ / mean contact force in its reference + "
            "displacement coordinates (the stored positions add about eps L / δ of round-off)",
        ),
    )
    lowest_eigenvalue: float | None = field(
        default=None,
        metadata=_about(
            "m_u/t_u²",
            "after a Newton finish: the lowest non-trivial eigenvalue of the rattler-free "
            "network's Hessian (translations removed; > 0: a minimum)",
        ),
    )

    def stored(self) -> dict:
        """The attributes written: the fields that have a value."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


@dataclass(frozen=True)
class StateAttrs:
    """A quasistatic state's own root attributes (campaign.schema: "quasistatic only")."""

    delta_phi: float
    phi: float | None = None  # the state's own phi_J + delta_phi (None: the chain failed)
    phi_j: float | None = None
    phi_j_lo: float | None = None
    phi_j_hi: float | None = None
    phi_j_trials: int | None = None
    phi_j_hi_verified: int | None = None  # finish: newton: the chain's base made a minimum
    start_phi: float | None = None
    start_box_length: float | None = None
    start_growth_steps: int | None = None
    origin_seconds: float | None = None


@dataclass(frozen=True)
class JammingPoint:
    """The minimum at phi_j_hi that a quasistatic chain is compressed from (its box and phi)."""

    positions: np.ndarray  # (N, 2), wrapped into [0, L)
    box_length: float
    phi: float


@dataclass
class SceneResult:
    """One run's outcome, as `run_scene` returns it and a run file stores it.

    Lengths are in l_u (the large disk's diameter), times in t_u (docs/physics.md, units);
    positions are (N, 2) arrays in a periodic box of side `box_length`.

    Examples
    --------
    >>> import jamsweep
    >>> cfg = jamsweep.parse_config(
    ...     {"system": {"n_particles": 64}, "grid": {"rho": [1.4], "phi": [0.86], "seeds": [1]}}
    ... )
    >>> result = jamsweep.run_scene(jamsweep.expand_grid(cfg)[0])
    >>> result.stop_reason, result.final.pressure > 0
    ('force_tolerance', True)
    """

    spec: RunSpec
    status: str  # "complete" or "failed"
    stop_reason: str
    message: str
    box_length: float
    h: float
    initial_positions: np.ndarray  # (N, 2)
    diameters: np.ndarray  # (N,) final diameters, l_u
    growth_positions: np.ndarray  # (N, 2) at the end of growth
    growth_velocities: np.ndarray
    final_positions: np.ndarray
    final_velocities: np.ndarray
    series: Series  # sampled every record.series_interval
    steps_growth: int
    steps_relax: int
    steps_fire: int
    relax_time: float  # t_u of damped relaxation after growth
    rebuilds: int
    wall_seconds: float
    final: Measures | None  # of the final state; None for a failed run
    snapshots: Snapshots  # (time, positions, velocities) every record.snapshot_interval
    contact_times: dict[str, float]  # t_c per pair type (ss, ls, ll), Eq. 5
    restitutions: dict[str, float]  # e per pair type, Eq. 6
    extra: StateAttrs | None = None  # a quasistatic state's own root attributes
    jamming_point: JammingPoint | None = None  # a quasistatic state's chain's

    @property
    def phi(self) -> float:
        """The run's area fraction: the spec's, or a quasistatic state's own."""
        own = None if self.extra is None else self.extra.phi
        return self.spec.phi if own is None else own


def final_phi(result: SceneResult) -> float:
    """Area fraction of the final diameters in the box: pi sum (d/2)^2 / L^2."""
    return float(math.pi * np.sum((0.5 * result.diameters) ** 2) / result.box_length**2)
