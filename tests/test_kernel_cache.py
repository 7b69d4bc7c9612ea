"""numba's cache cannot go stale: an edit in one kernel module recompiles the kernels of the
others that call it (jamsweep/sim/kernel/cache.py)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "jamsweep"

# One md_steps step (integrate.py) of two overlapping disks; md_steps calls
# contact.pair_forces, the callee the test edits.
ONE_STEP = """
import numpy as np
from jamsweep.sim.kernel.records import MDNumerics
from jamsweep.sim.state import State
st = State.from_arrays(np.array([[1.0, 1.0], [1.9, 1.0]]), np.ones(2), 10.0, skin=0.1)
st.advance(MDNumerics.of(1000.0, 0.0, 1e-3, 0.1), 1)
print(repr(float(st.velocities()[0, 0])))
"""


def _velocity(root: Path, jit: bool = True) -> float:
    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("NUMBA_CACHE_DIR", None)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run(
        [sys.executable, "-c", ONE_STEP],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    return float(done.stdout)


def test_editing_a_callee_in_another_module_recompiles_its_callers(tmp_path):
    """Without the package-wide stamp, the second run loads md_steps compiled with the old
    pair_forces and prints the old velocity."""
    shutil.copytree(PACKAGE, tmp_path / "jamsweep", ignore=shutil.ignore_patterns("__pycache__"))
    before = _velocity(tmp_path)  # compiles and caches every kernel it needs
    contact = tmp_path / "jamsweep" / "sim" / "kernel" / "contact.py"
    source = contact.read_text()
    assert source.count("fn = k_n * delta - eta_n * vn") == 1
    contact.write_text(source.replace("fn = k_n * delta", "fn = 2.0 * k_n * delta"))
    after = _velocity(tmp_path)
    assert (tmp_path / "jamsweep" / "sim" / "kernel" / "__pycache__").is_dir()  # cached in tree
    reference = _velocity(tmp_path, jit=False)  # the edited source run as plain Python
    assert after != before
    assert after == reference, (before, after, reference)
