"""Compare two campaign directories run file by run file: same run ids, and every dataset and
attribute bitwise equal, except the creation time, the software versions and host, the wall time
and the output path inside the stored config. Used to show that a refactoring changed nothing:

    python benchmarks/compare_runs.py results/before results/after

Prints one line per kind of difference and exits 1 if there is any.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import h5py
import numpy as np

# provenance that differs between two invocations by design
VOLATILE = {
    "created_utc",
    "wall_seconds",
    "host",
    "python_version",
    "numpy_version",
    "numba_version",
    "h5py_version",
    "jamsweep_version",
}


def digest(value) -> str:
    data = np.ascontiguousarray(value).tobytes() if isinstance(value, np.ndarray) else repr(value)
    return hashlib.sha256(data if isinstance(data, bytes) else data.encode()).hexdigest()


def without_output(config_yaml: str) -> str:
    return "\n".join(line for line in config_yaml.splitlines() if not line.startswith("output:"))


def contents(path: Path) -> dict[str, str]:
    out = {}
    with h5py.File(path, "r") as f:

        def attrs(name, obj):
            for key, value in obj.attrs.items():
                if key in VOLATILE:
                    continue
                if key == "config_yaml":
                    value = without_output(value)
                out[f"{name}@{key}"] = digest(value)

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = digest(obj[()])
            attrs(name, obj)

        attrs("", f)
        f.visititems(visit)
    return out


def compare(a: Path, b: Path) -> dict[str, int]:
    files_a = {p.name for p in (a / "runs").glob("*.h5")}
    files_b = {p.name for p in (b / "runs").glob("*.h5")}
    diff = {"run files in one directory only": len(files_a ^ files_b)}
    for name in sorted(files_a & files_b):
        ca, cb = contents(a / "runs" / name), contents(b / "runs" / name)
        for key in set(ca) | set(cb):
            if ca.get(key) != cb.get(key):
                diff[key] = diff.get(key, 0) + 1
    diff["files compared"] = len(files_a & files_b)
    return diff


def main() -> int:
    a, b = (Path(p) for p in sys.argv[1:3])
    diff = compare(a, b)
    n = diff.pop("files compared")
    bad = {k: v for k, v in diff.items() if v}
    print(f"{n} run files compared ({a} against {b})")
    for key, count in sorted(bad.items()):
        print(f"  differs: {key} in {count} files")
    print("bitwise identical (volatile provenance excepted)" if not bad else "DIFFERENT")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
