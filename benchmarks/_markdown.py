"""Writing a benchmark's tables into a results page, between markers, leaving the prose around them."""

from __future__ import annotations

from pathlib import Path

START, END = "<!-- table -->", "<!-- /table -->"


def write_block(path: Path, text: str) -> None:
    """Replace what lies between the markers in `path` with `text` (append it, marked, if none)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    old = path.read_text() if path.exists() else ""
    block = f"{START}\n{text}\n{END}"
    if START in old and END in old:
        new = old[:old.index(START)] + block + old[old.index(END) + len(END):]
    else:
        new = old + ("\n" if old else "") + block + "\n"
    path.write_text(new)
