"""phi_J per sample by the quasistatic protocol: wall time on one core, and the states after it.

    python benchmarks/jamming_point.py                    # N = 1024, rho = 1.4, seeds 1-5
    python benchmarks/jamming_point.py --rho 2.4 --seeds 1 2 3 --states 16

Per sample, with the `quasistatic` defaults of a campaign (configs/example.yaml):
- start: the shared-path bisection of the start packing (quasistatic.start_lo/hi to
  start_resolution, the config's relax settings), as a campaign does;
- phi_J: the bisection by affine steps + FIRE from that packing to quasistatic.resolution;
- check: the phi_J minimum compressed to phi_J + 1e-6 and decompressed to phi_J - 2e-7 and
  minimised to the states' tolerance must be jammed and unjammed (not timed);
- states: --states log-spaced delta_phi from 1e-6 to 1e-1, each compressed from the one below
  (median wall time per state; peak RSS of the process at the end).
Prints one row per seed and the medians. The target is phi_J <= 6 s per sample to 1e-7 at
N = 1024; `python benchmarks/bisection.py` measures the growth protocol's shared-path
bisection beside it (27 s per sample to 1e-4). With --sweep-dt, only phi_J, once per FIRE max
step given (e.g. --sweep-dt 0.02 0.035 0.06 0.1, in t_c(S-S): 2, 3.5, 6 and 10 h).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--rho", type=float, default=1.4)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--states", type=int, default=16, help="delta_phi values, 1e-6 ... 1e-1")
    ap.add_argument(
        "--sweep-dt",
        type=float,
        nargs="+",
        help="instead: only phi_J, once per quasistatic.fire_dt_max (t_c(S-S)) given",
    )
    args = ap.parse_args()
    os.environ["NUMBA_NUM_THREADS"] = "1"

    import numpy as np

    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.sim import chain, observables
    from jamsweep.sim import quasistatic as qs
    from jamsweep.sim.errors import SimulationFailure
    from jamsweep.sim.shared import bisect

    dphis = [float(d) for d in np.geomspace(1e-6, 1e-1, args.states)]
    warm = parse_config(
        {
            "protocol": "quasistatic",
            "system": {"n_particles": 64},
            "grid": {"delta_phi": [1e-3]},
        }
    )
    try:  # compile (or load) the kernels outside the timings
        chain.find_origin(expand_grid(warm)[0])
    except SimulationFailure:  # a small sample may not bracket: the kernels are loaded anyway
        pass
    print(f"N = {args.n}, rho = {args.rho}, {args.states} states from 1e-6 to 1e-1")
    head = (
        f"{'seed':>4} {'start s':>8} {'phi_start':>10} {'phi_J s':>8} {'trials':>6} "
        f"{'FIRE steps':>10} {'phi_J':>12} {'+1e-6':>8} {'-2e-7':>8} {'state s':>8} "
        f"{'jammed':>6}"
    )
    print(head if not args.sweep_dt else "seed  fire_dt_max  phi_J s  trials  FIRE steps  phi_J")
    rows, sweep = [], []
    for seed in args.seeds:
        cfg = parse_config(
            {
                "protocol": "quasistatic",
                "system": {"n_particles": args.n},
                "grid": {"rho": [args.rho], "seeds": [seed], "delta_phi": dphis},
            }
        )
        specs = expand_grid(cfg)
        spec, q = specs[0], specs[0].quasistatic
        t0 = time.perf_counter()
        b = bisect(spec.sample_spec(), q.start_lo, q.start_hi, q.start_resolution)
        t_start = time.perf_counter() - t0
        res = b.hi_result
        start = qs.Packing(res.final_positions, res.diameters, res.box_length)
        if args.sweep_dt:
            sweep.append(_sweep_dt(spec, start, args.sweep_dt, seed))
            continue
        decide, tight = chain.minimisers(spec)
        t0 = time.perf_counter()
        jp = qs.find_jamming_point(
            start, decide, q.resolution, first_step=q.first_step, marginal=q.marginal
        )
        t_jam = time.perf_counter() - t0
        up = tight(jp.minimum.packing.at(jp.phi_j + 1e-6)).verdict
        down = tight(jp.minimum.packing.at(jp.phi_j - 2e-7)).verdict
        t0 = time.perf_counter()
        states = qs.states_above(jp, dphis, tight)
        t_states = (time.perf_counter() - t0) / len(states)
        jammed = sum(
            observables.network_measures(
                observables.find_contacts(m.packing.positions, m.packing.diameters, m.packing.L),
                m.packing.L,
                spec.k_n,
            )["jammed"]
            for m in states
        )
        steps = sum(e["steps"] for e in jp.evaluations)
        rows.append((t_start, t_jam, t_states))
        print(
            f"{seed:4d} {t_start:8.1f} {start.phi:10.5f} {t_jam:8.2f} {len(jp.evaluations):6d} "
            f"{steps:10d} {jp.phi_j:12.8f} {up:>8} {down:>8} {t_states:8.2f} "
            f"{jammed:3d}/{len(states)}",
            flush=True,
        )
    if args.sweep_dt:
        for dt, steps in zip(args.sweep_dt, zip(*sweep, strict=True), strict=True):
            print(f"fire_dt_max {dt:g} t_c: median {statistics.median(steps):.0f} FIRE steps")
        return
    med = [statistics.median(c) for c in zip(*rows, strict=True)]
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"median: start {med[0]:.1f} s, phi_J {med[1]:.2f} s (target <= 6 s), "
        f"{med[2]:.2f} s per state; peak RSS {rss:.0f} MB"
    )


def _sweep_dt(spec, start, dts: list[float], seed: int) -> list[int]:
    """phi_J of one start packing with each FIRE max step: one printed row each; the steps."""
    from jamsweep.sim import chain
    from jamsweep.sim import quasistatic as qs

    q, out = spec.quasistatic, []
    for dt in dts:
        s = spec.model_copy(update={"quasistatic": q.model_copy(update={"fire_dt_max": dt})})
        decide, _ = chain.minimisers(s)
        t0 = time.perf_counter()
        jp = qs.find_jamming_point(
            start, decide, q.resolution, first_step=q.first_step, marginal=q.marginal
        )
        seconds = time.perf_counter() - t0
        steps = sum(e["steps"] for e in jp.evaluations)
        out.append(steps)
        print(
            f"{seed:4d} {dt:12g} {seconds:8.2f} {len(jp.evaluations):7d} {steps:11d} "
            f"{jp.phi_j:.8f}",
            flush=True,
        )
    return out


if __name__ == "__main__":
    main()
