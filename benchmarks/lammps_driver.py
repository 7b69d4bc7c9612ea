"""Run the jamsweep DEM protocol in LAMMPS, for side-by-side speed benchmarks with our kernel.

The model (2D, reduced units): disks in a periodic box [0, L)^2, masses m_i = sigma_i**2 at all
times (areal density 4/pi), linear spring-dashpot normal force F = k_n delta - eta_n v_n with no
mass factor, no friction, no rotation, no gravity, velocity Verlet from the given state. Growth:
sigma_i(t) = f0 sigma_i,final (1 + g_r t), capped at sigma_i,final, for `n_growth` steps, then
`n_relax` steps at the final diameters.

Its LAMMPS form: `atom_style sphere 1` (dynamic radii), `pair_style granular` with
`hooke k_n eta_n damping velocity tangential linear_nohistory 0 0 cutoff d_ij` (explicit cutoff at
the final contact distance, since the default one is sized from the initial radii),
`set density/disc` and `fix adapt ... atom diameter/disc ... scale yes` (plain `diameter` scales
masses as d^3 even in 2D), `fix nve` + `fix enforce2d`. fix adapt sets the diameters in pre_force,
so the forces of step n use sigma(n dt), and from step n_growth on exactly sigma_final: it rescales
radii multiplicatively, so the diameters and masses are then `set` to their exact final values
(one atom type per distinct final diameter). The relaxation continues the same Verlet loop
(`run ... pre no`), so the two phases together are one uninterrupted trajectory.

LAMMPS runs as the wheel's own `lmp` executable in a subprocess (1 MPI rank as an MPICH singleton,
OMP_NUM_THREADS=1): the wheel's binary needs `libmpi.so.12` from the `mpich` wheel, which is only
found through LD_LIBRARY_PATH, read by the loader at process start. The times reported are
LAMMPS's own "Loop time" of each run, which excludes start-up, input reading and setup. fix adapt
stays active (as a no-op) during the relaxation and costs ~2% of its loop time.
"""

from __future__ import annotations

import functools
import importlib.metadata
import importlib.util
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

AREAL_DENSITY = 4.0 / math.pi  # mass = (4/pi) * area = sigma**2
MAX_TYPES = 64  # one LAMMPS atom type per distinct final diameter
_LOOP_RE = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps", re.M)
_VERSION_RE = re.compile(r"^LAMMPS \((.+)\)\s*$", re.M)


@functools.lru_cache(maxsize=1)
def _lammps_paths() -> tuple[Path, Path | None] | None:
    """(lmp executable of the lammps wheel, directory holding libmpi.so.12 or None), or None."""
    spec = importlib.util.find_spec("lammps")  # locates the package without loading liblammps
    if spec is None or not spec.submodule_search_locations:
        return None
    exe = Path(next(iter(spec.submodule_search_locations))) / "lmp"
    libdirs = []
    try:  # the mpich wheel's own file list, as lammps/executable.py does it
        libdirs += [
            Path(str(f.locate())).resolve().parent
            for f in importlib.metadata.files("mpich") or []
            if f.name.startswith("libmpi.so")
        ]
    except importlib.metadata.PackageNotFoundError:
        pass
    libdirs.append(Path(sys.prefix) / "lib")  # where the mpich wheel puts it in a venv
    libdir = next((d for d in libdirs if (d / "libmpi.so.12").exists()), None)
    return (exe, libdir) if exe.is_file() else None


def _env(libdir: Path | None) -> dict[str, str]:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    old = env.get("LD_LIBRARY_PATH")
    if libdir is not None:
        env["LD_LIBRARY_PATH"] = f"{libdir}:{old}" if old else str(libdir)
    return env


