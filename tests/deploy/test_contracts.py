"""deploy/contracts.yaml (the source of the routers' access control) says what each service's
README contract table says: every row granted, nothing granted that no row asks for."""

import re
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
CONTRACTS = yaml.safe_load((REPO / "deploy" / "contracts.yaml").read_text())
ROW = re.compile(r"^\|\s*(subscribes|publishes|queryable)\s*\|\s*[^`|]*`([^`]+)`")
KIND = {"subscribes": "subscribes", "publishes": "publishes", "queryable": "serves"}
WITH_README = sorted(p.parent.name for p in (REPO / "services").glob("*/README.md"))


def readme_rows(service: str) -> dict[str, list[str]]:
    rows = {"subscribes": [], "publishes": [], "serves": []}
    for line in (REPO / "services" / service / "README.md").read_text().splitlines():
        m = ROW.match(line)
        if m and not m.group(2).endswith("/health"):  # health: granted to every service
            rows[KIND[m.group(1)]].append(m.group(2))
    return rows


def sample(key: str) -> str:
    """A concrete key of a README key: every <placeholder> (home, robot, recogniser) becomes 'x'."""
    return re.sub(r"<[^>]+>", "x", key)


def includes(pattern: str, key: str) -> bool:
    """Whether zenoh key expression `pattern` (with *, ** and $*) matches the concrete `key`."""
    parts = []
    for chunk in pattern.replace("<home>", "x").split("/"):
        parts.append(".*" if chunk == "**" else "[^/]+" if chunk == "*" else
                     re.escape(chunk).replace(r"\$\*", "[^/]*"))
    regex = "/".join(parts).replace("/.*", "(/.*)?")
    return re.fullmatch(regex, key) is not None


@pytest.mark.parametrize("service", WITH_README)
def test_contract_grants_exactly_the_readme_rows(service):
    assert service in CONTRACTS["services"], f"services/{service} has no entry in deploy/contracts.yaml"
    granted = CONTRACTS["services"][service] or {}
    rows = readme_rows(service)
    assert any(rows.values()), f"no contract rows parsed from services/{service}/README.md"
    for kind, keys in rows.items():
        patterns = granted.get(kind) or []
        for key in keys:
            assert any(includes(p, sample(key)) for p in patterns), f"{service}: README {kind} {key} not granted"
        for p in patterns:
            assert any(includes(p, sample(key)) for key in keys), f"{service}: {kind} {p} is in no README row"
    readme = (REPO / "services" / service / "README.md").read_text()
    for key in granted.get("requests") or []:  # queries a service makes are described in its text
        assert f"`{key}`" in readme, f"{service}: requests {key}, which its README does not mention"
    extra = set(granted) - {"subscribes", "publishes", "serves", "requests"}
    assert not extra, f"{service}: grants {extra} that its README does not list"


CLOUD_ROW = re.compile(r"^\|\s*(subscribes|publishes|queryable)\s*\(cloud[^)]*\)\s*\|\s*[^`|]*`([^`]+)`")


@pytest.mark.parametrize("service", sorted(CONTRACTS["cloud_services"]))
def test_cloud_services_grant_exactly_their_readme_rows(service):
    """A cloud-side service (the same code in its cloud role) may do what its README's plain rows
    say plus the rows marked "(cloud ...)", and every "(cloud ...)" row is granted there."""
    path = REPO / "services" / service / "README.md"
    if not path.exists():
        pytest.skip(f"{service}: no README (a dashboard / tool, not a service)")
    plain, cloud = readme_rows(service), {"subscribes": [], "publishes": [], "serves": []}
    for line in path.read_text().splitlines():
        m = CLOUD_ROW.match(line)
        if m:
            cloud[KIND[m.group(1)]].append(m.group(2))
    granted = CONTRACTS["cloud_services"][service] or {}
    for kind in cloud:
        patterns = granted.get(kind) or []
        for key in cloud[kind]:
            assert any(includes(p, sample(key)) for p in patterns), f"cloud {service}: README {kind} {key} not granted"
        for p in patterns:
            assert any(includes(p, sample(k)) for k in plain[kind] + cloud[kind]), \
                f"cloud {service}: {kind} {p} is in no README row"
    hub = CONTRACTS["services"].get(service) or {}
    for key in cloud["serves"]:  # what the cloud role serves, the hub role may only ask for
        assert not any(includes(p, sample(key)) for p in hub.get("serves") or []), key


def test_the_cloud_may_only_answer_the_hub_predictors_questions():
    """The link's one way in: replies on the cloud predictor's queryables, which only the hub
    predictor asks."""
    link = CONTRACTS["cloud_link"]
    assert sorted(link.get("serves") or []) == ["hearth/<home>/cloud_predictor/checkpoint",
                                                 "hearth/<home>/cloud_predictor/predict"]
    askers = [name for name, c in CONTRACTS["services"].items()
              if any(includes(p, "hearth/x/cloud_predictor/predict") for p in (c or {}).get("requests", []))]
    assert askers == ["predictor"]


def test_only_the_executor_may_send_robot_tasks():
    task = "hearth/x/executor/task_robot"
    senders = [name for name, c in CONTRACTS["services"].items()
               if any(includes(p, task) for p in (c or {}).get("publishes", []))]
    assert senders == ["executor"]
    assert not CONTRACTS["cloud_link"].get("publishes")


def test_includes_is_zenoh_like():
    assert includes("hearth/<home>/executor/task_$*", "hearth/x/executor/task_robot")
    assert not includes("hearth/<home>/executor/task_$*", "hearth/x/executor/label")
    assert includes("hearth/<home>/**", "hearth/x/a/b") and includes("hearth/<home>/*/clock", "hearth/x/sim/clock")
    assert not includes("hearth/<home>/*/clock", "hearth/x/a/b/clock")
