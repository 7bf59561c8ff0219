"""The CA, the certificates and the access control generated from the registry."""

from __future__ import annotations

import io
import json
import stat

import pytest
from cryptography import x509
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID
from rovnav import registry
from rovnav.errors import ConfigError

from rovnav_launcher import acl, cli, pki, pki_cli, router
from rovnav_launcher import zenoh_config as zc


@pytest.fixture
def folder(tmp_path):
    pki.init(tmp_path)
    return tmp_path


def _cert(path):
    return x509.load_pem_x509_certificate(path.read_bytes())


def test_an_issued_certificate_names_its_identity_and_chains_to_the_ca(folder):
    ident = pki.issue(folder, "pilot", "service")
    cert, ca = _cert(ident.cert), _cert(folder / "ca.crt")
    cert.verify_directly_issued_by(ca)
    assert cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == "pilot"
    assert pki.common_name(ident.cert) == "pilot"
    eku = cert.extensions.get_extension_for_class(x509.ExtendedKeyUsage).value
    assert ExtendedKeyUsageOID.CLIENT_AUTH in eku
    assert not cert.extensions.get_extension_for_class(x509.BasicConstraints).value.ca
    assert stat.S_IMODE(ident.key.stat().st_mode) == 0o600
    assert stat.S_IMODE((folder / "ca.key").stat().st_mode) == 0o600
    assert pki.load_index(folder) == {"pilot": {"role": "service"}}


def test_the_router_certificate_names_its_hosts(folder):
    ident = pki.issue(folder, "router", "router", hosts=["10.0.0.1", "rov.local"])
    san = _cert(ident.cert).extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert "rov.local" in san.get_values_for_type(x509.DNSName)
    assert "localhost" in san.get_values_for_type(x509.DNSName)
    assert {str(a) for a in san.get_values_for_type(x509.IPAddress)} >= {"10.0.0.1", "127.0.0.1"}


@pytest.mark.parametrize(("name", "role", "text"), [
    ("nosuch", "service", "named after its service"),
    ("pilot", "operator", "is a service name"),
    ("alice", "admin", "role must be"),
    ("al/ice", "operator", "identity name"),
    ("alice", "router", "router identity"),
])
def test_bad_identities_are_refused(folder, name, role, text):
    with pytest.raises(ValueError, match=text):
        pki.issue(folder, name, role)
    assert pki.load_index(folder) == {}


def test_a_second_init_keeps_the_ca_unless_forced(folder):
    before = (folder / "ca.crt").read_bytes()
    with pytest.raises(ConfigError, match="--force"):
        pki.init(folder)
    assert (folder / "ca.crt").read_bytes() == before
    pki.init(folder, force=True)
    assert (folder / "ca.crt").read_bytes() != before


def test_issue_without_a_ca_says_what_to_run(tmp_path):
    with pytest.raises(ConfigError, match="rovnav pki init"):
        pki.issue(tmp_path, "alice", "operator")


def _rules(name, role):
    return {m: keys for r in acl.rules_for(name, role) for m in r["messages"]
            for keys in [r["key_exprs"]]}


def test_each_service_puts_only_what_the_registry_says_it_publishes():
    for service in ("pilot", "gateway", "estimator", "sim"):
        puts = _rules(service, "service")["put"]
        want = {t.suffix for t in registry.TOPICS if t.publisher == service}
        assert {k.removeprefix("rov/*/") for k in puts} == want
        assert all(k.startswith(f"rov/*/{service}/") for k in puts)
    assert _rules("pilot", "service")["put"] == ["rov/*/pilot/thrusters", "rov/*/pilot/status"]
    assert all("pilot/thrusters" not in k for s in ("gateway", "estimator", "sim", "console")
               for k in _rules(s, "service").get("put", []))


def test_only_operators_and_their_services_query_command_rpcs():
    assert _rules("alice", "operator")["query"] == [acl.RPC_ALL]
    assert _rules("console", "service")["query"] == [acl.RPC_ALL]
    assert _rules("mavlink", "service")["query"] == [acl.RPC_ALL]
    for name, role in (("bob", "viewer"), ("gateway", "service"), ("pilot", "service")):
        queries = _rules(name, role)["query"]
        assert acl.RPC_ALL not in queries
        assert all("@rpc/pilot/" not in q for q in queries)
    assert "put" not in _rules("bob", "viewer")
    assert "declare_queryable" not in _rules("bob", "viewer")


