"""The coupler's end of the socket link to the OpenFOAM adapter (fluid_openfoam/adapter).

Frames are length-prefixed binary, in the machine's byte order (little-endian x86-64 on both
ends; checked on the first frame):

    uint32 kind | uint32 ncols | uint64 nrows | payload

kind 1 = float64 (nrows x ncols, row-major), 2 = int64 (nrows), 3 = UTF-8 text (nrows bytes).
A text frame is a command, ``WORD key=value ...`` (the words: fluid_openfoam/commands.py).

The coupler listens and the adapter connects. By default the socket is a Unix-domain one in a
private directory made for the run (mode 0700, the socket 0600, a short path under
``$XDG_RUNTIME_DIR`` or /tmp whatever the case's location), removed by :meth:`Link.close`. TCP
(``tcp:host:port``, for a fluid on another node) must name an interface: loopback, or with
``allow_remote`` a wildcard or external address. On either, the first frame of a connection
must be ``CONNECT version=.. token=..`` with the run's random token (written into the case's
controlDict): any other connection is dropped, noted, and the wait goes on.

Every wait on the adapter polls the solver process, so a crashed or killed solver is reported
within a fraction of a second instead of hanging, and none waits longer than
:attr:`Link.timeout` (see :class:`Link`). No file I/O is involved on this path.
"""

from __future__ import annotations

import ipaddress
import logging
import os
import secrets
import select
import shutil
import socket
import struct
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

from .commands import CONNECT, ERROR

FLOAT64, INT64, TEXT = 1, 2, 3
_HEADER = struct.Struct("<IIQ")
UNIX_PATH_MAX = 107          # bytes of a Unix socket path (sun_path is 108 with its NUL)
SOCKET_NAME = "fluid.sock"
FIRST_FRAME_S = 5.0          # an admitted peer sends CONNECT at once
log = logging.getLogger(__name__)


class LinkClosed(RuntimeError):
    """The adapter closed the connection or its process died."""


class LinkTimeout(LinkClosed):
    """The adapter sent nothing for :attr:`Link.timeout` seconds (a hung solver)."""


def private_socket_dir() -> Path:
    """A fresh directory for one run's socket: mode 0700 (tempfile.mkdtemp), under
    ``$XDG_RUNTIME_DIR`` when its path leaves room for the socket name, else /tmp. Its name
    carries the coupler's pid, so that folders left by a coupler that died without running any
    code (SIGKILL, or a library's signal handler that aborts) are removed by the next one."""
    base = os.environ.get("XDG_RUNTIME_DIR") or ""
    if not base or not os.path.isdir(base) or len(os.fsencode(base)) > UNIX_PATH_MAX - 32:
        base = "/tmp"
    remove_stale_socket_dirs(Path(base))
    return Path(tempfile.mkdtemp(prefix=f"fsi-{os.getpid()}-", dir=base))


def remove_stale_socket_dirs(base: Path) -> None:
    """Remove this user's ``fsi-<pid>-*`` folders of coupler processes that are gone."""
    for d in base.glob("fsi-*-*"):
        pid = d.name.split("-")[1]
        try:
            if not pid.isdigit() or d.stat().st_uid != os.getuid():
                continue
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(d, ignore_errors=True)
        except OSError:
            continue


def check_address(address: str, allow_remote: bool = False) -> str:
    """The reason ``address`` cannot be listened on ('' if it can): unix:/path within the
    path limit, or tcp:host:port on a named interface, loopback unless ``allow_remote``."""
    if address.startswith("unix:"):
        n = len(os.fsencode(address[5:]))
        return f"the socket path has {n} bytes, a Unix socket at most {UNIX_PATH_MAX}" if n > UNIX_PATH_MAX else ""
    if not address.startswith("tcp:") or ":" not in address[4:]:
        return f"give unix:/path or tcp:host:port, not {address!r}"
    host, port = address[4:].rsplit(":", 1)
    if not port.isdigit() or int(port) > 65535:
        return f"port {port!r} is not a number from 0 to 65535"
    if host in ("", "*"):
        return "a TCP address must name an interface (127.0.0.1 for this machine)"
    try:
        ips = {ipaddress.ip_address(ai[4][0]) for ai in socket.getaddrinfo(host.strip("[]"), None)}
    except (socket.gaierror, ValueError) as exc:
        return f"host {host!r} does not resolve ({exc})"
    if not allow_remote and not all(ip.is_loopback for ip in ips):
        return (f"{host} is not a loopback address: listening there lets other machines connect; "
                "set allow_remote = true to mean it")
    return ""


