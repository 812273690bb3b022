"""Certificates for ``tls/`` links between machines, made with the ``openssl`` command.

A private certificate authority (``ca.pem``, ``ca.key``) signs the router's certificate
(``router.pem``, ``router.key``) for the host names and addresses clients dial; clients trust
``ca.pem`` only (``--tls-root-ca``). The commands run are the ones the README gives, so a user
can make the same files by hand or with their own CA.
"""

from __future__ import annotations

import ipaddress
import shutil
import subprocess
import tempfile
from pathlib import Path

from shared.config import ConfigError

#: Days the router's certificate is valid: the most that clients accept without complaint.
ROUTER_DAYS = 825
CA_DAYS = 3650


def subject_alt_names(hosts: list[str]) -> str:
    """Return the ``subjectAltName`` value for ``hosts`` (names and IP addresses).

    Raises:
        ConfigError: when ``hosts`` is empty or a name holds characters a host cannot.
    """
    if not hosts:
        raise ConfigError("give at least one host name or address the router is reached at")
    names = []
    for host in hosts:
        try:
            names.append(f"IP:{ipaddress.ip_address(host)}")
        except ValueError:
            if not host or not all(c.isalnum() or c in "-." for c in host):
                raise ConfigError(f"{host!r} is neither a host name nor an IP address") from None
            names.append(f"DNS:{host}")
    return ",".join(names)


def make_certificates(tls_dir: Path, hosts: list[str]) -> list[Path]:
    """Make the CA (kept if present) and the router's certificate for ``hosts`` in ``tls_dir``.

    Returns:
        The files written.

    Raises:
        ConfigError: when ``openssl`` is not installed or refuses.
    """
    openssl = shutil.which("openssl")
    if openssl is None:
        raise ConfigError("making TLS certificates needs the openssl command; install openssl")
    san = subject_alt_names(hosts)
    tls_dir.mkdir(parents=True, exist_ok=True)
    tls_dir.chmod(0o700)
    ca, ca_key = tls_dir / "ca.pem", tls_dir / "ca.key"
    key, cert = tls_dir / "router.key", tls_dir / "router.pem"
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes"]
    with tempfile.TemporaryDirectory() as scratch:
        csr, ext = Path(scratch) / "router.csr", Path(scratch) / "router.ext"
        ext.write_text(
            f"subjectAltName={san}\nbasicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth\n"
        )
        steps = [
            [openssl, "req", "-new", *ec, "-keyout", str(key), "-out", str(csr)]
            + ["-subj", "/CN=imitate-router"],
            [openssl, "x509", "-req", "-in", str(csr), "-CA", str(ca), "-CAkey", str(ca_key)]
            + ["-CAcreateserial", "-days", str(ROUTER_DAYS), "-extfile", str(ext)]
            + ["-out", str(cert)],
        ]
        if not (ca.exists() and ca_key.exists()):
            steps.insert(
                0,
                [openssl, "req", "-x509", *ec, "-keyout", str(ca_key), "-out", str(ca)]
                + ["-days", str(CA_DAYS), "-subj", "/CN=imitate-ca"],
            )
        for step in steps:
            done = subprocess.run(step, capture_output=True, text=True, check=False)
            if done.returncode != 0:
                raise ConfigError(f"openssl {step[1]} failed: {done.stderr.strip()}")
    for private in (ca_key, key):
        private.chmod(0o600)
    return [ca, ca_key, cert, key]