def test_consoles_announce_control_and_their_instance_tokens_only():
    console = acl.rules_for("console", "service")
    assert any("put" in r["messages"] and "rov/*/console/control" in r["key_exprs"] for r in console)
    instances = [r for r in console if acl.CONSOLE_INSTANCES in r["key_exprs"]]
    assert len(instances) == 1 and "liveliness_token" in instances[0]["messages"]
    for name, role in (("pilot", "service"), ("bob", "viewer"), ("alice", "operator")):
        assert all(acl.CONSOLE_INSTANCES not in r["key_exprs"] for r in acl.rules_for(name, role))
        assert all("console/control" not in k for k in _rules(name, role).get("put", []))


def test_read_only_rpcs_exist_in_the_registry():
    names = {(r.service, r.name) for r in registry.RPCS}
    assert set(acl.READ_ONLY_RPCS) <= names


def test_the_access_control_denies_by_default_and_knows_every_identity(folder):
    for name, role in (("router", "router"), ("pilot", "service"), ("alice", "operator"),
                       ("bob", "viewer")):
        pki.issue(folder, name, role)
    doc = acl.access_control(pki.identities(folder))
    assert doc["enabled"] is True and doc["default_permission"] == "deny"
    assert {s["id"] for s in doc["subjects"]} == {"pilot", "alice", "bob"}
    ids = [r["id"] for r in doc["rules"]]
    assert len(ids) == len(set(ids))
    for policy in doc["policies"]:
        assert set(policy["rules"]) <= set(ids)


def test_router_and_client_configs_use_tls_only(folder):
    pki.issue(folder, "router", "router")
    pki.issue(folder, "pilot", "service")
    conf = zc.router_config(folder, ["tls/0.0.0.0:7447"])
    assert conf["transport"]["link"]["protocols"] == ["tls"]
    assert conf["transport"]["link"]["tls"]["enable_mtls"] is True
    with pytest.raises(ConfigError, match="tls/"):
        zc.router_config(folder, ["tcp/0.0.0.0:7447"])
    client = zc.client_config(folder, "pilot", ["tls/10.0.0.1:7447"], mount="/pki")
    assert client["transport"]["link"]["tls"]["connect_private_key"] == "/pki/pilot.key"
    with pytest.raises(ConfigError, match="rovnav pki issue"):
        zc.client_config(folder, "estimator", ["tls/10.0.0.1:7447"])


@pytest.mark.parametrize(("listen", "loopback"), [
    ("tcp/127.0.0.1:7447", True), ("tcp/localhost:7447", True), ("tcp/[::1]:7447", True),
    ("tcp/0.0.0.0:7447", False), ("tcp/[::]:7447", False), ("tcp/10.1.2.3:7447", False),
])
def test_beyond_loopback_a_plain_router_needs_insecure(listen, loopback):
    if loopback:
        assert router.check_listen([listen], None, insecure=False) is None
        return
    with pytest.raises(ConfigError, match="requires TLS"):
        router.check_listen([listen], None, insecure=False)
    assert "WARNING" in router.check_listen([listen], None, insecure=True)


def test_up_refuses_a_plain_wildcard_listen_and_says_so(capsys):
    assert cli.main(["up", "--check", "--listen", "tcp/0.0.0.0:7447"]) == 2
    assert "requires TLS" in capsys.readouterr().err
    assert cli.main(["up", "--check", "--insecure", "--listen", "tcp/0.0.0.0:7447"]) == 0


def test_pki_command_line_makes_a_working_folder(tmp_path, capsys):
    d = str(tmp_path / "p")
    assert pki_cli.main(["init", d]) == 0
    assert pki_cli.main(["issue", "alice", "--role", "operator", "--dir", d]) == 0
    assert pki_cli.main(["services", "--dir", d, "--san", "rov.local"]) == 0
    capsys.readouterr()
    assert pki_cli.main(["list", "--dir", d]) == 0
    listing = capsys.readouterr().out
    assert "alice (operator)" in listing and "pilot (service)" in listing
    assert pki_cli.main(["router-config", "--listen", "tls/0.0.0.0:7447", "--dir", d]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert "alice" in {s["id"] for s in doc["access_control"]["subjects"]}
    assert pki_cli.main(["issue", "pilot", "--role", "viewer", "--dir", d]) == 2
    assert "service name" in capsys.readouterr().err


def test_router_print_config(folder):
    out = io.StringIO()
    assert router.main(["--pki", str(folder), "--print-config"], out=out) == 0
    doc = json.loads(out.getvalue())
    assert doc["listen"]["endpoints"] == [router.TLS_LISTEN]
    assert (folder / "router.crt").is_file()
