"""Small file helpers shared by the stages: capped reads, atomic writes and content hashes."""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import InputError, OutputError


def check_readable(
    path: str | os.PathLike,
    what: str,
    error: type[InputError] = InputError,
    missing: str = "file not found",
) -> Path:
    """``path``, if it is a regular file; else ``error`` naming it (``missing`` where there is
    none, a directory or anything else, a FIFO or a device, as not ``what``, "a MIDI file"). No
    byte is read: a FIFO is refused before an open could wait for a writer."""
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise error(p, missing) from None
    except OSError as exc:
        raise error(p, f"cannot read: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(p, f"is a directory, expected {what}")
    if not stat.S_ISREG(st.st_mode):
        raise error(p, f"is not a regular file, expected {what}")
    return p


def read_capped(
    path: str | os.PathLike,
    limit: int,
    what: str,
    error: type[InputError] = InputError,
) -> bytes:
    """The bytes of the regular file ``path``, refused with ``error`` (naming the file) when it
    is missing, a directory, not a regular file, unreadable, or larger than ``limit`` bytes
    (checked before reading, and again on the bytes read, so a file that grows meanwhile is
    refused too). ``what`` names the expected kind in messages ("a MIDI file")."""
    p = check_readable(path, what, error)
    try:
        if p.stat().st_size > limit:
            raise error(p, f"file is larger than {_size(limit)}; expected {what}")
        with open(p, "rb") as f:
            data = f.read(limit + 1)
    except FileNotFoundError:
        raise error(p, "file not found") from None
    except IsADirectoryError:
        raise error(p, f"is a directory, expected {what}") from None
    except OSError as exc:
        raise error(p, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise error(p, f"file is larger than {_size(limit)}; expected {what}")
    return data


def _size(n: int) -> str:
    return f"{n // 2**20} MB" if n >= 2**20 else f"{n // 1024} KiB"


def check_writable(path: str | os.PathLike, *inputs: str | os.PathLike | None) -> Path:
    """Fail early, with :class:`OutputError`, if ``path`` cannot or must not be written.

    Only regular files are written: a directory, a device (``/dev/null``), a FIFO or a socket is
    refused, never replaced. A symbolic link is written through to its target (the link stays).
    An output that is one of the command's ``inputs`` (``dance s.mid -o s.mid``) is refused.
    Returns the path that will really be written (the link's target, where it is one).
    """
    p = Path(path)
    if str(path) == "" or p.name in ("", ".", ".."):
        raise OutputError(p, "is not a file name")
    target = Path(os.path.realpath(p)) if p.is_symlink() else p
    parent = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise OutputError(p, "is a directory, expected a file name")
    if target.exists() or p.is_symlink():
        try:
            st = target.stat()
        except OSError:
            st = None  # a dangling link: its target will be created
        if st is not None and not stat.S_ISREG(st.st_mode):
            kind = (
                "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a FIFO"
                if stat.S_ISFIFO(st.st_mode)
                else "a socket"
                if stat.S_ISSOCK(st.st_mode)
                else "not a regular file"
            )
            raise OutputError(p, f"is {kind}; melomotion writes regular files only")
    for inp in inputs:
        if inp is None:
            continue
        try:
            same = Path(inp).exists() and target.exists() and os.path.samefile(inp, target)
        except OSError:
            same = False
        if same:
            raise OutputError(p, f"is the input {str(inp)!r}; choose another output name")
    if parent.exists() and not parent.is_dir():
        raise OutputError(p, f"{str(parent)!r} is not a directory")
    if not parent.is_dir():
        raise OutputError(p, f"directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(p, f"directory {str(parent)!r} is not writable")
    if target.exists() and not os.access(target, os.W_OK):
        raise OutputError(p, "file exists and is not writable")
    return target


def atomic_write(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """Write a file so that it either appears complete or not at all.

    ``write`` is called with a temporary path in the same directory; on success the file is
    flushed to disk (fsync), renamed over ``path`` (through a symbolic link, to its target) and
    the directory entry synced; on any exception it is removed and the exception propagates.
    Returns ``path`` as given.
    """
    p = Path(path)
    target = check_writable(path)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or "."
        )
    except OSError as exc:
        raise OutputError(p, f"cannot write here: {exc.strerror or exc}") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        write(tmp_path)
        os.chmod(tmp_path, _default_mode(target))
        with open(tmp_path, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp_path, target)
        _fsync_dir(target.parent)
    except OSError as exc:
        tmp_path.unlink(missing_ok=True)
        raise OutputError(p, exc.strerror or str(exc)) from exc
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return p


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory or ".", os.O_RDONLY)
    except OSError:  # pragma: no cover - a platform without directory handles
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse; the rename is done
        pass
    finally:
        os.close(fd)


def _default_mode(p: Path) -> int:
    """The mode a plain ``open(p, "w")`` would give: keep an existing file's, else 0o666 - umask."""
    try:
        return p.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def sha256_file(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
