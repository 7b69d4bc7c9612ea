"""phi_J of the same samples from two quasistatic campaigns: the shift one start makes.

    python benchmarks/start_shift.py results/decades results/finite-size

A sample is (N, rho, seed, init): two campaigns with the same sample settings place the same
disks, so where both hold a sample its phi_J differs only by what the campaigns do
differently (here the start packing: quasistatic.start bisection against growth). Prints one
row per sample held by both, then per (N, rho) the mean shift B - A with its standard error,
and each directory's start settings. Reads the run files only (no reduce needed).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path


def sample_phi_j(directory: Path) -> tuple[dict[tuple, float], dict]:
    """{(N, rho, seed, init): phi_J} of the complete quasistatic runs of `directory`, and
    the quasistatic settings of one of them."""
    import h5py

    from jamsweep.campaign.store import RUNS

    out: dict[tuple, float] = {}
    settings: dict = {}
    for path in sorted((directory / RUNS).glob("*.h5")):
        with h5py.File(path, "r") as f:
            a = dict(f.attrs)
        if a.get("status") != "complete" or a.get("protocol") != "quasistatic":
            continue
        key = (int(a["n_particles"]), float(a["rho"]), int(a["seed"]), str(a["init"]))
        out.setdefault(key, float(a["phi_j"]))
        settings = settings or json.loads(a["spec_json"])["quasistatic"]
    return out, settings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path, help="campaign directory A (the reference)")
    ap.add_argument("b", type=Path, help="campaign directory B")
    args = ap.parse_args()
    a, qa = sample_phi_j(args.a)
    b, qb = sample_phi_j(args.b)
    for name, q in ((args.a, qa), (args.b, qb)):
        start = q.get("start", "bisection")
        if start == "growth":
            start += f", start_phi {q['start_phi']}, start_relax {q.get('start_relax', 'relax')}"
        print(f"{name}: start {start}")
    shared = sorted(a.keys() & b.keys())
    if not shared:
        raise SystemExit(f"no sample is in both {args.a} and {args.b}")
    print(f"{'N':>6} {'rho':>4} {'seed':>4} {'phi_J A':>10} {'phi_J B':>10} {'B - A':>10}")
    by_group: dict[tuple, list[float]] = {}
    for key in shared:
        n, rho, seed, _ = key
        shift = b[key] - a[key]
        by_group.setdefault((n, rho), []).append(shift)
        print(f"{n:6d} {rho:4g} {seed:4d} {a[key]:10.7f} {b[key]:10.7f} {shift:+10.7f}")
    for (n, rho), shifts in sorted(by_group.items()):
        err = statistics.stdev(shifts) / math.sqrt(len(shifts)) if len(shifts) > 1 else math.nan
        print(
            f"N = {n}, rho = {rho:g}: mean shift {statistics.mean(shifts):+.5f} +- {err:.5f} "
            f"({len(shifts)} samples; per sample {min(shifts):+.4f} ... {max(shifts):+.4f})"
        )


if __name__ == "__main__":
    main()
