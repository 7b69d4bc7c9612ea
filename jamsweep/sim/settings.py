"""Numerical settings of one run, shared by the campaign config and the run spec: integration,
relaxation and the observables computed at the end. Frozen pydantic models; unknown keys are
errors."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


class FrozenModel(BaseModel):
    """Immutable, no unknown keys, no inf/nan: every settings and config model."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Integration(FrozenModel):
    dt_fraction: float = Field(default=0.01, gt=0, le=0.5, description="h / t_c(S-S)")
    skin: float = Field(default=0.2, gt=0, le=2.0, description="Verlet-list skin, l_u")
    check_interval: int = Field(
        default=100, ge=1, le=100_000, description="steps between stop/failure checks"
    )
    max_overlap_fraction: float = Field(
        default=0.5, gt=0, le=2.0, description="fail if max overlap > this * sigma_S(t)"
    )


FINISH_DESCRIPTION = (
    "fire: FIRE's balance at force_tolerance; newton: then Newton steps to finish_tolerance and "
    "a stability check, a saddle stepped off along a negative mode and minimised again (at "
    "most max_escapes times)"
)


class Finish(FrozenModel):
    """How a static state is finished once FIRE has balanced it (docs/protocol.md): FIRE alone,
    or Newton and a stability check. The settings of relax: (fire and hybrid growth runs,
    default fire) and of quasistatic: (its states and the phi_J search's trials, default
    newton since results version 3)."""

    finish: Literal["fire", "newton"] = Field(default="fire", description=FINISH_DESCRIPTION)
    finish_tolerance: float = Field(
        default=1e-12, gt=0, description="finish: newton: max|F_i| / mean contact force"
    )
    max_escapes: int = Field(default=5, ge=0, description="finish: newton: saddles stepped off")

    def without_default_finish(self, dumped: dict) -> dict:
        """`dumped` (this model's dump) without the finish's keys when it is FIRE's: files and
        run ids of a FIRE finish stay as before the option existed."""
        if self.finish == "fire":
            for key in FINISH_KEYS:
                del dumped[key]
        return dumped


FINISH_KEYS = tuple(Finish.model_fields)


class Relax(Finish):
    method: Literal["damped", "fire", "hybrid"] = (
        "hybrid"  # docs/accuracy.md: 12x cheaper than damped, closer to converged
    )
    ke_threshold: float = Field(
        default=1.0e-10, gt=0, description="stop when K_p below, m_u l_u^2/t_u^2"
    )
    ke_measure: Literal["all", "network"] = Field(
        default="network",
        description="K_p over all particles (report) or those in contact (free rattlers ignored)",
    )
    ke_relative: float = Field(
        default=0.0,
        ge=0,
        description="damped: also stop when K_p < this * U_p (elastic energy per particle); 0: off",
    )
    max_time: float = Field(default=500.0, gt=0, description="relaxation cap, t_u")
    damped_time: float = Field(default=16.0, ge=0, description="hybrid: damped phase, t_u")
    force_tolerance: float = Field(
        default=1.0e-10, gt=0, description="FIRE: max|F_i| / mean contact force"
    )
    fire_dt_max: float = Field(
        default=2.0, gt=0, le=4.0, description="FIRE max step, in units of h (5 h was unstable)"
    )
    fire_max_steps: int = Field(default=2_000_000, ge=1)
    early_stop_unjammed: bool = True
    unjammed_min_time: float = Field(
        default=16.0, ge=0, description="damped: earliest energy-ratio verdict, t_u after growth"
    )
    unjammed_ratio: float = Field(
        default=1.0, gt=0, description="damped: unjammed if U_p <= ratio * K_p ..."
    )
    unjammed_ke: float = Field(
        default=1.0e-7, gt=0, description="... while K_p <= this (far below any jammed U_p) ..."
    )
    unjammed_window: float = Field(default=5.0, gt=0, description="... throughout this long, t_u")
    unjammed_energy: float = Field(
        default=1.0e-16, gt=0, description="unjammed if U_p / k_n below this (RMS overlap ~ 1e-8)"
    )

    @model_validator(mode="after")
    def _finish_needs_fire(self) -> Relax:
        if self.finish == "newton" and self.method == "damped":
            raise ValueError(
                "relax.finish: newton needs relax.method fire or hybrid: the damped protocol "
                "is the report's physics (its static state is where the motion dies out), not "
                "a minimiser to finish"
            )
        return self


