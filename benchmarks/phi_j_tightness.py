"""How phi_J moves with the phi_J search's trial tolerance: the origin of a quasistatic chain
(growth start) found with the default `decide_tolerance` (1e-3 of the mean contact force) and
with tighter ones, per sample: phi_J, its bracket, the trials, the seconds, and whether the
base (the minimum at phi_j_hi) is a minimum as the search leaves it (the Newton finish's check,
sim.finish). The issue-32 question: are the trials' verdicts tight enough to resolve phi_J to
quasistatic.resolution (1e-7)? With `--finish newton` every jammed trial is minimised on to
force_tolerance and finished by Newton (sim.finish.finished_trials), and `--force-tolerances`
varies that balance too. The growth start's own FIRE minimisation also uses
decide_tolerance (chain.start_sample); here it is held at the first tolerance's, so that every
search starts from the same packing and only the trials differ.

    python benchmarks/phi_j_tightness.py 1024 --seeds 1 2 3 --tolerances 1e-3 1e-4 1e-5
    python benchmarks/phi_j_tightness.py 1024 --finish newton --tolerances 1e-3 1e-4 \
        --force-tolerances 1e-6 1e-8
"""

from __future__ import annotations

import argparse
import time

from jamsweep.campaign.config import parse_config
from jamsweep.campaign.grid import expand_grid
from jamsweep.sim import chain
from jamsweep.sim.newton import newton_finish
from jamsweep.sim.stability import stability


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("n", type=int)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--tolerances", type=float, nargs="+", default=[1e-3, 1e-4, 1e-5])
    ap.add_argument("--finish", choices=["fire", "newton"], default="fire")
    ap.add_argument("--force-tolerances", type=float, nargs="+", default=[1e-6])
    args = ap.parse_args()
    start_sample = chain.start_sample

    def same_start(spec):  # the start as the first tolerance makes it, whatever the trials'
        q = spec.quasistatic.model_copy(update={"decide_tolerance": args.tolerances[0]})
        return start_sample(spec.model_copy(update={"quasistatic": q}))

    chain.start_sample = same_start
    for seed in args.seeds:
        first = None
        for tol, force in ((t, f) for t in args.tolerances for f in args.force_tolerances):
            cfg = parse_config(
                {
                    "protocol": "quasistatic",
                    "system": {"n_particles": args.n},
                    "grid": {"rho": [1.4], "seeds": [seed], "delta_phi": [1e-5]},
                    "quasistatic": {
                        "start": "growth",
                        "decide_tolerance": tol,
                        "force_tolerance": force,
                        "finish": args.finish,
                    },
                }
            )
            (spec,) = expand_grid(cfg)
            t0 = time.perf_counter()
            o = chain.find_origin(spec)
            seconds = time.perf_counter() - t0
            b = o.jamming_point
            fin = newton_finish(b.positions, b.diameters, b.L, spec.k_n)
            verdict = stability(fin.network, fin.factor).verdict if fin.factor else fin.reason
            first = o.phi_j if first is None else first
            print(
                f"N {args.n} seed {seed} decide_tolerance {tol:.0e} force_tolerance {force:.0e} "
                f"finish {args.finish}: phi_J {o.phi_j:.9f} "
                f"(shift {o.phi_j - first:+.1e}), bracket [{o.phi_lo:.9f}, {o.phi_hi:.9f}], "
                f"{o.trials} trials, {seconds:.1f} s; base: {verdict}",
                flush=True,
            )


if __name__ == "__main__":
    main()
