"""The shell every rovnav service shares: session, liveliness, typed pub/sub, RPCs, shutdown.

A service's ``main()`` builds its pure core, then lets a :class:`ServiceShell` own the I/O::

    with ServiceShell("estimator", opts, announce=False) as shell:
        pub = shell.publisher(shell.keys.estimator_state)
        shell.subscribe(shell.keys.navmodule, NavModuleSample, on_sample)
        shell.rpc("params", core.handle_params)
        shell.run_until_stopped()    # declares the liveliness token, then blocks

The token goes out after the RPCs are declared: a client that sees it can call them at once.
RPC handlers run in the shell's worker pool, so a handler may block (a calibration collects
seconds of samples) without holding up Zenoh's callback thread and the queries behind it.
Malformed samples are counted per key in ``shell.dropped`` and logged (rate-limited), never
raised into Zenoh's callback thread. Every sample is bounded before it is decoded
(:mod:`rovnav.bounds`: size, repeated and non-string keys). Every RPC request is checked
against its declared schema (:mod:`rovnav.requests`) before the handler runs. A rovnav service
may publish and serve only what :mod:`rovnav.registry` declares for it (ValueError otherwise).
"""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter, deque
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable, TypeVar

import zenoh

from rovnav import registry, requests, rpc
from rovnav.bounds import MAX_PAYLOAD_BYTES, unpack_sample
from rovnav.errors import MessageError
from rovnav.keys import VehicleKeys
from rovnav.messages import VideoFrame, encode, from_dict
from rovnav.session import SessionOptions, open_session
from rovnav.signals import set_on_stop_signals

T = TypeVar("T")

RPC_WORKERS = 4  # concurrent RPC handlers per service; a fifth request queues
MAX_FRAME_BYTES = 8 * 1024 * 1024  # a video frame (JPEG); every other sample: MAX_PAYLOAD_BYTES


class Publisher:
    """A Zenoh publisher that stamps ``seq`` and encodes schema instances."""

    def __init__(self, session: zenoh.Session, key: str, stamp_publish_time: bool = False,
                 **options: Any):
        """``options`` go to ``declare_publisher`` (``express``, ``priority``, ...).
        ``stamp_publish_time`` adds ``publish_t`` (wall s) to every sample, so subscribers can
        tell the publisher's own processing time from the network's."""
        self.key = key
        self._pub = session.declare_publisher(key, **options)
        self.seq = 0
        self._stamp = stamp_publish_time

    def put(self, msg: Any) -> None:
        """Publish ``msg`` (schema instance or dict); its ``seq`` is set here."""
        if isinstance(msg, dict):
            msg["seq"] = self.seq
            if self._stamp:
                msg["publish_t"] = time.time()
        else:
            msg.seq = self.seq
            if self._stamp:
                msg.publish_t = time.time()
        self.seq += 1
        self._pub.put(encode(msg))

    def undeclare(self) -> None:
        self._pub.undeclare()


class _Batcher(threading.Thread):
    """The worker behind :meth:`ServiceShell.subscribe_batches`; ``undeclare`` stops it."""

    def __init__(self, shell: ServiceShell, key: str, decode_raw: Callable[[bytes], Any],
                 on_batch: Callable[[list], None]):
        super().__init__(name=f"{shell.name}-batch", daemon=True)
        self.shell, self.key, self.decode_raw, self.on_batch = shell, key, decode_raw, on_batch
        self.subscriber: Any = None
        self.batches = 0  # wake-ups that found samples, and the samples they drained
        self.samples = 0
        self._queue: deque[tuple[bytes, float]] = deque()  # append/popleft are thread-safe
        self._wake = threading.Event()
        self._stop = threading.Event()

    def offer(self, raw: bytes, received_s: float) -> None:
        self._queue.append((raw, received_s))
        self._wake.set()

    def run(self) -> None:
        queue, pop = self._queue, self._queue.popleft
        while not self._stop.is_set():
            self._wake.wait(0.1)
            self._wake.clear()  # before draining: a sample queued from here on wakes us again
            batch = []
            while queue:
                raw, received_s = pop()
                try:
                    if len(raw) > MAX_PAYLOAD_BYTES:  # the same size limit as subscribe()
                        raise MessageError(f"sample of {len(raw)} bytes, more than "
                                           f"{MAX_PAYLOAD_BYTES}")
                    batch.append((self.decode_raw(raw), received_s))
                except MessageError as err:
                    self.shell._count_drop(self.key, err)
            if not batch:
                continue
            self.batches += 1
            self.samples += len(batch)
            try:
                self.on_batch(batch)
            except Exception as err:  # noqa: BLE001 - the worker must keep draining
                self.shell.log.exception("batch handler for %s failed", self.key)
                self.shell._count_drop(self.key, err)

    def undeclare(self) -> None:
        if self.subscriber is not None:
            self.subscriber.undeclare()
            self.subscriber = None
        self._stop.set()
        self._wake.set()
        if self.is_alive() and threading.current_thread() is not self:
            self.join(5.0)


