"""RunSpec: everything one run needs, resolved. Run ids and random seeds come from content (sha256).

A run id is a hash of the resolved physical and numerical parameters only: the same run has the same
id on any machine and in any grid order, and changing anything that changes the result gives a new
id. Pure recording options (`record.*`) are not part of the id.

A *sample* is (rho, seed, N, init): all target phi of one sample start from the same random
numbers (positions in units of L, types), so that per-sample phi_c makes sense.
"""

from __future__ import annotations

import hashlib
import json

from pydantic import BaseModel, ConfigDict, model_validator

from jamsweep.sim import units
from jamsweep.sim.settings import FINISH_KEYS, Integration, Observables, QuasiStatic, Relax

_DAMPED_UNJAMMED = {"unjammed_min_time", "unjammed_ratio", "unjammed_ke", "unjammed_window"}
_FIRE = ("force_tolerance", "fire_dt_max", "fire_max_steps")
RELAX_KEYS_USED = {
    "damped": ("method", "ke_threshold", "ke_measure", "max_time", "early_stop_unjammed"),
    "fire": ("method", "early_stop_unjammed", *_FIRE),
    "hybrid": ("method", "damped_time", "max_time", "early_stop_unjammed", *_FIRE),
}


class RunSpec(BaseModel):
    """Everything one run needs, resolved: the kernel driver receives this, never the YAML.

    Made by `expand_grid`; immutable. `run_id` (a hash of the fields that define the run's
    physics) names its file `DIR/runs/<run_id>.h5`.

    Examples
    --------
    >>> import jamsweep
    >>> spec = jamsweep.expand_grid(jamsweep.load_config("configs/demo.yaml"))[0]
    >>> spec.n_particles, spec.protocol, spec.relax.method
    (512, 'independent', 'hybrid')
    >>> smaller = spec.model_copy(update={"n_particles": 64})  # a variant (not re-validated)
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    rho: float
    phi: float
    seed: int
    n_particles: int
    k_n: float
    eta_n: float
    growth_rate: float
    initial_fraction: float
    init: str
    integration: Integration
    relax: Relax
    series_interval: float = 0.5
    snapshot_interval: float = 0.0
    observables: Observables = Observables()
    # shared growth (jamsweep.sim.shared): the run branches off one growth path to this phi, run
    # in that phi's box; None is the report's protocol (one growth per target phi)
    shared_phi_end: float | None = None
    # quasistatic (jamsweep.sim.quasistatic): a state at its sample's phi_J + delta_phi; phi is
    # then the upper end of the start bracket (the growth path of the start packing)
    delta_phi: float | None = None
    quasistatic: QuasiStatic | None = None
    chain: tuple[float, ...] | None = None  # every delta_phi of its chain: it sets the path

    @model_validator(mode="after")
    def _phi_on_path(self) -> RunSpec:
        if self.shared_phi_end is not None and not self.phi <= self.shared_phi_end < 1.0:
            raise ValueError(
                f"shared_phi_end = {self.shared_phi_end} must lie in [phi = {self.phi}, 1)"
            )
        quasistatic = (self.delta_phi, self.quasistatic, self.chain)
        if any(v is None for v in quasistatic) != all(v is None for v in quasistatic):
            raise ValueError("a quasistatic state needs delta_phi, quasistatic and chain")
        if self.chain is not None and (
            self.delta_phi not in self.chain or list(self.chain) != sorted(set(self.chain))
        ):
            raise ValueError(f"chain {self.chain} must rise and hold delta_phi {self.delta_phi}")
        if self.delta_phi is not None and self.shared_phi_end is not None:
            raise ValueError("a quasistatic state is not a shared-growth branch")
        return self

    def identity(self) -> dict:
        """The parameters that define the result: everything except recording options and the
        relax settings that the chosen method never reads (so they cannot force reruns)."""
        ident = self.model_dump(
            mode="json", exclude={"series_interval", "snapshot_interval", "observables"}
        )
        if self.shared_phi_end is None:  # the report's protocol: ids as before the option
            del ident["shared_phi_end"]
        if self.delta_phi is None:  # likewise for the quasistatic options
            del ident["delta_phi"], ident["quasistatic"], ident["chain"]
        else:  # ids as before the growth start; a growth start never reads the bracket
            ident["quasistatic"] = q = self.quasistatic.stored()
            if self.quasistatic.start == "growth":
                del q["start_lo"], q["start_resolution"]
        r = self.relax
        used = set(RELAX_KEYS_USED[r.method])
        if r.method == "damped" and r.ke_relative > 0:  # off: not in the id (ids unchanged)
            used.add("ke_relative")
        if r.early_stop_unjammed:
            used |= {"unjammed_energy"} | (_DAMPED_UNJAMMED if r.method != "fire" else set())
        if r.finish != "fire":  # off: not in the id (ids unchanged)
            used |= set(FINISH_KEYS)
        ident["relax"] = {k: v for k, v in ident["relax"].items() if k in used}
        return ident

    def stored(self) -> dict:
        """The spec as a run file stores it (spec_json): every field, but the defaults of options
        added since (a quasistatic state's bisection start, the FIRE finish) without those
        options' fields, so files are as before them."""
        out = self.model_dump(mode="json")
        out["relax"] = self.relax.without_default_finish(out["relax"])
        if self.quasistatic is not None:
            out["quasistatic"] = self.quasistatic.stored()
        return out

    @property
    def run_id(self) -> str:
        blob = json.dumps(self.identity(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    @property
    def sample_entropy(self) -> list[int]:
        """Seed material for numpy's SeedSequence: the sample, not the target phi."""
        key = json.dumps([self.seed, self.rho, self.n_particles, self.init], separators=(",", ":"))
        digest = hashlib.sha256(key.encode()).digest()
        return [int.from_bytes(digest[k : k + 4], "little") for k in range(0, 32, 4)]

    # derived numbers (units.py holds the formulas)
    @property
    def h(self) -> float:
        return units.time_step(self.k_n, self.eta_n, self.rho, self.integration.dt_fraction)

    @property
    def box_length(self) -> float:
        return units.box_length(self.n_particles, self.phi, self.rho)

    @property
    def n_growth_steps(self) -> int:
        return units.growth_steps(self.growth_rate, self.initial_fraction, self.h)

    @property
    def max_relax_steps(self) -> int:
        return int(self.relax.max_time / self.h) + 1

    def contact_times(self) -> dict[str, float]:
        return {
            p: units.contact_time(self.k_n, self.eta_n, units.pair_mass(self.rho, p))
            for p in units.PAIR_TYPES
        }

    def restitutions(self) -> dict[str, float]:
        return {
            p: units.restitution(self.k_n, self.eta_n, units.pair_mass(self.rho, p))
            for p in units.PAIR_TYPES
        }

    @property
    def protocol(self) -> str:
        if self.delta_phi is not None:
            return "quasistatic"
        return "independent" if self.shared_phi_end is None else "shared-growth"

    def sample_spec(self) -> RunSpec:
        """The start of a quasistatic state's chain: its sample at the start bracket's upper
        end, an independent spec (its growth is the shared path of the start bisection)."""
        if self.quasistatic is None:
            raise ValueError(f"run {self.run_id} is not a quasistatic state")
        return self.model_copy(update={"delta_phi": None, "quasistatic": None, "chain": None})

    def below(self) -> RunSpec | None:
        """The state of the chain this one is compressed from (None: the jamming point)."""
        k = self.chain.index(self.delta_phi)
        return None if k == 0 else self.model_copy(update={"delta_phi": self.chain[k - 1]})

    def path_spec(self) -> RunSpec:
        """The spec whose growth a shared-growth run branches off: the same sample at
        shared_phi_end, grown as an independent run (jamsweep.sim.shared). Runs with the same path
        spec share one growth."""
        if self.shared_phi_end is None:
            raise ValueError(f"run {self.run_id} grows on its own: it has no shared path")
        return self.model_copy(update={"phi": self.shared_phi_end, "shared_phi_end": None})

    def estimated_particle_steps(self, growth: bool = True) -> int:
        """Cost estimate for `plan`: growth (unless `growth` is False: a shared path's is
        counted once, sim.shared.path_cost) plus a typical relaxation.

        damped: 3e5 steps (observables converged, docs/physics.md section 5); hybrid: the damped
        phase + ~2e4 FIRE steps, fire: ~2e4 steps; all capped by relax.max_time.
        """
        if self.delta_phi is not None:  # a state: one minimisation (its origin: chain.origin_cost)
            return self.n_particles * 200_000
        r = self.relax
        damped = {"damped": 300_000, "hybrid": int(r.damped_time / self.h), "fire": 0}[r.method]
        fire = 0 if r.method == "damped" else 20_000
        relax_steps = min(damped, self.max_relax_steps) + fire
        return self.n_particles * (self.n_growth_steps * growth + relax_steps)
