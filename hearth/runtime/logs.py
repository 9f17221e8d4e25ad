"""One logging set-up for every command and service: plain lines on stderr, level by name."""

from __future__ import annotations

import logging
import sys

FORMAT = "%(asctime)s %(levelname)-7s %(name)s: %(message)s"


def setup_logging(level: str | int = "INFO", *, service: str | None = None) -> None:
    """Configure the root logger once (idempotent); `service` prefixes every line in multi-process logs."""
    if isinstance(level, str):
        name = level.upper()
        if name not in logging.getLevelNamesMapping():
            raise ValueError(f"unknown log level {level!r}; use DEBUG, INFO, WARNING or ERROR")
        level = logging.getLevelNamesMapping()[name]
    fmt = f"[{service}] {FORMAT}" if service else FORMAT
    root = logging.getLogger()
    for h in list(root.handlers):
        if getattr(h, "_hearth", False):
            root.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(fmt, datefmt="%H:%M:%S"))
    handler._hearth = True
    root.addHandler(handler)
    root.setLevel(level)
