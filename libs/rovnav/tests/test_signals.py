"""Stop signals set the event even when they land while the main thread holds its lock."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from rovnav.signals import set_on_stop_signals


@pytest.fixture
def restore_handlers():
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    yield
    for sig, handler in saved.items():
        signal.signal(sig, handler)


@pytest.mark.timeout(20)
def test_signal_inside_the_events_own_lock_does_not_deadlock(restore_handlers):
    stop = threading.Event()
    assert set_on_stop_signals(stop)
    # The main thread inside Event.wait()/set() holds the event's (non-reentrant) lock; a
    # handler that called stop.set() here would wait for itself forever.
    with stop._cond:  # noqa: SLF001 - the lock Event.wait/set hold
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.05)  # both handlers have run by now, in this thread
    assert stop.wait(5.0)


@pytest.mark.timeout(20)
def test_every_registered_event_is_set(restore_handlers):
    first, second = threading.Event(), threading.Event()
    set_on_stop_signals(first)
    set_on_stop_signals(second)
    os.kill(os.getpid(), signal.SIGTERM)
    assert first.wait(5.0) and second.wait(5.0)


def test_off_the_main_thread_nothing_is_installed():
    result = []
    t = threading.Thread(target=lambda: result.append(set_on_stop_signals(threading.Event())))
    t.start()
    t.join()
    assert result == [False]


@pytest.mark.timeout(60)
def test_a_burst_of_signals_stops_a_waiting_loop():
    """The shape of every service's main loop (``while not stop.wait(...)``) under a burst of
    SIGINTs, as when Ctrl-C reaches it both from the terminal and from the launcher. Signals
    still arriving while the interpreter finalizes must not turn the clean stop into a death by
    SIGINT (exit -2)."""
    child = textwrap.dedent("""
        import sys, threading
        from rovnav.signals import set_on_stop_signals
        stop = threading.Event()
        set_on_stop_signals(stop)
        print("ready", flush=True)
        while not stop.wait(0.0001):
            pass
        print("stopped", flush=True)
    """)
    for _ in range(5):
        proc = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, text=True)
        try:
            assert proc.stdout.readline().strip() == "ready"
            # Keep signalling until the process has gone, so some land during its finalization.
            deadline = time.monotonic() + 10.0
            while proc.poll() is None and time.monotonic() < deadline:
                proc.send_signal(signal.SIGINT)
                time.sleep(0.0002)
            assert proc.wait(10) == 0
            assert proc.stdout.read().strip() == "stopped"
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
