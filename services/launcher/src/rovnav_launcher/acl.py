"""Zenoh ``access_control`` for a rovnav router, generated from the registry and the PKI index.

Who may do what is derived, never written by hand: a service may put the keys
:mod:`rovnav.registry` names it the publisher of, serve its own RPCs and announce its own
liveliness token; operators (and the services that carry an operator's commands: the console
and the MAVLink bridge) may query every RPC; viewers may subscribe and query the RPCs that
change nothing whatever their body. Everything else is denied (``default_permission: deny``),
so a certificate whose name is not in the index can connect but do nothing.

Rules are on the router's ingress, i.e. on what a client sends; what the router forwards
(egress) is allowed to every known identity, since a viewer can only receive what someone
allowed to send has sent. ``*`` and ``**`` never match ``@`` chunks, so the ``@rpc`` and
``@alive`` keys are spelled out.
"""

from __future__ import annotations

from typing import Any, Iterable

from rovnav import registry
from rovnav.keys import ROOT

from rovnav_launcher.pki import Identity

VEHICLE = f"{ROOT}/*"
# Services that pass an operator's commands on: the web console (its operator login) and the
# MAVLink bridge (QGroundControl's commands).
OPERATOR_SERVICES = ("console", "mavlink")
# RPCs that only read, whatever the request's body: viewers may query these.
READ_ONLY_RPCS = (("gateway", "status"), ("mavlink", "status"), ("tracker", "calibration"))
# Keys an operator puts itself: its heartbeat while it commands (see the pilot's arming).
OPERATOR_PUTS = (f"{VEHICLE}/operator/**",)

_SUBSCRIBE = ("declare_subscriber",)
_LIVELINESS_READ = ("declare_liveliness_subscriber", "liveliness_query")
_ALL_MESSAGES = ("put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
                 "liveliness_token", "declare_liveliness_subscriber", "liveliness_query")
SAMPLES = f"{VEHICLE}/**"
RPC_ALL = f"{VEHICLE}/@rpc/*/*"
ALIVE_ALL = f"{VEHICLE}/@alive/*"
# Each console process's own token, so the consoles of a vehicle know when a holder of control
# has gone (console/control in docs/api.md).
CONSOLE_INSTANCES = f"{VEHICLE}/@console/*"


def published_keys(service: str) -> list[str]:
    """Key expressions ``service`` may put: its registry topics (``<camera>`` is one chunk)."""
    return [f"{VEHICLE}/{t.suffix.replace('<camera>', '*')}" for t in registry.TOPICS
            if t.publisher == service]


def _rule(rule_id: str, messages: Iterable[str], keys: Iterable[str],
          flows: Iterable[str] = ("ingress",)) -> dict[str, Any]:
    return {"id": rule_id, "permission": "allow", "flows": list(flows),
            "messages": list(messages), "key_exprs": list(keys)}


def rules_for(name: str, role: str) -> list[dict[str, Any]]:
    """The ingress rules of one identity (ids are unique per identity)."""
    out = [_rule(f"{name}:watch", _SUBSCRIBE, (SAMPLES,)),
           _rule(f"{name}:alive-watch", _LIVELINESS_READ, (ALIVE_ALL,))]
    if role == "service":
        puts = published_keys(name)
        if puts:
            out.append(_rule(f"{name}:publish", ("put", "delete"), puts))
        out.append(_rule(f"{name}:serve", ("declare_queryable", "reply"),
                         (f"{VEHICLE}/@rpc/{name}/*",)))
        out.append(_rule(f"{name}:alive", ("liveliness_token",), (f"{VEHICLE}/@alive/{name}",)))
        if name == "console":
            out.append(_rule(f"{name}:instances", ("liveliness_token", *_LIVELINESS_READ),
                             (CONSOLE_INSTANCES,)))
    if role == "operator" or (role == "service" and name in OPERATOR_SERVICES):
        out.append(_rule(f"{name}:command", ("query",), (RPC_ALL,)))
        out.append(_rule(f"{name}:heartbeat", ("put",), OPERATOR_PUTS))
    elif role in ("viewer", "service"):
        out.append(_rule(f"{name}:read", ("query",),
                         [f"{VEHICLE}/@rpc/{s}/{n}" for s, n in READ_ONLY_RPCS]))
    return out


def access_control(idents: Iterable[Identity]) -> dict[str, Any]:
    """The ``access_control`` section for a router whose clients are ``idents``."""
    rules: list[dict[str, Any]] = []
    subjects: list[dict[str, Any]] = []
    policies: list[dict[str, Any]] = []
    members = [i for i in idents if i.role != "router"]
    for ident in members:
        own = rules_for(ident.name, ident.role)
        rules.extend(own)
        subjects.append({"id": ident.name, "cert_common_names": [ident.name]})
        policies.append({"id": ident.name, "rules": [r["id"] for r in own],
                         "subjects": [ident.name]})
    if members:
        rules.append(_rule("deliver", _ALL_MESSAGES, (SAMPLES, RPC_ALL, ALIVE_ALL, CONSOLE_INSTANCES),
                           ("egress",)))
        policies.append({"id": "deliver", "rules": ["deliver"],
                         "subjects": [i.name for i in members]})
    return {"enabled": True, "default_permission": "deny", "rules": rules,
            "subjects": subjects, "policies": policies}


def describe(idents: Iterable[Identity]) -> list[str]:
    """One line per identity saying what the ACL lets it do (``rovnav router --check``)."""
    lines = []
    for ident in idents:
        if ident.role == "router":
            continue
        parts = []
        for rule in rules_for(ident.name, ident.role):
            parts.append(f"{'/'.join(rule['messages'])} {' '.join(rule['key_exprs'])}")
        lines.append(f"{ident.name} ({ident.role}): " + "; ".join(parts))
    return lines
