"""A Ray instance started without --address listens on the loopback interface only."""

import ipaddress
import os
import secrets
import signal
import socket
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("ray")
pytestmark = pytest.mark.skipif(not Path("/proc/net/tcp").is_file(),
                                reason="reads the Linux socket table")


def _listening() -> list[tuple[str, int, str]]:
    """(address, port, socket inode) of every listening TCP socket, from /proc/net."""
    out = []
    for family, table in ((socket.AF_INET, "/proc/net/tcp"), (socket.AF_INET6, "/proc/net/tcp6")):
        if not Path(table).is_file():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] != "0A":  # TCP_LISTEN
                continue
            host, port = fields[1].split(":")
            raw = bytes.fromhex(host)
            # /proc prints each 32-bit word in host (little-endian) order.
            packed = b"".join(struct.pack("<I", int.from_bytes(raw[i:i + 4], "big"))
                              for i in range(0, len(raw), 4))
            out.append((socket.inet_ntop(family, packed), int(port, 16), fields[9]))
    return out


def _process_tree(root: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    seen, todo = {root}, [root]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in seen:
                seen.add(child)
                todo.append(child)
    return seen


def _socket_owners(pids: set[int]) -> dict[str, int]:
    owners = {}
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if target.startswith("socket:["):
                owners[target[8:-1]] = pid
    return owners


def _loopback(address: str) -> bool:
    ip = ipaddress.ip_address(address)
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        ip = ip.ipv4_mapped
    return ip.is_loopback


# Starts the backend as `experiment run --backend ray` does without --address, runs a task,
# reports, and waits: the socket table is read from outside, while everything is up. A
# separate process keeps Ray's per-process state (auth token, node address) out of the
# other tests.
SERVE = textwrap.dedent("""
    import os, sys
    import ray
    from infantroll.experiments.backends import RayBackend
    backend = RayBackend(address=None, workers=1)
    assert ray.get(ray.remote(lambda: 1).remote()) == 1  # workers and agents are up
    print("ready", os.environ.get("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"), flush=True)
    sys.stdin.readline()
    backend.close()
""")


@pytest.mark.slow
def test_a_local_ray_instance_listens_on_loopback_only(tmp_path):
    token = tmp_path / "token"
    token.write_text(secrets.token_hex(32))  # a private token: ~/.ray stays untouched
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path),
           "RAY_AUTH_TOKEN_PATH": str(token)}
    env.pop("RAY_ADDRESS", None)
    proc = subprocess.Popen([sys.executable, "-c", SERVE], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, env=env, start_new_session=True)
    try:
        line = proc.stdout.readline().decode().split()
        assert line and line[0] == "ready", "the Ray backend did not start"
        assert line[1:] == ["None"]  # the loopback switch is not left set in the driver
        owners = _socket_owners(_process_tree(proc.pid))
        ours = [(a, p, owners[i]) for a, p, i in _listening() if i in owners]
        assert len(ours) >= 3  # GCS, raylet, agents: the table was read
        exposed = [(a, p, pid) for a, p, pid in ours if not _loopback(a)]
        assert not exposed, f"Ray services listening beyond loopback: {exposed}"
        proc.stdin.write(b"\n")
        proc.stdin.flush()
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # this test's Ray processes only
            proc.wait()
