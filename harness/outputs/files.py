"""Writing output files so that a failure or an interruption leaves nothing behind."""

from __future__ import annotations

import os
import secrets
import tempfile
from pathlib import Path

from harness.core.errors import OptionError


def write_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a hidden temporary file, fsync'ed, then renamed.

    On any failure or interruption (a full disk, SIGINT, SIGTERM raised as an exception)
    the temporary file is removed and ``path`` is untouched.
    """
    # Created like any new file (mode 0666 less the umask; mkstemp's would be 0600), exclusively.
    tmp = path.parent / f".{path.name}.{secrets.token_hex(8)}.partial"
    try:
        descriptor = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(descriptor, view) :]
            os.fsync(descriptor)
        finally:
            os.close(descriptor)
        os.replace(tmp, path)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        # os.write names no file: say which output could not be written.
        raise OSError(error.errno, error.strerror, str(path)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def require_writable_directory(out: str | os.PathLike[str], *, name: str = "out") -> Path:
    """``out`` as a folder that exists and can be written, or can be created; checked before
    any work, without creating anything.

    Raises `harness.core.errors.OptionError` (field "out"), its message naming ``name`` (the
    parameter, or the caller's flag), for an empty name (which would silently mean the current
    folder), a path under a file, or a folder that cannot be written.
    """
    if not os.fspath(out).strip():
        raise OptionError(f"{name} must not be empty (a folder; . for the current one), got {os.fspath(out)!r}", field="out")
    out = Path(out)
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise OptionError(f"{name} must be a folder you can write to, got {str(out)!r} ({str(existing)!r} is a file)", field="out")
    # Probe by writing: os.access says yes to root even on a read-only file system.
    try:
        with tempfile.NamedTemporaryFile(dir=existing, prefix=".harness-probe-"):
            pass
    except OSError as error:
        raise OptionError(
            f"{name} must be a folder you can write to, got {str(out)!r} ({str(existing)!r}: {error.strerror})", field="out"
        ) from None
    return out
