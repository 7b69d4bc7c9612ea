"""Atomic file writes: a temporary name in the target directory, fsync, rename.

A file with its final name is therefore always whole, also after a crash of the node; the
temporary gets the permissions the umask gives a normal file (mkstemp's are 0600, which would
hide results from the rest of a group sharing a campaign directory).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _temporary(final: Path) -> Path:
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.fchmod(fd, 0o666 & ~_umask())
    os.close(fd)
    return Path(tmp)


def _sync_file(path: Path) -> None:
    with open(path, "rb+") as fh:
        os.fsync(fh.fileno())


def _sync_directory(directory: Path) -> None:
    dir_fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


@contextmanager
def atomic_path(final: Path) -> Iterator[Path]:
    """Yields a temporary path next to `final`; on success it is fsynced and renamed to it."""
    final = Path(final)
    tmp = _temporary(final)
    try:
        yield tmp
        _sync_file(tmp)
        os.replace(tmp, final)
        _sync_directory(final.parent)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes_atomic(path: Path, data: bytes | memoryview) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)


def write_text_atomic(path: Path, text: str) -> None:
    write_bytes_atomic(path, text.encode())


def write_files_atomic(files: Mapping[Path, bytes], stale: Iterable[Path] = ()) -> None:
    """Replace several files together: every temporary is written and fsynced before the first
    rename, so a failed write (a full disk) leaves all the old files, not a mix of old and new.
    Then the `stale` files (an earlier set's that this one does not have) are removed. Only a
    kill between the renames, a few system calls, can leave a mix."""
    staged: list[tuple[Path, Path]] = []
    try:
        for final, data in files.items():
            staged.append((_temporary(Path(final)), Path(final)))
            with open(staged[-1][0], "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
    except BaseException:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        raise
    try:
        for tmp, final in staged:
            os.replace(tmp, final)
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
    written = {final for _, final in staged}
    for path in stale:
        if Path(path) not in written:
            Path(path).unlink(missing_ok=True)
    for directory in {final.parent for _, final in staged}:
        _sync_directory(directory)


def remove_stale_temporaries(directory: Path, name: str) -> None:
    """Delete `.<name>.*.tmp` left by a process killed while writing `name`."""
    for tmp in Path(directory).glob(f".{name}.*.tmp"):
        tmp.unlink(missing_ok=True)
