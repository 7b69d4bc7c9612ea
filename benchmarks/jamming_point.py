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

    python benchmarks/jamming_point.py --origin --sizes 256 1024 4096 16384 --seeds 11 12 13

With --origin, the cost of a chain's origin (start packing + phi_J to quasistatic.resolution)
per N and seed against one independent growth run of the same sample at phi = 0.85, for each
quasistatic.start: `bisection` (the default; only up to --bisection-max-n) and `growth` (one
growth run at start_phi, its end minimised by FIRE: quasistatic.start_relax). Per row: the
wall times, their ratio to the growth run, phi_J and the growth start's phi_J shift from the
bisection start's; then per N the medians, and the exponent of the median origin time in N
(least squares in log-log).
"""

from __future__ import annotations

import argparse
import math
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
    ap.add_argument("--origin", action="store_true", help="instead: the origin against N")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024], help="--origin: N values")
    ap.add_argument("--bisection-max-n", type=int, default=4096, help="--origin: bisection up to")
    args = ap.parse_args()
    os.environ["NUMBA_NUM_THREADS"] = "1"
    if args.origin:
        origin_table(args.sizes, args.rho, args.seeds, args.bisection_max_n)
        return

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
            "quasistatic": {"start": "bisection", "finish": "fire"},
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
                # results version 2's defaults, which the committed tables were made with
                "quasistatic": {"start": "bisection", "finish": "fire"},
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


GROWTH_RUN_PHI = 0.85


def origin_table(sizes: list[int], rho: float, seeds: list[int], bisection_max_n: int) -> None:
    """The --origin table (module docstring)."""
    import numpy as np

    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.sim import chain
    from jamsweep.sim.errors import SimulationFailure
    from jamsweep.sim.run import run_scene

    def spec(n: int, seed: int, start: str):
        cfg = parse_config(
            {
                "protocol": "quasistatic",
                "system": {"n_particles": n},
                "grid": {"rho": [rho], "seeds": [seed], "delta_phi": [1e-3]},
                "quasistatic": {"start": start, "finish": "fire"},  # as the tables were made
            }
        )
        return expand_grid(cfg)[0]

    def timed(f):
        t0 = time.perf_counter()
        out = f()
        return out, time.perf_counter() - t0

    for start in ("bisection", "growth"):  # compile (or load) the kernels outside the timings
        try:
            chain.find_origin(spec(64, 1, start))
        except SimulationFailure:  # a small sample may not bracket: the kernels are loaded
            pass
    print(f"rho = {rho}; growth run: one independent run at phi = {GROWTH_RUN_PHI}; one core")
    print(
        f"{'N':>6} {'seed':>4} {'growth s':>9} {'bisection s':>11} {'ratio':>6} "
        f"{'growth-start s':>14} {'ratio':>6} {'phi_J bisection':>15} {'phi_J growth':>12} "
        f"{'shift':>9}",
        flush=True,
    )
    medians = {}
    for n in sizes:
        rows = []
        for seed in seeds:
            base = spec(n, seed, "bisection")
            run = base.sample_spec().model_copy(update={"phi": GROWTH_RUN_PHI})
            _, t_run = timed(lambda run=run: run_scene(run))
            bis, t_bis = (None, math.nan)
            if n <= bisection_max_n:
                bis, t_bis = timed(lambda base=base: chain.find_origin(base))
            grown, t_grown = timed(
                lambda n=n, seed=seed: chain.find_origin(spec(n, seed, "growth"))
            )
            shift = grown.phi_j - bis.phi_j if bis is not None else math.nan
            rows.append((t_run, t_bis, t_grown, shift))
            print(
                f"{n:6d} {seed:4d} {t_run:9.2f} {t_bis:11.2f} {t_bis / t_run:6.2f} "
                f"{t_grown:14.2f} {t_grown / t_run:6.2f} "
                f"{bis.phi_j if bis else math.nan:15.7f} {grown.phi_j:12.7f} {shift:+9.6f}",
                flush=True,
            )
        medians[n] = [statistics.median(c) for c in zip(*rows, strict=True)]
        shifts = np.array([r[3] for r in rows])
        ratios = [r[2] / r[0] for r in rows]
        print(
            f"N = {n}: median growth run {medians[n][0]:.2f} s, bisection origin "
            f"{medians[n][1]:.2f} s, growth-start origin {medians[n][2]:.2f} s; growth start / "
            f"growth run: median {statistics.median(ratios):.2f}; phi_J shift "
            + (
                f"{shifts.mean():+.5f} +- {shifts.std(ddof=1) / math.sqrt(len(shifts)):.5f} "
                f"(mean of {len(shifts)})"
                if len(shifts) > 1 and np.isfinite(shifts).all()
                else "not measured"
            ),
            flush=True,
        )
    if len(sizes) > 1:
        logn = np.log([float(n) for n in sizes])
        for k, what in ((0, "growth run"), (2, "growth-start origin")):
            slope = np.polyfit(logn, np.log([medians[n][k] for n in sizes]), 1)[0]
            print(f"median {what} time ~ N^{slope:.2f} over N = {sizes[0]} ... {sizes[-1]}")


if __name__ == "__main__":
    main()
