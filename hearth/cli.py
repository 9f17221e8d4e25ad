"""`hearth …`: one entry point; each command lives in hearth/commands/<name>.py.

Commands are imported only when run, so `hearth --help` is instant and a command's heavy
dependencies (torch, pybullet) load only for the commands that need them. A command module
exposes `build_parser() -> argparse.ArgumentParser` and `main(argv: list[str]) -> int`.
"""

from __future__ import annotations

import importlib
import sys

# name -> (module, one-line help). Add a command here and in hearth/commands/.
COMMANDS: dict[str, tuple[str, str]] = {
    "router": ("hearth.commands.router", "run a Zenoh router in this process (no zenohd)"),
    "run": ("hearth.commands.run", "start one service: hearth run <service> [--config FILE]"),
    "demo": ("hearth.commands.demo", "run the whole system on one machine: simulated home, services, robot, report"),
    "train": ("hearth.commands.train", "train a neural routine model (slatepro, stot) for one household"),
    "eval": ("hearth.commands.eval", "score a model on HOMER+ days with the protocol of EVALUATION.md"),
    "audit": ("hearth.commands.audit", "inspect, verify, recover, export and replay MCAP recordings"),
    "generate": ("hearth.commands.generate", "sample days of a household routine (built-in or given) into a HOMER+-format folder"),
    "score": ("hearth.commands.score", "recount an exported prediction file against the ground truth"),
    "ask": ("hearth.commands.ask", "answer the home's questions at a terminal (dialogue service, answerer terminal)"),
}

USAGE = """usage: hearth <command> [options]

Hearth: proactive household assistance (SLaTe-PRO routine prediction on Zenoh).

commands:
{commands}

`hearth <command> --help` explains each command."""


def _usage() -> str:
    width = max(len(n) for n in COMMANDS)
    lines = [f"  {name.ljust(width)}  {help_}" for name, (_, help_) in COMMANDS.items()]
    return USAGE.format(commands="\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(_usage())
        return 0
    if argv[0] in ("-V", "--version"):
        from hearth import __version__
        print(__version__)
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"hearth: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    module = importlib.import_module(COMMANDS[name][0])
    return int(module.main(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
