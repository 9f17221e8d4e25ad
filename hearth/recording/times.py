"""Parse the household times people type (`--since 08:30`, `--until 2026-03-02T12:00`)."""

from __future__ import annotations

from datetime import datetime, time, timezone

NS = 1_000_000_000


def parse_household_time(text: str, day_of_ns: int | None = None) -> int:
    """Household time -> unix ns (UTC, like Header.stamp_ns).

    Accepts an integer (ns), an ISO date-time ("2026-03-02T08:30", UTC unless it names a zone),
    or a time of day ("08:30", "08:30:15") on the household day containing `day_of_ns` (the
    recording's first stamp).
    """
    text = text.strip()
    if text.lstrip("-").isdigit():
        return int(text)
    try:
        tod = time.fromisoformat(text)
    except ValueError:
        tod = None
    if tod is not None and "T" not in text and "-" not in text:
        if day_of_ns is None:
            raise ValueError(f"{text!r} is a time of day, but the recording has no household stamps to date it")
        day = datetime.fromtimestamp(day_of_ns / NS, tz=timezone.utc).date()
        when = datetime.combine(day, tod, tzinfo=tod.tzinfo or timezone.utc)
        return int(when.timestamp()) * NS + when.microsecond * 1000
    try:
        when = datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(
            f"cannot read {text!r} as a household time: use HH:MM[:SS], an ISO date-time "
            "(2026-03-02T08:30) or integer nanoseconds"
        ) from None
    if when.tzinfo is None:
        when = when.replace(tzinfo=timezone.utc)
    return int(when.timestamp()) * NS + when.microsecond * 1000
