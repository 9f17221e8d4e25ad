"""Find lost messages from the Header.seq numbers a publisher puts on each key (1, 2, 3, ...)."""

from __future__ import annotations


class SeqTracker:
    """Counts messages missing from each key's Header.seq sequence.

    A seq that goes back is a publisher restart (its counter starts again), not a loss; seq 0
    means the publisher does not number its messages."""

    def __init__(self):
        self._last: dict[str, int] = {}

    def see(self, key: str, seq: int) -> int:
        """How many messages were skipped on `key` before this one (0 when in order)."""
        last = self._last.get(key)
        self._last[key] = seq
        if last is None or seq <= last or seq == 0:
            return 0
        return seq - last - 1
