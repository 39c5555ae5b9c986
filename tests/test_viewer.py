"""``harness view --web``: serves on 127.0.0.1 only, reports a failed start in one line, and
leaves no process behind (after Ctrl-C, SIGTERM, a killed parent, or a failed start).

Sockets and processes are read from /proc (Linux); elsewhere these tests are skipped.
"""

from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.outputs import viewer
from harness.cli import main
from harness.core.errors import OptionError, ViewerError

pytestmark = pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")

REPO = Path(__file__).resolve().parents[1]
LISTEN = "0A"


# --- /proc helpers ----------------------------------------------------------------------------


def _listening(port: int) -> list[str]:
    """Local addresses of the TCP sockets listening on ``port`` (IPv4 and IPv6)."""
    found = []
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except FileNotFoundError:
            continue
        for line in lines:
            fields = line.split()
            address, port_hex = fields[1].split(":")
            if fields[3] == LISTEN and int(port_hex, 16) == port:
                found.append(_address(address, width))
    return found


def _address(hex_address: str, width: int) -> str:
    raw = bytes.fromhex(hex_address)
    if width == 8:
        return socket.inet_ntop(socket.AF_INET, raw[::-1])
    # /proc/net/tcp6 stores four little-endian 32-bit words.
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
    return socket.inet_ntop(socket.AF_INET6, words)


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    return text[text.rindex(")") + 2 :].split()  # fields from "state" on


def _alive(pid: int) -> bool:
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"


def _multiprocessing_helper(pid: int) -> bool:
    """The forkserver and resource tracker that an earlier test's process pool leaves for the
    life of this process (multiprocessing keeps them): not a viewer's child."""
    try:
        command = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
    return b"multiprocessing" in command


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _stat(int(entry.name))
            if fields is not None and int(fields[1]) == pid and not _multiprocessing_helper(int(entry.name)):
                out.append(int(entry.name))
    return out


def _descendants(pid: int) -> list[int]:
    found, todo = [], [pid]
    while todo:
        for child in _children(todo.pop()):
            found.append(child)
            todo.append(child)
    return found


