"""The coupler's end of the socket link to the OpenFOAM adapter (fluid_openfoam/adapter).

Frames are length-prefixed binary, in the machine's byte order (little-endian x86-64 on both
ends; checked on the first frame):

    uint32 kind | uint32 ncols | uint64 nrows | payload

kind 1 = float64 (nrows x ncols, row-major), 2 = int64 (nrows), 3 = UTF-8 text (nrows bytes).
A text frame is a command, ``WORD key=value ...`` (the words: fluid_openfoam/commands.py).

The coupler listens (Unix-domain socket by default, TCP for a fluid on another node) and the
adapter connects. Every wait on the adapter polls the solver process, so a crashed or killed
solver is reported within a fraction of a second instead of hanging (see :class:`Link`).
No file I/O is involved on this path.
"""

from __future__ import annotations

import os
import select
import socket
import struct
import time
from typing import Callable

import numpy as np

from .commands import ERROR

FLOAT64, INT64, TEXT = 1, 2, 3
_HEADER = struct.Struct("<IIQ")


class LinkClosed(RuntimeError):
    """The adapter closed the connection or its process died."""


class Link:
    """A listening socket and, after :meth:`accept`, the connection to one adapter.

    ``alive`` is a callable returning False when the peer process has died; it is polled every
    ``poll_s`` seconds while waiting, so no wait outlives the solver by more than that.
    """

    def __init__(self, address: str, alive: Callable[[], bool] | None = None, poll_s: float = 0.05):
        self.address = address
        self.alive = alive or (lambda: True)
        self.poll_s = poll_s
        self.conn: socket.socket | None = None
        if address.startswith("unix:"):
            path = address[5:]
            if os.path.exists(path):
                os.unlink(path)
            self._server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            self._server.bind(path)
            self._path = path
        elif address.startswith("tcp:"):
            host, port = address[4:].rsplit(":", 1)
            self._server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._server.bind((host, int(port)))
            if int(port) == 0:  # let the OS choose, report the real port
                self.address = f"tcp:{host}:{self._server.getsockname()[1]}"
            self._path = None
        else:
            raise ValueError(f"socket address must be unix:/path or tcp:host:port, got {address!r}")
        self._server.listen(1)

    # -- connection ---------------------------------------------------------------------------
    def accept(self, timeout: float) -> None:
        t0 = time.monotonic()
        self._server.settimeout(self.poll_s)
        while True:
            try:
                conn, _ = self._server.accept()
                break
            except (socket.timeout, BlockingIOError):
                if not self.alive():
                    raise LinkClosed("the solver exited before connecting to the coupler")
                if time.monotonic() - t0 > timeout:
                    raise LinkClosed(f"the solver did not connect within {timeout:.0f} s")
        conn.setblocking(True)
        if conn.family in (socket.AF_INET, socket.AF_INET6):
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.conn = conn

    def close(self) -> None:
        for s in (self.conn, getattr(self, "_server", None)):
            if s is not None:
                try:
                    s.close()
                except OSError:
                    pass
        self.conn = None
        if getattr(self, "_path", None) and os.path.exists(self._path):
            os.unlink(self._path)

    # -- raw bytes ----------------------------------------------------------------------------
    def _recv_exact(self, n: int) -> memoryview:
        buf = bytearray(n)
        view = memoryview(buf)
        got = 0
        conn = self.conn
        while got < n:
            r, _, _ = select.select([conn], [], [], self.poll_s)
            if not r:
                if not self.alive():
                    raise LinkClosed("the solver process died")
                continue
            k = conn.recv_into(view[got:], n - got)
            if k == 0:
                raise LinkClosed("the solver closed the connection")
            got += k
        return view

    def _send(self, *parts) -> None:
        try:
            for p in parts:
                self.conn.sendall(p)
        except (BrokenPipeError, ConnectionResetError) as exc:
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
