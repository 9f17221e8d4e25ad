"""Create what a new home needs to join a Hearth deployment: certificates, passwords, router and
service configs with access control. Nothing secret is committed: it all goes under --secrets.

    python deploy/new_home.py --home flat1                         # -> deploy/secrets/...
    python deploy/new_home.py --home flat2 --cloud-host cloud.example.org
    hearth router --config deploy/secrets/flat1/hub.json5          # the home hub router (from the repo root)
    hearth router --config deploy/secrets/cloud/cloud.json5        # the cloud router (all homes)
    hearth run executor --zenoh-config deploy/secrets/flat1/clients/executor.json5 --home flat1

Layout of --secrets (created or updated; existing certificates and passwords are kept):
    ca/ca.pem, ca-key.pem              the deployment CA: made once; keep ca-key.pem offline
    cloud/cloud.json5, cloud.pem, ...  the cloud router: mutual TLS, access control per home
    cloud/clients/<home>-<svc>.json5   cloud-side services (mutual TLS, CN cloud-<home>-<svc>)
    <home>/hub.json5, hub.pem, ...     the hub router: user/password for services, mutual TLS to the cloud
    <home>/users.txt                   the hub's user:password dictionary (one user per service)
    <home>/clients/<svc>.json5         each hub service's client config (its user and password)

Security model: services on the hub authenticate with user/password (usrpwd) and may only publish
and subscribe what deploy/contracts.yaml (= their README contract) allows; the hub-cloud link is
mutual TLS with certificates of this CA only; the hub lets the cloud hear the home's routine but say
nothing into it; the cloud router keeps each home's hub to that home's keys.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import secrets
import sys
from pathlib import Path

import yaml

DEPLOY = Path(__file__).resolve().parent
REPO = DEPLOY.parent
_spec = importlib.util.spec_from_file_location("hearth_make_certs", DEPLOY / "tls" / "make_certs.py")
certs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(certs)

CLOUD_PORT, HUB_PORT = 7448, 7447
# Advanced publishers/subscribers (link-outage recovery) talk on <key>/@adv/...: '**' does not
# match a verbatim '@adv' chunk, so every allowed key also allows its @adv sub-keys.
ADV = "/@adv/**"
# A dead WAN path that still looks open (no resets, TCP backing up) holds every lossless publisher
# on the hub until zenoh gives up on the link: 5 s by default (measured: a 5.0 s gap in local
# delivery). The hub closes a link blocked for longer than this instead (then relinks, and the
# cloud recovers what it missed); measured gap with 1 s: ~1 s.
BLOCK_CLOSE_US = 1_000_000


def load_contracts(path: Path = DEPLOY / "contracts.yaml") -> dict:
    data = yaml.safe_load(path.read_text())
    for section in ("services", "cloud_link", "cloud_services"):
        if section not in data:
            raise ValueError(f"{path}: missing section {section!r}")
    return data


def _keys(patterns: list[str], home: str) -> list[str]:
    out = []
    for p in patterns:
        k = p.replace("<home>", home)
        out += [k, k + ADV]
    return out


def _rule(rid: str, messages: list[str], flow: str, key_exprs: list[str]) -> dict:
    return {"id": rid, "messages": messages, "flows": [flow], "permission": "allow", "key_exprs": key_exprs}


def contract_rules(name: str, contract: dict, home: str, *, own_keys: bool = True) -> list[dict]:
    """Zenoh ACL rules (ids prefixed with name) granting exactly what one contract entry says.
    Letting a subject subscribe takes ingress declare_subscriber plus egress put (FACTS.md)."""
    c = {k: list(contract.get(k) or []) for k in ("publishes", "subscribes", "serves", "requests", "watches")}
    if own_keys:
        c["publishes"].append(f"hearth/<home>/{name}/health")
    rules = []

    def add(kind, messages, flow, patterns):
        if patterns:
            rules.append(_rule(f"{name}-{kind}-{flow}", messages, flow, _keys(patterns, home)))

    add("pub", ["put", "delete", "declare_queryable", "reply", "liveliness_token"], "ingress", c["publishes"])
    add("pub", ["query", "declare_subscriber", "put"], "egress", c["publishes"])
    add("sub", ["declare_subscriber", "query", "declare_liveliness_subscriber", "liveliness_query"], "ingress",
        c["subscribes"])
    add("sub", ["put", "reply", "liveliness_token", "declare_queryable"], "egress", c["subscribes"])
    add("serve", ["declare_queryable", "reply"], "ingress", c["serves"])
    add("serve", ["query"], "egress", c["serves"])
    add("request", ["query"], "ingress", c["requests"])
    add("request", ["reply", "declare_queryable"], "egress", c["requests"])
    add("watch", ["declare_liveliness_subscriber", "liveliness_query"], "ingress", c["watches"])
    add("watch", ["liveliness_token"], "egress", c["watches"])
    if own_keys:
        rules.append(_rule(f"{name}-alive-ingress", ["liveliness_token"], "ingress", [f"hearth/{home}/alive/{name}"]))
        # Who listens inside the home is no secret: a publisher must learn of a wildcard subscriber
        # (the recorder's hearth/<home>/**) to send it anything; an egress declaration is checked
        # for inclusion in the rule's keys, so a narrow rule would hide it. Data stays governed by
        # the put / query rules above.
        rules.append(_rule(f"{name}-learn-egress", ["declare_subscriber", "declare_queryable"], "egress",
                           [f"hearth/{home}/**", f"hearth/{home}/**{ADV}"]))
    return rules


def _acl(entries: list[tuple[dict, list[dict]]]) -> dict:
    """access_control from (subject, rules) pairs; everything else is denied."""
    rules, subjects, policies = [], [], []
    for subject, subject_rules in entries:
        rules += subject_rules
        subjects.append(subject)
        policies.append({"id": f"{subject['id']}-policy", "subjects": [subject["id"]],
                         "rules": [r["id"] for r in subject_rules]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}


def hub_acl(home: str, contracts: dict) -> dict:
    entries = [({"id": name, "usernames": [name]}, contract_rules(name, c or {}, home))
               for name, c in contracts["services"].items()]
    entries.append(({"id": "cloud", "cert_common_names": ["cloud"]},
                    contract_rules("cloud", contracts["cloud_link"], home, own_keys=False)))
    return _acl(entries)


def cloud_acl(homes: list[str], contracts: dict) -> dict:
    everything = ["put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
                  "liveliness_token", "liveliness_query", "declare_liveliness_subscriber"]
    entries = []
    for home in homes:
        keys = [f"hearth/{home}/**", f"hearth/{home}/**{ADV}"]
        entries.append(({"id": f"hub-{home}", "cert_common_names": [f"hub-{home}"]},
                        [_rule(f"hub-{home}-{flow}", everything, flow, keys) for flow in ("ingress", "egress")]))
        for name, c in contracts["cloud_services"].items():
            sid = f"cloud-{home}-{name}"
            rules = contract_rules(name, c or {}, home)
            for r in rules:  # rule ids are global: one set per home
                r["id"] = f"{home}-{r['id']}"
            entries.append(({"id": sid, "cert_common_names": [sid]}, rules))
    return _acl(entries)


def ref(path: Path) -> str:
    """How a generated config names one of its files: relative to the repository root when inside it
    (zenoh opens it from the working directory: the repo root here, /app in the container, where
    deploy/secrets is mounted at the same place), else absolute."""
    path = Path(path).resolve()
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def _tls(d: Path, stem: str, *, listen: bool, connect: bool) -> dict:
    tls = {"root_ca_certificate": ref(d / "ca.pem"), "enable_mtls": True, "verify_name_on_connect": True}
    if listen:
        tls |= {"listen_certificate": ref(d / f"{stem}.pem"), "listen_private_key": ref(d / f"{stem}-key.pem")}
    if connect:
        tls |= {"connect_certificate": ref(d / f"{stem}.pem"), "connect_private_key": ref(d / f"{stem}-key.pem")}
    return tls


def _write_json(path: Path, header: str, data: dict, private: bool = False) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    text = "".join(f"// {line}\n" for line in header.splitlines()) + json.dumps(data, indent=2) + "\n"
    path.write_text(text)
    if private:
        path.chmod(0o600)
    return path


def _passwords(path: Path, users: list[str]) -> dict[str, str]:
    """user -> password; existing ones are kept, new users get a fresh random password."""
    known = {}
    if path.exists():
        for line in path.read_text().splitlines():
            if ":" in line:
                u, p = line.split(":", 1)
                known[u] = p
    for u in users:
        known.setdefault(u, secrets.token_urlsafe(18))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{u}:{p}\n" for u, p in known.items()))
    path.chmod(0o600)
    return known


def _copy_ca(ca: Path, d: Path) -> None:
    d.mkdir(parents=True, exist_ok=True)
    (d / "ca.pem").write_bytes((ca / "ca.pem").read_bytes())


def _client(endpoint: str, extra: dict) -> dict:
    return {"mode": "client",
            "connect": {"endpoints": [endpoint], "timeout_ms": 10000, "exit_on_failure": True},
            "scouting": {"multicast": {"enabled": False}}, "transport": extra}


def new_home(home: str, root: Path, *, cloud_host: str = "localhost", hub_host: str = "127.0.0.1",
             hub_listen: str | None = None, cloud_listen: str | None = None, sans: list[str] | None = None,
             contracts: dict | None = None) -> dict[str, Path]:
    """Create or update root/ca, root/cloud and root/<home>; returns the main files by name."""
    contracts = contracts or load_contracts()
    sans = list(sans or [])
    ca = root / "ca"
    certs.make_ca(ca)
    cloud_dir, hub_dir = root / "cloud", root / home
    for d in (cloud_dir, hub_dir):
        _copy_ca(ca, d)
    if not (cloud_dir / "cloud.pem").exists():
        certs.make_cert(ca, "cloud", [cloud_host, *sans], out=cloud_dir)
    if not (hub_dir / "hub.pem").exists():
        certs.make_cert(ca, f"hub-{home}", [hub_host, *sans], out=hub_dir, stem="hub")

    # the hub: services by user/password, the cloud by mutual TLS
    users = list(contracts["services"])
    passwords = _passwords(hub_dir / "users.txt", users)
    hub = {
        "mode": "router",
        "listen": {"endpoints": [hub_listen or f"tcp/0.0.0.0:{HUB_PORT}"]},
        "connect": {"endpoints": [f"tls/{cloud_host}:{CLOUD_PORT}"], "timeout_ms": 0, "exit_on_failure": False,
                    "retry": {"period_init_ms": 1000, "period_max_ms": 8000, "period_increase_factor": 2}},
        "scouting": {"multicast": {"enabled": False}},
        "transport": {"auth": {"usrpwd": {"dictionary_file": ref(hub_dir / "users.txt")}},
                      "link": {"tls": _tls(hub_dir, "hub", listen=False, connect=True),
                               "tx": {"queue": {"congestion_control": {"block": {"wait_before_close": BLOCK_CLOSE_US}}}}}},
        "access_control": hub_acl(home, contracts),
    }
    files = {"hub": _write_json(hub_dir / "hub.json5", f"Hub router of home {home} (deploy/new_home.py).", hub)}
    for user in users:
        conf = _client(f"tcp/{hub_host}:{HUB_PORT}", {"auth": {"usrpwd": {"user": user, "password": passwords[user]}}})
        files[f"client-{user}"] = _write_json(hub_dir / "clients" / f"{user}.json5",
                                              f"{user} on the hub of {home} (deploy/new_home.py).", conf, private=True)

    # the cloud: every home made so far, each hub kept to its own keys
    homes = sorted(p.name for p in root.iterdir() if (p / "hub.pem").exists())
    cloud = {
        "mode": "router",
        "listen": {"endpoints": [cloud_listen or f"tls/0.0.0.0:{CLOUD_PORT}"]},
        "scouting": {"multicast": {"enabled": False}},
        "transport": {"link": {"tls": _tls(cloud_dir, "cloud", listen=True, connect=False)}},
        "access_control": cloud_acl(homes, contracts),
    }
    files["cloud"] = _write_json(cloud_dir / "cloud.json5", f"Cloud router for {', '.join(homes)} (deploy/new_home.py).",
                                 cloud)
    for name in contracts["cloud_services"]:
        stem = f"{home}-{name}"
        if not (cloud_dir / f"{stem}.pem").exists():
            certs.make_cert(ca, f"cloud-{stem}", [*sans], out=cloud_dir, stem=stem)
        conf = _client(f"tls/{cloud_host}:{CLOUD_PORT}", {"link": {"tls": _tls(cloud_dir, stem, listen=False, connect=True)}})
        files[f"cloud-client-{name}"] = _write_json(cloud_dir / "clients" / f"{stem}.json5",
                                                    f"{name} of {home} in the cloud (deploy/new_home.py).", conf)
    return files


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--home", required=True, help="home id (a key segment: letters, digits, '_' or '-')")
    p.add_argument("--secrets", type=Path, default=DEPLOY / "secrets", help="output folder (default: %(default)s)")
    p.add_argument("--cloud-host", default="localhost", help="name the hub dials for the cloud (default: %(default)s)")
    p.add_argument("--hub-host", default="127.0.0.1", help="name services dial for the hub (default: %(default)s)")
    p.add_argument("--san", action="append", default=[], help="extra DNS name / IP on every certificate")
    args = p.parse_args(argv)
    sys.path.insert(0, str(DEPLOY.parent))
    from hearth.bus.keys import InvalidKey, segment
    try:
        segment(args.home, "home")
    except InvalidKey as e:
        print(f"new_home: {e}", file=sys.stderr)
        return 2
    try:
        files = new_home(args.home, args.secrets, cloud_host=args.cloud_host, hub_host=args.hub_host, sans=args.san)
    except (certs.CertError, ValueError, OSError) as e:
        print(f"new_home: {e}", file=sys.stderr)
        return 1
    for name, path in files.items():
        print(f"{name:24s} {os.path.relpath(path)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
