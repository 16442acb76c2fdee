"""`tracklens keys`: a TLS certificate authority and one certificate per robot or tracker.

What zenoh's mutual TLS needs (docs/zenoh.md): a CA every participant trusts, and for each one
a key and a certificate the CA signed, whose name (CN and subjectAltName) is the participant's
host name. Made with the `openssl` command line (OpenSSL 1.1.1 or later): EC P-256 keys, SHA-256
signatures. The CA's key stays where it is made; only `ca.pem` goes to every participant.
"""

from __future__ import annotations

import ipaddress
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from tracklens.app.errors import UserError

DAYS = 825  # the longest a TLS client accepts for a leaf certificate
NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9.-]{0,62}$")


def _openssl(*args: str) -> None:
    binary = shutil.which("openssl")
    if binary is None:
        raise UserError("tracklens keys needs the `openssl` command (apt install openssl)")
    done = subprocess.run([binary, *args], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise UserError(f"openssl {args[0]} failed: {done.stderr.strip()}")


def _alt_names(name: str, extra: list[str]) -> str:
    names = []
    for n in [name, *extra]:
        try:
            names.append(f"IP:{ipaddress.ip_address(n)}")
        except ValueError:
            names.append(f"DNS:{n}")
    return ",".join(dict.fromkeys(names))


def make_ca(folder: Path) -> None:
    """ca.pem and ca-key.pem in `folder` (kept if they exist)."""
    if (folder / "ca.pem").exists() and (folder / "ca-key.pem").exists():
        return
    _openssl(
        "ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", str(folder / "ca-key.pem")
    )
    _openssl(
        "req", "-x509", "-new", "-key", str(folder / "ca-key.pem"), "-sha256", "-days", str(DAYS),
        "-subj", "/CN=tracklens CA", "-addext", "basicConstraints=critical,CA:TRUE",
        "-addext", "keyUsage=critical,keyCertSign,cRLSign", "-out", str(folder / "ca.pem"),
    )  # fmt: skip
    os.chmod(folder / "ca-key.pem", 0o600)


def make_certificate(folder: Path, name: str, also: list[str]) -> tuple[Path, Path]:
    """NAME.pem and NAME-key.pem, signed by the CA in `folder`, for host `name` (and `also`)."""
    if not NAME.match(name):
        raise UserError(f"keys: {name!r} is not a host name (letters, digits, '.', '-')")
    key, cert = folder / f"{name}-key.pem", folder / f"{name}.pem"
    _openssl("ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", str(key))
    os.chmod(key, 0o600)
    with tempfile.TemporaryDirectory() as tmp:
        csr, ext = Path(tmp) / "req.csr", Path(tmp) / "ext.cnf"
        _openssl("req", "-new", "-key", str(key), "-subj", f"/CN={name}", "-out", str(csr))
        ext.write_text(
            "basicConstraints=critical,CA:FALSE\n"
            "keyUsage=critical,digitalSignature\n"
            "extendedKeyUsage=serverAuth,clientAuth\n"
            f"subjectAltName={_alt_names(name, also)}\n"
        )
        _openssl(
            "x509", "-req", "-in", str(csr), "-CA", str(folder / "ca.pem"),
            "-CAkey", str(folder / "ca-key.pem"), "-CAcreateserial", "-sha256",
            "-days", str(DAYS), "-extfile", str(ext), "-out", str(cert),
        )  # fmt: skip
    return cert, key


def keys_command(folder: Path, names: list[str], also: list[str]) -> int:
    """`tracklens keys`: a CA in `folder`, and a certificate for each of `names` (and `also`)."""
    if folder.exists() and not folder.is_dir():
        raise UserError(f"keys: {folder} is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    make_ca(folder)
    print(f"tracklens keys: CA {folder / 'ca.pem'} (keep {folder / 'ca-key.pem'} here)")
    for name in names:
        cert, key = make_certificate(folder, name, also)
        print(f"tracklens keys: {name}: {cert}, {key}")
    return 0
