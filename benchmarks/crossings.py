"""Crossings between the campaign wing (jamsweep.campaign) and the simulation wing (jamsweep.sim)
on one run's path: every Python call whose caller is in one wing and callee in the other, traced
with sys.setprofile while a task of each protocol runs in this process (N = 64, fixed seed).

    python benchmarks/crossings.py            # table: protocol, direction, call sites, calls

A call site is a (caller function, callee function) pair; `calls` counts them all (a site
inside the chunk loop, such as a checkpoint or progress call, repeats once per chunk). Numba
kernels do not appear (no Python frames). Run it on two commits to compare them.
"""

from __future__ import annotations

import sys
import tempfile
from collections import Counter
from pathlib import Path

CAMPAIGNS = {
    "independent": {"grid": {"rho": [1.4], "phi": [0.86], "seeds": [1]}},
    "shared-growth": {
        "protocol": "shared-growth",
        "grid": {"rho": [1.4], "phi": [0.84, 0.86], "seeds": [1]},
    },
    "quasistatic": {
        "protocol": "quasistatic",
        "grid": {"rho": [1.4], "seeds": [1], "delta_phi": [1e-3]},
        "quasistatic": {"start": "bisection", "finish": "fire"},  # results version 2's defaults
    },
}
WINGS = ("jamsweep.campaign", "jamsweep.sim")


def wing(frame) -> str | None:
    name = frame.f_globals.get("__name__", "")
    for w in WINGS:
        if name == w or name.startswith(w + "."):
            return w.split(".")[1]
    return None


def trace(protocol: str) -> Counter:
    """(direction, caller, callee) -> calls, for the tasks of one small campaign."""
    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.campaign.task import make_tasks

    cfg = parse_config({"system": {"n_particles": 64}, **CAMPAIGNS[protocol]})
    tasks = make_tasks(expand_grid(cfg))
    seen: Counter = Counter()

    def profile(frame, event, arg):
        if event != "call" or frame.f_back is None:
            return
        callee, caller = wing(frame), wing(frame.f_back)
        if callee and caller and callee != caller:
            where = (
                f"{caller} -> {callee}",
                f"{frame.f_back.f_globals['__name__']}.{frame.f_back.f_code.co_name}",
                f"{frame.f_globals['__name__']}.{frame.f_code.co_name}",
            )
            seen[where] += 1

    with tempfile.TemporaryDirectory() as tmp:
        for task in tasks:  # warm-up: compile the kernels outside the trace
            task.execute(Path(tmp) / "warm")
        sys.setprofile(profile)
        try:
            for task in tasks:
                task.execute(Path(tmp) / "traced")
        finally:
            sys.setprofile(None)
    return seen


def main() -> None:
    verbose = "-v" in sys.argv
    print(f"{'protocol':<14} {'direction':<18} {'call sites':>10} {'calls':>8}")
    for protocol in CAMPAIGNS:
        seen = trace(protocol)
        for direction in ("campaign -> sim", "sim -> campaign"):
            sites = {k: n for k, n in seen.items() if k[0] == direction}
            print(f"{protocol:<14} {direction:<18} {len(sites):>10} {sum(sites.values()):>8}")
            if verbose:
                for (_, caller, callee), n in sorted(sites.items()):
                    print(f"    {n:>6}  {caller} -> {callee}")


if __name__ == "__main__":
    main()
