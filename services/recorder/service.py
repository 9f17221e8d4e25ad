"""recorder: writes every message of hearth/<home>/** to MCAP files (see README.md)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from hearth.bus import Sample, keys
from hearth.recording import SessionInfo, WriterConfig
from hearth.recording.reader import is_truncated
from hearth.runtime import ConfigError, Service, ServiceConfig, option

from services.recorder.logic import Recorder, RecorderStats

import hearth.msgs  # noqa: F401  - loads every Hearth schema, so each channel gets its FileDescriptorSet


@dataclass
class RecorderConfig(ServiceConfig):
    out_dir: str = option("recordings", "folder for the MCAP files <session>_000.mcap, _001, ...")
    key_expr: str = option("", "key expression to record; empty = hearth/<home>/**")
    session_id: str = option("", "session name; empty = <home>_<UTC start time>")
    models: dict[str, str] = option({}, 'models in use, stored in the session metadata, e.g. {"predictor": "slate_pro"}')
    chunk_kib: int = option(64, "MCAP chunk size in KiB: a crash loses at most the chunk being filled")
    flush_interval_s: float = option(1.0, "close a chunk after this long even if it is not full (0 = only when full)")
    compression: str = option("zstd", "chunk compression: zstd, lz4 or none")
    rotate_mib: int = option(256, "start a new numbered file past this size in MiB (0 = never)")
    rotate_minutes: float = option(60.0, "start a new numbered file after this long (0 = never)")
    fsync: bool = option(False, "fsync every chunk (survives power loss; slower)")


class RecorderService(Service):
    """Subscribes to everything of one home and records it, raw, to MCAP."""

    name = "recorder"
    Config = RecorderConfig

    def __init__(self, bus, config: RecorderConfig):
        super().__init__(bus, config)
        try:
            self.writer_config = WriterConfig(
                chunk_bytes=config.chunk_kib * 1024, flush_interval_s=config.flush_interval_s,
                compression=config.compression, fsync=config.fsync,
                rotate_bytes=config.rotate_mib * 1024 * 1024, rotate_s=config.rotate_minutes * 60)
        except ValueError as e:
            raise ConfigError(f"recorder: {e}") from None
        self.key_expr = config.key_expr or keys.home_all(self.home)
        self.recorder: Recorder | None = None
        self._sub = None

    def start(self) -> None:
        self._warn_truncated()
        session = SessionInfo(self.home, dict(self.config.models), dataclasses.asdict(self.config),
                              session_id=self.config.session_id)
        # fixed keys, so the runner can copy the counters while the writer thread sets them
        dict.update(self.counters, dict.fromkeys(["backlog", *RecorderStats().counters()], 0))
        self.recorder = Recorder(self.config.out_dir, session, self.writer_config,
                                 on_stats=lambda c: dict.update(self.counters, c))  # set, not add (Counter.update adds)
        self._sub = self.bus.subscribe_raw(self.key_expr, self.on_sample)

    def _warn_truncated(self) -> None:
        """A file left without its footer by a crash (a previous run killed) is worth a word."""
        out = Path(self.config.out_dir)
        for path in sorted(out.glob("*.mcap")) if out.is_dir() else []:
            if is_truncated(path):
                self.log.warning("%s was not closed (recorder killed?): `hearth audit recover %s --out %s`",
                                 path, path, path.with_suffix(".recovered.mcap"))

    def on_sample(self, s: Sample) -> None:
        self.recorder.submit(s.key, s.payload, s.schema)

    def detail(self) -> str:
        rec = self.recorder
        if rec is None:
            return "not started"
        return f"recording {self.key_expr} to {rec.current_file}"

    def stop(self) -> None:
        if self._sub is not None:
            self._sub.close()  # no new samples while the queue drains
        if self.recorder is not None:
            self.recorder.close()
            self.log.info("recorded %d of %d messages to %s", self.recorder.stats.written,
                          self.recorder.stats.received, ", ".join(map(str, self.recorder.files)))


SERVICE = RecorderService
