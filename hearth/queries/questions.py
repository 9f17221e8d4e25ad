"""Questions to the resident and their answers: kinds, plain sentences, parsing what comes back.

EVALUATION.md: an activity question ("what will you do next?") is answered with the next new
activity within 30 minutes or "none"; an object question ("will you use the bowl in the next
30 minutes?") with yes or no. Sentences use the household's own vocabulary, made readable.
"""

from __future__ import annotations

from dataclasses import dataclass

ACTIVITY, OBJECT = "activity", "object"
NO_NEW_ACTIVITY = "none"
HORIZON = 3  # ticks: questions are about the next 30 minutes (EVALUATION.md)

_YES = {"yes", "y", "yeah", "yep", "sure", "true", "1"}
_NO = {"no", "n", "nope", "false", "0"}
_NONE = {NO_NEW_ACTIVITY, "nothing", "no new activity", "nothing new", "no"}


@dataclass(frozen=True)
class Question:
    kind: str  # ACTIVITY or OBJECT
    about: str | None = None  # the object's node name for object questions
    gain: float = 0.0  # expected information gain (bits) that made it worth asking
    text: str = ""

    def __post_init__(self):
        if self.kind not in (ACTIVITY, OBJECT):
            raise ValueError(f"question kind {self.kind!r}: expected {ACTIVITY!r} or {OBJECT!r}")
        if (self.kind == OBJECT) != (self.about is not None):
            raise ValueError(f"{self.kind} question: 'about' is {'needed' if self.kind == OBJECT else 'not used'}")


def readable(name: str) -> str:
    """'food_cereal' -> 'cereal', 'coffee_cup' -> 'coffee cup', 'wash_dishes_lunch' -> 'washing the dishes
    after lunch'."""
    special = {"wash_dishes_breakfast": "washing the dishes after breakfast",
               "wash_dishes_lunch": "washing the dishes after lunch",
               "wash_dishes_dinner": "washing the dishes after dinner",
               "leave_home": "leaving home", "come_home": "coming home", "wake_up": "waking up",
               "take_out_trash": "taking out the trash", "going_to_the_bathroom": "going to the bathroom",
               "taking_medication": "taking your medication", "getting_dressed": "getting dressed",
               "instrument_guitar": "guitar", "tooth_paste": "toothpaste"}
    if name in special:
        return special[name]
    for prefix in ("food_", "instrument_"):
        if name.startswith(prefix):
            name = name[len(prefix):]
    return name.replace("_", " ")


def _gerund(activity: str) -> str:
    """Activity labels as '-ing' phrases ('breakfast' -> 'having breakfast')."""
    text = readable(activity)
    if activity in ("breakfast", "lunch", "dinner"):
        return f"having {text}"
    if activity in ("nap", "sleep"):
        return {"nap": "taking a nap", "sleep": "going to sleep"}[activity]
    if activity == "cleaning":
        return "cleaning up"
    return text


def activity_text(likely: str | None = None) -> str:
    """The activity question; with the model's most likely answer it reads as a yes/no-style prompt
    that still expects the activity's name."""
    if likely:
        return f"Will you be {_gerund(likely)} soon? If not, what will you do next?"
    return "What will you do next?"


def object_text(obj: str) -> str:
    return f"Will you need the {readable(obj)} in the next half hour?"


def parse_object_answer(text: str) -> bool | None:
    """yes -> True, no -> False, anything else -> None (garbled: the prediction stays as it was)."""
    t = (text or "").strip().lower().rstrip(".!")
    return True if t in _YES else False if t in _NO else None


def parse_activity_answer(text: str, activities) -> str | None:
    """An activity label from the vocabulary, NO_NEW_ACTIVITY, or None when it names neither.
    Accepts the label ('wash_dishes_lunch') or its readable form ('washing the dishes after lunch')."""
    t = (text or "").strip().lower().rstrip(".!")
    if t in _NONE:
        return NO_NEW_ACTIVITY
    for a in activities:
        if a in ("unknown", "idle"):
            continue
        if t in (a, a.replace("_", " "), readable(a), _gerund(a)):
            return a
    return None
