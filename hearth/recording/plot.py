"""A recording at a glance: one row per channel, a tick per message, over household or receive time."""

from __future__ import annotations

from collections import defaultdict
from datetime import datetime, timezone
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.dates as mdates  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from hearth.recording.reader import Recording  # noqa: E402


def timeline(recording: Recording, out: str | Path, key=None, exclude=None, clock: str = "household") -> dict:
    """Save the timeline PNG to `out`; returns {"channels", "messages", "skipped"} where skipped
    counts messages with no household stamp (left out when clock="household")."""
    if clock not in ("household", "received"):
        raise ValueError(f"clock must be household or received, not {clock!r}")
    times: dict[str, list[datetime]] = defaultdict(list)
    skipped = 0
    for m in recording.messages(key=key, exclude=exclude, decode=False):
        if clock == "household":
            if m.publish_time_ns == m.log_time_ns:  # no Header stamp: not on the household clock
                skipped += 1
                continue
            ns = m.publish_time_ns
        else:
            ns = m.log_time_ns
        times[m.key].append(datetime.fromtimestamp(ns / 1e9, tz=timezone.utc))
    keys = sorted(times)
    if not keys:
        raise ValueError("no messages to plot (check --key / --clock)")
    fig, ax = plt.subplots(figsize=(12, 1.0 + 0.35 * len(keys)))
    for row, key in enumerate(keys):
        ax.plot(times[key], [row] * len(times[key]), "|", markersize=9, alpha=0.6)
    ax.set_yticks(range(len(keys)), [f"{k}  ({len(times[k])})" for k in keys], fontsize=8)
    ax.set_ylim(-0.7, len(keys) - 0.3)
    ax.xaxis.set_major_formatter(mdates.DateFormatter("%m-%d %H:%M" if clock == "household" else "%H:%M:%S"))
    ax.set_xlabel(f"{clock} time (UTC)")
    ax.set_title(f"{', '.join(p.name for p in recording.files[:3])}{' ...' if len(recording.files) > 3 else ''}: "
                 f"{sum(map(len, times.values()))} messages on {len(keys)} channels")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return {"channels": len(keys), "messages": sum(map(len, times.values())), "skipped": skipped}
