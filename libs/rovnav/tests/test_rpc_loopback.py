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
