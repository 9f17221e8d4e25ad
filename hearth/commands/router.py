"""`hearth router`: run a Zenoh router in this Python process (no zenohd binary needed).

    hearth router --config deploy/zenoh/hub.json5
    hearth router --config deploy/zenoh/hub.json5 --listen tcp/127.0.0.1:7450
    hearth router --config deploy/zenoh/cloud.json5

Logs its endpoints, prints "router ready" once it accepts connections, and exits 0 on SIGINT or
SIGTERM after closing the session.
"""

from __future__ import annotations

import argparse
import logging
import signal
import threading

from hearth.runtime.logs import setup_logging

log = logging.getLogger("hearth.router")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth router", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default="deploy/zenoh/hub.json5",
                   help="zenoh json5 config (default: %(default)s; deploy/zenoh/ has hub, cloud, client)")
    p.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help="endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable; replaces the config's)")
    p.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help="router to link to, e.g. the cloud tcp/host:7448 (repeatable; replaces the config's)")
    p.add_argument("--no-connect", action="store_true",
                   help="link to no other router (ignore the config's connect endpoints)")
    p.add_argument("--log-level", default="INFO", help="DEBUG, INFO, WARNING (default: %(default)s)")
    return p


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.log_level)
    from hearth.bus import BusError, Router
    from hearth.runtime import resolve_path

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.set())
    connect = [] if args.no_connect else args.connect
    try:
        router = Router(resolve_path(args.config), listen=args.listen, connect=connect)
    except BusError as e:
        log.error("%s", e)
        return 1
    with router:
        log.info("router %s listening on %s", router.zid, ", ".join(router.listen) or "(nothing)")
        if router.connect:
            log.info("linking to %s (retried in the background)", ", ".join(router.connect))
        print("router ready", flush=True)
        while not stop.wait(5.0):
            pass
        log.info("stopping router")
    return 0
