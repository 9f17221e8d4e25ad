"""deploy/new_home.py as a user runs it: a second home joins the same CA, reruns keep passwords and
certificates, secrets are private files, bad input is a clear error."""

import json
import os
import re
import stat
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "deploy" / "new_home.py"


def run(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=120)


def json5(path: Path) -> dict:
    return json.loads(re.sub(r"^//.*$", "", path.read_text(), flags=re.M))


def test_homes_share_a_ca_and_reruns_keep_secrets(tmp_path):
    assert run("--home", "flat1", "--secrets", str(tmp_path)).returncode == 0
    users, hub_cert = (tmp_path / "flat1" / "users.txt").read_text(), (tmp_path / "flat1" / "hub.pem").read_bytes()
    r = run("--home", "flat2", "--secrets", str(tmp_path), "--cloud-host", "cloud.example.org")
    assert r.returncode == 0, r.stderr
    assert run("--home", "flat1", "--secrets", str(tmp_path)).returncode == 0
    assert (tmp_path / "flat1" / "users.txt").read_text() == users  # same passwords after a rerun
    assert (tmp_path / "flat1" / "hub.pem").read_bytes() == hub_cert
    cloud = json5(tmp_path / "cloud" / "cloud.json5")
    subjects = {s["id"] for s in cloud["access_control"]["subjects"]}
    assert {"hub-flat1", "hub-flat2", "cloud-flat1-predictor", "cloud-flat2-predictor"} <= subjects
    hub2 = json5(tmp_path / "flat2" / "hub.json5")
    assert hub2["connect"]["endpoints"] == ["tls/cloud.example.org:7448"]
    assert hub2["access_control"]["default_permission"] == "deny"
    assert all(r["key_exprs"][0].startswith("hearth/flat2/") for r in hub2["access_control"]["rules"])
    for secret in [tmp_path / "ca" / "ca-key.pem", tmp_path / "flat1" / "hub-key.pem", tmp_path / "flat1" / "users.txt",
                   tmp_path / "flat1" / "clients" / "executor.json5"]:
        assert stat.S_IMODE(secret.stat().st_mode) == 0o600, secret
    assert not (tmp_path / "flat1" / "ca-key.pem").exists()  # only the CA's certificate travels to a hub
    out = subprocess.run(["openssl", "x509", "-in", str(tmp_path / "flat2" / "hub.pem"), "-noout", "-subject"],
                         capture_output=True, text=True, timeout=30).stdout
    assert "CN = hub-flat2" in out or "CN=hub-flat2" in out


def test_bad_home_id_is_refused(tmp_path):
    r = run("--home", "flat 1", "--secrets", str(tmp_path))
    assert r.returncode == 2 and "home 'flat 1'" in r.stderr
    assert not any(tmp_path.iterdir())


def test_configs_inside_the_repo_name_their_files_from_the_repo_root():
    """deploy/secrets is mounted at /app/deploy/secrets in the containers (WORKDIR /app): paths in the
    generated configs must be repo-relative to work there too."""
    import shutil

    root = REPO / "deploy" / "secrets" / f"_pytest_{os.getpid()}"  # git-ignored, removed below
    try:
        assert run("--home", "flat1", "--secrets", str(root)).returncode == 0
        hub = json5(root / "flat1" / "hub.json5")
        tls = hub["transport"]["link"]["tls"]
        rel = f"deploy/secrets/{root.name}/flat1/"
        assert tls["root_ca_certificate"] == rel + "ca.pem" and tls["connect_certificate"] == rel + "hub.pem"
        assert hub["transport"]["auth"]["usrpwd"]["dictionary_file"] == rel + "users.txt"
        cloud_tls = json5(root / "cloud" / "cloud.json5")["transport"]["link"]["tls"]
        assert all(not v.startswith("/") for k, v in cloud_tls.items() if isinstance(v, str))
        assert all((REPO / v).is_file() for k, v in tls.items() if isinstance(v, str))
    finally:
        shutil.rmtree(root, ignore_errors=True)
