"""The gateway's RPC handlers: ``navmodule`` and ``status``.

``navmodule`` waits up to a second for the module's MSG_ACK; like every RPC it runs in the
shell's worker pool (:meth:`rovnav.service.ServiceShell.rpc`), never on Zenoh's callback thread,
which also carries the thruster demands. The gateway serves no surface pressure: pressure goes
out in counts and pascals, and depth is the estimator's (its ``calibrate`` measures the surface).
"""

from __future__ import annotations

from typing import Callable

from rovnav.errors import LinkError, RequestError

from rovnav_gateway.can_link import AckWaiter
from rovnav_gateway.navmodule_requests import RefusedError, command_frame

ACK_TIMEOUT_S = 1.0


class GatewayRpc:
    """Handlers taking the decoded request (or None) and returning the reply fields.

    ``send(frame_id, data)`` puts one CAN frame on the bus (LinkError if it cannot);
    ``counters()`` gives ``{"can": {...}, "icb": {...}}``.
    """

    def __init__(self, waiter: AckWaiter, send: Callable[[int, bytes], None],
                 counters: Callable[[], dict], ack_timeout_s: float = ACK_TIMEOUT_S):
        self.waiter, self.send = waiter, send
        self.counters, self.ack_timeout_s = counters, ack_timeout_s

    def navmodule(self, request: dict | None) -> dict:
        # validate before taking a token, so a bad request costs nothing and sends nothing
        command = command_frame(request, 0).command
        token = self.waiter.expect(command)
        frame = command_frame(request, token)
        try:
            self.send(frame.frame_id, frame.data)
        except LinkError as err:
            self.waiter.cancel(token, frame.command)
            raise RequestError(str(err)) from err
        ack = self.waiter.wait(token, frame.command, self.ack_timeout_s)
        if ack is None:
            raise RequestError(f"no MSG_ACK from the navigation module within {self.ack_timeout_s:g} s "
                               f"({frame.command}, token {token})")
        if not ack.accepted:
            raise RefusedError(ack.result, ack.value)
        return {"command": frame.command, "result": ack.result, "value": ack.value, "token": token}

    def status(self, request: dict | None) -> dict:
        return self.counters()
