"""A small certificate authority for a rovnav system: one certificate per identity.

Zenoh's TLS transport (rustls) authenticates both ends with certificates signed by one CA
(``enable_mtls``), and its access control names who may do what by the certificate's common
name (``cert_common_names``). So every service, operator and viewer gets its own key and
certificate, CN = the identity's name, and the router's ACL is generated from the list kept
here (``identities.json``): the role of each name.

Layout of a PKI folder::

    ca.crt  ca.key            the CA (keep ca.key off the vehicle: it signs new identities)
    NAME.crt NAME.key         one identity; keys are written 0600
    identities.json           {"NAME": {"role": "service|operator|viewer|router"}}

Keys are ECDSA P-256 (rustls and every browser accept them); everything is done with the
``cryptography`` package, nothing is shelled out.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import json
import os
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from rovnav.errors import ConfigError
from rovnav.keys import SERVICES, check_chunk

ROLES = ("service", "operator", "viewer", "router")
CA_CERT, CA_KEY, INDEX = "ca.crt", "ca.key", "identities.json"
ROUTER_NAME = "router"
DEFAULT_DAYS = 825  # the longest leaf lifetime browsers accept; the CA lives ten years
CA_DAYS = 3650
# Names the router answers to on a single machine; `--san` adds the vehicle's address/hostname.
LOCAL_NAMES = ("localhost", "127.0.0.1", "::1")


@dataclass(frozen=True)
class Identity:
    name: str
    role: str
    cert: Path
    key: Path


def _now() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


def _write_key(path: Path, key: ec.EllipticCurvePrivateKey) -> None:
    data = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                             serialization.NoEncryption())
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.chmod(path, 0o600)


def _write_cert(path: Path, cert: x509.Certificate) -> None:
    path.write_bytes(cert.public_bytes(serialization.Encoding.PEM))


def init(folder: str | Path, name: str = "rovnav CA", force: bool = False) -> Path:
    """Create ``folder`` with a new CA; ConfigError if a CA is already there (unless
    ``force``: every certificate it signed stops being trusted)."""
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    if (root / CA_KEY).exists() and not force:
        raise ConfigError(f"{root / CA_KEY} exists; a new CA would orphan every certificate it "
                          "signed (use --force to replace it)")
    key = ec.generate_private_key(ec.SECP256R1())
    subject = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)])
    now = _now()
    cert = (x509.CertificateBuilder().subject_name(subject).issuer_name(subject)
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5))
            .not_valid_after(now + dt.timedelta(days=CA_DAYS))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                         content_commitment=False, key_encipherment=False,
                                         data_encipherment=False, key_agreement=False,
                                         encipher_only=False, decipher_only=False), critical=True)
            .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()),
                           critical=False)
            .sign(key, hashes.SHA256()))
    _write_key(root / CA_KEY, key)
    _write_cert(root / CA_CERT, cert)
    if not (root / INDEX).exists() or force:
        _save_index(root, {})
    return root / CA_CERT


def check_identity(name: str, role: str) -> None:
    """ValueError for a name or role the ACL could not use."""
    check_chunk(name, "identity name")
    if role not in ROLES:
        raise ValueError(f"role must be one of {', '.join(ROLES)}, got {role!r}")
    if role == "service" and name not in SERVICES:
        raise ValueError(f"a service identity is named after its service ({', '.join(SERVICES)}), "
                         f"got {name!r}")
    if role != "service" and name in SERVICES:
        raise ValueError(f"{name!r} is a service name; give the {role} another name")
    if (role == "router") != (name == ROUTER_NAME):
        raise ValueError(f"the router identity is named {ROUTER_NAME!r} with role router")


def _san(names: list[str]) -> x509.SubjectAlternativeName:
    entries: list[x509.GeneralName] = []
    for n in names:
        try:
            entries.append(x509.IPAddress(ipaddress.ip_address(n)))
        except ValueError:
            entries.append(x509.DNSName(n))
    return x509.SubjectAlternativeName(entries)


def issue(folder: str | Path, name: str, role: str, hosts: list[str] | tuple[str, ...] = (),
          days: int = DEFAULT_DAYS) -> Identity:
    """Sign a new key for ``name`` (CN = name) and record its role. ``hosts`` are the DNS
    names/addresses the identity is reached at (the router's, a console's HTTPS); the local
    names are always included, so a client's name check passes on one machine."""
    check_identity(name, role)
    if not 1 <= days <= CA_DAYS:
        raise ValueError(f"days must be 1..{CA_DAYS}, got {days}")
    root = Path(folder)
    ca_cert, ca_key = load_ca(root)
    key = ec.generate_private_key(ec.SECP256R1())
    now = _now()
    names = list(dict.fromkeys([name, *LOCAL_NAMES, *hosts]))
    cert = (x509.CertificateBuilder()
            .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name),
                                     x509.NameAttribute(NameOID.ORGANIZATIONAL_UNIT_NAME, role)]))
            .issuer_name(ca_cert.subject).public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5))
            .not_valid_after(min(now + dt.timedelta(days=days), ca_cert.not_valid_after_utc))
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(x509.KeyUsage(digital_signature=True, key_encipherment=False,
                                         content_commitment=False, data_encipherment=False,
                                         key_agreement=False, key_cert_sign=False, crl_sign=False,
                                         encipher_only=False, decipher_only=False), critical=True)
            # every identity is a TLS client of the router; the router (and a console serving
            # HTTPS) is also a server
            .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.CLIENT_AUTH,
                                                  ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
            .add_extension(_san(names), critical=False)
            .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()),
                           critical=False)
            .sign(ca_key, hashes.SHA256()))
    _write_key(root / f"{name}.key", key)
    _write_cert(root / f"{name}.crt", cert)
    index = load_index(root)
    index[name] = {"role": role}
    _save_index(root, index)
    return Identity(name, role, root / f"{name}.crt", root / f"{name}.key")


