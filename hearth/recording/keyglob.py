"""Match recorded keys against a Zenoh-style key expression, without importing zenoh.

`*` is exactly one segment, `**` any number of segments (zero included), and inside a segment
`*`/`?` work as in shell globs (`pred*` matches `predictor`): `hearth/home1/**`,
`hearth/*/predictor/*`, `**/prediction`.
"""

from __future__ import annotations

from fnmatch import fnmatchcase
from functools import lru_cache


def _match(pattern: tuple[str, ...], key: tuple[str, ...]) -> bool:
    if not pattern:
        return not key
    head, rest = pattern[0], pattern[1:]
    if head == "**":
        return any(_match(rest, key[i:]) for i in range(len(key) + 1))
    return bool(key) and fnmatchcase(key[0], head) and _match(rest, key[1:])


@lru_cache(maxsize=4096)
def key_matches(pattern: str, key: str) -> bool:
    if not pattern:
        raise ValueError("empty key expression")
    return _match(tuple(pattern.strip("/").split("/")), tuple(key.strip("/").split("/")))
