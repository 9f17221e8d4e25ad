"""`hearth run <service>`: start one service of services/<name>/ in this process.

    hearth run activity
    hearth run activity --config my.yaml --router tcp/127.0.0.1:7447 --home flat3
    hearth run activity --help          # that service's options
    hearth run --list

Configuration: the service's defaults < --config FILE (yaml or json) < HEARTH_<SERVICE>_<FIELD>
environment variables (HEARTH_HOME, HEARTH_ROUTER, ... for the shared fields) < flags.
Stops cleanly on SIGTERM / SIGINT.
"""

from __future__ import annotations

import argparse
import sys

from hearth.runtime import ConfigError, add_flags, flags_from, load, run_service, setup_logging
from hearth.runtime import registry


def build_parser(service: str | None = None) -> argparse.ArgumentParser:
    names = registry.available()
    p = argparse.ArgumentParser(prog="hearth run", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=f"services: {', '.join(names) or '(none)'}")
    p.add_argument("service", nargs="?", help="service to start: " + ", ".join(names))
    p.add_argument("--list", action="store_true", help="list the services and exit")
    p.add_argument("--config", metavar="FILE", help="yaml/json file of the service's config fields")
    if service is not None:
        add_flags(p, registry.load(service).Config)
    return p


def main(argv: list[str]) -> int:
    # Two passes: find the service name, then parse again with that service's own flags.
    service = argv[0] if argv and not argv[0].startswith("-") else None
    try:
        parser = build_parser(service)
    except registry.UnknownService as e:
        print(f"hearth run: {e}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    if args.list or not args.service:
        if not args.list:
            parser.print_usage(sys.stderr)
        for name in registry.available():
            print(f"  {name:12s} {registry.summary(name)}")
        return 0 if args.list else 2
    cls = registry.load(args.service)
    try:
        config = load(cls.Config, cls.name, file=args.config, flags=flags_from(args))
        setup_logging(config.log_level, service=cls.name)
    except (ConfigError, ValueError) as e:
        print(f"hearth run {cls.name}: {e}", file=sys.stderr)
        return 2
    from hearth.bus import BusError
    try:
        return run_service(cls, config)
    except ConfigError as e:
        print(f"hearth run {cls.name}: {e}", file=sys.stderr)
        return 2
    except BusError as e:
        print(f"hearth run {cls.name}: {e}", file=sys.stderr)
        return 1
