"""A static state made a verified minimum: FIRE's balanced state finished by Newton (sim.newton),
checked by the inertia of its Hessian (sim.stability) and, where it is a saddle, stepped off
along a negative mode and minimised again, a bounded number of times (docs/physics.md,
minimisation). A state that cannot be made a minimum is a SimulationFailure (stored failed,
with the reason), never a complete state.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from jamsweep.sim import quasistatic as qs
from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.newton import (
    CONVERGED,
    FLOOR,
    NO_NETWORK,
    STALLED,
    Finish,
    candidate_pairs,
    newton_finish,
)
from jamsweep.sim.stability import escape_direction, lowest_energy_step, stability
from jamsweep.sim.state import State


@dataclass(frozen=True)
class Verified:
    """How a minimum was finished: Newton's iterations (over every finish), the escapes from
    saddles, the lowest non-trivial eigenvalue of its network's Hessian (units of k_n) and the
    reason the last finish stopped (newton.CONVERGED, FLOOR or MAX_ITERATIONS)."""

    newton_iterations: int
    escapes: int
    lowest_eigenvalue: float
    finish: str


def verified_minimum(
    minimise: qs.Minimiser,
    first: qs.Minimum,
    tolerance: float,
    max_escapes: int,
    stop_check: Callable[[], None] | None = None,
) -> qs.Minimum:
    """`first` (a FIRE minimum) finished by Newton to `tolerance` and verified a minimum. A
    minimisation that stopped at FIRE's step cap is finished too where Newton balances it (its
    stop is then FORCES), and otherwise returned as it is, as one that unjammed always is (and
    one with no load-bearing network left: nothing to finish)."""
    m, escapes, iterations, steps = first, 0, 0, first.steps  # FIRE steps over every try
    while m.stop in (qs.FORCES, qs.CAP):
        p = m.packing
        fin = newton_finish(p.positions, p.diameters, p.L, minimise.k_n, tolerance)
        iterations += fin.iterations
        if fin.reason == NO_NETWORK:  # unjammed: no load-bearing network to finish or check
            break
        if not _balanced(fin, minimise.tolerance):
            if m.stop == qs.CAP:  # neither FIRE nor Newton balanced it: the cap stands
                break
            raise SimulationFailure(
                "newton", f"the Newton finish failed at phi = {p.phi:.9f} (force ratio "
                f"{fin.residual:.1e} after {fin.iterations} iterations: {fin.reason})",
            )  # fmt: skip
        st = stability(fin.network, fin.factor)
        if st.is_minimum:
            lowest = float(st.lowest[0]) if len(st.lowest) else float("nan")
            done = Verified(iterations, escapes, lowest, fin.reason)
            balanced = dataclasses.replace(m, steps=steps, stop=qs.FORCES)
            return _minimum_at(fin, p, balanced, minimise.k_n, done)
        if escapes >= max_escapes:
            raise SimulationFailure(
                "saddle", f"still {st.negative} unstable directions at phi = {p.phi:.9f} after "
                f"{escapes} escapes",
            )  # fmt: skip
        pairs = candidate_pairs(fin.positions, p.diameters, p.L)
        step = escape_direction(fin.network, st.mode, len(p.diameters))
        scale = float(np.min(p.diameters))
        u = lowest_energy_step(pairs, np.zeros_like(step), step, minimise.k_n, scale)
        if u is None:
            raise SimulationFailure(
                "saddle", f"no step along the negative mode at phi = {p.phi:.9f} lowers the energy"
            )
        m = minimise(qs.Packing(np.mod(fin.positions + u, p.L), p.diameters, p.L), stop_check)
        steps += m.steps
        escapes += 1
    return dataclasses.replace(m, steps=steps)


def _balanced(fin: Finish, fire_tolerance: float) -> bool:
    """Newton's end is a balanced state: converged, at the round-off floor, or out of iterations
    no worse than FIRE's own tolerance; with a factorisation to check it by."""
    if fin.factor is None or fin.reason == STALLED:
        return False
    return fin.reason in (CONVERGED, FLOOR) or fin.residual <= fire_tolerance


def _minimum_at(fin: Finish, start: qs.Packing, m: qs.Minimum, k_n: float, done: Verified):
    """The Minimum at Newton's positions: its measures as the Minimiser takes them."""
    st = State.from_arrays(fin.positions, start.diameters, start.L)
    stats = st.stats(1.0, k_n)
    return dataclasses.replace(
        m,
        packing=qs.Packing(fin.positions, start.diameters, start.L),
        energy=stats.elastic_energy,
        pressure=stats.pressure,
        max_overlap=stats.max_overlap,
        residual=fin.residual,
        contacts=int(stats.contacts),
        verified=done,
    )
