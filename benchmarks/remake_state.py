"""Re-make one state of a quasistatic campaign with this checkout's code, from the stored state
below it in its chain, and print how it ends: to see why a state failed, or what a change of
the finish does to it, without re-running its chain.

    python benchmarks/remake_state.py results/finite-size-verified 08e5d3d06b3762fe

The state is compressed from the state below (its stored final positions) to that sample's
phi_J + delta_phi, minimised by the states' FIRE and, with `finish: newton`, made a verified
minimum (sim.finish.verified_minimum), as sim.chain.state does; nothing is written. The
lowest state of a chain (compressed from the chain's base) is not supported.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import jamsweep
from jamsweep.campaign.store import read_run, run_path
from jamsweep.sim import chain
from jamsweep.sim.errors import SimulationFailure
from jamsweep.sim.finish import verified_minimum


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("directory", type=Path, help="a quasistatic campaign's output directory")
    ap.add_argument("run_id")
    args = ap.parse_args()
    specs = jamsweep.expand_grid(jamsweep.load_config(args.directory / "campaign.yaml"))
    spec = next((s for s in specs if s.run_id == args.run_id), None)
    if spec is None:
        raise SystemExit(f"{args.run_id}: not a run of {args.directory / 'campaign.yaml'}")
    below_spec = spec.below()
    if below_spec is None:
        raise SystemExit(f"{args.run_id}: the lowest state of its chain (not supported)")
    below_id = below_spec.run_id
    data = read_run(run_path(args.directory, below_id))
    below, phi_j = chain.packing_from_file(data), chain.origin_from_file(data).phi_j
    _, minimise = chain.minimisers(spec)
    q = spec.quasistatic
    t0 = time.perf_counter()
    m = minimise(below.at(phi_j + spec.delta_phi))
    print(f"{args.run_id} (N = {spec.n_particles}, seed {spec.seed}, delta_phi "
          f"{spec.delta_phi:.3g}), from {below_id}: FIRE {m.stop}, {m.steps} steps, force "
          f"ratio {m.residual:.2e}")  # fmt: skip
    if q.finish == "newton":
        try:
            v = verified_minimum(minimise, m, q.finish_tolerance, q.max_escapes)
            print(f"  verified: {v.verified}, {v.steps - m.steps} more FIRE steps")
        except SimulationFailure as e:
            print(f"  failed: {e}")
    print(f"  {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
