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
from dataclasses import dataclass, field

import numpy as np

from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.kernel import fire
from jamsweep.sim.kernel.integrate import VX, VY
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
    residual: float  # max |F_i| / mean contact force, in FIRE's coordinates
    contacts: int


@dataclass(frozen=True)
class Minimiser:
    """FIRE from rest at a fixed box. `dt_max` in t_u (the run's h times relax.fire_dt_max).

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

    def __call__(self, packing: Packing) -> Minimum:
        """Minimise the elastic energy of `packing` at its box, from rest."""
        st = State.from_arrays(packing.positions, packing.diameters, packing.L, skin=self.skin)
        st.pairs, st.shift, dx0, dy0 = fire.fire_prepare(*st.kernel_arrays(), st.L, self.skin)
        state = np.array([self.dt_max / 10.0, fire.ALPHA_START, 0.0])
        done, status, stop = 0, fire.FIRE_RUNNING, CAP
        energy = mean_f = fmax = 0.0
        contacts, flat = 0, 0
        while done < self.max_steps:
            n = min(self.chunk, self.max_steps - done)
            before = energy
            (status, k, energy, mean_f, fmax, contacts, st.pairs, st.shift, dx0, dy0) = (
                fire.fire_steps(
                    *st.kernel_arrays(),
                    dx0,
                    dy0,
                    st.L,
                    self.k_n,
                    self.skin,
                    state,
                    self.dt_max,
                    n,
                    self.tolerance,
                    self.energy_floor,
                    st.rebuilds,
                )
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
        fire.fold_displacements(st.x, st.y, st.P)
        st.P[VX] = 0.0
        st.P[VY] = 0.0
        stats = st.stats(1.0, self.k_n)
        above_floor = energy / (st.n * self.k_n) >= self.energy_floor
        return Minimum(
            packing=Packing(st.positions(), packing.diameters, packing.L),
            verdict=JAMMED if stop != FLOOR and above_floor else UNJAMMED,
            stop=stop,
            steps=done,
            energy=stats["elastic_energy"],
            pressure=stats["pressure"],
            max_overlap=stats["max_overlap"],
            residual=fmax / mean_f if mean_f > 0 else 0.0,
            contacts=contacts,
        )


MARGINAL = "marginal"  # force-balanced, but within a fraction of the resolution of p = 0


@dataclass
class JammingPoint:
    """phi_J of one packing: the bracket [phi_lo, phi_hi] (not jammed, jammed), the minimum at
    phi_hi from which the states above phi_J are compressed, and phi_J itself, where the
    pressure of the jammed minima extrapolates to zero."""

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
    """Bracket the jamming point of `start` (which must minimise to a jammed state) to
    `resolution` in phi. Every trial starts from the lowest jammed minimum found so far.

    Decompression in steps that double from `first_step` finds an unjammed phi. The bracket is
    then shrunk by trials aimed at the p -> 0 extrapolation of the two lowest jammed minima
    (p is linear in phi - phi_J along one contact network), a quarter of the resolution to the
    side that would close the bracket; two aimed trials that do not halve it are followed by a
    plain bisection step, so a rearrangement (a new network) costs only those steps.

    A force-balanced trial whose pressure puts it within `marginal` resolutions of p = 0 counts
    as not jammed (MARGINAL): so close to phi_J a balanced packing can sit in a valley so flat
    that a longer minimisation slides it to p ~ 0, and the chain of states must start from a
    stable one. phi_J is then the p -> 0 extrapolation, below phi_lo by up to that margin."""
    hi = decide(start)
    evaluations = [_evaluation(hi)]
    if hi.verdict != JAMMED:
        raise SimulationFailure(
            "unjammed_start", f"the start packing at phi = {start.phi:.6f} is not jammed"
        )
    jammed = [hi]  # jammed minima, lowest phi last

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
        return verdict

    lo_phi, step = None, first_step
    while lo_phi is None:
        trial = decide(hi.packing.at(hi.packing.phi - step))
        if judge(trial) == JAMMED:
            hi, step = trial, 2 * step
        else:
            lo_phi = trial.packing.phi
    margin, aim_below, bisect_next = 0.25 * resolution, True, False
    widths = [hi.packing.phi - lo_phi]  # before each aimed trial
    while hi.packing.phi - lo_phi > resolution:
        guess = None if bisect_next else _p_zero(jammed)
        if guess is not None and lo_phi < guess < hi.packing.phi:
            phi = guess - margin if aim_below else guess + margin
            phi = min(max(phi, lo_phi + margin), hi.packing.phi - margin)
        else:
            phi = 0.5 * (lo_phi + hi.packing.phi)
        trial = decide(hi.packing.at(phi))
        aim_below = judge(trial) == JAMMED
        if aim_below:
            hi = trial
        else:
            lo_phi = trial.packing.phi
        # two aimed trials that did not halve the bracket: the line misleads (a rearrangement)
        bisect_next = False
        if guess is not None:
            widths.append(hi.packing.phi - lo_phi)
            bisect_next = len(widths) >= 3 and widths[-1] > 0.5 * widths[-3]
            if bisect_next:
                widths = [widths[-1]]
    zero = _p_zero(jammed)
    phi_j = zero if zero is not None and zero < hi.packing.phi else hi.packing.phi
    return JammingPoint(lo_phi, hi.packing.phi, phi_j, hi, evaluations)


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
