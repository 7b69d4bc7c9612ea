"""numba's on-disk cache, made to notice edits anywhere in this package.

numba decides whether a cached kernel is fresh from a stamp of the one file that defines it, so
a kernel whose callee in another module was edited (md_steps calling contact.pair_forces) would
keep running the old machine code. The locators installed here are numba's own (in-tree
__pycache__, NUMBA_CACHE_DIR, the user-wide directory), except that for the files of this
package the stamp is a SHA-256 of every kernel source together: any edit here recompiles every
kernel once. This must run before a kernel module is imported (the package __init__ does it),
because numba picks a function's locator when its @njit(cache=True) decorator runs.
"""

from __future__ import annotations

import hashlib
import os

from numba.core import caching

KERNEL_DIR = os.path.dirname(os.path.abspath(__file__))


def sources_hash() -> str:
    """SHA-256 over the names and bytes of this package's .py files, read now."""
    digest = hashlib.sha256()
    for name in sorted(os.listdir(KERNEL_DIR)):
        path = os.path.join(KERNEL_DIR, name)
        # the modules only: not an editor's lock or backup (.#contact.py, a dangling link)
        if name.endswith(".py") and not name.startswith(".") and os.path.isfile(path):
            digest.update(name.encode() + b"\0")
            with open(path, "rb") as fh:
                digest.update(fh.read() + b"\0")
    return digest.hexdigest()


class _PackageStamp:
    """Mixin for a numba locator: this package's files carry the stamp of all of them."""

    def get_source_stamp(self):
        return ("jamsweep-kernels", sources_hash())

    @classmethod
    def from_function(cls, py_func, py_file):
        if os.path.dirname(os.path.abspath(py_file)) != KERNEL_DIR:
            return None  # another module's function: numba's own locators take it
        return super().from_function(py_func, py_file)


def _impl_class():
    # CacheImpl since numba 0.62, _CacheImpl before
    return getattr(caching, "CacheImpl", None) or caching._CacheImpl


def install() -> None:
    """Put a package-stamped copy of each of numba's file-backed locators first (once)."""
    impl = _impl_class()
    if any(issubclass(c, _PackageStamp) for c in impl._locator_classes):
        return
    ours = [
        type(f"Kernel{c.__name__.lstrip('_')}", (_PackageStamp, c), {})
        for c in impl._locator_classes
        if issubclass(c, caching._SourceFileBackedLocatorMixin)
    ]
    impl._locator_classes = ours + list(impl._locator_classes)
