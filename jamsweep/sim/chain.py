"""One sample's quasi-static chain as run results (protocol: quasistatic, docs/protocol.md).

1. Start packing: one growth run at quasistatic.start_phi (at start_hi if that one is not
   jammed), its end minimised by FIRE (quasistatic.start_relax). With start: bisection (the
   default before results version 3) the sample's shared growth path is instead bisected
   (jamsweep.sim.shared) between start_lo and start_hi to start_resolution, and the jammed
   end's relaxed branch is a packing made by the growth protocol just above its phi_c: about
   ten times the cost, and a phi_J that differs (docs/protocol.md).
2. Its jamming point phi_J (jamsweep.sim.quasistatic.find_jamming_point), with finish: newton
   (the default) from trials finished into verified minima (sim.finish.finished_trials).
3. States at phi_J + delta_phi in rising delta_phi, each compressed from the one below, with
   finish: newton each a verified minimum.

Each state becomes a SceneResult, stored as an ordinary run file with its phi_J, delta_phi and
where it came from, and the jamming point's minimum as /snapshots/jamming_point, so a chain
resumes from its stored states (`Resume`) and gives bitwise the states of one run.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jamsweep._version import RESULTS_VERSION, provenance
from jamsweep.files import atomic_path
from jamsweep.sim import quasistatic as qs
from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.finish import finished_trials, verified_minimum
from jamsweep.sim.progress import Series, Snapshots
from jamsweep.sim.result import JammingPoint, Measures, SceneResult, StateAttrs
from jamsweep.sim.scene import Scene
from jamsweep.sim.shared import bisect, jammed
from jamsweep.sim.spec import RunSpec
from jamsweep.sim.stops import FIRE_MAX_STEPS, FORCE_TOLERANCE, UNJAMMED

STOP_REASONS = {
    qs.FORCES: FORCE_TOLERANCE,
    qs.CAP: FIRE_MAX_STEPS,
    qs.FLOOR: UNJAMMED,
    qs.PLATEAU: "plateau",
}
ORIGIN_FORMAT = 1


def chain_id(spec: RunSpec) -> str:
    """The id of the chain `spec` is a state of: the run id of its first state (the states of
    one chain share everything but delta_phi)."""
    return spec.model_copy(update={"delta_phi": spec.chain[0]}).run_id


def chain_specs(spec: RunSpec) -> list[RunSpec]:
    """Every state of the chain of `spec`, in rising delta_phi."""
    return [spec.model_copy(update={"delta_phi": d}) for d in spec.chain]


def origin_cost(spec: RunSpec) -> int:
    """Estimated particle-steps of a chain's origin: the start bisection (a growth, then about
    log2(bracket / resolution) + 2 branches; a growth start: one growth and its relaxation or
    FIRE) and the jamming point (about 10 trials of up to 1e5 FIRE steps)."""
    q, sample = spec.quasistatic, spec.sample_spec()
    if q.start == "growth":
        branches, sample = 1, start_sample(spec)
    else:
        branches = math.log2((q.start_hi - q.start_lo) / q.start_resolution) + 2
    branch = sample.estimated_particle_steps(growth=False)
    return int(
        sample.n_particles * sample.n_growth_steps + branches * branch + 1e6 * spec.n_particles
    )


def minimisers(spec: RunSpec) -> tuple[qs.Minimiser, qs.Minimiser]:
    """(the jammed/unjammed decider, the states' minimiser) of a quasistatic spec."""
    q, skin = spec.quasistatic, spec.integration.skin
    dt_max = q.fire_dt_max * spec.contact_times()["ss"]
    decide = qs.Minimiser(
        k_n=spec.k_n,
        dt_max=dt_max,
        tolerance=q.decide_tolerance,
        energy_floor=1e-3 * q.resolution**2,  # U/(N k_n) ~ 0.2 dphi^2 jammed: 1/200 of it
        max_steps=q.decide_max_steps,
        plateau=q.plateau,
        chunk=1000,
        skin=skin,
    )
    state = qs.Minimiser(
        k_n=spec.k_n,
        dt_max=dt_max,
        tolerance=q.force_tolerance,
        energy_floor=1e-6 * q.resolution**2,
        max_steps=q.max_steps,
        skin=skin,
    )
    return decide, state


@dataclass(frozen=True)
class Origin:
    """Where a chain's states come from: the jamming point and the start packing."""

    phi_j: float
    phi_lo: float
    phi_hi: float
    trials: int
    jamming_point: qs.Packing  # the minimum at phi_hi
    start: qs.Packing  # the start packing
    start_initial: np.ndarray  # its growth path's t = 0 positions, in the start's box
    start_growth_steps: int
    seconds: float  # wall time of the start bisection and the phi_J search
    verified: int | None = None  # finish: newton: 1 if jamming_point is a verified minimum

    def attrs(self) -> dict:
        out = dict(
            phi_j=self.phi_j,
            phi_j_lo=self.phi_lo,
            phi_j_hi=self.phi_hi,
            phi_j_trials=self.trials,
            start_phi=self.start.phi,
            start_box_length=self.start.L,
            start_growth_steps=self.start_growth_steps,
            origin_seconds=self.seconds,
        )
        return out if self.verified is None else out | {"phi_j_hi_verified": self.verified}


def find_origin(spec: RunSpec, stop_check: Callable[[], None] | None = None) -> Origin:
    """Steps 1 and 2 for the sample of `spec` (any state of the chain). `stop_check` is called
    before every branch of the start bisection and every FIRE chunk of the phi_J search, and
    may raise (sim.errors.Interrupted) to stop there: at N = 16384 the origin takes minutes."""
    t0 = time.perf_counter()
    q = spec.quasistatic
    res = grown_start(spec, stop_check) if q.start == "growth" else bisected_start(spec, stop_check)
    start = qs.Packing(res.final_positions, res.diameters, res.box_length)
    decide, states = minimisers(spec)
    if q.finish == "newton":  # every jammed trial finished and verified, the base with them
        decide = finished_trials(decide, states, q.finish_tolerance, q.max_escapes)
    jp = qs.find_jamming_point(
        start,
        lambda packing: decide(packing, stop_check),  # stoppable before each FIRE chunk
        q.resolution,
        first_step=q.first_step,
        marginal=q.marginal,
    )
    verified = None if q.finish == "fire" else int(jp.minimum.verified is not None)
    return Origin(
        phi_j=jp.phi_j,
        phi_lo=jp.phi_lo,
        phi_hi=jp.phi_hi,
        trials=len(jp.evaluations),
        jamming_point=jp.minimum.packing,
        start=start,
        start_initial=res.initial_positions,
        start_growth_steps=res.steps_growth,
        seconds=time.perf_counter() - t0,
        verified=verified,
    )


def bisected_start(spec: RunSpec, stop_check: Callable[[], None] | None) -> SceneResult:
    """The jammed end of the start bisection on the sample's shared growth path."""
    q = spec.quasistatic
    b = bisect(spec.sample_spec(), q.start_lo, q.start_hi, q.start_resolution, None, stop_check)
    if b.hi_result is None or b.note:
        raise SimulationFailure("start", f"no start packing: {b.note or 'no jammed branch'}")
    return b.hi_result


def grown_start(spec: RunSpec, stop_check: Callable[[], None] | None) -> SceneResult:
    """One growth run of the sample at start_phi; if it is not jammed there (a small N can jam
    above it), the run at start_hi. Its end is minimised by FIRE to the trials' tolerance
    (start_relax: fire), or relaxed as the config's relax: says (start_relax: relax): the
    damped phase of the default hybrid relaxation costs more than the growth itself."""
    q = spec.quasistatic
    sample = start_sample(spec)
    for phi in dict.fromkeys((q.start_phi, q.start_hi)):  # start_phi may equal start_hi
        if stop_check is not None:
            stop_check()
        res = Scene(sample.model_copy(update={"phi": phi})).run()
        if res.status == "complete" and jammed(res):
            return res
    raise SimulationFailure(
        "start",
        f"no start packing: the growth runs at {q.start_phi} and {q.start_hi} are not jammed",
    )


def start_sample(spec: RunSpec) -> RunSpec:
    """The growth run of a growth start (any phi): the sample, its relaxation by start_relax."""
    q, sample = spec.quasistatic, spec.sample_spec()
    if q.start_relax == "relax":
        return sample
    # FIRE alone, whatever relax.finish says: the search's first trial decides and finishes it
    fire_now = {"method": "fire", "force_tolerance": q.decide_tolerance, "finish": "fire"}
    return sample.model_copy(update={"relax": sample.relax.model_copy(update=fire_now)})


def state(
    spec: RunSpec,
    origin: Origin,
    below: qs.Packing | None = None,
    stop_check: Callable[[], None] | None = None,
) -> SceneResult:
    """The state of `spec`, compressed from `below` (the state under it in the chain; None: the
    jamming point's minimum) to phi_J + delta_phi and minimised. `stop_check` is called
    between FIRE chunks and may raise to stop: a stopped state is made again from `below`."""
    _, minimise = minimisers(spec)
    below = origin.jamming_point if below is None else below
    t0 = time.perf_counter()
    m = minimise(below.at(origin.phi_j + spec.delta_phi), stop_check)
    q = spec.quasistatic
    if q.finish == "newton":
        m = verified_minimum(minimise, m, q.finish_tolerance, q.max_escapes, stop_check)
    v = m.verified
    jp = origin.jamming_point
    zeros = np.zeros((spec.n_particles, 2))
    return _result(
        spec,
        status="complete",
        stop_reason=STOP_REASONS[m.stop],
        box_length=m.packing.L,
        initial_positions=origin.start_initial,
        diameters=m.packing.diameters,
        growth_positions=origin.start.positions,
        growth_velocities=zeros,
        final_positions=m.packing.positions,
        final_velocities=zeros,
        steps_growth=origin.start_growth_steps,
        steps_fire=m.steps,
        wall_seconds=time.perf_counter() - t0,
        final=Measures(
            contacts=m.contacts,
            elastic_energy=m.energy,
            pressure=m.pressure,
            max_overlap=m.max_overlap,
            kinetic_energy=0.0,
            kinetic_energy_network=0.0,
            residual_force=m.residual,
            newton_iterations=None if v is None else v.newton_iterations,
            escapes=None if v is None else v.escapes,
            newton_residual=None if v is None else v.residual,
            lowest_eigenvalue=None if v is None else v.lowest_eigenvalue,
        ),
        extra=StateAttrs(delta_phi=spec.delta_phi, phi=m.packing.phi, **origin.attrs()),
        jamming_point=JammingPoint(jp.positions, box_length=jp.L, phi=jp.phi),
    )


def _result(spec: RunSpec, **fields) -> SceneResult:
    """A state's SceneResult (docs/hdf5.md): final = the state, growth_end = the start packing,
    initial = its growth path's start; no series, snapshots or damped relaxation."""
    common = dict(
        spec=spec,
        message="",
        h=spec.h,
        series=Series(),
        steps_growth=0,
        steps_relax=0,
        steps_fire=0,
        relax_time=0.0,
        rebuilds=0,
        wall_seconds=0.0,
        final=None,
        snapshots=Snapshots(),
        contact_times=spec.contact_times(),
        restitutions=spec.restitutions(),
    )
    return SceneResult(**(common | fields))


def origin_from_file(data: dict) -> Origin:
    """The Origin stored in a state's run file (store.read_run's dict)."""
    a = data["attrs"]
    jp = qs.Packing(
        data["snapshots/jamming_point/positions"],
        data["final/diameters"],
        float(data["snapshots/jamming_point@attrs"]["box_length"]),
    )
    start_box = float(a["start_box_length"])
    return Origin(
        phi_j=float(a["phi_j"]),
        phi_lo=float(a["phi_j_lo"]),
        phi_hi=float(a["phi_j_hi"]),
        trials=int(a["phi_j_trials"]),
        jamming_point=jp,
        start=qs.Packing(
            data["snapshots/growth_end/positions"], data["final/diameters"], start_box
        ),
        start_initial=data["initial/positions"],
        start_growth_steps=int(a["start_growth_steps"]),
        seconds=float(a.get("origin_seconds", 0.0)),
        verified=int(a["phi_j_hi_verified"]) if "phi_j_hi_verified" in a else None,
    )


# -- a quasistatic chain's origin ---------------------------------------------------------------
def origin_path(directory: Path, chain_key: str) -> Path:
    """The origin of a quasistatic chain (chain_id), kept until its states exist."""
    return Path(directory) / "checkpoints" / f"chain-{chain_key}.npz"


def save_origin(path: Path, origin: Origin, chain_key: str) -> None:
    """Write an Origin (start packing and jamming point) as found, atomically, in a state
    file's terms (origin_from_file reads it back)."""
    meta = origin.attrs() | dict(
        format=ORIGIN_FORMAT,
        **provenance(),
        chain_key=chain_key,
        jamming_point_box_length=origin.jamming_point.L,
    )
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(
            fh,
            meta=np.array(json.dumps(meta)),
            diameters=origin.start.diameters,
            start=origin.start.positions,
            start_initial=origin.start_initial,
            jamming_point=origin.jamming_point.positions,
        )


def load_origin(path: Path, chain_key: str) -> Origin | None:
    """The Origin saved for this chain, or None (none, another chain's or results version's, or
    unreadable: it is then found again, which costs time, never a wrong state)."""
    if not Path(path).exists():
        return None
    try:
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in z.files if k != "meta"}
    except Exception:  # truncated (BadZipFile), corrupt, unreadable
        return None
    if (meta.get("format"), meta.get("results_version"), meta.get("chain_key")) != (
        ORIGIN_FORMAT,
        RESULTS_VERSION,
        chain_key,
    ):
        return None
    return origin_from_file(
        {
            "attrs": meta,
            "final/diameters": arrays["diameters"],
            "snapshots/jamming_point/positions": arrays["jamming_point"],
            "snapshots/jamming_point@attrs": {"box_length": meta["jamming_point_box_length"]},
            "snapshots/growth_end/positions": arrays["start"],
            "initial/positions": arrays["start_initial"],
        }
    )


def packing_from_file(data: dict) -> qs.Packing:
    """A stored state's final packing."""
    return qs.Packing(
        data["final/positions"], data["final/diameters"], float(data["attrs"]["box_length"])
    )


def packing_from_result(res: SceneResult) -> qs.Packing:
    """A state's final packing, as stored."""
    return qs.Packing(res.final_positions, res.diameters, res.box_length)


def failed(spec: RunSpec, err: SimulationFailure) -> SceneResult:
    """A state whose chain could not start (no start packing, or no bracket of phi_J)."""
    nan2, nan1 = np.full((spec.n_particles, 2), np.nan), np.full(spec.n_particles, np.nan)
    return _result(
        spec,
        status="failed",
        stop_reason=f"failed:{err.reason}",
        message=str(err),
        box_length=float("nan"),
        initial_positions=nan2,
        diameters=nan1,
        growth_positions=nan2,
        growth_velocities=nan2,
        final_positions=nan2,
        final_velocities=nan2,
        extra=StateAttrs(delta_phi=spec.delta_phi),
    )
