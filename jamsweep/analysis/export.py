"""One frame of a run file as a packing for viewers: GSD (HOOMD-blue, OVITO) or extended XYZ
(OVITO, ASE).

A frame is the final state, the state at t = 0, or a stored snapshot (numbered, `growth_end`,
`jamming_point`), with the box, diameters and masses that belong to it. Its contacts are the
overlapping pairs, with the spring force k_n delta (the dashpot part, which needs relative
velocities, is left out: it vanishes in a static state). Positions are shifted by -L/2 into the
centred box [-L/2, L/2) that HOOMD and OVITO use.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jamsweep.campaign.store import StoreError, read_run
from jamsweep.files import atomic_path, write_bytes_atomic
from jamsweep.sim.kernel.integrate import growth_scale
from jamsweep.sim.observables import find_contacts
from jamsweep.sim.units import box_length

FORMATS = {"gsd": ".gsd", "extxyz": ".xyz"}
TYPES = ("L", "S")  # typeid 0: large (sigma = 1), 1: small (sigma = 1/rho)


class ExportError(ValueError):
    """A run file or frame that cannot be exported; the message names it."""


@dataclass
class Frame:
    run_id: str
    name: str
    time: float
    step: int
    box_length: float
    positions: np.ndarray  # (N, 2), wrapped into [0, L)
    velocities: np.ndarray  # (N, 2)
    diameters: np.ndarray  # (N,)
    masses: np.ndarray  # (N,)
    typeid: np.ndarray  # (N,) 0 = L, 1 = S
    bonds: np.ndarray  # (C, 2) contacting particle ids, i < j
    bond_forces: np.ndarray  # (C,) k_n delta
    net_forces: np.ndarray  # (N, 2) sum of the contact spring forces on each particle
    contacts: np.ndarray  # (N,) contacts per particle
    phi: float


def read_frame(path: Path, frame: str = "final", snapshot: str | None = None) -> Frame:
    """The frame `frame` ('final', 'initial' or 'snapshot', then `snapshot` = its number or
    name) of the run file `path`."""
    path = Path(path)
    if frame not in ("final", "initial", "snapshot"):
        raise ExportError(f"unknown frame {frame!r}: final, initial or snapshot")
    if not path.is_file():
        raise ExportError(f"{path}: no such run file")
    try:
        run = read_run(path)
    except (StoreError, OSError) as err:
        raise ExportError(str(err)) from None
    a = run["attrs"]
    if frame == "initial":
        name, group = "initial", "initial"
        time, step = 0.0, 0
        diameters = run["initial/diameters"] * _placement_scale(a)
        velocities = np.zeros_like(run["initial/positions"])  # every run starts at rest
    elif a["status"] != "complete":
        raise ExportError(
            f"{path}: the run failed ({a['stop_reason']}: {a['message']}); only its initial "
            "frame can be exported (--frame initial)"
        )
    elif frame == "final":
        name, group = "final", "final"
        time, step = float("nan"), int(a["steps"])
        diameters = run["final/diameters"]
        velocities = run["final/velocities"]
    else:
        stored = sorted(
            {k.split("/")[1] for k in run if k.startswith("snapshots/") and k.endswith("positions")}
        )
        if snapshot not in stored:
            raise ExportError(
                f"{path}: no snapshot {snapshot!r}; it holds: {', '.join(stored) or 'none'}"
            )
        name, group = f"snapshot {snapshot}", f"snapshots/{snapshot}"
        attrs = run.get(f"{group}@attrs", {})
        time = float(attrs.get("time", float("nan")))
        step = int(round(time / a["dt"])) if np.isfinite(time) else 0
        scale = growth_scale(
            step, a["steps_growth"], a["growth_rate"], a["initial_fraction"], a["dt"]
        )
        if snapshot in ("growth_end", "jamming_point"):
            scale = 1.0  # both are taken at full size
        diameters = run["final/diameters"] * scale
        velocities = run.get(f"{group}/velocities", np.zeros_like(run[f"{group}/positions"]))
    positions = run[f"{group}/positions"]
    if not np.isfinite(positions).all():
        raise ExportError(f"{path}: frame {name} has no positions (NaN)")
    box = _box_length(run, group)
    wrapped = np.mod(positions, box)
    wrapped[wrapped >= box] -= box  # np.mod(-1e-17, L) rounds to L
    full = run["final/diameters"]
    typeid = np.where(full >= full.max() * (1 - 1e-12), 0, 1).astype(np.uint32)
    bonds, bond_forces, net, counts = _contact_forces(wrapped, diameters, box, float(a["k_n"]))
    return Frame(
        run_id=a["run_id"],
        name=name,
        time=time,
        step=step,
        box_length=box,
        positions=wrapped,
        velocities=velocities,
        diameters=diameters,
        masses=full**2,  # m_i = sigma_i(t_0)^2 in m_u, fixed while the disks grow
        typeid=typeid,
        bonds=bonds,
        bond_forces=bond_forces,
        net_forces=net,
        contacts=counts,
        phi=float(np.pi * np.sum(diameters**2) / 4 / box**2),
    )


def _placement_scale(a: dict) -> float:
    """Initial positions off a growth path to phi_end are the path's placement scaled into the
    run's (or, for a quasistatic state, the start's) box by L / L(phi_end); the disks' sigma(0)
    scale with them, so the frame is the placement itself, overlap-free, at f^2 phi_end."""
    if a.get("protocol") == "shared-growth":
        box, phi_end = a["box_length"], a["shared_phi_end"]
    elif a.get("protocol") == "quasistatic":  # a growth start grew to its own phi
        q = json.loads(a["spec_json"])["quasistatic"]
        grown = q.get("start", "bisection") == "growth"
        box, phi_end = a["start_box_length"], a["start_phi"] if grown else q["start_hi"]
    else:
        return 1.0
    return float(box / box_length(int(a["n_particles"]), float(phi_end), float(a["rho"])))


def _box_length(run: dict, group: str) -> float:
    """A quasistatic state's start packing and its path (growth_end, initial) live in the start
    box, its jamming point in its own; every other frame in the run's box."""
    a = run["attrs"]
    attrs = run.get(f"{group}@attrs", {})
    if "box_length" in attrs:
        return float(attrs["box_length"])
    if "start_box_length" in a and group in ("initial", "snapshots/growth_end"):
        return float(a["start_box_length"])
    return float(a["box_length"])


