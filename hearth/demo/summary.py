"""After the run: read the recording back, print the report, draw each day, write report.json."""

from __future__ import annotations

import json
import time
from collections import Counter, defaultdict
from pathlib import Path

from rich.console import Console
from rich.table import Table

from hearth.recording import Recording

from .report import SCORE_WINDOW, count_by_process, day_report

NS_PER_MIN = 60_000_000_000
NOT_COUNTED = ("router", "recorder")  # the router publishes nothing; the recorder's last health comes after it stops


def write_report(console: Console, run_dir: Path, scen, opts, sup, monitor, state: dict, timing: dict) -> bool:
    files = sorted((run_dir / "recordings").glob("*.mcap"))
    if not files:
        console.print(f"[red]no recording in {run_dir / 'recordings'}")
        return False
    t0 = time.monotonic()
    rec = Recording(files)
    messages = list(rec.messages())
    timing["read_recording_s"] = time.monotonic() - t0
    h = scen.household

    days, plots = [], []
    for day in scen.assist:
        lo = (day.epoch_day * 1440 + h.start_minute) * NS_PER_MIN
        hi = (day.epoch_day * 1440 + h.end_minute) * NS_PER_MIN
        on_day = [m for m in messages if lo <= m.publish_time_ns <= hi and m.message is not None]
        rep = day_report(on_day, day, h, opts.seed, graph_source="mapping" if "mapping" in opts.optional else "sim")
        days.append(rep)
        if opts.plots:
            from .plot import day_timeline

            recognised = [(int(m.message.tick), m.message.label) for m in on_day if m.key.endswith("/activity/label")]
            predicted: dict[str, list[tuple[int, float]]] = defaultdict(list)
            for m in on_day:
                if m.key.endswith("/predictor/prediction"):
                    for wp in m.message.windows:
                        if wp.window == SCORE_WINDOW:
                            for r in wp.relocations:
                                predicted[r.object].append((int(m.message.tick), float(r.prob)))
            plots.append(day_timeline(rep, day, h, recognised, predicted, run_dir / f"day_{day.day.name}.png",
                                      seed=opts.seed))

    instances = []
    for name, child in sup.children.items():
        if name in NOT_COUNTED:
            continue
        for i, (pid, t0_, t1, how) in enumerate(child.instances):
            nxt = child.instances[i + 1][1] if i + 1 < len(child.instances) else None  # the next one's start
            instances.append((name, pid, t0_, t1, how, nxt))
    published = {}
    for name, pid, *_ in instances:
        h_ = monitor.stopped_cleanly(name, pid)
        if h_ is not None:
            # + the STOPPING health itself; queries and replies are not samples: the recorder never sees them
            published[(name, pid)] = int(h_.published) + 1 - int(h_.counters.get("bus_queries", 0))
    instances.append(("replay", 0, state["bus_pid_start"], time.time(), "demo process", None))
    published[("replay", 0)] = int(state["bus_published"])
    counts = count_by_process(messages, instances, published)
    outages = _outages(sup, messages)

    _print(console, scen, opts, days, counts, outages, files, plots, timing, len(messages))
    report = {
        "household": scen.name, "model": opts.model, "observe_days": len(scen.observe),
        "assist_days": len(scen.assist), "speed": opts.speed, "threshold": opts.threshold,
        "days": [d.summary() | {"fetch_list": [vars(f) for f in d.fetches],
                                "return_list": [vars(r) for r in d.returns]} for d in days],
        "messages": [{"process": c.name, "pid": c.pid, "ended": c.how, "published": c.published,
                      "recorded": c.recorded, "lost": c.lost} for c in counts],
        "outages": outages, "recordings": [str(f) for f in files], "plots": [str(p) for p in plots],
        "timing_s": timing, "events": [vars(e) for e in sup.events],
    }
    (run_dir / "report.json").write_text(json.dumps(report, indent=1, default=str))
    console.print(f"report: {run_dir / 'report.json'}")
    return True


def _outages(sup, messages: list) -> list[dict]:
    """For each killed service: when it died and came back, and what the others published meanwhile."""
    out = []
    events = sup.events
    for i, e in enumerate(events):
        if e.what != "killed":
            continue
        back = next((x for x in events[i + 1:] if x.name == e.name and x.what == "restarted"), None)
        lo = int(e.wall * 1e9)
        first_after = None
        if back is not None:  # its own output again; for the recorder: anything recorded again
            after = [m for m in messages if m.log_time_ns > back.wall * 1e9 and (e.name == "recorder" or (
                     m.message is not None and getattr(m.message, "header", None) is not None
                     and m.message.header.source == e.name and not m.key.endswith("/health")))]
            first_after = min(after, key=lambda m: m.log_time_ns) if after else None
        hi = first_after.log_time_ns if first_after is not None else int(time.time() * 1e9)
        if e.name == "recorder":  # nothing was recorded meanwhile: what the others published shows in Header.seq gaps
            others = _seq_gaps(messages, lo, hi)
        else:
            others = Counter()
            for m in messages:
                hdr = getattr(m.message, "header", None)
                if lo <= m.log_time_ns < hi and hdr is not None and hdr.source != e.name \
                        and not m.key.endswith("/health"):
                    others[hdr.source] += 1
        out.append({
            "service": e.name, "killed_wall": e.wall,
            "restarted_after_s": (back.wall - e.wall) if back else None,
            "output_again_after_s": (first_after.log_time_ns / 1e9 - e.wall) if first_after else None,
            "output_again_key": first_after.key if first_after else None,
            "output_again_household": _hhmm(first_after.publish_time_ns) if first_after else None,
            "others_meanwhile": dict(others),
        })
    return out


