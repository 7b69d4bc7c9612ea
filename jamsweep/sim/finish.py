"""A static state made a verified minimum: FIRE's balanced state finished by Newton (sim.newton),
checked by the inertia of its Hessian (sim.stability) and, where it is a saddle, stepped off
along a negative mode (to the lowest energy along it) and minimised again, a bounded number of
times (docs/protocol.md). A state that cannot be made a minimum (a saddle still, or marginal) is
a SimulationFailure (stored failed, with the reason), never a complete state.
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
    MAX_ITERATIONS,
    NO_NETWORK,
    STALLED,
    Finish,
    Geometry,
    candidate_pairs,
    energy,
    newton_finish,
)
from jamsweep.sim.stability import MARGINAL, escape_direction, stability
from jamsweep.sim.state import State

ESCAPE_STEPS = 2.0 ** np.arange(-12, 0)  # of the smallest diameter: 2.4e-4 ... 0.5
# Newton stopped this far above its tolerance (its line search found no step: a pair its step
# would close, a kink of the piecewise-quadratic energy) goes back to FIRE from its point, to
# FALLBACK_TOLERANCE in at most FALLBACK_STEPS, and then Newton again (docs/protocol.md)
KINK = 100.0
FALLBACK_TOLERANCE = 1e-9
FALLBACK_STEPS = 200_000


@dataclass(frozen=True)
class Verified:
    """How a minimum was finished: Newton's iterations (over every finish), the escapes from
    saddles, the lowest non-trivial eigenvalue of its network's Hessian (m_u/t_u^2), the
    reason the last finish stopped (newton.CONVERGED, FLOOR or MAX_ITERATIONS) and its force
    ratio."""

    newton_iterations: int
    escapes: int
    lowest_eigenvalue: float
    finish: str
    residual: float  # Newton's force ratio, in its reference + displacement coordinates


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
        fin, fire_steps = newton_with_fallback(minimise, p, tolerance, stop_check)
        iterations += fin.iterations
        steps += fire_steps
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
            done = Verified(iterations, escapes, st.lowest, fin.reason, fin.residual)
            balanced = dataclasses.replace(m, steps=steps, stop=qs.FORCES)
            return _minimum_at(fin, p, balanced, minimise.k_n, done)
        if st.verdict == MARGINAL:
            raise SimulationFailure(
                "marginal", f"the state at phi = {p.phi:.9f} is neither a minimum nor a saddle "
                f"(pivots near zero or off the diagonal: zero modes beyond the translations)",
            )  # fmt: skip
        if escapes >= max_escapes:
            raise SimulationFailure(
                "saddle", f"still {st.negative} unstable directions at phi = {p.phi:.9f} after "
                f"{escapes} escapes",
            )  # fmt: skip
        step = escape_direction(fin.network, st.mode, len(p.diameters))
        escaped = lowest_energy_step(fin.positions, p, step, minimise.k_n)
        if escaped is None:
            raise SimulationFailure(
                "saddle", f"no step along the negative mode at phi = {p.phi:.9f} lowers the energy"
            )
        m = minimise(escaped, stop_check)
        steps += m.steps
        escapes += 1
    return dataclasses.replace(m, steps=steps)


def newton_with_fallback(
    minimise: qs.Minimiser,
    p: qs.Packing,
    tolerance: float,
    stop_check: Callable[[], None] | None = None,
) -> tuple[Finish, int]:
    """Newton's finish of `p`, and FIRE's steps on the way. Where Newton's line search stops far
    above the tolerance (FLOOR or MAX_ITERATIONS at more than KINK x tolerance), its step
    found no way down: it crossed a kink, a pair at a gap of 1e-11 ... 1e-3 of the mean overlap
    that it would close (4 of 1,120 states at N <= 4096 stopped at 4-6e-7 so), or the shifted
    step of an indefinite Hessian did not lower |F| (one state at N = 8192, at 3.9e-6, an
    eigenvalue -1.8e-5 k_n). FIRE, which minds neither, takes Newton's point on to
    FALLBACK_TOLERANCE, and Newton finishes from there (on the four kinks: 700-10,000 FIRE
    steps, then one iteration to 1.5-3.8e-14). Where the Hessian is indefinite, only if
    Newton's end is above FIRE's own tolerance: a point FIRE would call balanced is a saddle,
    for the stability check to step off and count (FIRE would slide off it uncounted), but
    one worse than that is none (the check took that state at N = 8192 for one and found its
    energy linear along the mode). The better of the two finishes is kept; the iterations
    are both's."""
    fin = newton_finish(p.positions, p.diameters, p.L, minimise.k_n, tolerance)
    stuck = fin.reason in (FLOOR, MAX_ITERATIONS) and fin.residual > KINK * tolerance
    if not stuck or fin.factor is None:
        return fin, 0
    # a shifted factor (H indefinite, newton.factorise) at a point FIRE calls balanced: a saddle
    if fin.factor.shift != 0.0 and fin.residual <= minimise.tolerance:
        return fin, 0
    fire = dataclasses.replace(
        minimise,
        tolerance=FALLBACK_TOLERANCE,
        max_steps=min(minimise.max_steps, FALLBACK_STEPS),
    )
    m = fire(qs.Packing(fin.positions, p.diameters, p.L), stop_check)
    again = newton_finish(m.packing.positions, p.diameters, p.L, minimise.k_n, tolerance)
    both = fin.iterations + again.iterations
    if again.factor is not None and again.reason != STALLED and again.residual < fin.residual:
        return dataclasses.replace(again, iterations=both), m.steps
    return dataclasses.replace(fin, iterations=both), m.steps


