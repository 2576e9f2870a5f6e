"""The test suite's network guard: no test process may reach an address off this machine.

Installed in the pytest process by tests/conftest.py and, through `sitecustomize.py` beside this file
(tests/conftest.py puts this folder on PYTHONPATH), in every Python subprocess a test starts:
`lerobot-train`, `lerobot-record`, loader workers, accelerate ranks. A connection (TCP `connect`, UDP
`sendto` / `sendmsg`) to an address outside 127.0.0.0/8 and ::1, and a name lookup of anything but
`localhost`, is refused before the kernel sees it (OSError ENETUNREACH) and written as one line to
$LFS_NETGUARD_LOG, which the suite's autouse fixture reads after each test: a library that swallows
the error still fails the test. Unix-domain sockets and loopback traffic pass.
"""

from __future__ import annotations

import errno
import ipaddress
import os
import socket
import traceback
from pathlib import Path

ENV = "LFS_NETGUARD_LOG"
MARK = "lfs-lerobot test network guard"
_LOCAL_NAMES = {"localhost", "localhost.", "ip6-localhost", "ip6-loopback"}

# The real calls, module attributes so that a test can put a tripwire behind the guard.
_real = {"connect": socket.socket.connect, "connect_ex": socket.socket.connect_ex,
         "sendto": socket.socket.sendto, "sendmsg": socket.socket.sendmsg, "getaddrinfo": socket.getaddrinfo}


def is_loopback(host: object) -> bool:
    """True for 127.0.0.0/8, ::1 (and IPv4-mapped loopback), `localhost`, the unspecified address or no
    host (binding)."""
    if host is None or host == "":
        return True
    if isinstance(host, bytes):
        host = host.decode(errors="replace")
    if not isinstance(host, str):
        return False
    if host.lower() in _LOCAL_NAMES:
        return True
    try:
        address = ipaddress.ip_address(host.split("%")[0])
    except ValueError:
        return False  # a name that needs a lookup: refused, so no query reaches a resolver
    address = getattr(address, "ipv4_mapped", None) or address
    # The unspecified address (0.0.0.0, ::) binds, or connects to this machine itself.
    return address.is_loopback or address.is_unspecified


def _refuse(what: str, target: object) -> None:
    callers = traceback.extract_stack(limit=9)[:-3]  # without _refuse, _check and the guarded call
    where = " <- ".join(f"{Path(f.filename).name}:{f.lineno} {f.name}" for f in reversed(callers[-3:]))
    line = f"{MARK}: pid {os.getpid()} {what} {target!r} refused (only loopback is allowed); at {where}"
    path = os.environ.get(ENV)
    if path:
        try:
            with open(path, "a") as log:
                log.write(line.replace("\n", " ") + "\n")
        except OSError:
            pass
    raise OSError(errno.ENETUNREACH, f"{MARK}: {what} {target!r} refused; tests may reach loopback only")


def _check(sock: socket.socket, address: object, what: str) -> None:
    if sock.family in (socket.AF_INET, socket.AF_INET6) and isinstance(address, tuple) \
            and not is_loopback(address[0]):
        _refuse(what, address)


def _connect(self, address):
    _check(self, address, "connect to")
    return _real["connect"](self, address)


def _connect_ex(self, address):
    _check(self, address, "connect to")
    return _real["connect_ex"](self, address)


def _sendto(self, data, *args):
    _check(self, args[-1] if args else None, "sendto")
    return _real["sendto"](self, data, *args)


def _sendmsg(self, buffers, ancdata=(), flags=0, address=None):
    if address is not None:
        _check(self, address, "sendmsg to")
        return _real["sendmsg"](self, buffers, ancdata, flags, address)
    return _real["sendmsg"](self, buffers, ancdata, flags)


def _is_numeric(host: object) -> bool:
    try:
        ipaddress.ip_address((host.decode() if isinstance(host, bytes) else str(host)).split("%")[0])
        return True
    except ValueError:
        return False


def _getaddrinfo(host, *args, **kwargs):
    # A numeric address needs no query (its connection is checked); any other name but localhost would.
    if not is_loopback(host) and not _is_numeric(host):
        _refuse("name lookup of", host)
    return _real["getaddrinfo"](host, *args, **kwargs)


def install() -> None:
    """Guard this process (idempotent)."""
    if getattr(socket.socket.connect, "__lfs_netguard__", False):
        return
    for name, guard in (("connect", _connect), ("connect_ex", _connect_ex), ("sendto", _sendto),
                        ("sendmsg", _sendmsg)):
        guard.__lfs_netguard__ = True
        setattr(socket.socket, name, guard)
    _getaddrinfo.__lfs_netguard__ = True
    socket.getaddrinfo = _getaddrinfo


def read_log(path: str, offset: int) -> tuple[list[str], int]:
    """The lines written to the log at `path` since `offset`, and the new offset."""
    try:
        with open(path) as log:
            log.seek(offset)
            text = log.read()
            return [line for line in text.splitlines() if line], log.tell()
    except FileNotFoundError:
        return [], offset
