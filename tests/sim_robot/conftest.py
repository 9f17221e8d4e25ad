import os
from pathlib import Path

import pytest

HOMER = Path(os.environ.get("HEARTH_HOMER_PLUS", Path(__file__).resolve().parents[3] / "shared" / "homer_plus"))


@pytest.fixture
def homer_folder():
    """homer_folder("A") -> the householdA folder (the test is skipped when the data is absent)."""
    def find(name: str) -> Path:
        folder = HOMER / f"household{name}"
        if not (folder / "household.json").exists():
            pytest.skip(f"HOMER+ data not found at {folder}")
        return folder
    return find
