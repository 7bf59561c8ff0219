"""Helpers for tests over mTLS with access control: a PKI, a TLS router, client sessions."""

from __future__ import annotations

import json
from pathlib import Path

import zenoh

from rovnav_launcher import pki
from rovnav_launcher import zenoh_config as zc

SERVICE_NAMES = ("sim", "gateway", "estimator", "pilot", "console")


def make_pki(folder: Path, services=SERVICE_NAMES, operators=("alice",), viewers=("bob",),
             router_hosts=()) -> Path:
    pki.init(folder)
    pki.issue(folder, "router", "router", hosts=list(router_hosts))
    for name in services:
        pki.issue(folder, name, "service")
    for name in operators:
        pki.issue(folder, name, "operator")
    for name in viewers:
        pki.issue(folder, name, "viewer")
    return folder


def tls_router(folder: Path, endpoint: str) -> zenoh.Session:
    return zenoh.open(zenoh.Config.from_json5(json.dumps(zc.router_config(folder, [endpoint]))))


def client_config(folder: Path, name: str, endpoint: str) -> zenoh.Config:
    return zenoh.Config.from_json5(json.dumps(zc.client_config(folder, name, [endpoint])))


def client(folder: Path, name: str, endpoint: str) -> zenoh.Session:
    return zenoh.open(client_config(folder, name, endpoint))


def tls_section(folder: Path, name: str) -> dict:
    """zenoh's ``transport/link/tls`` for identity ``name`` of ``folder``."""
    return {"root_ca_certificate": str(folder / "ca.crt"),
            "connect_certificate": str(folder / f"{name}.crt"),
            "connect_private_key": str(folder / f"{name}.key"), "enable_mtls": True}


def anonymous_config(endpoint: str, ca: Path | None = None) -> zenoh.Config:
    """A client with no certificate of its own (it may trust the CA, to get as far as it can)."""
    conf: dict = {"mode": "client", "connect": {"endpoints": [endpoint]},
                  "scouting": {"multicast": {"enabled": False}}}
    if ca is not None:
        conf["transport"] = {"link": {"tls": {"root_ca_certificate": str(ca)}}}
    return zenoh.Config.from_json5(json.dumps(conf))
