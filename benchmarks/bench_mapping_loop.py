"""Mapping in the loop: the predictor's 30-minute F1 on scene graphs from mapping vs on ground truth.

Runs `hearth demo` twice on the same household, days and seed, through the real services (router,
recorder, activity, predictor, executor, sim, and with --mapping the mapping service fed by the
simulator's lidar, robot camera and room cameras; dialogue off in both, so no answers differ):

1. live: the demo's own report — the predictor service's 30-minute F1 against the resident's plan
   (EVALUATION.md) — with `--mapping` (graphs from mapping/scene_graph) and without (the
   simulator's sim/scene_graph). The two runs live the same day, but a fetching robot acts on
   what was predicted and when (mapping adds latency at --speed 0), so their worlds can part;
   `--threshold 1` keeps the robot still, and the two runs then live the very same day; the
   executor also acts on mapping's graphs between ticks (on change), which the simulator does
   not publish: `--tick-graphs-only` turns those off;
2. same run: from the `--mapping` run's recording, the simulator's true graph and mapping's graph
   at every tick of the very same simulated day; `--model` (lookup by default) fitted on the
   observed days with the eval protocol's tuning (hearth.eval.tuning) predicts the day from each,
   scored against the resident's plan. Also the relation accuracy in the loop (mapped parent =
   true parent, object-ticks, held objects apart) and what the room cameras sent.

  .venv/bin/python benchmarks/bench_mapping_loop.py --household A --observe-days 10
  .venv/bin/python benchmarks/bench_mapping_loop.py --mapping-run demo_out/X --truth-run demo_out/Y   # re-score
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hearth.data import Day, load_days  # noqa: E402
from hearth.demo import scenario as scenario_mod  # noqa: E402
from hearth.eval.metrics import count, f1, ground_truth, reference_ticks  # noqa: E402
from hearth.eval.protocol import HEADLINE_WINDOW  # noqa: E402
from hearth.eval.tuning import fit_tuned  # noqa: E402
from hearth.recording import Recording  # noqa: E402

NS_PER_MIN = 60_000_000_000


def run_demo(a, out: Path, mapping: bool) -> Path:
    cmd = [str(ROOT / ".venv/bin/hearth"), "demo", "--household", a.household, "--observe-days", str(a.observe_days),
           "--assist-days", str(a.assist_days), "--seed", str(a.seed), "--data", str(a.data), "--out", str(out),
           "--no-dialogue", "--no-plots", "--model", a.model, "--threshold", str(a.threshold),
           "--speed", str(a.speed)] + (["--mapping"] if mapping else [])
    env = dict(os.environ)
    if mapping and a.tick_graphs_only:  # mapping's graphs at the ticks only, as the simulator publishes them
        env["HEARTH_MAPPING_CHANGE_MIN_S"] = "1e12"
    print("running:", " ".join(cmd), flush=True)
    t = time.monotonic()
    code = subprocess.call(cmd, cwd=ROOT, env=env)
    if code != 0:
        raise SystemExit(f"hearth demo exited with {code}")
    run = (out / "latest").resolve()
    print(f"  {run} ({time.monotonic() - t:.0f} s wall)")
    return run


def live_f1(run: Path) -> list[tuple[str, float]]:
    rep = json.loads((run / "report.json").read_text())
    return [(d["label"], float(d["f1_30"])) for d in rep["days"]]


def _rows(messages, day, h, key_suffix: str) -> tuple[np.ndarray, int]:
    """(T, N) parent rows from the graphs stamped at each tick (previous row where an object or a
    tick has none; tick 0 falls back to the plan's first row); and how many object-ticks had none."""
    at = {}
    for m in messages:
        if m.key.endswith(key_suffix) and m.message is not None:
            at[m.message.header.stamp_ns] = {r.object: r.parent for r in m.message.relations}
    plan = np.asarray(day.day.location)
    rows, missing = plan.copy(), 0
    for k, minute in enumerate(day.day.minutes):
        g = at.get((day.epoch_day * 1440 + int(minute)) * NS_PER_MIN)
        prev = rows[k - 1] if k else plan[0]
        for i in h.movable:
            p = g.get(h.nodes[int(i)].name) if g is not None else None
            if p is None or p not in h.node_index:
                rows[k, i] = prev[i]
                missing += 1
            else:
                rows[k, i] = h.node_index[p]
    return rows, missing


def same_run(a, run: Path) -> dict:
    scen = scenario_mod.build(a.household, a.observe_days, a.assist_days, seed=a.seed, data_root=a.data,
                              out=Path(tempfile.mkdtemp()))
    h = scen.household
    observed = {d.day.name for d in scen.observe}
    train = [d for d in load_days(scen.household_dir, h) if d.name in observed]
    tuned = fit_tuned(a.model, h, train, 100, a.seed)
    rec = Recording(sorted((run / "recordings").glob("*.mcap")))
    out = {"model": a.model, "days": []}
    for day in scen.assist:
        lo = (day.epoch_day * 1440 + h.start_minute) * NS_PER_MIN
        hi = (day.epoch_day * 1440 + h.end_minute) * NS_PER_MIN + 1
        msgs = list(rec.messages(["hearth/*/sim/scene_graph", "hearth/*/mapping/scene_graph"],
                                 household_since_ns=lo, household_until_ns=hi))
        true_rows, true_missing = _rows(msgs, day, h, "/sim/scene_graph")
        mapped_rows, mapped_missing = _rows(msgs, day, h, "/mapping/scene_graph")
        refs = reference_ticks(day.day.n_ticks)
        target = ground_truth(h, day.day, refs)
        f = {}
        for tag, rows in (("truth", true_rows), ("mapped", mapped_rows)):
            d = Day(day.day.name, day.day.minutes, day.day.activity, rows)
            rel = tuned.predictor.predict_day(h, d, refs)
            f[tag] = float(f1(count(tuned.predictor.decide(rel), rel.dest, target))[HEADLINE_WINDOW - 1])
        mov = np.asarray(h.movable)
        agree = int((true_rows[:, mov] == mapped_rows[:, mov]).sum())
        room = room_frames(rec, lo, hi)
        out["days"].append({"day": day.label, "f1_truth": f["truth"], "f1_mapped": f["mapped"],
                            "ratio": f["mapped"] / f["truth"] if f["truth"] else float("nan"),
                            "relation_agreement": agree / true_rows[:, mov].size, "object_ticks": true_rows[:, mov].size,
                            "missing_true": true_missing, "missing_mapped": mapped_missing, **room})
    return out


def room_frames(rec: Recording, lo: int, hi: int) -> dict:
    """What the room cameras sent that day: full frames, repeats, bytes on the bus (and in the MCAP)."""
    full = same = nbytes = 0
    for m in rec.messages("hearth/*/roomcam/*", household_since_ns=lo, household_until_ns=hi):
        nbytes += len(m.data)
        if m.message is not None and m.message.image_format == "same":
            same += 1
        else:
            full += 1
    return {"room_frames_full": full, "room_frames_repeat": same, "room_frame_bytes": nbytes}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "homer_plus")
    ap.add_argument("--household", default="A", help="A, B, C (HOMER+ in --data) or builtin")
    ap.add_argument("--observe-days", type=int, default=10)
    ap.add_argument("--assist-days", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default="lookup")
    ap.add_argument("--threshold", type=float, default=0.5,
                    help="the executor's fetch threshold; 1 keeps the robot still (it then cannot make two "
                         "runs' worlds differ)")
    ap.add_argument("--tick-graphs-only", action="store_true",
                    help="mapping publishes no graphs on change (the executor acts on every graph it gets, so "
                         "graphs between ticks make its robot act otherwise than with the simulator's)")
    ap.add_argument("--speed", type=float, default=0.0, help="simulator speed (household s per wall s; 0: flat out)")
    ap.add_argument("--out", type=Path, default=Path("demo_out/mapping_loop"))
    ap.add_argument("--mapping-run", type=Path, help="an existing `hearth demo --mapping` run folder to score")
    ap.add_argument("--truth-run", type=Path, help="an existing `hearth demo` run (same options, no --mapping)")
    ap.add_argument("--json", type=Path, help="write the figures as JSON")
    a = ap.parse_args(argv)
    if a.household.upper() in ("A", "B", "C") and not (a.data / f"household{a.household.upper()}").is_dir():
        ap.error(f"no household{a.household.upper()} in {a.data}")
    mapping_run = a.mapping_run or run_demo(a, a.out / "mapping", True)
    truth_run = a.truth_run or run_demo(a, a.out / "truth", False)
    out = {"mapping_run": str(mapping_run), "truth_run": str(truth_run), "live": []}
    for (label, fm), (_, ft) in zip(live_f1(mapping_run), live_f1(truth_run)):
        ratio = fm / ft if ft else float("nan")
        out["live"].append({"day": label, "f1_mapped": fm, "f1_truth": ft, "ratio": ratio})
        print(f"live ({a.model} in the predictor service), {label}: F1@30min on mapping graphs {fm:.4f}, "
              f"on ground-truth graphs {ft:.4f}, ratio {ratio:.3f} (target >= 0.95)")
    out["same_run"] = same_run(a, mapping_run)
    for d in out["same_run"]["days"]:
        print(f"same run ({a.model}, eval tuning on the observed days), {d['day']}: F1@30min on mapping graphs "
              f"{d['f1_mapped']:.4f}, on the simulator's graphs {d['f1_truth']:.4f}, ratio {d['ratio']:.3f}; "
              f"mapped = true parent for {100 * d['relation_agreement']:.2f} % of {d['object_ticks']} object-ticks "
              f"(no relation: {d['missing_mapped']} mapped, {d['missing_true']} true, e.g. held); room frames "
              f"{d['room_frames_full']} full + {d['room_frames_repeat']} repeats, {d['room_frame_bytes'] / 1e6:.1f} MB")
    if a.json:
        a.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
