"""``harness view``: open a recording in the viewer that ships in rerun-sdk.

The native viewer needs a display. ``--web`` serves the web viewer (HTTP, port N) and the
recording (gRPC, port N + 1) on 127.0.0.1 only: rerun's own default bind address is
0.0.0.0, every interface.

The rerun executable is run directly, not through ``python -m rerun``: that is a Python
wrapper that starts the executable as its child, and stopping the wrapper leaves the
executable running (an orphan that keeps both ports). The executable runs in its own
process group, is stopped with that group, and on Linux also dies with its parent
(``PR_SET_PDEATHSIG``), so a killed ``harness view`` leaves nothing behind either.

`start_web_server` is the one way the web viewer is started: by ``harness view --web`` and by
`harness.outputs.snapshot` (the browser end-to-end test).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from harness.core.errors import OptionError, ViewerError

BIND_ADDRESS = "127.0.0.1"
STARTUP_TIMEOUT = 20.0
STOP_TIMEOUT = 5.0
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
# "2026-01-01T00:00:00Z  WARN rerun::commands::entrypoint: Address already in use"
_LOG_PROBLEM = re.compile(r"\b(?:WARN|ERROR)\s+\S+?:\s(.*)$")


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def rerun_executable() -> Path:
    """The rerun executable bundled with rerun-sdk (``RERUN_CLI_PATH`` overrides it, as in rerun)."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        candidates = [Path(override)]
    else:
        spec = importlib.util.find_spec("rerun_cli")
        if spec is None or spec.origin is None:
            raise ViewerError("the rerun executable is missing: rerun-sdk is not installed (package rerun_cli)")
        package = Path(spec.origin).parent
        candidates = [package / "Rerun.app" / "Contents" / "MacOS" / "Rerun", package / "rerun"]
    if sys.platform.startswith("win"):
        candidates = [c if c.suffix == ".exe" else c.with_name(c.name + ".exe") for c in candidates]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise ViewerError(f"the rerun executable is missing, looked for {', '.join(map(str, candidates))}")


def viewer_command(recording: Path, *, web: bool, port: int) -> list[str]:
    """The rerun invocation for ``recording``: native viewer, or web viewer on ports port, port + 1."""
    command = [str(rerun_executable()), str(recording)]
    if web:
        command += [
            "--serve-web",
            "--bind", BIND_ADDRESS,
            "--web-viewer-port", str(port),
            "--port", str(port + 1),
        ]
    return command


def viewer_url(http_port: int, grpc_port: int) -> str:
    """Web viewer URL that loads the served recording.

    The data URL names 127.0.0.1 rather than rerun's ``localhost``: the server listens on IPv4
    loopback only, and ``localhost`` may resolve to ::1 first.
    """
    data = quote(f"rerun+http://{BIND_ADDRESS}:{grpc_port}/proxy", safe="")
    return f"http://{BIND_ADDRESS}:{http_port}/?url={data}"


def check_port(port: int) -> None:
    """Raise `OptionError` unless the web port N and the data port N + 1 are both valid."""
    if isinstance(port, bool) or not isinstance(port, int) or not 1024 <= port <= 65534:
        raise OptionError(f"--port must be in [1024, 65534] (the data port is port + 1), got {port}")


def port_is_free(port: int) -> bool:
    """Whether ``port`` can be bound on 127.0.0.1 right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((BIND_ADDRESS, port))
        except OSError:
            return False
    return True


def free_port_pair() -> int:
    """A port N with N and N + 1 both free on 127.0.0.1 (for tests and snapshots)."""
    for _ in range(100):
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.bind((BIND_ADDRESS, 0))
            port = probe.getsockname()[1]
        if 1024 <= port <= 65534 and port_is_free(port) and port_is_free(port + 1):
            return port
    raise ViewerError("no two adjacent free ports found on 127.0.0.1")


def _accepts_connections(port: int) -> bool:
    try:
        with socket.create_connection((BIND_ADDRESS, port), timeout=0.2):
            return True
    except OSError:
        return False


def _die_with_parent() -> None:  # pragma: no cover - runs in the child between fork and exec
    try:
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def _spawn(command: list[str], log) -> subprocess.Popen:
    options = {}
    if os.name == "posix":
        options["start_new_session"] = True  # own process group: stopped as a whole
        if sys.platform.startswith("linux"):
            options["preexec_fn"] = _die_with_parent
    return subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, **options)


def _last_message(log) -> str:
    """The most telling line of rerun's log: its last warning or error, else its last line."""
    log.seek(0)
    text = _ANSI.sub("", log.read().decode("utf-8", "replace"))
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    for line in reversed(lines):
        found = _LOG_PROBLEM.search(line)
        if found:
            return found.group(1)
    return lines[-1] if lines else "no output"


