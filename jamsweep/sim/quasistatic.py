"""Quasi-static states: one packing against its own jamming point (docs/protocol.md).

From a jammed packing, affine decompression and compression steps, each followed by an energy
minimisation (FIRE from the previous minimum, kernel.fire), find that packing's jamming point
phi_J by bisection on jammed / unjammed, then make states at phi_J + delta_phi for each
delta_phi, each compressed from the nearest lower state [O'Hern 2003]. Diameters stay at their
final values; the box shrinks or grows (L^2 phi is constant), so every state is a normal static
state in the run's units.

Every function here is pure: a state depends only on the packing it starts from and the
settings, so a chain of states interrupted anywhere and restarted from its last stored state
gives bitwise the same states.

The jammed / unjammed verdict does not wait for full convergence: FIRE stops as unjammed once
the elastic energy per particle falls below a floor scaled to the resolution asked for
(U / (N k_n) ~ 0.2 delta_phi^2 for a jammed state), and as jammed once the forces balance to a
loose tolerance or the energy settles above the floor (Minimiser).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.kernel import fire
from jamsweep.sim.kernel.integrate import VX, VY
from jamsweep.sim.kernel.records import FireNumerics, FireState
from jamsweep.sim.state import State

JAMMED = "jammed"
UNJAMMED = "unjammed"


@dataclass(frozen=True)
class Packing:
    """Positions (N, 2) in id order, final diameters (N,), square box side L."""

    positions: np.ndarray
    diameters: np.ndarray
    L: float

    @property
    def phi(self) -> float:
        return float(math.pi * np.sum((0.5 * self.diameters) ** 2) / self.L**2)

    def at(self, phi: float) -> Packing:
        """This packing dilated affinely (box and positions) to area fraction phi."""
        ratio = math.sqrt(self.phi / phi)
        return Packing(self.positions * ratio, self.diameters, self.L * ratio)


# why a minimisation stopped
FORCES = "forces"  # max|F_i| below the tolerance times the mean contact force
FLOOR = "energy_floor"  # elastic energy per particle below the floor (or no contact left)
PLATEAU = "plateau"  # the energy stopped falling while above the floor
CAP = "cap"  # max_steps


@dataclass(frozen=True)
class Minimum:
    """A minimised packing and what FIRE saw at its end."""

    packing: Packing
    verdict: str  # JAMMED or UNJAMMED
    stop: str  # FORCES, FLOOR, PLATEAU or CAP
    steps: int
    energy: float  # elastic energy per particle
    pressure: float
    max_overlap: float
    residual: float  # max |F_i| / mean contact force, in FIRE's (or Newton's) coordinates
    contacts: int
    verified: Any = None  # a finish.Verified after a Newton finish and a stability check


@dataclass(frozen=True)
class Minimiser:
    """FIRE from rest at a fixed box. `dt_max` in t_u (quasistatic.fire_dt_max t_c(S-S)).

    With `plateau` > 0 it also stops, jammed, once the elastic energy has changed by less than
    that fraction over each of two consecutive chunks: after a small affine step from a
    minimum the energy settles long before the forces balance, and an unjammed packing loses
    its energy instead. At the step cap the verdict is the energy's: above the floor, jammed."""

    k_n: float
    dt_max: float
    tolerance: float  # FORCES when max|F_i| < tolerance * mean contact force
    energy_floor: float  # FLOOR (unjammed) when U / (N k_n) falls below this
    max_steps: int
    plateau: float = 0.0
    chunk: int = 10_000
    skin: float = 0.2

    def __call__(self, packing: Packing, stop_check: Callable[[], None] | None = None) -> Minimum:
        """Minimise the elastic energy of `packing` at its box, from rest. `stop_check` is
        called before each chunk and may raise (sim.errors.Interrupted) to stop there: a state
        at N = 16384 can take minutes, longer than a cluster's grace period after SIGTERM."""
        st = State.from_arrays(packing.positions, packing.diameters, packing.L, skin=self.skin)
        reference = st.fire_prepare(self.skin)
        numerics = FireNumerics.of(
            self.k_n, self.skin, self.dt_max, self.tolerance, self.energy_floor
        )
        state = FireState.of(self.dt_max / 10.0, fire.ALPHA_START)
        done, status, stop = 0, fire.FIRE_RUNNING, CAP
        energy = mean_f = fmax = 0.0
        contacts, flat = 0, 0
        while done < self.max_steps:
            if stop_check is not None:
                stop_check()
            n = min(self.chunk, self.max_steps - done)
            before = energy
            out, reference = st.fire(numerics, state, reference, n)
            state, k, status = out.state, out.steps, out.status
            energy, mean_f, fmax, contacts = (
                out.energy,
                out.mean_contact_force,
                out.max_force,
                out.contacts,
            )
            done += k
            if status == fire.FIRE_NONFINITE:
                raise SimulationFailure("nonfinite", f"FIRE diverged after {done} steps")
            if status != fire.FIRE_RUNNING:
                stop = FORCES if status == fire.FIRE_CONVERGED else FLOOR
                break
            flat = flat + 1 if done > k and abs(before - energy) < self.plateau * energy else 0
            if flat >= 2:
                stop = PLATEAU
                break
        st.fold_displacements()
        st.P[VX] = 0.0
        st.P[VY] = 0.0
        stats = st.stats(1.0, self.k_n)
        above_floor = energy / (st.n * self.k_n) >= self.energy_floor
        return Minimum(
            packing=Packing(st.positions(), packing.diameters, packing.L),
            verdict=JAMMED if stop != FLOOR and above_floor else UNJAMMED,
            stop=stop,
            steps=done,
            energy=stats.elastic_energy,
            pressure=stats.pressure,
            max_overlap=stats.max_overlap,
            residual=fmax / mean_f if mean_f > 0 else 0.0,
            contacts=contacts,
        )


