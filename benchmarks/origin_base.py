"""Is a quasistatic chain's base a minimum? The phi_J search's lowest jammed minimum (at
phi_j_hi, balanced only to decide_tolerance) checked as it is, then minimised as a state is
(FIRE to force_tolerance) and put through the Newton finish and the check, as `finish: newton`
does to every jammed trial of the search (sim.finish.finished_trials). The search here is
`finish: fire`'s, with trials balanced only to decide_tolerance.

    python benchmarks/origin_base.py 1024 --seeds 1 2 3

Prints, per sample: phi_j_hi - phi_J; the search's base after a Newton finish (its stop reason,
verdict and negative directions); FIRE's steps and seconds to 1e-6 from it, its pressure; the
verified minimum (escapes, lowest eigenvalue) or the failure; the seconds of the whole.
"""

from __future__ import annotations

import argparse
import time

from newton_finish import spec_for

from jamsweep.sim import chain
from jamsweep.sim.finish import verified_minimum
from jamsweep.sim.newton import newton_finish
from jamsweep.sim.stability import stability


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("n", type=int)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    args = ap.parse_args()
    for seed in args.seeds:
        spec = spec_for(args.n, seed, [1e-5])
        origin = chain.find_origin(spec)
        _, minimise = chain.minimisers(spec)
        base = origin.jamming_point
        fin = newton_finish(base.positions, base.diameters, base.L, minimise.k_n)
        verdict = stability(fin.network, fin.factor).verdict if fin.factor else "none"
        t0 = time.perf_counter()
        m = minimise(base)
        fire_s = time.perf_counter() - t0
        try:
            v = verified_minimum(minimise, m, 1e-12, 5)
            done = (
                f"{v.stop}, escapes {v.verified.escapes}, lowest {v.verified.lowest_eigenvalue:.3g}"
                if v.verified
                else f"{v.stop}, not verified"
            )
        except Exception as err:  # noqa: BLE001 - a failure is a row of the table
            done = f"failed: {err}"
        print(
            f"N {args.n} seed {seed}: phi_j_hi - phi_J {origin.phi_hi - origin.phi_j:.1e} | the "
            f"search's base: {fin.reason}, {verdict}, {fin.factor.negative if fin.factor else '-'} "
            f"negative | FIRE to 1e-6: {m.stop}, {m.steps} steps, {fire_s:.1f} s, p = "
            f"{m.pressure:.2e} | {done} | {time.perf_counter() - t0:.1f} s in all",
            flush=True,
        )


if __name__ == "__main__":
    main()