def _contact_forces(positions, diameters, box, k_n):
    """Contact pairs, their spring forces k_n delta, the net force and contact count per disk."""
    c = find_contacts(positions, diameters, box)
    n = len(diameters)
    keep = c.i != c.j  # a disk touching its own image needs a box below two diameters
    i, j, delta = c.i[keep], c.j[keep], c.overlap[keep]
    d = positions[i] - positions[j]
    d -= box * np.round(d / box)  # minimum image: the box is many diameters wide
    normal = d / np.linalg.norm(d, axis=1)[:, None]
    force = k_n * delta
    net = np.zeros((n, 2))
    np.add.at(net, i, force[:, None] * normal)
    np.add.at(net, j, -force[:, None] * normal)
    counts = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    return np.stack([i, j], axis=1), force, net, counts


def write_gsd(frame: Frame, out: Path) -> None:
    """One HOOMD-schema frame: a 2D box, z = 0, types L/S, the contacts as bonds of type
    'contact', and per-particle net force and contact count, per-bond force as log chunks."""
    import gsd.hoomd

    n = len(frame.diameters)
    f = gsd.hoomd.Frame()
    f.configuration.step = frame.step
    f.configuration.dimensions = 2
    f.configuration.box = [frame.box_length, frame.box_length, 0.0, 0.0, 0.0, 0.0]
    f.particles.N = n
    f.particles.types = list(TYPES)
    f.particles.typeid = frame.typeid
    half = np.float32(frame.box_length / 2)
    centred = _in_3d(frame.positions - frame.box_length / 2).astype(np.float32)
    centred[:, :2] = np.minimum(centred[:, :2], np.nextafter(half, np.float32(0)))  # [-L/2, L/2)
    f.particles.position = centred
    f.particles.velocity = _in_3d(frame.velocities)
    f.particles.diameter = frame.diameters
    f.particles.mass = frame.masses
    f.bonds.N = len(frame.bonds)
    f.bonds.types = ["contact"]
    f.bonds.typeid = np.zeros(len(frame.bonds), np.uint32)
    f.bonds.group = frame.bonds.astype(np.uint32)
    f.log["particles/net_force"] = _in_3d(frame.net_forces)
    f.log["particles/contacts"] = frame.contacts.astype(np.int32)
    f.log["bonds/force"] = frame.bond_forces
    f.log["jamsweep/phi"] = np.array([frame.phi])
    with atomic_path(out) as tmp, gsd.hoomd.open(str(tmp), "w") as traj:
        traj.append(f)


def extxyz_text(frame: Frame) -> str:
    """Extended XYZ: type (L/S), pos, velo, diameter, radius (OVITO's display size), mass,
    force (net contact force) and contacts per disk. The types are a `type` column, which OVITO
    reads as particle types, not `species`, which ASE requires to be chemical elements. The
    cell's third vector is a unit z, not periodic, because OVITO rejects a zero one."""
    box = frame.box_length
    header = (
        f'Lattice="{box!r} 0.0 0.0 0.0 {box!r} 0.0 0.0 0.0 1.0" '
        "Properties=type:S:1:pos:R:3:velo:R:3:diameter:R:1:radius:R:1:mass:R:1:"
        'force:R:3:contacts:I:1 pbc="T T F" '
        f'run_id={frame.run_id} frame="{frame.name}" phi={frame.phi!r} step={frame.step}'
    )
    out = io.StringIO()
    out.write(f"{len(frame.diameters)}\n{header}\n")
    zeros = np.zeros(len(frame.diameters))
    cols = [
        frame.positions[:, 0],
        frame.positions[:, 1],
        zeros,
        frame.velocities[:, 0],
        frame.velocities[:, 1],
        zeros,
        frame.diameters,
        frame.diameters / 2,
        frame.masses,
        frame.net_forces[:, 0],
        frame.net_forces[:, 1],
        zeros,
    ]
    table = np.column_stack(cols)
    for t, row, z in zip(frame.typeid, table, frame.contacts, strict=True):
        out.write(TYPES[t] + " " + " ".join(repr(float(v)) for v in row) + f" {z}\n")
    return out.getvalue()


def export(path: Path, out: Path | None, fmt: str, frame: str, snapshot: str | None) -> Path:
    """Write the frame of run file `path` to `out` (default: <run_id>-<frame><ext> here)."""
    if fmt not in FORMATS:
        raise ExportError(f"unknown format {fmt!r}: {' or '.join(FORMATS)}")
    fr = read_frame(path, frame, snapshot)
    if out is None:
        tag = fr.name.replace(" ", "-")
        out = Path(f"{fr.run_id}-{tag}{FORMATS[fmt]}")
    out = Path(out)
    if out.is_dir():
        raise ExportError(f"{out}: is a directory; give a file name")
    if fmt == "gsd":
        write_gsd(fr, out)
    else:
        write_bytes_atomic(out, extxyz_text(fr).encode())
    return out


def _in_3d(xy: np.ndarray) -> np.ndarray:
    return np.column_stack([xy, np.zeros(len(xy))])
