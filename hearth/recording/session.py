"""A recording session: what was running (home, models, config) and when, and how its numbered
files are named. Every file of a session carries the same `hearth.session` metadata record, so
any one file says where it came from even when the others are lost.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

SESSION_METADATA = "hearth.session"
FILE_END_METADATA = "hearth.file_end"
_FILE_RE = re.compile(r"^(?P<session>.+)_(?P<index>\d{3,})\.mcap$")
_SAFE = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass(frozen=True)
class SessionInfo:
    home: str
    models: dict[str, str] = field(default_factory=dict)  # role -> model name, e.g. predictor: slate_pro
    config: dict[str, Any] = field(default_factory=dict)  # the recorder's (or demo's) config, JSON-able
    started_ns: int = field(default_factory=time.time_ns)  # wall clock, unix ns
    session_id: str = ""  # defaults to <home>_<UTC start>

    @property
    def id(self) -> str:
        if self.session_id:
            return self.session_id
        start = datetime.fromtimestamp(self.started_ns / 1e9, tz=timezone.utc)
        return _SAFE.sub("-", f"{self.home}_{start:%Y%m%dT%H%M%SZ}")

    def metadata(self, file_index: int) -> dict[str, str]:
        """The `hearth.session` record of file number `file_index` (MCAP metadata is str -> str)."""
        start = datetime.fromtimestamp(self.started_ns / 1e9, tz=timezone.utc)
        from hearth import __version__

        return {
            "session": self.id,
            "home": self.home,
            "models": json.dumps(self.models, sort_keys=True),
            "config": json.dumps(self.config, sort_keys=True, default=str),
            "started_ns": str(self.started_ns),
            "started_utc": start.isoformat(),
            "file_index": str(file_index),
            "hearth_version": __version__,
        }

    @staticmethod
    def from_metadata(data: dict[str, str]) -> "SessionInfo":
        return SessionInfo(
            home=data.get("home", ""),
            models=json.loads(data.get("models", "{}")),
            config=json.loads(data.get("config", "{}")),
            started_ns=int(data.get("started_ns", "0")),
            session_id=data.get("session", ""),
        )


def file_path(out_dir: Path, session_id: str, index: int) -> Path:
    return Path(out_dir) / f"{session_id}_{index:03d}.mcap"


def session_files(path: Path) -> list[Path]:
    """All numbered files of the session `path` belongs to, in order (just `path` if it is not a
    numbered session file)."""
    path = Path(path)
    m = _FILE_RE.match(path.name)
    if not m:
        return [path]
    siblings = []
    for p in path.parent.glob(f"{glob_escape(m['session'])}_*.mcap"):
        pm = _FILE_RE.match(p.name)
        if pm and pm["session"] == m["session"]:
            siblings.append((int(pm["index"]), p))
    return [p for _, p in sorted(siblings)]


def glob_escape(text: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", text)


def expand_paths(paths: list[str | Path]) -> list[Path]:
    """Command-line paths -> files: a directory stands for the .mcap files in it, sorted."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(p.glob("*.mcap"))
            if not found:
                raise FileNotFoundError(f"{p}: no .mcap files in this directory")
            out.extend(found)
        elif p.exists():
            out.append(p)
        else:
            raise FileNotFoundError(f"{p}: no such file")
    return out
