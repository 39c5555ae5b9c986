"""Writing output files so that a failure or an interruption leaves nothing behind."""

from __future__ import annotations

import os
import secrets
from pathlib import Path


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
