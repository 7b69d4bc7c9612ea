"""Save a reduced finite-size campaign into docs/reproduction: what the finite-size page's collapse
tables are checked against (tests/test_readme.py).

    jamsweep run campaigns/finite-size.yaml -j 2 && jamsweep mechanics results/finite-size -j 2
    jamsweep reduce results/finite-size --figures
    python benchmarks/save_finite_size.py [results/finite-size]

Writes docs/reproduction/finite-size-fits.json (its fits.json), and
docs/reproduction/decades/collapse-N.md: what `jamsweep reduce` prints of the collapse over N
(N dZ and, with mechanics, G N and the unstable fraction against p N^2 / k_n) and of the fits
per N; copies the two collapse figures beside it (collapse-N.png, mechanics-N.png).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from jamsweep.analysis.results import load_fits
from jamsweep.analysis.summary import collapse_lines, mechanics_over_n_lines, per_n_lines
from jamsweep.files import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "reproduction"
FIGURES = {"decades_collapse.png": "collapse-N.png", "mech03_collapse.png": "mechanics-N.png"}


def main() -> None:
    directory = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "results" / "finite-size")
    fits = load_fits(directory / "tables" / "fits.json")
    write_text_atomic(DOCS / "finite-size-fits.json", fits.to_json() + "\n")
    c = fits.counts
    lines = [
        f"`jamsweep reduce {directory.name}` of `campaigns/finite-size.yaml` (ρ = 1.4): "
        f"{c.complete} states, {c.failed} failed, {c.left_out} left out"
        + (f" ({'; '.join(fits.selection.left_out)})" if c.left_out else "")
        + ". Saved by `python benchmarks/save_finite_size.py`.",
        *collapse_lines(fits.collapse),
        *mechanics_over_n_lines(fits.mechanics),
        *per_n_lines(fits.per_n or {}),
    ]
    lines += ["", "cost on this machine (core-minutes, from the run files' wall times):"]
    lines += cost_lines(directory)
    write_text_atomic(DOCS / "decades" / "collapse-N.md", "\n".join(lines) + "\n")
    for name, saved in FIGURES.items():
        if (directory / "figures" / name).exists():
            shutil.copyfile(directory / "figures" / name, DOCS / "decades" / saved)
    print(f"saved {directory} into {DOCS.relative_to(ROOT)}")


def cost_lines(directory: Path) -> list[str]:
    """Per N: chains, states, and the core-minutes of the origins (one per chain) and of the
    states, from each state's wall_seconds and its chain's origin_seconds."""
    import h5py

    from jamsweep.analysis.markdown import table
    from jamsweep.campaign.store import RUNS

    per_n: dict[int, dict] = {}
    for path in sorted((directory / RUNS).glob("*.h5")):
        with h5py.File(path, "r") as f:
            a = f.attrs
            if a.get("status") != "complete":
                continue
            d = per_n.setdefault(int(a["n_particles"]), {"origins": {}, "states": 0, "s": 0.0})
            d["origins"][int(a["seed"])] = float(a["origin_seconds"])
            d["states"] += 1
            d["s"] += float(a["wall_seconds"])
    rows, total = [], 0.0
    for n, d in sorted(per_n.items()):
        origin = sum(d["origins"].values())
        total += origin + d["s"]
        rows.append(
            [str(n), str(len(d["origins"])), str(d["states"]), f"{origin / 60:.1f}",
             f"{d['s'] / 60:.1f}", f"{(origin + d['s']) / 60:.1f}"]
        )  # fmt: skip
    rows.append(["all", "", "", "", "", f"{total / 60:.1f}"])
    return table(["N", "chains", "states", "origins", "states", "total"], rows)


if __name__ == "__main__":
    main()
