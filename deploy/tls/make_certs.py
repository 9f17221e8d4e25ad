"""Create the TLS material of a Hearth deployment with the openssl CLI (no Python dependency).

    python deploy/tls/make_certs.py --out deploy/secrets/tls --home flat1
    python deploy/tls/make_certs.py --out DIR --home flat2          # reuses DIR/ca.pem: same deployment

Writes into --out:
    ca.pem, ca-key.pem               the deployment's CA (created once, reused for every new home)
    cloud.pem, cloud-key.pem         the cloud router (CN "cloud")
    hub-<home>.pem, -key.pem         the home's hub router (CN "hub-<home>")
    <name>.pem, -key.pem             any --service certificate (CN "<name>"; e.g. cloud-side services)

Every router certificate names localhost, 127.0.0.1 and the --san names (the hosts clients dial:
zenoh checks the name on connect). Keys are EC P-256; certificates last --days days.
The CA key signs everything: keep it off the hub and the cloud host (only ca.pem travels).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

DEFAULT_SANS = ["localhost", "127.0.0.1"]


class CertError(RuntimeError):
    pass


def _openssl(*args: str) -> None:
    if shutil.which("openssl") is None:
        raise CertError("the openssl command is needed (apt-get install openssl)")
    r = subprocess.run(["openssl", *args], capture_output=True, text=True, timeout=60)
    if r.returncode != 0:
        raise CertError(f"openssl {args[0]} failed: {r.stderr.strip()}")


def _san_line(names: list[str]) -> str:
    parts = [f"IP:{n}" if n.replace(".", "").isdigit() or ":" in n else f"DNS:{n}" for n in names]
    return "subjectAltName=" + ",".join(parts)


def make_ca(out: Path, name: str = "hearth-ca", days: int = 825) -> tuple[Path, Path]:
    """out/ca.pem and out/ca-key.pem; an existing CA is kept (a new home joins the same deployment)."""
    cert, key = out / "ca.pem", out / "ca-key.pem"
    if cert.exists() and key.exists():
        return cert, key
    out.mkdir(parents=True, exist_ok=True)
    _openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
             "-keyout", str(key), "-out", str(cert), "-days", str(days), "-subj", f"/O=Hearth/CN={name}",
             "-addext", "basicConstraints=critical,CA:TRUE", "-addext", "keyUsage=critical,keyCertSign,cRLSign")
    key.chmod(0o600)
    return cert, key


def make_cert(ca: Path, cn: str, sans: list[str] | None = None, days: int = 825, *, out: Path | None = None,
              stem: str | None = None) -> tuple[Path, Path]:
    """out/<stem>.pem and out/<stem>-key.pem (out defaults to the CA's folder, stem to cn) for CN `cn`,
    signed by ca/ca.pem; usable as server and as client certificate."""
    ca_cert, ca_key = ca / "ca.pem", ca / "ca-key.pem"
    if not ca_cert.exists():
        raise CertError(f"no CA in {ca}: make_ca first")
    out = out or ca
    out.mkdir(parents=True, exist_ok=True)
    cert, key = out / f"{stem or cn}.pem", out / f"{stem or cn}-key.pem"
    names = list(dict.fromkeys([cn, *DEFAULT_SANS, *(sans or [])]))
    with tempfile.TemporaryDirectory() as tmp:
        csr, ext = Path(tmp) / "req.csr", Path(tmp) / "ext.cnf"
        ext.write_text("\n".join([_san_line(names), "basicConstraints=CA:FALSE",
                                  "keyUsage=critical,digitalSignature,keyEncipherment",
                                  "extendedKeyUsage=serverAuth,clientAuth", ""]))
        _openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes", "-keyout", str(key),
                 "-out", str(csr), "-subj", f"/O=Hearth/CN={cn}")
        _openssl("x509", "-req", "-in", str(csr), "-CA", str(ca_cert), "-CAkey", str(ca_key), "-set_serial",
                 str(int.from_bytes(os.urandom(8), "big")), "-out", str(cert), "-days", str(days), "-extfile", str(ext))
    key.chmod(0o600)
    return cert, key


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, type=Path, help="folder for the PEM files")
    p.add_argument("--home", action="append", default=[], help="home id: a hub-<home> certificate (repeatable)")
    p.add_argument("--service", action="append", default=[], help="a client certificate with this CN (repeatable)")
    p.add_argument("--san", action="append", default=[], help="extra DNS name or IP for every certificate")
    p.add_argument("--days", type=int, default=825, help="validity (default: %(default)s)")
    args = p.parse_args(argv)
    try:
        make_ca(args.out, days=args.days)
        made = [make_cert(args.out, "cloud", args.san, args.days)]
        made += [make_cert(args.out, f"hub-{h}", args.san, args.days) for h in args.home]
        made += [make_cert(args.out, s, args.san, args.days) for s in args.service]
    except CertError as e:
        print(f"make_certs: {e}", file=sys.stderr)
        return 1
    for cert, _ in made:
        print(cert)
    return 0


if __name__ == "__main__":
    sys.exit(main())
