"""The suite's network guard (tests/netguard/): attempts to reach beyond loopback are refused before the
kernel sees them, in this process and in subprocesses, and fail the test that made them.

The refused targets are multicast addresses: the kernel itself rejects a TCP connect to them
(ENETUNREACH) without sending anything, so even a broken guard could not put a packet on a network.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import lfs_test_netguard as guard
import pytest

pytest_plugins = ["pytester"]
OFF_MACHINE = [("224.0.0.1", 9), ("ff02::1", 9, 0, 0)]


@pytest.fixture
def tripwire(monkeypatch):
    """Records every call that got past the guard to the real socket functions."""
    reached = []
    for name in ("connect", "getaddrinfo"):
        monkeypatch.setitem(guard._real, name, lambda *args, _n=name: reached.append((_n, args)))
    return reached


@pytest.mark.parametrize("address", OFF_MACHINE, ids=["ipv4", "ipv6"])
def test_a_connection_off_the_machine_is_refused_and_logged(address, tripwire, network_attempts):
    family = socket.AF_INET if len(address) == 2 else socket.AF_INET6
    with socket.socket(family, socket.SOCK_STREAM) as sock, pytest.raises(OSError, match=guard.MARK):
        sock.connect(address)
    assert tripwire == []  # the real connect was never called
    (line,) = network_attempts.take()
    assert address[0] in line and "test_netguard.py" in line


def test_a_name_lookup_is_refused_before_any_query(tripwire, network_attempts):
    with pytest.raises(OSError, match="name lookup of 'huggingface.co'"):
        socket.create_connection(("huggingface.co", 443), timeout=1)
    assert tripwire == []
    assert len(network_attempts.take()) == 1


def test_loopback_and_unix_sockets_pass(tmp_path, network_attempts):
    with socket.create_server(("127.0.0.1", 0)) as server:
        port = server.getsockname()[1]
        for host in ("127.0.0.1", "localhost"):
            with socket.create_connection((host, port), timeout=5):
                conn, _ = server.accept()
                conn.close()
    with socket.socket(socket.AF_UNIX) as unix_server:
        unix_server.bind(str(tmp_path / "s"))
        unix_server.listen()
        with socket.socket(socket.AF_UNIX) as client:
            client.connect(str(tmp_path / "s"))
    assert network_attempts.take() == []


@pytest.mark.parametrize(("host", "expected"), [
    ("127.0.0.1", True), ("127.8.9.10", True), ("::1", True), ("::ffff:127.0.0.1", True), ("localhost", True),
    ("0.0.0.0", True), (None, True), ("10.0.0.1", False), ("192.168.1.185", False), ("8.8.8.8", False),
    ("::ffff:10.0.0.1", False), ("fe80::1%eth0", False), ("example.com", False), ("128.0.0.1", False)])
def test_which_hosts_count_as_this_machine(host, expected):
    assert guard.is_loopback(host) is expected


def test_a_subprocess_is_guarded_too(network_attempts):
    code = "import socket; s = socket.socket(); s.connect(('224.0.0.1', 9))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode != 0 and guard.MARK in done.stderr, done.stderr
    (line,) = network_attempts.take()
    assert "224.0.0.1" in line and f"pid {os.getpid()} " not in line  # logged by the child


def test_a_test_that_swallows_the_error_still_fails(pytester, monkeypatch):
    """An inner test run under this suite's conftest hides the refused connection; it fails anyway."""
    tests = Path(__file__).parent
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tests), os.environ["PYTHONPATH"]]))
    pytester.makeconftest((tests / "conftest.py").read_text())
    pytester.makepyfile(test_inner=textwrap.dedent("""
        import subprocess, sys

        def test_hides_it():
            try:
                import socket
                socket.socket().connect(("224.0.0.1", 9))
            except OSError:
                pass

        def test_hides_a_child_of_it():
            code = "import socket\\ntry: socket.socket().connect(('224.0.0.1', 9))\\nexcept OSError: pass"
            subprocess.run([sys.executable, "-c", code])

        def test_stays_local():
            pass
    """))
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(passed=3, errors=2)  # the two hiders pass their call, then error
    result.stdout.fnmatch_lines(["*ERROR at teardown of test_hides_it*",
                                 "*tried to reach the network beyond*",
                                 "*connect to ('224.0.0.1', 9) refused*test_inner.py*test_hides_it*"])
    result.stdout.fnmatch_lines(["*ERROR at teardown of test_hides_a_child_of_it*"])
