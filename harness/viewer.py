"""``harness view``: open a recording in the viewer that ships in rerun-sdk.

The native viewer needs a display. ``--web`` serves the web viewer and the recording on
127.0.0.1 only (rerun's own default bind address is 0.0.0.0, every interface); the data
(gRPC) port is the one after the HTTP port.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from harness.errors import OptionError, ViewerError

BIND_ADDRESS = "127.0.0.1"


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_command(recording: Path, *, web: bool, port: int) -> list[str]:
    """The rerun CLI invocation for ``recording``."""
    command = [sys.executable, "-m", "rerun", str(recording)]
    if web:
        command += [
            "--serve-web",
            "--bind", BIND_ADDRESS,
            "--web-viewer-port", str(port),
            "--port", str(port + 1),
        ]
    return command


def view(recording: Path, *, web: bool, port: int) -> int:
    """Run the viewer until it exits or the user presses Ctrl-C; returns its exit status."""
    if not 1024 <= port <= 65534:
        raise OptionError(f"--port must be in [1024, 65534] (the data port is port + 1), got {port}")
    from harness.recording import read_recording

    read_recording(recording)  # refuse an unreadable file before starting anything
    if not web and not has_display():
        raise ViewerError("no display available (DISPLAY and WAYLAND_DISPLAY are unset); use harness view --web")
    process = subprocess.Popen(viewer_command(recording, web=web, port=port))
    if web:
        print(f"web viewer: http://{BIND_ADDRESS}:{port}  (data on {BIND_ADDRESS}:{port + 1}); Ctrl-C stops it")
    try:
        return process.wait()
    except KeyboardInterrupt:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        return 0
