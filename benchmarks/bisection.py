"""Per-sample phi_c by bisection on the shared growth path: wall time per sample on one core.

    python benchmarks/bisection.py                       # N = 1024, rho = 1.4, seeds 1-5
    python benchmarks/bisection.py --n 1024 --seeds 1 2 3 --resolution 1e-4

The bracket is the nominal phi_c of the laptop campaign +- 0.005 (jamsweep.bench.accuracy), phi_end
its top. Relax settings compared: the default hybrid (16 t_u damped, FIRE to 1e-10), a
cheaper verdict (3 t_u damped, FIRE to 1e-6, at most 2e5 FIRE steps) and FIRE alone (another
basin: the bench's FIRE rows). Prints one row per
(setting, seed) and the medians; the issue's target is <= 6 s per sample to 1e-4 at N = 1024.
"""

from __future__ import annotations

import argparse
import os
import statistics

SETTINGS = {
    "hybrid default": {"method": "hybrid"},
    "hybrid 3 t_u, tol 1e-6": {
        "method": "hybrid",
        "damped_time": 3.0,
        "force_tolerance": 1e-6,
        "fire_max_steps": 200_000,
    },
    "fire only, tol 1e-6": {"method": "fire", "force_tolerance": 1e-6},  # no damped phase
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--rho", type=float, default=1.4)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--resolution", type=float, default=1e-4)
    args = ap.parse_args()
    os.environ["NUMBA_NUM_THREADS"] = "1"

    from jamsweep.bench.accuracy import nominal_phi_c
    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.sim import shared

    centre = nominal_phi_c(args.rho)
    lo, hi = round(centre - 0.005, 6), round(centre + 0.005, 6)
    warm = parse_config({"system": {"n_particles": 16}, "relax": {"method": "hybrid"}})
    shared.bisect(expand_grid(warm)[0], 0.5, 0.9, 0.1)  # compile outside the timings
    print(f"N = {args.n}, rho = {args.rho}, bracket [{lo}, {hi}], resolution {args.resolution:g}")
    print(f"{'setting':<24} {'seed':>4} {'phi_c':>10} {'evals':>5} {'wall s':>7}  note")
    for name, relax in SETTINGS.items():
        walls = []
        for seed in args.seeds:
            cfg = parse_config(
                {
                    "system": {"n_particles": args.n},
                    "grid": {"rho": [args.rho], "phi": [lo], "seeds": [seed]},
                    "relax": relax,
                }
            )
            b = shared.bisect(expand_grid(cfg)[0], lo, hi, args.resolution)
            walls.append(b.wall_seconds)
            print(
                f"{name:<24} {seed:4d} {b.phi_c:10.6f} {len(b.evaluations):5d} "
                f"{b.wall_seconds:7.2f}  {b.note}"
            )
        print(f"{name:<24} median wall {statistics.median(walls):.2f} s per sample")


if __name__ == "__main__":
    main()