MARGINAL = "marginal"  # force-balanced, but within a fraction of the resolution of p = 0


@dataclass
class JammingPoint:
    """phi_J of one packing, where the pressure of its jammed minima extrapolates to zero; the
    highest unjammed trial phi_lo, within a resolution below it; the lowest stable jammed
    minimum, at phi_hi, within (marginal + 1) resolutions above it, from which the states
    above phi_J are compressed."""

    phi_lo: float
    phi_hi: float
    phi_j: float
    minimum: Minimum
    evaluations: list[dict] = field(default_factory=list)


def find_jamming_point(
    start: Packing,
    decide: Minimiser,
    resolution: float,
    first_step: float = 1e-3,
    marginal: float = 2.0,
    max_trials: int = 200,
) -> JammingPoint:
    """The jamming point of `start` (which must minimise to a jammed state), bracketed by an
    unjammed trial within `resolution` below it and the lowest stable jammed minimum. Every
    trial starts from the lowest jammed minimum found so far.

    Decompression in steps that double from `first_step` finds a phi that is not jammed (and
    again whenever a jammed minimum turns up below every such phi). Then trials are aimed with
    the p -> 0 line through the two lowest jammed minima (p is linear in phi - phi_J along one
    contact network), whose zero estimates phi_J:
    - A force-balanced trial whose pressure puts it within `marginal` resolutions of p = 0
      counts as not jammed (MARGINAL): so close to phi_J a balanced packing can sit in a
      valley so flat that a longer minimisation slides it to p ~ 0, and the chain of states
      must start from a stable one. A trial on the line there is marginal whatever FIRE does,
      and it is the costliest kind (it creeps to the step cap), so none is aimed there: the
      trials aim a quarter resolution above that edge, until the lowest jammed minimum is
      within a resolution of it,
    - then a quarter resolution below the zero (lower again while they come out marginal),
      until one is unjammed: it confirms the line down to phi_J.
    An aimed trial that is not jammed means the line misleads (a rearrangement, or a minimum
    not yet converged): a plain bisection step follows. phi_J is the zero of the final line;
    if an unjammed trial lies above that zero (the network unjams before p reaches 0), the
    line is not used, and phi_J is the middle of the bracket bisected to `resolution`."""
    hi = decide(start)
    evaluations = [_evaluation(hi)]
    if hi.verdict != JAMMED:
        raise SimulationFailure(
            "unjammed_start", f"the start packing at phi = {start.phi:.6f} is not jammed"
        )
    jammed = [hi]  # jammed minima, lowest phi last
    not_jammed: list[float] = []  # phi of the trials that were not (marginal or unjammed)
    unjammed: list[float] = []

    def judge(trial: Minimum) -> str:
        verdict = trial.verdict
        if verdict == JAMMED:
            zero = _p_zero([*jammed, trial])
            if zero is not None and trial.packing.phi - zero < marginal * resolution:
                verdict = MARGINAL
        evaluations.append(_evaluation(trial) | {"verdict": verdict})
        _check_trials(evaluations, max_trials)
        if verdict == JAMMED:
            jammed.append(trial)
        else:
            not_jammed.append(trial.packing.phi)
        if verdict == UNJAMMED:
            unjammed.append(trial.packing.phi)
        return verdict

    margin, bisect_next, step = 0.25 * resolution, False, first_step
    confirmed_at, probe = math.inf, math.inf  # the zero an unjammed trial confirmed; last try
    while True:
        lo = max((x for x in not_jammed if x < hi.packing.phi), default=None)
        zero = None if bisect_next else _line_zero(jammed, unjammed, hi)
        bisect_next, confirming, aimed = False, False, False
        if lo is None:  # nothing below the lowest jammed minimum is known not to be: decompress
            phi, step = hi.packing.phi - step, 2 * step
        elif zero is not None:
            aimed, edge = True, max(zero + marginal * resolution, lo)
            if hi.packing.phi - edge > resolution:
                phi = min(edge + margin, hi.packing.phi - margin)
            elif abs(zero - confirmed_at) > margin:
                phi, confirming, aimed = min(zero, probe) - margin, True, False
            else:
                break
        elif hi.packing.phi - lo > resolution:
            phi = 0.5 * (lo + hi.packing.phi)
        else:
            break
        trial = decide(hi.packing.at(phi))
        verdict = judge(trial)
        if verdict == JAMMED:
            hi, probe = trial, math.inf
            continue
        step = first_step  # a later decompression starts small again
        if confirming:
            probe = phi
            if verdict == UNJAMMED:
                confirmed_at = zero
        bisect_next = aimed
    zero = _line_zero(jammed, unjammed, hi)
    phi_j = zero if zero is not None else 0.5 * (lo + hi.packing.phi)
    lo = max((x for x in unjammed if x < hi.packing.phi), default=lo)
    return JammingPoint(lo, hi.packing.phi, phi_j, hi, evaluations)


