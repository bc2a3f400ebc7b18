"""Output files: checked before a run starts, written atomically after it.

Every file the toolkit writes goes to a temporary file in the same folder
first and is renamed over the target when complete, so a failed or
interrupted write never leaves half a file.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from .exceptions import InvalidParameter


def _writable_dir(folder: Path, what: str) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise InvalidParameter(
            f"cannot write {what}: {folder} exists and is not a folder"
        ) from None
    except OSError as err:
        raise InvalidParameter(
            f"cannot write {what}: cannot create folder {folder} ({err.strerror})"
        ) from None
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-test-"):
            pass
    except OSError as err:
        raise InvalidParameter(
            f"cannot write {what}: folder {folder} is not writable ({err.strerror})"
        ) from None


def check_output_file(path: Path | str, what: str = "output") -> Path:
    """Check, before any work, that ``path`` can be written as a regular file.

    Creates missing parent folders.

    Raises:
        InvalidParameter: one line naming the path and the reason.
    """
    text = str(path)
    if not text.strip():
        raise InvalidParameter(f"{what} path is empty; give a file name")
    path = Path(path)
    if path.is_dir():
        raise InvalidParameter(f"cannot write {what}: {path} is a folder, give a file")
    if path.exists() and not path.is_file():
        raise InvalidParameter(
            f"cannot write {what}: {path} exists and is not a regular file"
        )
    _writable_dir(path.parent if str(path.parent) else Path("."), f"{what} {path}")
    return path


def check_output_dir(path: Path | str, what: str = "output folder") -> Path:
    """Check (and create) a folder that files will be written into.

    Raises:
        InvalidParameter: one line naming the path and the reason.
    """
    if not str(path).strip():
        raise InvalidParameter(f"{what} path is empty; give a folder name")
    path = Path(path)
    _writable_dir(path, f"{what} {path}")
    return path


def _umask() -> int:
    """The process's umask, read from /proc (022 where it cannot be read)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    return 0o022


@contextlib.contextmanager
def atomic_open(path: Path | str, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file beside ``path``; rename it over ``path`` on success.

    On any error the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        handle = os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8")
    except BaseException:
        os.close(fd)
        os.unlink(tmp)
        raise
    try:
        with handle:
            os.fchmod(handle.fileno(), 0o666 & ~_umask())  # mkstemp makes 0600
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path: Path | str, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)
    return Path(path)
