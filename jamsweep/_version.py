"""Versions: of the package, and of the numbers it stores (one place: pyproject reads the first;
run files, checkpoints and chain origins record both, with the git commit when there is one).

RESULTS_VERSION changes whenever a change of code can change a stored number: run ids do not
depend on it, so it is what tells runs of different code apart. `jamsweep status` counts runs per
results version, `jamsweep reduce` refuses to mix them in one fit unless told (--allow-mixed),
checkpoints and chain origins of another results version are not resumed, and
tests/test_versions.py fails when the stored numbers of a fixed set of small runs change while
RESULTS_VERSION does not. CHANGELOG.md says what changed in each.
"""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path

__version__ = "0.5.0"
RESULTS_VERSION = 4  # 1: every file before 0.2.0 (which did not record it); CHANGELOG.md


@functools.cache
def git_commit() -> str:
    """The commit of the checkout this package runs from, '+dirty' when it has uncommitted
    changes to tracked files; '' when it is not a git checkout (an installed wheel) or git is
    missing."""
    here = Path(__file__).resolve().parent
    try:
        subprocess.run(  # the package itself is tracked (not a venv inside another checkout)
            ["git", "-C", str(here), "ls-files", "--error-unmatch", "_version.py"],
            capture_output=True,
            timeout=10,
            check=True,
        )
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no", "."],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    return head + ("+dirty" if dirty else "")


def provenance() -> dict[str, str | int]:
    """What every stored file records of the code that wrote it."""
    return dict(
        jamsweep_version=__version__, results_version=RESULTS_VERSION, git_commit=git_commit()
    )
