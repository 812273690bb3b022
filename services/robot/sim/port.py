"""The simulator's end of the cable: a TCP port serving one client at a time, or a pty.

services/robot/sim/server.py serves the robot through it. Over TCP a new connection replaces
the old one, like plugging a new cable into a robot whose session may still be open; a pty is
kept open on both ends, so its master never sees a hang-up between two clients. Reads and writes
never block: what cannot go out now is the server's to keep or to lose, as on a wire.
"""

from __future__ import annotations

import contextlib
import os
import selectors
import socket
import tty
from typing import Literal


class SimPort:
    """A TCP listener (port 0 = a free port) or a pty, registered with the server's selector.

    Attributes:
        url: what a driver opens (``socket://host:port`` or the pty's path).
        host: the TCP host (the given one for a pty).
        port: the TCP port (0 for a pty).
    """

    def __init__(
        self,
        sel: selectors.BaseSelector,
        transport: Literal["tcp", "pty"],
        *,
        host: str,
        port: int,
    ) -> None:
        """Bind the TCP port (its listener registered as ``"accept"``) or create the pty."""
        self.transport = transport
        self._sel = sel
        self.client: socket.socket | None = None
        self._listener: socket.socket | None = None
        self._master = self._slave = -1
        self.host, self.port = host, 0
        self.url = self._open_tcp(host, port) if transport == "tcp" else self._open_pty()

    def _open_tcp(self, host: str, port: int) -> str:
        self._listener = socket.create_server((host, port))
        self._listener.setblocking(False)
        self._sel.register(self._listener, selectors.EVENT_READ, "accept")
        self.host, self.port = self._listener.getsockname()[:2]
        return f"socket://{self.host}:{self.port}"

    def _open_pty(self) -> str:
        self._master, self._slave = os.openpty()
        # Raw mode: no echo, no line editing, bytes pass unchanged. The simulator keeps the
        # slave open too, so the master never sees a hang-up between two clients.
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        return os.ttyname(self._slave)

    def data_end(self) -> socket.socket | int | None:
        """What the robot's bytes are read from and written to now; None: nothing (no client)."""
        fileobj = self.client if self.transport == "tcp" else self._master
        if fileobj is None or (isinstance(fileobj, int) and fileobj < 0):
            return None
        return fileobj

    def accept(self) -> None:
        """Take the waiting TCP connection as the client, dropping the one before."""
        assert self._listener is not None
        conn, _ = self._listener.accept()
        self.drop_client()
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.client = conn

    def drop_client(self) -> None:
        """Close the TCP client's connection, if any (the cable pulled)."""
        if self.client is None:
            return
        with contextlib.suppress(KeyError, ValueError):
            self._sel.unregister(self.client)
        self.client.close()
        self.client = None

    def read(self, budget: int) -> bytes | None:
        """Up to ``budget`` bytes; None when there are none now or the client went away."""
        try:
            if self.transport == "tcp" and self.client is not None:
                data = self.client.recv(budget)
                if not data:
                    self.drop_client()
                    return None
            else:
                data = os.read(self._master, budget)
        except (BlockingIOError, InterruptedError):
            return None
        except OSError:
            self.drop_client()
            return None
        return data

    def send(self, data: bytes) -> int:
        """Write what goes out now; returns how many bytes left (or were lost on the way)."""
        try:
            if self.transport == "tcp":
                return self.client.send(data) if self.client is not None else len(data)
            return os.write(self._master, data)
        except (BlockingIOError, InterruptedError):
            # A full pty buffer means nobody reads the line: drop, as on a wire. TCP waits.
            return 0 if self.transport == "tcp" else len(data)
        except OSError:
            # Nobody is listening (no client, pty buffer full): the bytes are lost, as on a wire.
            self.drop_client()
            return len(data)

    def close(self) -> None:
        """Drop the client and release the port or pty (the selector stays the server's)."""
        self.drop_client()
        for sock in (self._listener,):
            if sock is not None:
                self._sel.unregister(sock)
                sock.close()
        self._listener = None
        for fd in (self._master, self._slave):
            if fd >= 0:
                os.close(fd)
        self._master = self._slave = -1
