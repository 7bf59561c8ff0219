"""Zenoh configuration files for a rovnav system over mTLS: the router's and one per client.

The router listens on ``tls/`` endpoints only, requires a client certificate signed by the
system's CA (``enable_mtls``) and applies the generated ``access_control``; each client
connects with its own certificate. The files are JSON (valid JSON5), in zenoh's own format,
so ``zenohd -c router.json5`` and ``--zenoh-config NAME.json5`` read them as they are.
"""

from __future__ import annotations

import ipaddress
import json
from pathlib import Path
from typing import Any

from rovnav.errors import ConfigError

from rovnav_launcher import acl, pki


def endpoint_host(endpoint: str) -> str:
    """``tls/HOST:PORT`` -> ``HOST`` (brackets of an IPv6 address removed)."""
    _, _, addr = endpoint.partition("/")
    host = addr.rpartition(":")[0]
    return host.strip("[]")


def is_loopback(endpoint: str) -> bool:
    """Whether ``endpoint`` only listens on this machine (``localhost`` and 127/8, ::1)."""
    host = endpoint_host(endpoint.split("#")[0])
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_tls_endpoints(endpoints: list[str]) -> None:
    for ep in endpoints:
        if not ep.startswith("tls/"):
            raise ConfigError(f"with certificates the router listens on tls/ endpoints only, "
                              f"got {ep!r}")


def _tls(root: Path, ident: pki.Identity, side: str, mount: str | None) -> dict[str, Any]:
    """``mount``: where the PKI folder is seen by the program that reads the file (a
    container's volume), else the folder's absolute path here."""
    def where(path: Path) -> str:
        return f"{mount.rstrip('/')}/{path.name}" if mount else str(path.resolve())

    return {"root_ca_certificate": where(root / pki.CA_CERT),
            f"{side}_certificate": where(ident.cert),
            f"{side}_private_key": where(ident.key),
            "enable_mtls": True}


def router_config(pki_dir: str | Path, listen: list[str],
                  mount: str | None = None) -> dict[str, Any]:
    """The router's config: TLS listen endpoints, mTLS, the generated ACL."""
    check_tls_endpoints(listen)
    root = Path(pki_dir)
    idents = pki.identities(root)
    router = next((i for i in idents if i.role == "router"), None)
    if router is None:
        raise ConfigError(f"no router certificate in {root}; run "
                          f"`rovnav pki issue router --role router --dir {root} --san HOST`")
    return {
        "mode": "router",
        "listen": {"endpoints": list(listen)},
        "connect": {"endpoints": []},
        "scouting": {"multicast": {"enabled": False}},
        "transport": {"link": {"protocols": ["tls"], "tls": _tls(root, router, "listen", mount)}},
        "access_control": acl.access_control(idents),
    }


def client_config(pki_dir: str | Path, name: str, connect: list[str],
                  mount: str | None = None) -> dict[str, Any]:
    """A client's config: connect to ``connect`` (tls/) with ``name``'s certificate."""
    check_tls_endpoints(connect)
    root = Path(pki_dir)
    ident = pki.identity(root, name)
    return {
        "mode": "client",
        "connect": {"endpoints": list(connect)},
        "scouting": {"multicast": {"enabled": False}},
        "transport": {"link": {"protocols": ["tls"], "tls": _tls(root, ident, "connect", mount)}},
    }


def write(path: Path, config: dict[str, Any]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")
    return path