def load_ca(root: Path) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey]:
    if not (root / CA_KEY).is_file():
        raise ConfigError(f"no CA in {root}; run `rovnav pki init {root}` first")
    cert = x509.load_pem_x509_certificate((root / CA_CERT).read_bytes())
    key = serialization.load_pem_private_key((root / CA_KEY).read_bytes(), password=None)
    if not isinstance(key, ec.EllipticCurvePrivateKey):
        raise ConfigError(f"{root / CA_KEY} is not an EC key")
    return cert, key


def load_index(root: str | Path) -> dict[str, dict[str, str]]:
    path = Path(root) / INDEX
    if not path.is_file():
        raise ConfigError(f"no {INDEX} in {root}; run `rovnav pki init {root}` first")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as err:
        raise ConfigError(f"{path}: {err}") from err
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected an object of name -> {{role}}")
    return data


def _save_index(root: Path, index: dict[str, dict[str, str]]) -> None:
    (root / INDEX).write_text(json.dumps(index, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def identities(root: str | Path) -> list[Identity]:
    """Every identity of the folder whose certificate and key are there, checked."""
    root = Path(root)
    out = []
    for name, entry in sorted(load_index(root).items()):
        role = str(entry.get("role", ""))
        try:
            check_identity(name, role)
        except ValueError as err:
            raise ConfigError(f"{root / INDEX}: {err}") from err
        ident = Identity(name, role, root / f"{name}.crt", root / f"{name}.key")
        if ident.cert.is_file() and ident.key.is_file():
            out.append(ident)
    return out


def identity(root: str | Path, name: str) -> Identity:
    for ident in identities(root):
        if ident.name == name:
            return ident
    raise ConfigError(f"no certificate for {name!r} in {root}; "
                      f"run `rovnav pki issue {name} --role ... --dir {root}`")


def common_name(cert_path: str | Path) -> str:
    cert = x509.load_pem_x509_certificate(Path(cert_path).read_bytes())
    return str(cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value)
