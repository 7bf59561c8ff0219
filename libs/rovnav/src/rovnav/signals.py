"""SIGINT/SIGTERM that set a ``threading.Event``, safely.

A Python signal handler runs in the main thread between two bytecodes, which can be in the
middle of that same thread's ``event.wait()`` or ``event.set()`` with the event's lock held
(a loop around ``stop.wait(0.1)``, or a second Ctrl-C landing while the first is handled: a
terminal sends SIGINT to every process of ``rovnav up`` and the launcher forwards another). A
handler that called ``event.set()`` would then wait for a lock its own thread holds, and the
process would hang instead of stopping. So the handler only writes a byte to a pipe, and one
watcher thread per process sets the events.

At exit the stop signals are ignored: CPython's finalization puts back the default action of
every signal it handled, so one more Ctrl-C landing in the last milliseconds of a clean stop
would kill the process with SIGINT instead of letting it exit 0.

    stop = threading.Event()
    set_on_stop_signals(stop)      # from the main thread; later calls add more events
"""

from __future__ import annotations

import atexit
import ctypes
import os
import signal
import sys
import threading
import weakref

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

_lock = threading.Lock()  # never taken by the handler itself
_events: weakref.WeakSet[threading.Event] = weakref.WeakSet()
_wake_fd: int | None = None


def _watch(read_fd: int) -> None:
    while os.read(read_fd, 64):
        with _lock:
            events = list(_events)
        for event in events:
            event.set()


def _on_signal(_signum, _frame) -> None:
    if _wake_fd is None:  # installed only after the pipe exists
        return
    try:
        os.write(_wake_fd, b"\0")
    except OSError:  # pipe full: the watcher has bytes to read already
        pass


def _ignore_stop_signals_at_exit(signals) -> None:
    if threading.current_thread() is threading.main_thread():
        for sig in signals:
            signal.signal(sig, signal.SIG_IGN)


def set_on_stop_signals(event: threading.Event, signals=STOP_SIGNALS) -> bool:
    """Have ``signals`` set ``event`` (as well as every event registered before). Only the
    main thread can install signal handlers: elsewhere nothing is installed and False is
    returned. Calling it again re-installs the handlers (after a library replaced them)."""
    global _wake_fd
    if threading.current_thread() is not threading.main_thread():
        return False
    with _lock:
        if _wake_fd is None:
            read_fd, write_fd = os.pipe()
            os.set_blocking(write_fd, False)
            threading.Thread(target=_watch, args=(read_fd,), name="stop-signals", daemon=True).start()
            _wake_fd = write_fd
            # Registered first, so among atexit hooks (run last-first) it runs last.
            atexit.register(_ignore_stop_signals_at_exit, STOP_SIGNALS)
        _events.add(event)
    for sig in signals:
        signal.signal(sig, _on_signal)
    return True


PARENT_ENV = "ROVNAV_PARENT_PID"
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(sig: int = signal.SIGTERM) -> bool:
    """If started by ``rovnav up`` (``$ROVNAV_PARENT_PID`` set), get ``sig`` when the launcher
    dies, however it dies (kill -9 too): Linux's ``PR_SET_PDEATHSIG`` through ctypes, so a
    killed launcher leaves no orphans to join the next system. A launcher that died before
    this call (the child was still importing) is caught by comparing the parent's pid. The
    variable is removed so this process's own children do not inherit the rule. Returns
    whether the rule is in place (False: not started by the launcher, or not Linux)."""
    parent = os.environ.pop(PARENT_ENV, "")
    if not parent.isdigit() or not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"prctl(PR_SET_PDEATHSIG): {os.strerror(err)}")
    if os.getppid() != int(parent):
        os.kill(os.getpid(), sig)  # the launcher is already gone
    return True