def _seq_gaps(messages: list, lo: int, hi: int) -> Counter:
    """Per source: messages published (Header.seq advanced) between the last recorded before `lo` and
    the first recorded after `hi`, on keys of processes that lived through it (no seq restart)."""
    before: dict[str, tuple[int, str]] = {}
    after: dict[str, int] = {}
    for m in messages:
        hdr = getattr(m.message, "header", None)
        if hdr is None or m.key.endswith("/health"):
            continue
        if m.log_time_ns < lo:
            before[m.key] = (hdr.seq, hdr.source)
        elif m.log_time_ns >= hi and m.key not in after:
            after[m.key] = hdr.seq
    gaps: Counter[str] = Counter()
    for key, (seq, source) in before.items():
        if key in after and after[key] > seq:
            gaps[source] += after[key] - seq - 1
    return gaps


def _hhmm(stamp_ns: int) -> str:
    m = (stamp_ns // NS_PER_MIN) % 1440
    return f"{m // 60:02d}:{m % 60:02d}"


def _print(console: Console, scen, opts, days, counts, outages, files, plots, timing, n_messages) -> None:
    t = Table(title=f"Hearth demo: household {scen.name}, model {opts.model}, {len(scen.observe)} days observed")
    t.add_column("")
    for d in days:
        t.add_column(d.label, justify="right")
    rows = [
        ("predictions (ticks 1-102)", lambda s, d: str(s["predictions"])),
        ("predicted relocations, 30 min", lambda s, d: f"{s['predicted_relocations']} ({s['relocations_right']} right, "
                                                       f"of {s['true_relocations']} true)"),
        ("F1 30 min (precision, recall)", lambda s, d: f"{s['f1_30']:.2f} ({s['precision_30']:.2f}, {s['recall_30']:.2f})"),
        ("robot tasks done / sent", lambda s, d: f"{s['tasks_done']} / {d.tasks_sent}"),
        ("objects ready in time", lambda s, d: str(s["in_time"])),
        ("fetched late", lambda s, d: str(s["late"])),
        ("needless moves", lambda s, d: str(s["needless"])),
        ("fetches failed", lambda s, d: str(s["failed"])),
        ("returns done (undoing needless)", lambda s, d: f"{s['returns_done']} ({s['undo_returns']})"),
        ("questions asked (answered; declined)", lambda s, d: f"{s['questions']} ({s['answers']}; "
                                                              f"{s['not_answered']})"),
        ("activity recognised right", lambda s, d: f"{s['activity_accuracy']:.0%}"),
    ]
    summaries = [d.summary() for d in days]
    for name, cell in rows:
        t.add_row(name, *[cell(s, d) for s, d in zip(summaries, days)])
    console.print(t)
    in_time = sum(d.fetch_count("in_time") for d in days)
    needless = sum(d.fetch_count("needless") for d in days)
    late = sum(d.fetch_count("late") for d in days)
    in_the_way = needless + late  # moved for nothing, or after the resident had already needed it
    verdict = "helped in time more often than it got in the way" if in_time > in_the_way else \
        "did NOT help in time more often than it got in the way"
    console.print(f"The robot {verdict}: {_n(in_time, 'object')} ready in time, {_n(in_the_way, 'fetch', 'es')} "
                  f"in the way ({needless} needless, {late} late; failed: "
                  f"{sum(d.fetch_count('failed') for d in days)}).")
    for d in days:
        s = d.summary()
        console.print(f"  {d.label}: prediction compute p50 {s['predict_ms_p50']:.1f} ms, p99 {s['predict_ms_p99']:.1f} ms;"
                      f" scene graph -> prediction p99 {s['graph_to_prediction_ms_p99']:.1f} ms; scene graph -> task"
                      f" p99 {s['graph_to_task_ms_p99']:.1f} ms ({len(d.graph_to_task_ms)} tasks; recorder receive times)")

    m = Table(title=f"messages recorded vs published ({n_messages} in the recording)")
    for c in ("process", "pid", "ended", "published", "recorded", "lost"):
        m.add_column(c, justify="left" if c in ("process", "ended") else "right")
    for c in counts:
        lost = "?" if c.lost is None else str(c.lost)
        m.add_row(c.name, str(c.pid or "-"), c.how or "running", "?" if c.published is None else str(c.published),
                  str(c.recorded), lost if lost in ("0", "?") else f"[red]{lost}")
    console.print(m)
    console.print("  (published: from each process's last health, sent as it stopped, less its queries and "
                  "replies; '?' = it did not stop cleanly; the recorder's own health is not counted)")
    for o in outages:
        console.print(f"  {o['service']} killed: restarted after {o['restarted_after_s'] or float('nan'):.1f} s, "
                      f"published again after {o['output_again_after_s'] or float('nan'):.1f} s "
                      f"({o['output_again_key']} at {o['output_again_household']}); meanwhile "
                      + ", ".join(f"{k} {v}" for k, v in sorted(o["others_meanwhile"].items())))
    console.print(f"recording: {', '.join(str(f) for f in files)}")
    for p in plots:
        console.print(f"plot: {p}")
    console.print("wall time: " + ", ".join(f"{k} {v:.1f} s" for k, v in timing.items()))


def _n(count: int, word: str, plural: str = "s") -> str:
    return f"{count} {word}{'' if count == 1 else plural}"
