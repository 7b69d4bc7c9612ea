"""Kernel speed: particle-steps per second on one core, growth phase and dense relaxation.

    python benchmarks/kernel.py                    # N = 1024 4096 16384 32768 65536
    python benchmarks/kernel.py --lammps 4096 32768 # LAMMPS side by side at these N
    python benchmarks/kernel.py --sizes 1024 4096 --relax-steps 20000

Protocol: rho = 1.4, phi = 0.86, seed 1, RSA start, the report's numerics (dt = t_c/100, g_r = 0.04,
k_n = 1e4, eta_n = 1). Each size runs in its own process (fresh peak-RSS reading,
NUMBA_NUM_THREADS=1);
compilation is done once beforehand and reported separately. With --lammps, LAMMPS runs the same
protocol from the same initial positions in the same benchmark run (pip install .[bench]).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path


def _spec(n: int):
    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid

    cfg = parse_config(
        {"system": {"n_particles": n}, "grid": {"rho": [1.4], "phi": [0.86], "seeds": [1]}}
    )
    return expand_grid(cfg)[0]


def measure_one(n: int, relax_steps: int, lammps: bool) -> dict:
    """Time growth and `relax_steps` of damped relaxation for one N (call in a fresh process)."""
    from jamsweep.sim.scene import Scene

    warm_up()  # compile time is never inside the timed phases
    _reset_peak_rss()  # peak memory of the run itself, not of loading or compiling kernels
    spec = _spec(n)
    scene = Scene(spec)
    t = time.perf_counter()
    st = scene._make_state()
    t_init = time.perf_counter() - t
    t = time.perf_counter()
    scene._grow(st)
    t_grow = time.perf_counter() - t
    rebuilds_grow = int(st.rebuilds[0])
    t = time.perf_counter()
    done = 0
    while done < relax_steps:
        k = min(spec.integration.check_interval, relax_steps - done)
        scene._md(st, k)
        done += k
    t_relax = time.perf_counter() - t
    row = dict(
        n=n,
        init_s=t_init,
        growth_steps=scene.n_growth,
        growth_s=t_grow,
        growth_rate=n * scene.n_growth / t_grow,
        relax_steps=relax_steps,
        relax_s=t_relax,
        relax_rate=n * relax_steps / t_relax,
        rebuilds_growth=rebuilds_grow,
        rebuilds_relax=int(st.rebuilds[0]) - rebuilds_grow,
        peak_rss_mb=_peak_rss_mb(),
    )
    if lammps:
        sys.path.insert(0, str(Path(__file__).parent))
        from lammps_driver import lammps_available, run_lammps

        if lammps_available():
            pos = scene.progress.initial_positions
            out = run_lammps(
                pos[:, 0],
                pos[:, 1],
                scene.progress.diameters,
                spec.box_length,
                k_n=spec.k_n,
                eta_n=spec.eta_n,
                dt=spec.h,
                growth_rate=spec.growth_rate,
                initial_fraction=spec.initial_fraction,
                n_growth=scene.n_growth,
                n_relax=relax_steps,
            )
            row["lammps_growth_rate"] = n * out["steps_growth"] / out["wall_growth"]
            row["lammps_relax_rate"] = n * out["steps_relax"] / out["wall_relax"]
    return row


def _reset_peak_rss() -> None:
    """Linux: writing 5 to clear_refs resets the process's peak RSS (VmHWM)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass


def _peak_rss_mb() -> float:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def warm_up() -> float:
    """Compile (or load from cache) every kernel once; returns the seconds it took."""
    from jamsweep.sim.run import run_scene

    t = time.perf_counter()
    spec = _spec(64).model_copy(
        update={"relax": _spec(64).relax.model_copy(update={"max_time": 1.0})}
    )
    run_scene(spec)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024, 4096, 16384, 32768, 65536])
    ap.add_argument("--relax-steps", type=int, default=100_000)
    ap.add_argument(
        "--lammps",
        type=int,
        nargs="*",
        default=[],
        metavar="N",
        help="time LAMMPS side by side at these sizes (pip install .[bench])",
    )
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--json", type=Path, help="also write the rows as JSON")
    a = ap.parse_args()
    if a.one:
        print(json.dumps(measure_one(a.one, a.relax_steps, a.one in a.lammps)))
        return
    print(f"compile/cache load: {warm_up():.1f} s")
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    rows = []
    for n in a.sizes:
        cmd = [sys.executable, __file__, "--one", str(n), "--relax-steps", str(a.relax_steps)]
        cmd += ["--lammps", *map(str, a.lammps)] if a.lammps else []
        out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
        rows.append(json.loads(out.strip().splitlines()[-1]))
        print_table(rows[-1:], header=len(rows) == 1)
    base = rows[0]["relax_rate"]
    print(
        "\ncost per particle-step relative to the smallest N (relax): "
        + ", ".join(f"N={r['n']}: {base / r['relax_rate']:.2f}" for r in rows)
    )
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))


def _cells(r: dict) -> list[str]:
    def ratio(ours: str, theirs: str) -> str:
        return f"{r[ours] / r[theirs]:.2f}" if theirs in r else "-"

    def rate(key: str) -> str:
        return f"{r[key]:.3g}" if key in r else "-"

    return [
        str(r["n"]),
        str(r["growth_steps"]),
        rate("growth_rate"),
        rate("relax_rate"),
        rate("lammps_growth_rate"),
        rate("lammps_relax_rate"),
        ratio("growth_rate", "lammps_growth_rate"),
        ratio("relax_rate", "lammps_relax_rate"),
        f"{r['rebuilds_growth']}/{r['rebuilds_relax']}",
        f"{r['peak_rss_mb']:.0f}",
    ]


HEADER = [
    "N",
    "growth steps",
    "growth p-steps/s",
    "relax p-steps/s",
    "LAMMPS growth",
    "LAMMPS relax",
    "x growth",
    "x relax",
    "rebuilds g/r",
    "peak MB",
]


def print_table(rows: list[dict], header: bool = True) -> None:
    """Markdown table rows (pipe-separated), so the output can be pasted into the README."""
    if header:
        print("| " + " | ".join(HEADER) + " |")
        print("|" + "---|" * len(HEADER))
    for r in rows:
        print("| " + " | ".join(_cells(r)) + " |")


if __name__ == "__main__":
    main()