@functools.lru_cache(maxsize=1)
def lammps_available() -> bool:
    """True if the lammps wheel's executable is there and starts (it runs `lmp -h` once)."""
    paths = _lammps_paths()
    if paths is None:
        return False
    exe, libdir = paths
    try:
        out = subprocess.run(
            [str(exe), "-h"],
            env=_env(libdir),
            capture_output=True,
            text=True,
            timeout=60,
            stdin=subprocess.DEVNULL,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return out.returncode == 0 and "GRANULAR" in out.stdout


def _f(v: float) -> str:
    return repr(float(v))  # shortest string that reads back to the same double


def _write_data(path: Path, x, y, d0, types, box_length, vx, vy) -> None:
    n = len(x)
    lo_hi = f"0.0 {_f(box_length)}"
    header = (
        f"LAMMPS data file (jamsweep lammps_driver)\n\n{n} atoms\n{int(types.max())} atom types\n\n"
        f"{lo_hi} xlo xhi\n{lo_hi} ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n"
    )
    lines = [header]
    lines += [
        f"{i + 1} {types[i]} {_f(d0[i])} {_f(AREAL_DENSITY)} {_f(x[i])} {_f(y[i])} 0.0"
        for i in range(n)
    ]
    if vx is not None:
        lines += ["", "Velocities", ""]
        lines += [f"{i + 1} {_f(vx[i])} {_f(vy[i])} 0.0 0.0 0.0 0.0" for i in range(n)]
    path.write_text("\n".join(lines) + "\n")


def _script(kinds, k_n, eta_n, dt, growth_rate, f0, n_growth, n_relax, skin) -> str:
    s = [
        "units lj\ndimension 2\nboundary p p p\natom_style sphere 1\natom_modify map array",
        f"comm_modify vel yes\nread_data in.data\nset group all density/disc {_f(AREAL_DENSITY)}",
        "pair_style granular",
    ]
    for a, da in enumerate(kinds, 1):
        for b, db in enumerate(kinds[a - 1 :], a):
            s.append(
                f"pair_coeff {a} {b} hooke {_f(k_n)} {_f(eta_n)} damping velocity "
                f"tangential linear_nohistory 0 0 cutoff {_f(0.5 * (da + db))}"
            )
    s += [
        f"neighbor {_f(skin)} bin\nneigh_modify delay 0 every 1 check yes\ntimestep {_f(dt)}",
        "fix integrate all nve\nfix twod all enforce2d\nthermo 0",
    ]
    if n_growth > 0:  # s(step) = f0 (1 + g_r step dt), capped at 1 and exactly 1 from n_growth on
        grow = f"{_f(f0)}*(1.0+{_f(growth_rate)}*time)"  # (LAMMPS formulas have no min())
        s += [
            f"variable scale equal ternary((step<{n_growth})&&({grow}<1.0),{grow},1.0)/{_f(f0)}",
            "fix grow all adapt 1 atom diameter/disc v_scale scale yes reset no mass yes",
            f"run {n_growth}",
        ]
    for t, d in enumerate(kinds, 1):  # exact final diameters and masses
        s += [f"set type {t} diameter {_f(d)}", f"set type {t} density/disc {_f(AREAL_DENSITY)}"]
    if n_relax > 0:
        # `pre no` continues the Verlet loop: a new setup would recompute the forces with the
        # full-step velocities. fix grow stays (its scale is now constant: radius *= 1.0), since
        # an `unfix` without the setup's re-init is unsafe.
        s.append(f"run {n_relax}" + (" pre no" if n_growth > 0 else ""))
    s.append(
        "write_dump all custom final.dump id x y vx vy mass diameter "
        "modify sort id format float %.17g"
    )
    return "\n".join(s) + "\n"


def run_lammps(
    x,
    y,
    diameters_final,
    box_length,
    *,
    k_n,
    eta_n,
    dt,
    growth_rate,
    initial_fraction,
    n_growth,
    n_relax,
    workdir=None,
    vx=None,
    vy=None,
    skin=0.2,
    timeout=None,
) -> dict:
    """Run growth (`n_growth` steps) then relaxation (`n_relax` steps) in LAMMPS from x, y.

    x, y, diameters_final: arrays of shape (N,), positions in [0, box_length). The initial
    diameters are initial_fraction * diameters_final (initial_fraction = 1: no growth phase);
    vx, vy (optional) are initial velocities, default at rest. `skin`: neighbour skin in l_u
    (large diameters). Files go to `workdir` (kept) or to a temporary directory (removed).
    `timeout` (s) bounds the LAMMPS subprocess.

    Returns n_particles; wall_growth, wall_relax (LAMMPS loop seconds); steps_growth, steps_relax;
    final_x, final_y, final_vx, final_vy, final_diameters, final_masses (input order);
    final_kinetic_energy_per_particle (sum m v^2 / 2N); lammps_version; workdir (or None).
    """
    paths = _lammps_paths()
    if paths is None:
        raise RuntimeError("LAMMPS not found: pip install 'lammps[mpi]' into this environment")
    exe, libdir = paths
    x, y, d = (np.asarray(a, dtype=float).ravel() for a in (x, y, diameters_final))
    n = len(x)
    if not (len(y) == len(d) == n) or n == 0:
        raise ValueError("x, y and diameters_final must have the same non-zero length")
    if vx is not None or vy is not None:
        vx, vy = (
            np.broadcast_to(np.asarray(0.0 if v is None else v, dtype=float), (n,))
            for v in (vx, vy)
        )
    if not 0.0 < initial_fraction <= 1.0:
        raise ValueError("initial_fraction must be in (0, 1]")
    kinds, types = np.unique(d, return_inverse=True)
    if len(kinds) > MAX_TYPES:
        raise ValueError(f"{len(kinds)} distinct diameters; at most {MAX_TYPES} are supported")
    n_growth = int(n_growth) if initial_fraction < 1.0 else 0
    n_relax = int(n_relax)
    L = float(box_length)
    with tempfile.TemporaryDirectory(prefix="lmp_") as tmp:
        wd = Path(workdir) if workdir is not None else Path(tmp)
        wd.mkdir(parents=True, exist_ok=True)
        _write_data(
            wd / "in.data", np.mod(x, L), np.mod(y, L), initial_fraction * d, types + 1, L, vx, vy
        )
        script = _script(
            kinds.tolist(), k_n, eta_n, dt, growth_rate, initial_fraction, n_growth, n_relax, skin
        )
        (wd / "in.lammps").write_text(script)
        proc = subprocess.run(
            [str(exe), "-in", "in.lammps", "-log", "log.lammps", "-screen", "none", "-nocite"],
            cwd=wd,
            env=_env(libdir),
            capture_output=True,
            text=True,
            timeout=timeout,
            stdin=subprocess.DEVNULL,
        )
        log = (wd / "log.lammps").read_text() if (wd / "log.lammps").exists() else ""
        if proc.returncode != 0 or not (wd / "final.dump").exists():
            tail = "\n".join((log + proc.stdout + proc.stderr).splitlines()[-25:])
            raise RuntimeError(f"LAMMPS failed (exit {proc.returncode}) in {wd}:\n{tail}")
        dump = np.loadtxt(wd / "final.dump", skiprows=9, ndmin=2)
    loops = [(float(t), int(p), int(k)) for t, p, k in _LOOP_RE.findall(log)]
    if len(loops) != (n_growth > 0) + (n_relax > 0) or any(p != 1 for _, p, _ in loops):
        raise RuntimeError(f"unexpected LAMMPS run summary: {loops}")
    if dump.shape[0] != n or not np.array_equal(dump[:, 0], np.arange(1, n + 1)):
        raise RuntimeError("LAMMPS lost or reordered atoms")
    wall_g, _, steps_g = loops.pop(0) if n_growth > 0 else (0.0, 1, 0)
    wall_r, _, steps_r = loops.pop(0) if n_relax > 0 else (0.0, 1, 0)
    out = dict(
        zip(["x", "y", "vx", "vy", "masses", "diameters"], dump[:, 1:].T.copy(), strict=True)
    )
    ke = 0.5 * np.sum(out["masses"] * (out["vx"] ** 2 + out["vy"] ** 2)) / n
    version = _VERSION_RE.search(log)
    return {
        "n_particles": n,
        "wall_growth": wall_g,
        "wall_relax": wall_r,
        "steps_growth": steps_g,
        "steps_relax": steps_r,
        **{f"final_{k}": v for k, v in out.items()},
        "final_kinetic_energy_per_particle": float(ke),
        "lammps_version": version.group(1) if version else "unknown",
        "workdir": str(wd) if workdir is not None else None,
    }
