"""One assistance day on one timeline (PNG): what the resident did (true and recognised activity),
what the predictor expected, what the robot did, and what the resident then needed.

Rows, top to bottom: true activity, recognised activity, then one row per object the robot moved or
the predictor expected to move (up to `max_objects`): grey shading where the object was in the
30-minute predicted set (darker = likelier), black triangles at the resident's moves of it, fetch bars from dispatch to done coloured by verdict, returns
in blue.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from hearth.data import Household  # noqa: E402

from .report import SCORE_WINDOW, DayReport, resident_moves  # noqa: E402
from .scenario import DemoDay  # noqa: E402

VERDICT_COLOURS = {"in_time": "#2ca02c", "late": "#ff7f0e", "needless": "#d62728", "failed": "#9467bd"}
RETURN_COLOUR = "#1f77b4"
QUIET = ("idle", "unknown")  # drawn light grey, unlabelled
MIN_BAR_H = 0.08  # hours: a robot task of a minute or two stays visible


def _spans(ticks_labels: list[tuple[float, str]], end: float) -> list[tuple[float, float, str]]:
    """Runs of equal labels: (start hour, end hour, label)."""
    out: list[tuple[float, float, str]] = []
    for i, (t, lab) in enumerate(ticks_labels):
        t1 = ticks_labels[i + 1][0] if i + 1 < len(ticks_labels) else end
        if out and out[-1][2] == lab and abs(out[-1][1] - t) < 1e-9:
            out[-1] = (out[-1][0], t1, lab)
        else:
            out.append((t, t1, lab))
    return out


def day_timeline(rep: DayReport, day: DemoDay, household: Household, recognised: list[tuple[int, str]],
                 predicted: dict[str, list[tuple[int, float]]], out: str | Path, seed: int = 0,
                 max_objects: int = 18) -> Path:
    """recognised: [(tick, label)]; predicted: obj -> [(tick, prob)] in the 30-minute predicted set."""
    d = day.day
    hours = d.minutes / 60.0
    end = float(hours[-1])
    moves = resident_moves(day, household, seed)
    acts = sorted({household.activities[int(a)] for a in d.activity} | {lab for _, lab in recognised})
    cmap = plt.get_cmap("Pastel1"), plt.get_cmap("Pastel2"), plt.get_cmap("Set3")
    busy = [a for a in acts if a not in QUIET]
    colour = {a: cmap[i % 3](i // 3 % 8) for i, a in enumerate(busy)} | {a: "#eeeeee" for a in QUIET}

    objects: list[str] = []
    for name in [f.obj for f in rep.fetches] + [r.obj for r in rep.returns]:
        if name not in objects:
            objects.append(name)
    for name in sorted(predicted, key=lambda o: -len(predicted[o])):
        if name not in objects:
            objects.append(name)
    objects = objects[:max_objects]

    rows = 2 + len(objects)
    fig, ax = plt.subplots(figsize=(14, 1.6 + 0.36 * rows))
    y_true, y_rec = rows - 1, rows - 2
    true_spans = _spans([(float(hours[k]), household.activities[int(d.activity[k])]) for k in range(d.n_ticks)], end)
    rec_spans = _spans([(float(hours[k]), lab) for k, lab in sorted(recognised) if 0 <= k < d.n_ticks], end)
    for y, spans in ((y_true, true_spans), (y_rec, rec_spans)):
        for t0, t1, lab in spans:
            ax.barh(y, t1 - t0, left=t0, height=0.8, color=colour.get(lab, "#cccccc"), edgecolor="white", lw=0.3)
            if t1 - t0 >= 0.3 and lab not in QUIET:
                ax.text((t0 + t1) / 2, y, lab.replace("_", " "), ha="center", va="center", fontsize=5.5, clip_on=True,
                        rotation=0 if t1 - t0 >= 0.8 else 90)
    for row, obj in enumerate(objects):
        y = len(objects) - 1 - row
        for k, p in predicted.get(obj, []):
            t = float(hours[k])
            ax.barh(y, SCORE_WINDOW * household.dt_minutes / 60.0, left=t, height=0.7, color="black",
                    alpha=min(0.08 + 0.25 * p, 0.35), lw=0)
        for f in rep.fetches:
            if f.obj == obj:
                t0, t1 = f.sent_min / 60.0, (f.done_min if f.done_min is not None else f.sent_min + 5) / 60.0
                ax.barh(y, max(t1 - t0, MIN_BAR_H), left=t0, height=0.45, color=VERDICT_COLOURS[f.verdict])
        for r in rep.returns:
            if r.obj == obj:
                t0, t1 = r.sent_min / 60.0, (r.done_min if r.done_min is not None else r.sent_min + 5) / 60.0
                ax.barh(y, max(t1 - t0, MIN_BAR_H), left=t0, height=0.3, color=RETURN_COLOUR)
        for minute, _ in moves.get(obj, []):
            ax.plot(minute / 60.0, y + 0.33, marker="v", color="black", markersize=4)
    ax.set_yticks(range(rows), [*objects[::-1], "recognised activity", "true activity"], fontsize=7)
    ax.set_xlim(float(hours[0]), end)
    ax.set_xticks(range(int(hours[0]), int(end) + 1))
    ax.set_xlabel("hour of the day (household time)")
    ax.grid(axis="x", alpha=0.3)
    s = rep.summary()
    ax.set_title(f"{day.label}: {s['in_time']} fetches in time, {s['late']} late, {s['needless']} needless, "
                 f"{s['failed']} failed; {s['returns_done']} returns; 30-min F1 {s['f1_30']:.2f}", fontsize=9)
    ax.legend(handles=[Patch(color="black", alpha=0.25, label="predicted to move (30 min)"),
                       plt.Line2D([], [], color="black", marker="v", lw=0, label="resident moves it"),
                       *[Patch(color=c, label=f"fetch: {v.replace('_', ' ')}") for v, c in VERDICT_COLOURS.items()],
                       Patch(color=RETURN_COLOUR, label="return")],
              fontsize=6, ncol=7, loc="upper center", bbox_to_anchor=(0.5, -0.08 - 0.6 / rows), frameon=False)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