def _line_zero(jammed: list[Minimum], unjammed: list[float], hi: Minimum) -> float | None:
    """The p -> 0 zero of the two lowest jammed minima, if it lies below `hi` and above every
    unjammed trial below `hi`: otherwise that network unjams before p reaches 0 (or the line
    is not defined), and phi_J is left to the bracket."""
    zero = _p_zero(jammed)
    below = max((x for x in unjammed if x < hi.packing.phi), default=-math.inf)
    return zero if zero is not None and below < zero < hi.packing.phi else None


def _p_zero(jammed: list[Minimum]) -> float | None:
    """phi where the line through the (phi, p) of the two lowest jammed minima reaches p = 0."""
    if len(jammed) < 2:
        return None
    a, b = sorted(jammed[-2:], key=lambda m: m.packing.phi)
    pa, pb, fa, fb = a.pressure, b.pressure, a.packing.phi, b.packing.phi
    if not (pb > pa > 0 and fb > fa):
        return None
    return fa - pa * (fb - fa) / (pb - pa)


def _evaluation(m: Minimum) -> dict:
    return dict(
        phi=m.packing.phi,
        verdict=m.verdict,
        stop=m.stop,
        steps=m.steps,
        energy=m.energy,
        pressure=m.pressure,
    )


def _check_trials(evaluations: list[dict], max_trials: int) -> None:
    if len(evaluations) > max_trials:
        raise SimulationFailure(
            "jamming_point", f"no bracket of phi_J after {max_trials} minimisations"
        )


def states_above(
    jp: JammingPoint,
    delta_phis: list[float],
    minimise: Minimiser,
    below: Packing | None = None,
) -> list[Minimum]:
    """The minima at phi_J + delta_phi, in rising delta_phi, each compressed from the one below
    (the first from `below`, by default the jamming point's minimum). A chain resumed from a
    stored state (`below`, with the delta_phi above it) gives bitwise the states of one run."""
    out, below = [], jp.minimum.packing if below is None else below
    for dphi in sorted(delta_phis):
        m = minimise(below.at(jp.phi_j + dphi))
        out.append(m)
        below = m.packing
    return out
