"""Play recorded messages back in their original rhythm (or N times faster) through a callback.

The bus side is the caller's: `replay(messages, publish, speed)` calls publish(key, payload,
schema) at the right moments, so this module needs no router and tests can collect the calls.
The rhythm follows log_time (when the recorder received each message), which is what the
services saw.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Iterable

from hearth.recording.reader import RecordedMessage

Publish = Callable[[str, bytes, str], None]


@dataclass
class ReplayReport:
    published: int = 0
    recorded_span_s: float = 0.0  # log-time span of what was played
    wall_s: float = 0.0
    max_lag_s: float = 0.0  # worst lateness against the schedule (the machine could not keep up)


def rehome(key: str, home: str | None) -> str:
    """Replace the <home> segment of hearth/<home>/... (replay into another home's keys)."""
    if not home:
        return key
    parts = key.split("/")
    if len(parts) < 3 or parts[0] != "hearth":
        return key
    parts[1] = home
    return "/".join(parts)


def replay(
    messages: Iterable[RecordedMessage],
    publish: Publish,
    speed: float = 1.0,
    home: str | None = None,
    on_progress: Callable[[int], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> ReplayReport:
    """Publish every message; speed > 0 keeps the recorded gaps divided by `speed`, speed 0 sends
    as fast as possible. Messages must come in log-time order (Recording.messages gives that per file)."""
    if speed < 0:
        raise ValueError(f"speed must be >= 0 (0 = as fast as possible), not {speed}")
    rep = ReplayReport()
    start_wall = clock()
    first_log: int | None = None
    last_log = 0
    for m in messages:
        if first_log is None:
            first_log = m.log_time_ns
        last_log = max(last_log, m.log_time_ns)
        if speed > 0:
            due = start_wall + (m.log_time_ns - first_log) / 1e9 / speed
            wait = due - clock()
            if wait > 0:
                sleep(wait)
            else:
                rep.max_lag_s = max(rep.max_lag_s, -wait)
        publish(rehome(m.key, home), m.data, m.schema_name)
        rep.published += 1
        if on_progress is not None:
            on_progress(1)
    rep.wall_s = clock() - start_wall
    rep.recorded_span_s = (last_log - first_log) / 1e9 if first_log is not None else 0.0
    return rep
