"""Save a reduced decades campaign into docs/reproduction: what the decades and
mechanics tables are checked against (tests/test_readme.py).

    jamsweep run campaigns/decades.yaml -j 2 && jamsweep mechanics results/decades -j 2
    jamsweep reduce results/decades --figures
    python benchmarks/save_decades.py [results/decades]

Writes docs/reproduction/decades-fits.json (fits.json without its mechanics),
docs/reproduction/mechanics-fits.json (its mechanics), docs/reproduction/decades/summary.md and
docs/reproduction/mechanics/summary.md (what reduce prints of each), and copies the scaling,
collapse and mechanics figures beside them.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from jamsweep.analysis.results import load_fits
from jamsweep.analysis.summary import mechanics_lines, summary
from jamsweep.files import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "reproduction"
FIGURES = {
    "fig04_scalings.png": DOCS / "decades",
    "decades_collapse.png": DOCS / "decades",
    "mech01_dos.png": DOCS / "mechanics",
    "mech02_moduli.png": DOCS / "mechanics",
    "mech03_collapse.png": DOCS / "mechanics",
}


def main() -> None:
    directory = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "results" / "decades")
    fits = load_fits(directory / "tables" / "fits.json")
    mechanics = fits.mechanics
    if mechanics is None or not mechanics.n_with:
        sys.exit(f"{directory}: no mechanics in its fits (run `jamsweep mechanics` and reduce)")
    without = json.loads(fits.to_json())
    without.pop("mechanics", None)
    write_text_atomic(DOCS / "decades-fits.json", json.dumps(without, indent=1) + "\n")
    write_text_atomic(DOCS / "mechanics-fits.json", mechanics.to_json() + "\n")
    write_text_atomic(DOCS / "decades" / "summary.md", summary(without) + "\n")
    write_text_atomic(
        DOCS / "mechanics" / "summary.md", "\n".join(mechanics_lines(mechanics)) + "\n"
    )
    for name, where in FIGURES.items():
        shutil.copyfile(directory / "figures" / name, where / name)
    print(f"saved {directory} into {DOCS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
