"""What the predictor keeps on disk so that a restart rejoins where it left off.

    <state_dir>/days/day_<n>.json   every finished day, in the HOMER+ format (hearth.data reads it)
    <state_dir>/model.pkl           the fitted predictor, pickled, with the model name it was built as
    <state_dir>/today.npz           the day in progress (what was observed so far, by tick)

Every file is written to a temporary name and renamed, so a kill leaves the old version or the new
one, never half of one. model.pkl is this service's own cache (written and read by the same code
on the same machine), not a checkpoint to ship: checkpoints are hearth.model's business.
"""

from __future__ import annotations

import json
import logging
import os
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hearth.data import Day, Household, day_to_dict, load_days
from hearth.model import Predictor

log = logging.getLogger(__name__)


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        write(f)
    os.replace(tmp, path)


@dataclass
class Restored:
    days: list[tuple[int, Day]]  # (day number, day), oldest first
    model: Predictor | None
    model_name: str
    today: dict | None  # DayLog arrays of the day in progress


class StateStore:
    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        (self.folder / "days").mkdir(parents=True, exist_ok=True)

    def save_day(self, number: int, day: Day, household: Household) -> None:
        data = json.dumps(day_to_dict(day, household)).encode()
        _atomic(self.folder / "days" / f"day_{number:03d}.json", lambda f: f.write(data))

    def save_model(self, name: str, model: Predictor) -> None:
        _atomic(self.folder / "model.pkl", lambda f: pickle.dump({"name": name, "model": model}, f, protocol=5))

    def save_today(self, arrays: dict) -> None:
        _atomic(self.folder / "today.npz", lambda f: np.savez(f, **arrays))

    def load(self, household: Household) -> Restored:
        days = load_days(self.folder / "days", household)
        numbered = sorted((int(d.name), d) for d in days)
        model, name = None, ""
        path = self.folder / "model.pkl"
        if path.exists():
            try:
                with open(path, "rb") as f:
                    saved = pickle.load(f)
                model, name = saved["model"], saved["name"]
            except Exception as e:  # a cache that cannot be read is refitted, not fatal
                log.warning("%s unreadable (%s): the model will be refitted", path, e)
        today = None
        path = self.folder / "today.npz"
        if path.exists():
            with np.load(path) as z:
                today = {k: z[k] for k in z.files}
        return Restored(numbered, model, name, today)
