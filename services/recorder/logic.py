"""The recorder's work, without a bus: take (key, payload, schema, receive time) samples, write
them to MCAP on a thread of their own, and count what came and what was written.

The bus callback only calls `submit()` (a queue put, ~1 µs), so the Zenoh thread is never held
up by compression or disk writes; one writer thread owns the MCAP writer (it is not thread-safe).
Nothing is decoded except each message's Header, for its household stamp and sequence number;
a jump in Header.seq on one key means the recorder missed messages there (counted as seq_gaps).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from hearth.recording import SessionInfo, SessionWriter, WriterConfig
from hearth.recording.schemas import stamp_reader
from hearth.recording.seq import SeqTracker

log = logging.getLogger("hearth.recorder")

_STOP = object()


@dataclass
class RecorderStats:
    received: int = 0  # samples handed to submit()
    written: int = 0  # messages in the MCAP files
    write_errors: int = 0  # samples that could not be written (logged)
    seq_gaps: int = 0  # messages missing according to Header.seq jumps, per key
    files: int = 0
    queue_peak: int = 0
    by_key: Counter[str] = field(default_factory=Counter)

    def counters(self) -> dict[str, int]:
        return {"received": self.received, "written": self.written, "write_errors": self.write_errors,
                "seq_gaps": self.seq_gaps, "files": self.files, "queue_peak": self.queue_peak}


class Recorder:
    """Queue + writer thread around a SessionWriter. `submit()` may be called from any thread."""

    def __init__(self, out_dir: str | Path, session: SessionInfo, config: WriterConfig = WriterConfig(),
                 idle_tick_s: float = 0.2, on_stats: Callable[[dict[str, int]], None] | None = None):
        self.stats = RecorderStats()
        self._on_stats = on_stats  # called from the writer thread when idle and every 1000 writes
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._writer = SessionWriter(Path(out_dir), session, config)
        self._seq = SeqTracker()
        self._idle_tick_s = idle_tick_s
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="recorder-writer", daemon=True)
        self._closed = False
        self._thread.start()

    @property
    def files(self) -> list[Path]:
        return list(self._writer.files)

    @property
    def current_file(self) -> Path | None:
        return self._writer.files[-1] if self._writer.files else None

    def submit(self, key: str, payload: bytes, schema: str | None, receive_ns: int | None = None) -> None:
        """Hand one sample over; returns at once. receive_ns defaults to now (wall clock)."""
        self._queue.put((key, payload, schema or "", time.time_ns() if receive_ns is None else receive_ns))
        self.stats.received += 1  # only the bus thread submits: no lock needed for this counter

    def backlog(self) -> int:
        return self._queue.qsize()

    def _write(self, key: str, payload: bytes, schema: str, receive_ns: int) -> None:
        stamp = stamp_reader(schema)(payload) if schema else None
        if stamp is not None:
            self.stats.seq_gaps += self._seq.see(key, stamp.seq)
        self._writer.write(key, payload, schema, log_time_ns=receive_ns,
                           publish_time_ns=stamp.stamp_ns if stamp else receive_ns,
                           sequence=stamp.seq if stamp else 0)
        self.stats.written += 1
        self.stats.by_key[key] += 1

    def _run(self) -> None:
        while True:
            try:
                item = self._queue.get(timeout=self._idle_tick_s)
            except queue.Empty:
                self._tick()
                continue
            if item is _STOP:
                return
            try:
                self._write(*item)
            except Exception:  # a bad sample must not stop the recording
                self.stats.write_errors += 1
                if self.stats.write_errors <= 10 or self.stats.write_errors % 1000 == 0:  # no log floods
                    log.exception("could not record a sample on %s (error #%d)", item[0], self.stats.write_errors)
            size = self._queue.qsize()
            if size > self.stats.queue_peak:
                self.stats.queue_peak = size
            if size == 0:
                self._tick()
            elif self.stats.written % 1000 == 0:
                self._report()

    def _tick(self) -> None:
        try:
            self._writer.tick()  # time-based chunk flush and time-based rotation
        except Exception:
            self.stats.write_errors += 1
            log.exception("recorder flush failed")
        self.stats.files = len(self._writer.files)
        self._report()

    def _report(self) -> None:
        if self._on_stats is not None:
            counters = self.stats.counters()
            counters["backlog"] = self._queue.qsize()
            self._on_stats(counters)

    def close(self, timeout: float = 30.0) -> None:
        """Write everything still queued, then close the file (summary + footer). Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._queue.put(_STOP)
        self._thread.join(timeout)
        if self._thread.is_alive():
            log.error("recorder writer did not drain within %.0f s; %d samples unwritten", timeout, self.backlog())
        self._writer.close()
        self.stats.files = len(self._writer.files)
        self._report()