def finished_trials(
    decide: qs.Minimiser, states: qs.Minimiser, tolerance: float, max_escapes: int
) -> Callable[[qs.Packing, Callable[[], None] | None], qs.Minimum]:
    """The phi_J search's trial with `finish: newton`: decided by `decide` (jammed at its loose
    tolerance, its plateau or its cap; unjammed at its energy floor), and when jammed, minimised
    on as a state is (FIRE to the states' tolerance, `states`, with the decider's energy floor:
    one that loses its network on the way is unjammed by the same rule) and made a verified
    minimum. So the search's minima, the p -> 0 line through them and the chain's base are
    true minima (docs/protocol.md): with trials balanced only to decide_tolerance, phi_J moved
    by up to 5e-5 as that tolerance tightened (docs/bench/newton.md). A trial that cannot be
    made a minimum (a saddle still, or marginal) counts as not jammed (qs.MARGINAL)."""
    tight = dataclasses.replace(states, energy_floor=decide.energy_floor)

    def trial(packing: qs.Packing, stop_check: Callable[[], None] | None = None) -> qs.Minimum:
        m = decide(packing, stop_check)
        if m.verdict != qs.JAMMED:
            return m
        first = tight(m.packing, stop_check)
        try:
            v = verified_minimum(tight, first, tolerance, max_escapes, stop_check)
        except SimulationFailure:
            v = dataclasses.replace(first, verdict=qs.MARGINAL)
        return dataclasses.replace(v, steps=m.steps + v.steps)

    return trial


def lowest_energy_step(
    positions: np.ndarray, p: qs.Packing, step: np.ndarray, k_n: float
) -> qs.Packing | None:
    """The packing at positions + s step, s = +-ESCAPE_STEPS x the smallest diameter, of lowest
    energy (None: none is below the saddle's). Both signs are tried: a negative mode is a way
    down either way, not always as far. Each trial's energy is of its own contacts (pairs found
    anew), since the larger steps move disks by more than the saddle's pairs cover."""

    def energy_at(x: np.ndarray) -> float:
        return energy(Geometry.of(candidate_pairs(x, p.diameters, p.L), np.zeros_like(x)), k_n)

    best, best_x = energy_at(positions), None
    for sign in (1.0, -1.0):
        for s in ESCAPE_STEPS * float(np.min(p.diameters)):
            x = np.mod(positions + sign * s * step, p.L)
            e = energy_at(x)
            if e < best:
                best, best_x = e, x
    return None if best_x is None else qs.Packing(best_x, p.diameters, p.L)


def _balanced(fin: Finish, fire_tolerance: float) -> bool:
    """Newton's end is a balanced state: converged, or stopped (at its floor or out of
    iterations) no worse than FIRE's own tolerance; with a factorisation to check it by. A
    floor above FIRE's tolerance is not round-off but a step that found no way down."""
    if fin.factor is None or fin.reason == STALLED:
        return False
    return fin.reason == CONVERGED or fin.residual <= fire_tolerance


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
