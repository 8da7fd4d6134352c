"""A results folder on disk: atomic writes, a lock on the folder, a completion marker.

Every file of a results folder is written through :func:`atomic_write_bytes` (or
:func:`atomic_writer`): a unique temporary file in the same folder, flushed and
fsync'ed, then renamed over the target, so a reader sees the old file or the new one,
never half of one; on any error the temporary file is removed. A file-system error
becomes an :class:`OutputError` naming the path and what to do.

:func:`open_run_folder` checks ``--out`` (a folder, writable), takes an exclusive
``flock`` on ``DIR/.lock`` (a second run into the same folder is refused while the
first holds it) and removes ``DIR/COMPLETE``; :func:`mark_complete` writes
``COMPLETE`` last, listing the files and their SHA-256, so a folder without it is
partial (killed, diverged or still running).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import tempfile
from pathlib import Path

from .errors import CdmeltError, ConfigError

LOCK = ".lock"
COMPLETE = "COMPLETE"


def _file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


#: Mode of the files written (what ``open`` would give; mkstemp's own is 0600).
FILE_MODE = _file_mode()


class OutputError(CdmeltError, OSError):
    """A results file could not be written: names the path, the reason and what to do."""


def _advice(exc: OSError) -> str:
    if exc.errno == errno.ENOSPC:
        return "the disk is full; free space or choose another --out"
    if exc.errno == errno.EDQUOT:
        return "the disk quota is exceeded; free space or choose another --out"
    if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return "the folder is not writable; choose another --out"
    return "check the folder or choose another --out"


def output_error(path, exc: OSError) -> OutputError:
    """The one-line error of a failed write of ``path``."""
    reason = exc.strerror or str(exc)
    return OutputError(f"cannot write {str(path)!r}: {reason}; {_advice(exc)}")


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_writer(path, mode: str = "wb", **open_kw):
    """Context manager yielding a file object whose content replaces ``path`` on success.

    The temporary file is ``.NAME.<random>.tmp`` in the same folder; it is fsync'ed,
    renamed over ``path`` and the folder fsync'ed. On an exception inside the block
    or while writing, the temporary file is removed and ``path`` is left as it was;
    an ``OSError`` becomes :class:`OutputError`.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise output_error(path, exc) from None
    try:
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, mode, **open_kw) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, CdmeltError):
            raise output_error(path, exc) from None
        raise
    _fsync_dir(path.parent)


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_writer`)."""
    with atomic_writer(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def check_folder(path, what: str = "--out") -> Path:
    """Make sure ``path`` is (or can be made) a writable folder; one-line ConfigError if not."""
    path = Path(path)
    for parent in [path, *path.parents]:
        if parent.exists() and not parent.is_dir():
            where = "is a file" if parent == path else f"is under the file {str(parent)!r}"
            raise ConfigError(f"{what} = {str(path)!r} {where}; give a folder")
        if parent.exists():
            break
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{what} = {str(path)!r}: cannot create the folder: {exc.strerror}; "
                          f"{_advice(exc)}") from None
    try:
        fd, probe = tempfile.mkstemp(dir=path, prefix=".cdmelt-probe.")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ConfigError(f"{what} = {str(path)!r} is not writable: {exc.strerror}; {_advice(exc)}") from None
    return path


class FolderLock:
    """An exclusive, non-blocking ``flock`` on ``DIR/.lock``, held while a run writes DIR.

    The lock is released by the kernel when the process ends, however it ends, so a
    killed run never leaves the folder locked.
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.fd = None

    def acquire(self) -> "FolderLock":
        path = self.folder / LOCK
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise output_error(path, exc) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "unknown"
            finally:
                os.close(fd)
            raise ConfigError(f"--out = {str(self.folder)!r} is in use by another cdmelt run (pid {holder}); "
                              "wait for it or choose another folder") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def is_complete(folder) -> bool:
    """True when ``folder`` holds the completion marker of a finished run."""
    return (Path(folder) / COMPLETE).is_file()


def mark_incomplete(folder) -> None:
    """Remove the completion marker (first thing a run does to its folder)."""
    try:
        (Path(folder) / COMPLETE).unlink(missing_ok=True)
    except OSError as exc:
        raise output_error(Path(folder) / COMPLETE, exc) from None


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def mark_complete(folder, files=None) -> Path:
    """Write ``COMPLETE`` last: ``{"status": "complete", "files": {name: sha256}}``.

    ``files`` are names relative to ``folder`` (default: the top-level regular files
    except the lock and the marker).
    """
    folder = Path(folder)
    if files is None:
        files = sorted(p.name for p in folder.iterdir()
                       if p.is_file() and p.name not in (LOCK, COMPLETE) and not p.name.startswith("."))
    digest = {name: _sha256(folder / name) for name in files}
    return atomic_write_text(folder / COMPLETE, json.dumps({"status": "complete", "files": digest}, indent=2) + "\n")


@contextlib.contextmanager
def open_run_folder(folder, what: str = "--out"):
    """Check and lock a results folder and mark it incomplete; yields the folder.

    The completion marker is not written here: the caller writes it with
    :func:`mark_complete` once every result file is in place.
    """
    folder = check_folder(folder, what)
    with FolderLock(folder):
        mark_incomplete(folder)
        yield folder


__all__ = ["OutputError", "atomic_writer", "atomic_write_bytes", "atomic_write_text", "check_folder",
           "FolderLock", "open_run_folder", "mark_complete", "mark_incomplete", "is_complete", "COMPLETE", "LOCK"]
