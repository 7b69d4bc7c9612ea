"""Mechanics speed: the moduli (network, Hessian, exact sparse solve), the full spectrum and the
lowest modes of one static state, on one core, against a dense numpy version of the same linear
response.

    python benchmarks/mechanics.py                 # N = 256 1024 4096 16384
    python benchmarks/mechanics.py --sizes 1024 --repeats 9

States: the N = 256 and 1024 states are quasistatic states of one sample (rho = 1.4, seed 1,
delta_phi = 1e-3, the default quasistatic settings); larger N tile the N = 1024 state 2x2 and
4x4 (a periodic packing tiled is a static state of the larger box, with the same moduli: the
table checks it). Medians of --repeats runs; the sparse factor's size is nnz(L) + nnz(U) of
scipy's splu. The dense numpy version (pinv of the dense Hessian) runs up to N = 1024 and its
moduli are compared with ours. With --jax PYTHON (a Python with jax and jax-md), JAX MD's
`elasticity.athermal_moduli` runs on the same state up to N = 1024 (benchmarks/mechanics_jax.py,
warm call timed) and its B and G are compared with ours.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def state(n: int):
    """(positions, diameters, L, k_n) of the benchmark state at N (module docstring)."""
    from jamsweep.campaign.config import parse_config
    from jamsweep.campaign.grid import expand_grid
    from jamsweep.sim.run import run_scene

    base = 256 if n == 256 else 1024
    cfg = parse_config(
        {
            "protocol": "quasistatic",
            "system": {"n_particles": base},
            "grid": {"seeds": [1], "delta_phi": [1e-3]},
            "quasistatic": {"start": "bisection", "finish": "fire"},  # as the tables were made
        }
    )
    spec = expand_grid(cfg)[0]
    res = run_scene(spec)
    pos, diam, L = res.final_positions, res.diameters, res.box_length
    tiles = int(round(np.sqrt(n / base)))
    if tiles > 1:
        shifts = np.array([(i, j) for i in range(tiles) for j in range(tiles)], float) * L
        pos = (pos[None, :, :] + shifts[:, None, :]).reshape(-1, 2)
        diam, L = np.tile(diam, tiles * tiles), L * tiles
    return pos, diam, L, spec.k_n


def dense_moduli(net) -> dict:
    """The same C by dense linear algebra (numpy pinv of the dense Hessian)."""
    from jamsweep.sim.mechanics.response import affine_terms, contact_blocks, hessian

    blocks = contact_blocks(net)
    h = hessian(net, blocks).toarray()
    a, xi = affine_terms(net, blocks)
    m = (a - xi.T @ np.linalg.pinv(h, hermitian=True) @ xi) / net.volume
    return dict(bulk_modulus=(m[0, 0] + m[1, 1] + 2 * m[0, 1]) / 4)


def timed(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def jax_moduli(python: str, pos, diam, L, k) -> tuple[float, float, float]:
    """(seconds, B, G) of JAX MD on this state, in a subprocess of `python`."""
    import subprocess
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "state.npz"
        np.savez(path, pos=pos, diam=diam, L=L, k=k)
        script = Path(__file__).with_name("mechanics_jax.py")
        out = subprocess.run(
            [python, str(script), str(path)], capture_output=True, text=True, check=True
        )
    seconds, b, g = (float(v) for v in out.stdout.split()[:3])
    return seconds, b, g


def measure(n: int, repeats: int, jax_python: str | None = None) -> str:
    """One table row for N."""
    from scipy.sparse.linalg import splu

    from jamsweep.sim.mechanics.modes import spectrum
    from jamsweep.sim.mechanics.network import contact_network
    from jamsweep.sim.mechanics.response import dynamical_matrix, elastic_constants, hessian

    pos, diam, L, k = state(n)
    t_mod, c = timed(lambda: elastic_constants(contact_network(pos, diam, L, k)), repeats)
    net = contact_network(pos, diam, L, k)
    d = dynamical_matrix(net)
    t_spec, s = timed(lambda: spectrum(d, k), repeats if n <= 4096 else 1)
    lu = splu(hessian(net)[2:, 2:].tocsc())
    factor_mb = (lu.L.nnz + lu.U.nnz) * 12 / 1e6  # values and row indices
    dense, diff = f"{'-':>13}", f"{'-':>15}"
    if n <= 1024:
        t_dense, dm = timed(lambda: dense_moduli(net), max(1, repeats // 2))
        dense = f"{t_dense:13.3f}"
        diff = f"{abs(c['bulk_modulus'] - dm['bulk_modulus']) / c['bulk_modulus']:15.1e}"
    kind = "all" if s.complete else "lowest"
    jax = f"{'-':>7} {'-':>9} {'-':>9}"
    if jax_python and n <= 1024:
        t_jax, b, g = jax_moduli(jax_python, pos, diam, L, k)
        db = abs(b - c["bulk_modulus"]) / c["bulk_modulus"]
        dg = abs(g - c["shear_modulus"]) / abs(c["shear_modulus"])
        jax = f"{t_jax:7.2f} {db:9.1e} {dg:9.1e}"
    return (
        f"{n:6d} {net.n:6d} {t_mod:9.3f} {t_spec:10.3f} {kind:>7} {factor_mb:9.1f} {dense} "
        f"{c['bulk_modulus'] / k:8.4f} {c['shear_modulus'] / k:9.5f} {diff} {jax}"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 1024, 4096, 16384])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--jax", metavar="PYTHON", help="a Python with jax and jax-md")
    args = ap.parse_args()
    print(
        f"{'N':>6} {'N_nr':>6} {'moduli s':>9} {'spectrum s':>10} {'kind':>7} {'factor MB':>9} "
        f"{'dense numpy s':>13} {'B/k_n':>8} {'G/k_n':>9} {'|B - B_dense|/B':>15} "
        f"{'JAX MD s':>7} {'dB/B JAX':>9} {'dG/G JAX':>9}"
    )
    for n in args.sizes:
        print(measure(n, args.repeats, args.jax), flush=True)


if __name__ == "__main__":
    main()