def _stop(process: subprocess.Popen) -> None:
    """Stop ``process`` and its process group: SIGTERM, then SIGKILL after `STOP_TIMEOUT`."""
    if process.poll() is None:
        _signal_group(process, signal.SIGTERM)
        try:
            process.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            _signal_group(process, signal.SIGKILL)
            process.wait()
    # The leader is gone; anything else it started in its group goes too.
    _signal_group(process, signal.SIGKILL)


def _signal_group(process: subprocess.Popen, sig: int) -> None:
    try:
        if os.name == "posix":
            os.killpg(process.pid, sig)
        elif sig == signal.SIGTERM:
            process.terminate()
        else:
            process.kill()
    except (ProcessLookupError, PermissionError, OSError):
        pass


@dataclasses.dataclass
class WebServer:
    """A running ``rerun --serve-web``: stop it with `stop` (or use it as a context manager).

    Attributes
    ----------
    process : subprocess.Popen
        The rerun executable, leader of its own process group.
    http_port, grpc_port : int
        Ports of the web viewer and of the recording's data, both on 127.0.0.1.
    """

    process: subprocess.Popen
    http_port: int
    grpc_port: int
    _log: object = dataclasses.field(repr=False, default=None)

    @property
    def url(self) -> str:
        return viewer_url(self.http_port, self.grpc_port)

    def stop(self) -> None:
        _stop(self.process)
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> "WebServer":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def start_web_server(recording: Path, *, port: int, timeout: float = STARTUP_TIMEOUT) -> WebServer:
    """Serve ``recording`` and the web viewer on 127.0.0.1; return once both ports accept.

    Parameters
    ----------
    recording : Path
        An ``.rrd`` file (not checked here; `view` checks it first).
    port : int
        HTTP port of the web viewer; the recording's gRPC port is ``port + 1``.
    timeout : float
        Seconds to wait for both ports.

    Raises
    ------
    OptionError
        ``port`` is out of range.
    ViewerError
        A port is in use, rerun exited early or did not start in time; nothing is left running.
    """
    check_port(port)
    for taken in (port, port + 1):
        if not port_is_free(taken):
            what = "the web viewer port" if taken == port else "the data port, --port + 1"
            raise ViewerError(f"port {taken} on {BIND_ADDRESS} ({what}) is in use; choose another --port")
    log = tempfile.TemporaryFile()
    try:
        process = _spawn(viewer_command(recording, web=True, port=port), log)
    except OSError as error:
        log.close()
        raise ViewerError(f"cannot start rerun: {error}") from None
    server = WebServer(process, port, port + 1, log)
    deadline = time.monotonic() + timeout
    try:
        while True:
            if process.poll() is not None:
                raise ViewerError(
                    f"rerun exited with status {process.returncode} while starting: {_last_message(log)}"
                )
            if _accepts_connections(port) and _accepts_connections(port + 1):
                return server
            if time.monotonic() > deadline:
                raise ViewerError(f"rerun did not serve ports {port} and {port + 1} within {timeout:g} s")
            time.sleep(0.05)
    except BaseException:
        server.stop()
        raise


def view(recording: Path, *, web: bool, port: int) -> int:
    """Run the viewer until it exits or the user presses Ctrl-C; returns its exit status."""
    check_port(port)
    from harness.outputs.recording import read_recording

    read_recording(recording)  # refuse an unreadable file before starting anything
    if not web and not has_display():
        raise ViewerError("no display available (DISPLAY and WAYLAND_DISPLAY are unset); use harness view --web")
    server = None
    process = None
    previous = None
    try:
        if web:
            server = start_web_server(recording, port=port)
            process = server.process
            print(
                f"web viewer: {server.url}\n"
                f"(web viewer on {BIND_ADDRESS}:{server.http_port}, data on {BIND_ADDRESS}:{server.grpc_port}); "
                "Ctrl-C stops it",
                flush=True,
            )
        else:
            process = _spawn(viewer_command(recording, web=False, port=port), None)
        try:  # SIGTERM (e.g. from a supervisor) stops the viewer the same way as Ctrl-C.
            previous = signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
        except ValueError:  # not the main thread
            previous = None
        status = process.wait()
        if server is not None and status != 0:
            raise ViewerError(f"rerun exited with status {status}: {_last_message(server._log)}")
        return status
    except KeyboardInterrupt:
        return 0
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if server is not None:
            server.stop()
        elif process is not None:
            _stop(process)


def _raise_keyboard_interrupt(signum, frame):
    raise KeyboardInterrupt