class Observables(FrozenModel):
    """What each complete run computes into /observables (docs/hdf5.md); not part of the run id."""

    enabled: bool = True
    gxi_xi_max: float = Field(default=2.5, gt=1.0, le=5.0, description="g(xi) range")
    gxi_fine_range: float = Field(default=0.05, gt=0, lt=0.5, description="fine bins below 1")
    gxi_fine_width: float = Field(default=2.0e-4, gt=0, description="fine bin width")
    gxi_coarse_width: float = Field(default=0.01, gt=0, description="other bins' width")


class QuasiStatic(Finish):
    """protocol: quasistatic (docs/protocol.md): each sample's jamming point phi_J by affine
    decompression and FIRE minimisation, then states at phi_J + delta_phi. The defaults of
    results version 3: a growth start and the Newton finish (version 2: bisection, fire)."""

    finish: Literal["fire", "newton"] = Field(default="newton", description=FINISH_DESCRIPTION)
    start: Literal["bisection", "growth"] = Field(
        default="growth",
        description="start packing: one growth run at start_phi (the default), or bisected to "
        "the growth protocol's phi_c (6-11 growth runs a sample; its phi_J differs, "
        "docs/protocol.md)",
    )
    start_phi: float = Field(
        default=0.86, gt=0, lt=1, description="start: growth: that run's phi (start_hi if unjammed)"
    )
    start_relax: Literal["fire", "relax"] = Field(
        default="fire",
        description="start: growth: its end minimised by FIRE to decide_tolerance at once (the "
        "default; no damped phase), or relaxed as relax: says (about 2x the cost)",
    )
    start_lo: float = Field(default=0.80, gt=0, lt=1, description="start bracket: unjammed phi")
    start_hi: float = Field(default=0.90, gt=0, lt=1, description="start bracket: jammed phi")
    start_resolution: float = Field(
        default=1e-3, gt=0, description="bracket of the start packing (shared-path bisection)"
    )
    resolution: float = Field(default=1e-7, gt=0, description="bracket of phi_J")
    first_step: float = Field(default=1e-3, gt=0, description="first decompression step")
    decide_tolerance: float = Field(
        default=1e-3, gt=0, description="a trial is jammed once max|F_i| < this * <f>, ..."
    )
    plateau: float = Field(
        default=1e-4, ge=0, description="... or its energy changes by < this per 1000 steps"
    )
    decide_max_steps: int = Field(default=200_000, ge=1, description="FIRE steps per trial")
    fire_dt_max: float = Field(
        default=0.1,
        gt=0,
        le=0.25,
        description="FIRE max step of trials and states, in t_c(S-S) (linearly stable < 0.26)",
    )
    marginal: float = Field(
        default=2.0, ge=0, description="balanced within this many resolutions of p = 0: marginal"
    )
    force_tolerance: float = Field(
        default=1e-6, gt=0, description="states: max|F_i| / mean contact force"
    )
    max_steps: int = Field(default=2_000_000, ge=1, description="FIRE steps per state")

    def stored(self) -> dict:
        """As files store it: a bisection start without the growth start's fields and the FIRE
        finish without the Newton finish's, so files (and run ids, spec.identity) of those
        choices are as before the fields existed (results version 2, when they were the
        defaults)."""
        out = self.model_dump(mode="json")
        if self.start == "bisection":
            del out["start"], out["start_phi"], out["start_relax"]
        return self.without_default_finish(out)

    @model_validator(mode="after")
    def _bracket(self) -> QuasiStatic:
        if not self.start_lo < self.start_hi:
            raise ValueError(f"start_lo ({self.start_lo}) must be < start_hi ({self.start_hi})")
        if self.start == "growth" and not self.start_phi <= self.start_hi:
            raise ValueError(f"start_phi ({self.start_phi}) must be <= start_hi ({self.start_hi})")
        return self