class ServiceShell:
    def __init__(self, name: str, opts: SessionOptions, session: zenoh.Session | None = None,
                 announce: bool = True):
        """``announce=False`` defers the liveliness token to :meth:`announce` (or
        :meth:`run_until_stopped`), so a service can declare its RPCs before it says it is alive.
        Signal handlers go in first, so a SIGTERM during start-up is a clean stop."""
        self.name = name
        self.opts = opts
        self.keys = VehicleKeys(opts.vehicle)
        self.log = logging.getLogger(f"rovnav.{name}")
        self.stop_event = threading.Event()
        self.dropped: Counter[str] = Counter()
        self._last_drop_log = 0.0
        self._declared: list[Any] = []
        self._token: Any = None
        self._rpc_pool: ThreadPoolExecutor | None = None
        self.install_signal_handlers()
        self._owns_session = session is None
        self.session = session if session is not None else \
            open_session(opts, wait=True, stop=self.stop_event)
        if announce:
            self.announce()

    def announce(self) -> None:
        """Declare the liveliness token ``rov/<v>/@alive/<name>`` (once)."""
        if self._token is None:
            self._token = self.session.liveliness().declare_token(self.keys.alive(self.name))

    # --- declarations --------------------------------------------------------------------
    def publisher(self, key: str, stamp_publish_time: bool = False, **options: Any) -> Publisher:
        """A publisher on ``key``; ``options`` as zenoh's ``declare_publisher`` (for a stream
        that must not wait for batching: ``express=True``)."""
        registry.check_publisher(self.name, key)
        pub = Publisher(self.session, key, stamp_publish_time, **options)
        self._declared.append(pub)
        return pub

    def subscribe(self, key: str, cls: type[T] | None, callback: Callable[..., None]) -> Any:
        """Subscribe to ``key``; ``callback(msg, key)`` gets a decoded ``cls`` (or raw bytes
        when ``cls`` is None). Decode errors and callback errors are counted and logged."""
        max_bytes = MAX_FRAME_BYTES if cls is VideoFrame or cls is None else MAX_PAYLOAD_BYTES

        def on_sample(sample: zenoh.Sample) -> None:
            key_str = str(sample.key_expr)
            try:
                raw = sample.payload.to_bytes()
                if cls is None:
                    msg: Any = raw
                else:
                    msg = from_dict(cls, unpack_sample(raw, max_bytes))
            except MessageError as err:
                self._count_drop(key_str, err)
                return
            try:
                callback(msg, key_str)
            except Exception as err:  # noqa: BLE001 - never kill Zenoh's callback thread
                self.log.exception("handler for %s failed", key_str)
                self._count_drop(key_str, err)

        sub = self.session.declare_subscriber(key, on_sample)
        self._declared.append(sub)
        return sub

    def subscribe_batches(self, key: str, decode_raw: Callable[[bytes], T],
                          on_batch: Callable[[list[tuple[T, float]]], None],
                          clock: Callable[[], float] = time.monotonic) -> Any:
        """Subscribe to a fast stream (hundreds to thousands of samples a second): Zenoh's
        thread only queues each payload with its receipt time ``clock()``; one worker thread
        wakes up, decodes *every* pending sample with ``decode_raw`` (MessageError: counted and
        dropped) and hands them to ``on_batch([(msg, received_s), ...])`` in one call, in
        arrival order. Nothing is dropped for being late: under load batches grow, not losses."""
        batcher = _Batcher(self, key, decode_raw, on_batch)
        batcher.subscriber = self.session.declare_subscriber(
            key, lambda sample: batcher.offer(sample.payload.to_bytes(), clock()))
        batcher.start()
        self._declared.append(batcher)
        return batcher

    def rpc(self, name: str, handler: rpc.Handler, config: type | None = None) -> Any:
        """Serve ``rov/<v>/@rpc/<service>/<name>``: ``handler`` runs in the shell's worker pool
        and may block; the queryable is returned. Requests are checked against the RPC's schema
        in :mod:`rovnav.requests` first; ``config`` is the settings class of a config RPC
        (``requests.CONFIG_RPCS``), whose fields and ranges are its schema."""
        registry.check_rpc(self.name, name)
        if (self.name, name) in requests.CONFIG_RPCS and config is None:
            raise ValueError(f"{self.name}/{name} sets a config: pass its class as config=")
        schema = requests.schema_for(self.name, name, config)
        if self._rpc_pool is None:
            self._rpc_pool = ThreadPoolExecutor(max_workers=RPC_WORKERS,
                                                thread_name_prefix=f"{self.name}-rpc")
        q = rpc.serve(self.session, self.keys.rpc(self.name, name), handler, self._rpc_pool,
                      schema)
        self._declared.append(q)
        return q

    def _count_drop(self, key: str, err: Exception) -> None:
        self.dropped[key] += 1
        now = time.monotonic()
        if now - self._last_drop_log > 5.0:
            self._last_drop_log = now
            self.log.warning("dropped malformed sample on %s (%d so far): %s",
                             key, self.dropped[key], err)

    # --- lifetime ------------------------------------------------------------------------
    def install_signal_handlers(self) -> None:
        """SIGINT/SIGTERM set the stop event (only possible from the main thread)."""
        set_on_stop_signals(self.stop_event)

    def run_until_stopped(self, tick: Callable[[], None] | None = None,
                          period_s: float = 0.1) -> None:
        """Block until a stop signal, calling ``tick()`` every ``period_s`` if given."""
        self.install_signal_handlers()
        self.announce()
        while not self.stop_event.is_set():
            if tick is not None:
                tick()
            self.stop_event.wait(period_s)

    def close(self) -> None:
        """Undeclare everything, let running RPC handlers finish (the stop event is set first,
        so a handler waiting on it returns at once), then close the session if it is ours."""
        self.stop_event.set()
        for item in reversed(self._declared):
            try:
                item.undeclare()
            except Exception:  # noqa: BLE001 - closing must finish
                pass
        self._declared.clear()
        if self._rpc_pool is not None:
            self._rpc_pool.shutdown(wait=True, cancel_futures=True)
            self._rpc_pool = None
        if self._token is not None:
            try:
                self._token.undeclare()
            except Exception:  # noqa: BLE001
                pass
            self._token = None
        if self._owns_session:
            self.session.close()

    def __enter__(self) -> ServiceShell:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
