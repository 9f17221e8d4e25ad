"""docker-compose.yml, checked without a Docker engine: every command is a real `hearth` command
with arguments its parser accepts, every config file is in the repo (or made by
deploy/new_home.py), and the hub and cloud profiles' commands run outside Docker against the
secured routers (the sim profile's `hearth run sim` is parsed here and run by tests/sim_robot)."""

import importlib.util
import re
import subprocess
from pathlib import Path

import pytest
import yaml

from hearth.bus import ZenohBus, keys
from hearth.cli import COMMANDS
from hearth.commands import router as router_cmd
from hearth.commands import run as run_cmd
from hearth.msgs import ServiceHealth
from hearth.runtime import flags_from, load, registry
from hearth.runtime.processes import free_port

REPO = Path(__file__).resolve().parents[2]
HOME = "flat1"
SECRETS = "deploy/secrets/"
pytestmark = pytest.mark.timeout(240)

_spec = importlib.util.spec_from_file_location("hearth_new_home_c", REPO / "deploy" / "new_home.py")
new_home = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(new_home)


def _expand(text: str) -> str:
    """${VAR:-default} -> default (compose interpolation with nothing set)."""
    return re.sub(r"\$\{[A-Z_]+:-([^}]*)\}", r"\1", text)


COMPOSE = yaml.safe_load(_expand((REPO / "docker-compose.yml").read_text()))
SERVICES = COMPOSE["services"]
TRACKED = set(subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True).stdout.split())


def _profile(name: str) -> dict[str, list[str]]:
    return {n: s["command"] for n, s in SERVICES.items() if name in s.get("profiles", [])}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """What deploy/new_home.py makes for HOME, in a scratch folder standing for deploy/secrets/."""
    root = tmp_path_factory.mktemp("secrets")
    new_home.new_home(HOME, root)
    return root


def test_profiles_place_services_as_the_deploy_profiles_say():
    hub, cloud, sim = _profile("hub"), _profile("cloud"), _profile("sim")
    assert set(hub) | set(cloud) | set(sim) == set(SERVICES), "every service belongs to a profile"
    run_on = lambda prof: {c[2] for c in prof.values() if c[1] == "run"}
    assert run_on(hub) == {"activity", "predictor", "executor", "recorder", "dialogue"}
    assert run_on(sim) == {"sim"}
    assert run_on(cloud) == {"predictor"} and "executor" not in run_on(cloud)
    assert sum(c[1] == "router" for c in hub.values()) == 1 and sum(c[1] == "router" for c in cloud.values()) == 1
    assert (REPO / "deploy" / "Dockerfile").read_text().count("FROM python:3.11") == 1
    for s in SERVICES.values():
        assert s["build"]["dockerfile"] == "deploy/Dockerfile" and s["image"] == "hearth:0.1.0"


@pytest.mark.parametrize("name", sorted(SERVICES))
def test_every_command_parses_and_its_files_exist(name, made):
    command = SERVICES[name]["command"]
    assert command[0] == "hearth" and command[1] in COMMANDS, command
    args = command[2:]
    for flag, value in zip(args, args[1:]):
        if flag in ("--config", "--zenoh-config"):
            if value.startswith(SECRETS):
                assert (made / value[len(SECRETS):]).is_file(), f"{value}: deploy/new_home.py does not make it"
            else:
                assert value in TRACKED, f"{name}: {value} is not a file in the repo"
    if command[1] == "router":
        router_cmd.build_parser().parse_args(args)
    elif command[1] == "run":
        service = args[0]
        assert service in registry.available(), f"{name}: no service {service!r}"
        parsed = run_cmd.build_parser(service).parse_args(args)
        cls = registry.load(service)
        env = {k: str(v) for k, v in (SERVICES[name].get("environment") or {}).items()}
        config = load(cls.Config, cls.name, file=REPO / parsed.config, env=env, flags=flags_from(parsed))  # every field known
        fields = set(vars(config))
        for var in env:  # each HEARTH_* variable set in compose is a field of the service (a typo would do nothing)
            field = var.removeprefix(f"HEARTH_{cls.name.upper()}_").removeprefix("HEARTH_").lower()
            assert field in fields, f"{name}: environment {var} is no {cls.name} option"
    else:
        pytest.fail(f"{name}: {command[1]} is not a long-running command")


def test_mounts_are_the_secrets_or_named_volumes():
    declared = set(COMPOSE.get("volumes") or {})
    for name, s in SERVICES.items():
        for v in s.get("volumes", []):
            source = v.split(":")[0]
            if source == "./deploy/secrets":
                assert v.endswith(":ro") and "deploy/secrets/" in (REPO / ".gitignore").read_text()  # never committed
            elif source.startswith("."):  # data read-only: the household folders the services default to
                assert v == "../shared/homer_plus:/shared/homer_plus:ro", f"{name}: bind mount {v}"
                assert (REPO / source / "householdA" / "household.json").is_file()
            else:
                assert source in declared, f"{name}: volume {source} not declared"


def _outside_docker(command: list[str], made: Path, tmp: Path, hub_ep: str, cloud_port: int) -> list[str]:
    """The compose command for a run on this machine: secrets from the scratch folder, loopback
    endpoints instead of container names, writable folders under tmp."""
    args = [a.replace(SECRETS, f"{made}/") for a in command[1:]]
    if args[0] == "router":
        is_hub = "hub.json5" in args[2]
        listen = hub_ep if is_hub else f"tls/127.0.0.1:{cloud_port}"
        return args + ["--listen", listen] + (["--connect", f"tls/localhost:{cloud_port}"] if is_hub else [])
    config = yaml.safe_load((REPO / args[args.index("--config") + 1]).read_text())
    args += ["--router", hub_ep if config["router"].startswith("tcp/") else f"tls/localhost:{cloud_port}"]
    for field, value in config.items():
        if isinstance(value, str) and value.startswith("/var/lib/hearth/"):
            args += [f"--{field.replace('_', '-')}", str(tmp / value.rsplit("/", 1)[1])]
    return args + ["--health-period-s", "0.3"]


def test_both_profiles_run_outside_docker(made, tmp_path, hearth_process, wait_until):
    hub_ep, cloud_port = f"tcp/127.0.0.1:{free_port()}", free_port()
    procs = {}
    for profile in ("cloud", "hub"):  # routers first, then the services
        for name, command in sorted(_profile(profile).items(), key=lambda kv: kv[1][1] != "router"):
            env = {k: str(v) for k, v in (SERVICES[name].get("environment") or {}).items()}
            procs[name] = p = hearth_process(_outside_docker(command, made, tmp_path, hub_ep, cloud_port), env=env)
            if command[1] == "router":
                p.wait_for("router ready")
    with ZenohBus(HOME, "monitor", router=hub_ep, config_file=made / HOME / "clients" / "monitor.json5") as monitor:
        health = {}
        monitor.subscribe(keys.health_any(HOME), ServiceHealth, lambda k, m: health.__setitem__(m.service, m))
        hub_services = {"activity", "predictor", "executor", "recorder", "dialogue"}
        ok = wait_until(lambda: hub_services <= set(health), 60)
        assert ok, {n: p.output[-1500:] for n, p in procs.items() if n in hub_services - set(health)}
        assert wait_until(lambda: {keys.alive(HOME, s) for s in hub_services} <= monitor.alive(keys.alive_any(HOME)), 10)
    procs["cloud-predictor"].wait_for("predictor ready", 60)
    for name, p in procs.items():
        assert p.proc.poll() is None, f"{name} exited:\n{p.output[-2000:]}"
