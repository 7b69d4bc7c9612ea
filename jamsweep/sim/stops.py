"""Why a relaxation stops: the stop reasons recorded with every run, and the unjammed early-stop
rule of damped relaxation (docs/protocol.md, docs/physics.md section 5)."""

from __future__ import annotations

# stop reasons recorded with every run
KE_THRESHOLD = "ke_threshold"
FORCE_TOLERANCE = "force_tolerance"
UNJAMMED = "unjammed"
MAX_TIME = "max_time"
FIRE_MAX_STEPS = "fire_max_steps"


class UnjammedWatch:
    """Rule 2 of the unjammed early stop for damped relaxation (docs/protocol.md).

    A jammed packing keeps a static elastic energy U_p while K_p decays to zero, so U_p / K_p
    grows without bound; a cooling gas or dense liquid has U_p <~ K_p. Near phi_c the static U_p
    can be small (~2e-6 at delta_phi = 5e-5) while the packing still vibrates, so the verdict is
    given only once K_p is far below that (`unjammed_ke`), after `unjammed_min_time`, and when
    U_p <= ratio * K_p has held for a whole `unjammed_window` of time."""

    def __init__(self, min_time: float, ratio: float, ke_ceiling: float, window: float):
        self.min_time, self.ratio, self.ke_ceiling, self.window = (
            min_time,
            ratio,
            ke_ceiling,
            window,
        )

    def verdict(
        self, since: float | None, t_relax: float, elastic: float, kinetic: float
    ) -> tuple[bool, float | None]:
        """(unjammed, the window's start now) given the window's start so far (None: no window
        open). Pure: the open window is the scene's state (progress.DampedProgress), so a
        checkpoint holds it."""
        gas_like = (
            t_relax >= self.min_time
            and kinetic <= self.ke_ceiling
            and elastic <= self.ratio * kinetic
        )
        if not gas_like:
            return False, None
        if since is None:
            since = t_relax
        return t_relax - since >= self.window, since
