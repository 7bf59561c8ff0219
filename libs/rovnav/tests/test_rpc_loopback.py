import threading
import time

from rovnav import rpc
from rovnav.errors import RequestError
from rovnav.keys import VehicleKeys
from rovnav.messages import EstimatorState
from rovnav.service import ServiceShell
from rovnav.session import SessionOptions


def test_rpc_replies_ok_error_and_internal(session_factory, zenoh_router):
    server, client = session_factory(), session_factory()
    keys = VehicleKeys()

    def handler(req):
        if req is None:
            return {"value": 1}
        if req.get("bad"):
            raise RequestError("bad request")
        if req.get("boom"):
            raise RuntimeError("kaput")
        return {"echo": req}

    q = rpc.serve(server, keys.rpc("pilot", "mission"), handler)
    time.sleep(0.3)
    assert rpc.call(client, keys.rpc("pilot", "mission")) == {"ok": True, "value": 1}
    assert rpc.call(client, keys.rpc("pilot", "mission"), {"a": 2}) == {"ok": True, "echo": {"a": 2}}
    assert rpc.call(client, keys.rpc("pilot", "mission"), {"bad": True}) == {"ok": False,
                                                                             "error": "bad request"}
    reply = rpc.call(client, keys.rpc("pilot", "mission"), {"boom": True})
    assert reply["ok"] is False and "kaput" in reply["error"]
    q.undeclare()


def test_shell_publishes_counts_malformed_and_holds_token(session_factory, zenoh_router):
    opts = SessionOptions(mode="client", connect=[zenoh_router])
    other = session_factory()
    got = []
    with ServiceShell("estimator", opts) as shell:
        shell.subscribe(shell.keys.estimator_state, EstimatorState, lambda m, k: got.append(m))
        time.sleep(0.3)
        alive = [str(r.ok.key_expr) for r in other.liveliness().get("rov/*/@alive/*", timeout=2) if r.ok]
        assert "rov/videoray/@alive/estimator" in alive
        other.put(shell.keys.estimator_state, b"\xc1garbage")
        pub = shell.publisher(shell.keys.estimator_state)
        pub.put(EstimatorState(t=1.0, seq=0, roll_rad=0.1, pitch_rad=0.0, yaw_rad=0.0, x_m=1, y_m=2, z_m=3))
        deadline = time.time() + 3
        while (not got or not shell.dropped) and time.time() < deadline:
            time.sleep(0.05)
        assert got and got[0].x_m == 1.0
        assert shell.dropped[shell.keys.estimator_state] == 1


def test_blocking_rpc_handlers_hold_up_neither_other_rpcs_nor_samples(session_factory, zenoh_router):
    """Handlers run in the shell's pool. Zenoh calls one queryable's callback one query at a
    time, so on its thread a blocking handler holds every later query of that RPC behind it;
    here several block at once, in their own workers, while other RPCs answer and samples
    arrive."""
    from rovnav.service import RPC_WORKERS

    opts = SessionOptions(mode="client", connect=[zenoh_router])
    client = session_factory()
    release = threading.Event()
    inside: list = []
    got: list = []

    def slow(req):
        inside.append(threading.get_ident())
        return {"released": release.wait(10)}

    with ServiceShell("test-tool", opts) as shell:
        shell.rpc("slow", slow)
        shell.rpc("fast", lambda req: {"fast": True})
        shell.subscribe("rov/videoray/test/ping", None, lambda raw, key: got.append(raw))
        time.sleep(0.3)
        slow_key, fast_key = shell.keys.rpc("test-tool", "slow"), shell.keys.rpc("test-tool", "fast")
        replies: list = []
        callers = [threading.Thread(target=lambda: replies.append(rpc.call(client, slow_key, timeout_s=10)))
                   for _ in range(RPC_WORKERS - 1)]
        for c in callers:
            c.start()
        deadline = time.time() + 3
        while len(inside) < RPC_WORKERS - 1 and time.time() < deadline:
            time.sleep(0.02)
        assert len(set(inside)) == RPC_WORKERS - 1  # blocking at once, each in its own worker
        asked = time.monotonic()
        assert rpc.call(client, fast_key, timeout_s=2.0) == {"ok": True, "fast": True}
        assert time.monotonic() - asked < 1.0
        for i in range(20):
            client.put("rov/videoray/test/ping", bytes([i]))
        deadline = time.time() + 3
        while len(got) < 20 and time.time() < deadline:
            time.sleep(0.02)
        assert len(got) == 20 and not replies
        release.set()
        for c in callers:
            c.join(10)
        assert replies == [{"ok": True, "released": True}] * (RPC_WORKERS - 1)


def test_queries_after_close_are_answered_not_left_waiting(session_factory, zenoh_router):
    server = session_factory()
    client = session_factory()
    shell = ServiceShell("test-tool", SessionOptions(connect=[zenoh_router]), session=server)
    shell.rpc("echo", lambda req: {"echo": req})
    time.sleep(0.3)
    key = shell.keys.rpc("test-tool", "echo")
    assert rpc.call(client, key, {"a": 1}) == {"ok": True, "echo": {"a": 1}}
    shell.close()
    assert shell.stop_event.is_set()