def _in_group(pgid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _stat(int(entry.name))
            if fields is not None and int(fields[2]) == pgid and fields[0] != "Z":
                out.append(int(entry.name))
    return out


def _wait_gone(pids, timeout: float = 10.0) -> list[int]:
    """The pids still running after ``timeout`` s: each exit is awaited on its pidfd, which
    becomes readable when the process ends (a zombie counts as ended), with no polling."""
    deadline = time.monotonic() + timeout
    handles = {}
    for pid in pids:
        try:
            handles[os.pidfd_open(pid)] = pid
        except ProcessLookupError:
            pass  # gone already
    try:
        while handles and (left := deadline - time.monotonic()) > 0:
            ended, _, _ = select.select(list(handles), [], [], left)
            for handle in ended:
                os.close(handle)
                del handles[handle]
        return [pid for pid in handles.values() if _alive(pid)]
    finally:
        for handle in handles:
            os.close(handle)


def _start_view(recording: Path, port: int) -> tuple[subprocess.Popen, str]:
    """``harness view --web`` in a subprocess; returns it once it printed its URL."""
    process = subprocess.Popen(
        [sys.executable, "-m", "harness.cli", "view", str(recording), "--web", "--port", str(port)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    first = process.stdout.readline()
    if not first.startswith("web viewer: "):
        process.kill()
        raise AssertionError(f"no URL printed: {first!r} {process.stderr.read()!r}")
    return process, first


# --- tests --------------------------------------------------------------------------------------


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_view_web_binds_loopback_only_and_stops_cleanly(synthetic_recording, sig):
    port = viewer.free_port_pair()
    process, first = _start_view(synthetic_recording, port)
    try:
        assert first.strip() == f"web viewer: {viewer.viewer_url(port, port + 1)}"
        second = process.stdout.readline()
        assert f"127.0.0.1:{port}" in second and f"127.0.0.1:{port + 1}" in second
        for listening_port in (port, port + 1):
            assert _listening(listening_port) == ["127.0.0.1"], listening_port
        spawned = _descendants(process.pid)
        assert spawned, "no rerun process under harness view"
    finally:
        process.send_signal(sig)
        status = process.wait(timeout=15)
    assert status == 0, process.stderr.read()
    assert _wait_gone(spawned) == []
    assert _listening(port) == [] and _listening(port + 1) == []


def test_killed_view_leaves_no_server(synthetic_recording):
    # SIGKILL gives harness no chance to clean up: the server must die with its parent.
    port = viewer.free_port_pair()
    process, _ = _start_view(synthetic_recording, port)
    spawned = _descendants(process.pid)
    process.kill()
    process.wait(timeout=10)
    assert _wait_gone(spawned) == []


def test_server_serves_the_recording_and_the_viewer(synthetic_recording):
    import urllib.request

    with viewer.start_web_server(synthetic_recording, port=viewer.free_port_pair()) as server:
        with urllib.request.urlopen(f"http://127.0.0.1:{server.http_port}/", timeout=5) as response:
            assert b"the_canvas_id" in response.read()
        with urllib.request.urlopen(f"http://127.0.0.1:{server.http_port}/re_viewer_bg.wasm", timeout=5) as response:
            assert response.status == 200
        leader = server.process.pid
    assert _in_group(leader) == []


@pytest.mark.parametrize("taken", [0, 1], ids=["web-port", "data-port"])
def test_port_in_use_is_one_line_and_starts_nothing(synthetic_recording, capsys, taken):
    port = viewer.free_port_pair()
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", port + taken))
        holder.listen()
        before = set(_children(os.getpid()))
        assert main(["view", str(synthetic_recording), "--web", "--port", str(port)]) == 2
        assert set(_children(os.getpid())) == before
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("harness: error: ")
    assert f"port {port + taken} on 127.0.0.1" in err and "in use" in err


def _fake_rerun(tmp_path: Path, body: str) -> Path:
    fake = tmp_path / "rerun"
    fake.write_text("#!/bin/sh\n" + body)
    fake.chmod(0o755)
    return fake


def test_rerun_exiting_early_is_one_line_and_leaves_nothing(synthetic_recording, tmp_path, monkeypatch, capsys):
    fake = _fake_rerun(
        tmp_path,
        'echo "\033[2m2026-01-01T00:00:00Z\033[0m \033[33m WARN\033[0m rerun::commands::entrypoint: '
        'Address already in use (os error 98)" >&2\nexit 1\n',
    )
    monkeypatch.setenv("RERUN_CLI_PATH", str(fake))
    assert main(["view", str(synthetic_recording), "--web", "--port", str(viewer.free_port_pair())]) == 2
    err = capsys.readouterr().err
    assert err == "harness: error: rerun exited with status 1 while starting: Address already in use (os error 98)\n"
    assert [pid for pid in _children(os.getpid()) if _alive(pid)] == []


def test_rerun_never_ready_is_stopped_with_everything_it_started(synthetic_recording, tmp_path, monkeypatch):
    # A rerun that starts a helper and never listens: after the timeout both are gone.
    fake = _fake_rerun(tmp_path, "sleep 300 &\nsleep 300\n")
    monkeypatch.setenv("RERUN_CLI_PATH", str(fake))
    started = time.monotonic()
    with pytest.raises(ViewerError, match=r"did not serve ports \d+ and \d+ within 1 s"):
        viewer.start_web_server(synthetic_recording, port=viewer.free_port_pair(), timeout=1.0)
    assert time.monotonic() - started < 8
    leftovers = [pid for pid in _descendants(os.getpid()) if _alive(pid)]
    assert leftovers == []


@pytest.mark.parametrize("port", [80, 65535, 0, -1])
def test_bad_port_is_an_option_error(synthetic_recording, capsys, port):
    assert main(["view", str(synthetic_recording), "--web", "--port", str(port)]) == 2
    assert capsys.readouterr().err.startswith("harness: error: --port must be in [1024, 65534]")
    with pytest.raises(OptionError):
        viewer.start_web_server(synthetic_recording, port=port)


def test_viewer_command_runs_the_executable_on_loopback(synthetic_recording):
    command = viewer.viewer_command(synthetic_recording, web=True, port=9090)
    assert Path(command[0]).name.startswith("rerun") and Path(command[0]).is_file()
    assert command[1:] == [
        str(synthetic_recording), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", "9090", "--port", "9091",
    ]
    assert viewer.viewer_url(9090, 9091) == "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9091%2Fproxy"
