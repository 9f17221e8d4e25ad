"""Typed service configuration: defaults < config file (yaml/json) < environment < CLI flags.

A service declares one dataclass deriving from ServiceConfig, documenting each field with
`option(default, "help")`. This module is the only place that reads the environment:

    HEARTH_<SERVICE>_<FIELD>   e.g. HEARTH_ACTIVITY_SMOOTHER=majority
    HEARTH_<FIELD>             for the shared fields only (HEARTH_HOME, HEARTH_ROUTER, ...)

and `add_flags` gives every field a `--field-name` flag.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import types
import typing
from pathlib import Path
from typing import Any, Mapping, TypeVar

import yaml

C = TypeVar("C", bound="ServiceConfig")


class ConfigError(ValueError):
    """A config value that cannot be used; the message names where it came from."""


def option(default: Any, help: str) -> Any:
    """A documented config field (lists and dicts get a fresh copy per instance)."""
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: type(default)(default), metadata={"help": help})
    return dataclasses.field(default=default, metadata={"help": help})


@dataclasses.dataclass
class ServiceConfig:
    """Fields every service has."""

    home: str = option("home", "home id: the second segment of every key (hearth/<home>/...)")
    router: str = option("tcp/127.0.0.1:7447", "router endpoint to connect to")
    zenoh_config: str = option("deploy/zenoh/client.json5",
                               "zenoh client json5 (its connect endpoints are replaced by --router)")
    health_period_s: float = option(1.0, "seconds between ServiceHealth messages")
    log_level: str = option("INFO", "DEBUG, INFO, WARNING or ERROR")
    publish_cache: int = option(0, "keep the last N messages per published key for subscribers that "
                                   "recover gaps (a cloud link outage); 0 = plain publishers")
    recover: bool = option(False, "subscriptions recover what a link outage made them miss from the "
                                  "publishers' caches; the rest is counted (health counter bus_missed)")


SHARED_FIELDS = tuple(f.name for f in dataclasses.fields(ServiceConfig))


def _base_type(tp: Any) -> Any:
    """float for `float`, list for `list[str]`; the first non-None member of an Optional."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return _base_type(args[0])
    return origin or tp


def _coerce(value: Any, tp: Any, where: str) -> Any:
    base = _base_type(tp)
    try:
        if base is bool:
            if isinstance(value, bool):
                return value
            if isinstance(value, str) and value.strip().lower() in ("1", "true", "yes", "on"):
                return True
            if isinstance(value, str) and value.strip().lower() in ("0", "false", "no", "off"):
                return False
            raise ValueError("expected true/false")
        if base in (list, tuple):
            if isinstance(value, str):
                value = json.loads(value) if value.strip().startswith("[") else \
                    [v.strip() for v in value.split(",") if v.strip()]
            if not isinstance(value, (list, tuple)):
                raise ValueError("expected a list")
            args = typing.get_args(tp)
            item = args[0] if args else str
            return base(_coerce(v, item, where) for v in value)
        if base is dict:
            value = json.loads(value) if isinstance(value, str) else value
            if not isinstance(value, dict):
                raise ValueError("expected a mapping")
            return dict(value)
        if base is int and isinstance(value, float) and not value.is_integer():
            raise ValueError("expected an integer")
        if base in (int, float) and isinstance(value, bool):
            raise ValueError(f"expected a {base.__name__}")
        if base is str and not isinstance(value, str):
            raise ValueError("expected a string")
        return base(value)
    except (ValueError, TypeError, json.JSONDecodeError) as e:
        raise ConfigError(f"{where}: {value!r} is not a valid {getattr(base, '__name__', base)} ({e})") from None


def _fields(cls: type) -> dict[str, dataclasses.Field]:
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        f.type = hints[f.name]
        out[f.name] = f
    return out


def read_file(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file {path} not found")
    try:
        with open(path) as fh:
            data = json.load(fh) if path.suffix == ".json" else yaml.safe_load(fh)
    except (json.JSONDecodeError, yaml.YAMLError) as e:
        raise ConfigError(f"{path}: cannot parse: {e}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of field: value at the top level")
    return data


def load(cls: type[C], service: str, *, file: str | Path | None = None,
         env: Mapping[str, str] | None = None, flags: Mapping[str, Any] | None = None) -> C:
    """Build cls from its defaults, then the file, then the environment, then explicit flags."""
    env = os.environ if env is None else env
    fields = _fields(cls)
    values: dict[str, Any] = {}
    if file:
        for name, value in read_file(file).items():
            key = name.replace("-", "_")
            if key not in fields:
                raise ConfigError(f"{file}: unknown field {name!r} for {service}; known: {', '.join(fields)}")
            values[key] = _coerce(value, fields[key].type, f"{file}: {name}")
    prefix = f"HEARTH_{service.upper().replace('-', '_')}_"
    for name, f in fields.items():
        for var in ([f"HEARTH_{name.upper()}"] if name in SHARED_FIELDS else []) + [prefix + name.upper()]:
            if var in env:  # the service-specific variable comes last and wins
                values[name] = _coerce(env[var], f.type, f"environment {var}")
    for name, value in (flags or {}).items():
        if name not in fields:
            raise ConfigError(f"unknown option {name!r} for {service}")
        values[name] = _coerce(value, fields[name].type, f"--{name.replace('_', '-')}")
    return cls(**values)


def add_flags(parser: argparse.ArgumentParser, cls: type) -> None:
    """A --field-name flag per field; only the flags given on the command line override."""
    group = parser.add_argument_group(f"{cls.__name__} options (also from --config FILE or HEARTH_* env)")
    for name, f in _fields(cls).items():
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        base = _base_type(f.type)
        metavar = "LIST" if base in (list, tuple) else "BOOL" if base is bool else base.__name__.upper()
        group.add_argument(f"--{name.replace('_', '-')}", dest=f"cfg_{name}", default=argparse.SUPPRESS,
                           metavar=metavar, help=f"{f.metadata.get('help', '')} (default: {default!r})")


def flags_from(args: argparse.Namespace) -> dict[str, Any]:
    return {k.removeprefix("cfg_"): v for k, v in vars(args).items() if k.startswith("cfg_")}


def describe(config: Any) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in dataclasses.asdict(config).items())