class Link:
    """A listening socket and, after :meth:`accept`, the connection to one adapter.

    ``address`` None: a Unix socket in a private directory (:func:`private_socket_dir`).
    ``alive`` is a callable returning False when the peer process has died; it is polled every
    ``poll_s`` seconds while waiting, so no wait outlives the solver by more than that.
    ``timeout`` (s, None: no limit) bounds every wait for a frame: :class:`LinkTimeout`.
    ``token`` (default: a fresh random one) is what the peer's CONNECT frame must carry.
    """

    def __init__(self, address: str | None = None, alive: Callable[[], bool] | None = None,
                 poll_s: float = 0.05, token: str | None = None, allow_remote: bool = False,
                 timeout: float | None = None):
        self.alive = alive or (lambda: True)
        self.poll_s = poll_s
        self.timeout = timeout
        self.token = token or secrets.token_hex(16)
        self.conn: socket.socket | None = None
        self.peer: dict[str, str] = {}      # the admitted CONNECT frame's keys
        self.dropped: list[str] = []        # connections refused, why
        self._path: str | None = None
        self._dir: Path | None = None
        self.address = self._listen(address, allow_remote)

    def _listen(self, address: str | None, allow_remote: bool) -> str:
        if address is None:
            self._dir = private_socket_dir()
            address = f"unix:{self._dir / SOCKET_NAME}"
        why = check_address(address, allow_remote)
        if why:
            self.close()
            raise ValueError(f"socket address {address!r}: {why}")
        if address.startswith("unix:"):
            self._path = address[5:]
            if os.path.exists(self._path):
                os.unlink(self._path)
            self._server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            self._server.bind(self._path)
            os.chmod(self._path, 0o600)
        else:
            host, port = address[4:].rsplit(":", 1)
            family = socket.AF_INET6 if ":" in host else socket.AF_INET
            self._server = socket.socket(family, socket.SOCK_STREAM)
            self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._server.bind((host.strip("[]"), int(port)))
            if int(port) == 0:  # let the OS choose, report the real port
                address = f"tcp:{host}:{self._server.getsockname()[1]}"
        self._server.listen(4)
        return address

    # -- connection ---------------------------------------------------------------------------
    def accept(self, timeout: float) -> dict[str, str]:
        """Wait up to ``timeout`` s for an adapter whose first frame carries the token; returns
        that frame's keys. Other connections are dropped and noted (:attr:`dropped`)."""
        t0 = time.monotonic()
        self._server.settimeout(self.poll_s)
        while True:
            try:
                conn, peer = self._server.accept()
            except (socket.timeout, BlockingIOError):
                if not self.alive():
                    raise LinkClosed("the solver exited before connecting to the coupler")
                if time.monotonic() - t0 > timeout:
                    raise LinkClosed(f"the solver did not connect within {timeout:.0f} s")
                continue
            why = self._admit(conn)
            if not why:
                return self.peer
            note = f"dropped a connection from {peer or 'a local process'}: {why}"
            self.dropped.append(note)
            log.warning("fluid link %s: %s", self.address, note)
            conn.close()
            self.conn = None

    def _admit(self, conn: socket.socket) -> str:
        """'' if the first frame on ``conn`` is CONNECT with the run's token, else why not."""
        conn.setblocking(True)
        if conn.family in (socket.AF_INET, socket.AF_INET6):
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.conn = conn
        try:
            kind, _, nrows = _HEADER.unpack(self._recv_exact(_HEADER.size, FIRST_FRAME_S))
            if kind != TEXT or nrows > 4096:
                return f"its first frame is not a CONNECT text (kind {kind}, {nrows} rows)"
            text = bytes(self._recv_exact(nrows, FIRST_FRAME_S)).decode(errors="replace")
        except LinkClosed as exc:
            return f"no CONNECT frame ({exc})"
        word, kv = parse_command(text) if text.strip() else ("", {})
        if word != CONNECT:
            stale = f" (an adapter of protocol version {kv['version']}? run `make setup`)" if "version" in kv else ""
            return f"its first frame is {text[:80]!r}, not CONNECT{stale}"
        if not secrets.compare_digest(kv.get("token", ""), self.token):
            return "wrong token"
        self.peer = kv
        return ""

    def close(self) -> None:
        """Close the connection and the listening socket; remove the socket file and the
        private directory (called on every exit path of the participant)."""
        for s in (self.conn, getattr(self, "_server", None)):
            if s is not None:
                try:
                    s.close()
                except OSError:
                    pass
        self.conn = None
        if self._path:
            try:
                os.unlink(self._path)
            except OSError:
                pass
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None

    # -- raw bytes ----------------------------------------------------------------------------
    def _recv_exact(self, n: int, limit: float | None = None) -> memoryview:
        """``n`` bytes from the connection; LinkClosed when the solver dies or closes it (a
        reset included), LinkTimeout after ``limit`` s (default :attr:`timeout`) of silence."""
        limit = self.timeout if limit is None else limit
        buf = bytearray(n)
        view = memoryview(buf)
        got = 0
        conn = self.conn
        last = time.monotonic()
        try:
            while got < n:
                r, _, _ = select.select([conn], [], [], self.poll_s)
                if not r:
                    if not self.alive():
                        raise LinkClosed("the solver process died")
                    if limit is not None and time.monotonic() - last > limit:
                        raise LinkTimeout(f"no word from the solver for {limit:g} s")
                    continue
                k = conn.recv_into(view[got:], n - got)
                if k == 0:
                    raise LinkClosed("the solver closed the connection")
                got += k
                last = time.monotonic()
        except OSError as exc:          # ConnectionResetError, a closed descriptor, ...
            raise LinkClosed(f"the connection to the solver broke ({exc})") from None
        return view

    def _send(self, *parts) -> None:
        """Send every part; MSG_NOSIGNAL: a peer that went away is an EPIPE here, never a SIGPIPE
        that kills the coupler (gmsh.initialize(), used by mesh generators in this process,
        resets SIGPIPE to its default, terminate)."""
        try:
            for p in parts:
                self.conn.sendall(p, socket.MSG_NOSIGNAL)
        except OSError as exc:          # BrokenPipeError, ConnectionResetError, ...
            raise LinkClosed(f"the solver went away ({exc})") from None

    # -- frames -------------------------------------------------------------------------------
    def send_text(self, text: str) -> None:
        data = text.encode()
        self._send(_HEADER.pack(TEXT, 1, len(data)), data)

    def send_array(self, arr: np.ndarray) -> None:
        a = np.ascontiguousarray(arr, dtype=np.float64)
        if a.ndim == 1:
            a = a.reshape(-1, 1)
        self._send(_HEADER.pack(FLOAT64, a.shape[1], a.shape[0]), a.tobytes() if a.size == 0 else memoryview(a).cast("B"))

    def recv_frame(self):
        kind, ncols, nrows = _HEADER.unpack(self._recv_exact(_HEADER.size))
        if kind == TEXT:
            text = bytes(self._recv_exact(nrows)).decode()
            if text.startswith(ERROR + " "):
                raise LinkClosed(text[len(ERROR) + 1:])
            return text
        if kind == FLOAT64:
            data = self._recv_exact(8 * ncols * nrows)
            return np.frombuffer(data, dtype=np.float64).reshape(nrows, ncols).copy()
        if kind == INT64:
            data = self._recv_exact(8 * nrows)
            return np.frombuffer(data, dtype=np.int64).copy()
        raise LinkClosed(f"protocol error: frame kind {kind} (byte order or version mismatch?)")

    def recv_text(self, expect: str | None = None) -> tuple[str, dict[str, str]]:
        frame = self.recv_frame()
        if not isinstance(frame, str):
            raise LinkClosed(f"protocol error: expected a text frame, got an array {frame.shape}")
        word, kv = parse_command(frame)
        if expect is not None and word != expect:
            raise LinkClosed(f"protocol error: expected {expect}, got {frame!r}")
        return word, kv

    def recv_array(self) -> np.ndarray:
        frame = self.recv_frame()
        if isinstance(frame, str):
            raise LinkClosed(f"protocol error: expected an array, got text {frame!r}")
        return frame


def parse_command(text: str) -> tuple[str, dict[str, str]]:
    """'WORD k=v k=v' -> ('WORD', {'k': 'v'})."""
    word, *rest = text.split()
    kv = dict(tok.split("=", 1) for tok in rest if "=" in tok)
    return word, kv
