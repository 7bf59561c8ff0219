"""TCP ports for the simulated devices. :class:`SingleClientServer` behaves like one serial
device (one client at a time, a new connection replaces the old one): the ICB's RS-232, pyserial
``socket://HOST:PORT`` on the other side. :class:`MultiClientServer` takes several clients at
once, each its own device: the adapters on the multi-drop CAN bus."""

from __future__ import annotations

import logging
import select
import selectors
import socket
import threading
from typing import Callable, Self, cast

from rovnav.errors import LinkError

POLL_S = 0.1  # the selector's longest wait (stop requests are seen this often)


class _ListeningServer:
    """The part both servers share: the listening socket, the selector thread that accepts
    clients and reads them, and the counters. Subclasses say what a client is: ``_adopt`` takes
    a new connection, ``_received`` gets its bytes, ``_closed`` sees it go (EOF or read error),
    ``_drop_all`` closes every client on :meth:`stop`; ``_idle`` runs after each round of
    reads and says when it wants to run again (at most ``POLL_S`` later)."""

    def __init__(self, name: str, host: str, port: int):
        self.name = name
        self.log = logging.getLogger(f"rovnav.sim.{name}")
        self._lock = threading.Lock()  # guards the subclass's client state
        self._stop = threading.Event()
        self.connections = 0
        self.handler_errors = 0
        self.bytes_in = 0
        self.bytes_out = 0
        self._idle_in_s = POLL_S
        try:
            self._listener = socket.create_server((host, port), reuse_port=False)
        except OSError as err:
            raise LinkError(f"{name}: cannot listen on {host}:{port}: {err}") from err
        self._listener.setblocking(False)
        self.host, self.port = self._listener.getsockname()[:2]
        self._sel = selectors.DefaultSelector()
        self._sel.register(self._listener, selectors.EVENT_READ)
        self._thread = threading.Thread(target=self._run, name=f"sim-{name}", daemon=True)

    def start(self) -> Self:
        self._thread.start()
        return self

    def _accept(self) -> None:
        try:
            conn, addr = self._listener.accept()
        except OSError:
            return
        conn.setblocking(True)
        conn.settimeout(2.0)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._adopt(conn, addr)

    def _safe(self, fn: Callable, *args) -> None:
        try:
            fn(*args)
        except Exception:  # noqa: BLE001 - a bad client must never stop the device
            self.handler_errors += 1
            self.log.exception("%s handler failed", self.name)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                events = self._sel.select(timeout=self._idle_in_s)
            except (OSError, ValueError):
                if self._stop.is_set():
                    return
                continue
            for key, _ in events:
                if key.fileobj is self._listener:
                    self._accept()
                    continue
                try:
                    data = cast(socket.socket, key.fileobj).recv(4096)  # only sockets registered
                except OSError:
                    data = b""
                if not data:
                    self._closed(key)
                    continue
                self.bytes_in += len(data)
                self._received(key, data)
            wanted = self._idle()
            self._idle_in_s = POLL_S if wanted is None else max(0.0, min(POLL_S, wanted))

    def _idle(self) -> float | None:
        return None

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self._drop_all()
        self._listener.close()
        self._sel.close()

    def _adopt(self, conn: socket.socket, addr) -> None:
        raise NotImplementedError

    def _received(self, key: selectors.SelectorKey, data: bytes) -> None:
        raise NotImplementedError

    def _closed(self, key: selectors.SelectorKey) -> None:
        raise NotImplementedError

    def _drop_all(self) -> None:
        raise NotImplementedError


