import argparse
import dataclasses

import pytest

from hearth.runtime import ConfigError, ServiceConfig, add_flags, flags_from, load, option


@dataclasses.dataclass
class EchoConfig(ServiceConfig):
    rate_hz: float = option(2.0, "how often")
    names: list[str] = option(["a"], "some names")
    verbose: bool = option(False, "talk more")
    limits: dict[str, int] = option({}, "per-name limits")
    retries: int = option(3, "retries")


def test_defaults_then_file_then_env_then_flags(tmp_path):
    f = tmp_path / "echo.yaml"
    f.write_text("rate_hz: 5\nnames: [x, y]\nhome: flat\nretries: 4\n")
    env = {"HEARTH_ECHO_RATE_HZ": "7.5", "HEARTH_ECHO_VERBOSE": "yes", "HEARTH_HOME": "from-env",
           "HEARTH_ROUTER": "tcp/10.0.0.1:7447", "HEARTH_ECHO_ROUTER": "tcp/10.0.0.2:7447"}
    c = load(EchoConfig, "echo", file=f, env=env, flags={"retries": "9"})
    assert c.rate_hz == 7.5 and c.names == ["x", "y"] and c.verbose is True
    assert c.home == "from-env"  # shared field from the global variable beats the file
    assert c.router == "tcp/10.0.0.2:7447"  # the service's own variable beats the global one
    assert c.retries == 9  # flags last
    assert load(EchoConfig, "echo", env={}) == EchoConfig()
    assert EchoConfig().names is not EchoConfig().names  # no shared mutable default


def test_env_lists_and_dicts():
    c = load(EchoConfig, "echo", env={"HEARTH_ECHO_NAMES": "p, q", "HEARTH_ECHO_LIMITS": '{"p": 2}'})
    assert c.names == ["p", "q"] and c.limits == {"p": 2}
    assert load(EchoConfig, "echo", env={"HEARTH_ECHO_NAMES": '["r"]'}).names == ["r"]


@pytest.mark.parametrize("content, match", [
    ("rate: 3\n", "unknown field 'rate'.*known: home"),
    ("rate_hz: fast\n", "rate_hz: 'fast' is not a valid float"),
    ("retries: 2.5\n", "expected an integer"),
    ("- a\n- b\n", "expected a mapping"),
    ("names: 3\n", "expected a list"),
    ("a: [\n", "cannot parse"),
])
def test_bad_files_name_the_problem(tmp_path, content, match):
    f = tmp_path / "bad.yaml"
    f.write_text(content)
    with pytest.raises(ConfigError, match=match):
        load(EchoConfig, "echo", file=f, env={})


def test_bad_env_and_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="environment HEARTH_ECHO_VERBOSE"):
        load(EchoConfig, "echo", env={"HEARTH_ECHO_VERBOSE": "maybe"})
    with pytest.raises(ConfigError, match="not found"):
        load(EchoConfig, "echo", file=tmp_path / "nope.yaml", env={})


def test_json_file(tmp_path):
    f = tmp_path / "c.json"
    f.write_text('{"rate_hz": 1, "verbose": true}')
    c = load(EchoConfig, "echo", file=f, env={})
    assert c.rate_hz == 1.0 and c.verbose is True


def test_flags_only_override_when_given():
    p = argparse.ArgumentParser()
    add_flags(p, EchoConfig)
    assert flags_from(p.parse_args([])) == {}
    got = flags_from(p.parse_args(["--rate-hz", "4", "--names", "m,n", "--home", "h2"]))
    assert got == {"rate_hz": "4", "names": "m,n", "home": "h2"}
    c = load(EchoConfig, "echo", env={}, flags=got)
    assert c.rate_hz == 4.0 and c.names == ["m", "n"] and c.home == "h2"
    assert "how often" in p.format_help()