class SingleClientServer(_ListeningServer):
    """``on_data(bytes)`` runs in the server thread; ``on_connect()`` runs when a client
    replaces the previous one. ``on_idle()``, also in the server thread, runs once every byte
    the client has sent so far went to ``on_data`` and returns the seconds until it wants to run
    again (None: no wish); a device that keeps time (a paced line) lives there, never blocking
    ``on_data``. ``send`` is thread-safe."""

    def __init__(self, name: str, host: str, port: int, on_data: Callable[[bytes], None],
                 on_connect: Callable[[], None] | None = None,
                 on_idle: Callable[[], float | None] | None = None):
        self._on_data = on_data
        self._on_connect = on_connect
        self._on_idle = on_idle
        self._client: socket.socket | None = None
        super().__init__(name, host, port)

    @property
    def connected(self) -> bool:
        return self._client is not None

    def send(self, data: bytes) -> bool:
        """Write to the current client; False if none (the bytes are lost, as on a line
        nobody listens to)."""
        with self._lock:
            client = self._client
            if client is None:
                return False
            try:
                client.sendall(data)
            except OSError as err:
                self.log.info("client write failed: %s", err)
                self._drop_locked()
                return False
            self.bytes_out += len(data)
            return True

    def _drop_locked(self) -> None:
        if self._client is not None:
            try:
                self._sel.unregister(self._client)
            except (KeyError, ValueError):
                pass
            self._client.close()
            self._client = None

    def _adopt(self, conn: socket.socket, addr) -> None:
        with self._lock:
            self._drop_locked()
            self._client = conn
            self._sel.register(conn, selectors.EVENT_READ)
            self.connections += 1
        self.log.info("client %s connected", addr)
        if self._on_connect is not None:
            self._safe(self._on_connect)

    def _received(self, key: selectors.SelectorKey, data: bytes) -> None:
        self._safe(self._on_data, data)

    def _idle(self) -> float | None:
        if self._on_idle is None:
            return None
        client = self._client
        if client is not None:
            try:
                more, _, _ = select.select([client], [], [], 0)
            except (OSError, ValueError):
                more = []
            if more:
                return 0.0  # read the rest first: what is older than it must not act first
        try:
            return self._on_idle()
        except Exception:  # noqa: BLE001 - a bad device must never stop the server
            self.handler_errors += 1
            self.log.exception("%s idle handler failed", self.name)
            return None

    def _closed(self, key: selectors.SelectorKey) -> None:
        with self._lock:
            if self._client is key.fileobj:
                self._drop_locked()

    def _drop_all(self) -> None:
        with self._lock:
            self._drop_locked()


class _Client:
    __slots__ = ("sock", "addr", "send_lock")

    def __init__(self, sock: socket.socket, addr):
        self.sock, self.addr = sock, addr
        self.send_lock = threading.Lock()


class MultiClientServer(_ListeningServer):
    """A TCP port several clients use at once, each with its own id (a multi-drop bus: every
    client is one adapter on it). ``on_connect(cid)``, ``on_data(cid, bytes)`` and
    ``on_disconnect(cid)`` run in the server thread; ``send(cid, data)`` is thread-safe, and a
    client whose socket fails is dropped without affecting the others. ``_lock`` guards the
    client map; each client's writes have their own lock."""

    def __init__(self, name: str, host: str, port: int, on_data: Callable[[int, bytes], None],
                 on_connect: Callable[[int], None] | None = None,
                 on_disconnect: Callable[[int], None] | None = None):
        self._on_data, self._on_connect, self._on_disconnect = on_data, on_connect, on_disconnect
        self._clients: dict[int, _Client] = {}
        self._next_id = 1
        super().__init__(name, host, port)

    def clients(self) -> list[int]:
        with self._lock:
            return list(self._clients)

    @property
    def connected(self) -> bool:
        with self._lock:
            return bool(self._clients)

    def send(self, cid: int, data: bytes) -> bool:
        """Write to one client; False if it is gone (or goes now: it is dropped)."""
        with self._lock:
            client = self._clients.get(cid)
        if client is None:
            return False
        try:
            with client.send_lock:
                client.sock.sendall(data)
        except OSError as err:
            self.log.info("client %d write failed: %s", cid, err)
            self._drop(cid)
            return False
        self.bytes_out += len(data)
        return True

    def _drop(self, cid: int) -> None:
        with self._lock:
            client = self._clients.pop(cid, None)
            if client is None:
                return
            try:
                self._sel.unregister(client.sock)
            except (KeyError, ValueError):
                pass
        client.sock.close()
        self.log.info("client %d (%s) disconnected", cid, client.addr)
        if self._on_disconnect is not None:
            self._safe(self._on_disconnect, cid)

    def _adopt(self, conn: socket.socket, addr) -> None:
        with self._lock:
            cid = self._next_id
            self._next_id += 1
            self._clients[cid] = _Client(conn, addr)
            self._sel.register(conn, selectors.EVENT_READ, cid)
            self.connections += 1
        self.log.info("client %d (%s) connected", cid, addr)
        if self._on_connect is not None:
            self._safe(self._on_connect, cid)

    def _received(self, key: selectors.SelectorKey, data: bytes) -> None:
        self._safe(self._on_data, key.data, data)

    def _closed(self, key: selectors.SelectorKey) -> None:
        self._drop(key.data)

    def _drop_all(self) -> None:
        for cid in self.clients():
            self._drop(cid)
