"""`hearth demo`: the whole system on one machine, in a simulated home, with a report at the end.

    hearth demo                                   # built-in household, 30 days observed, 1 day assisted
    hearth demo --household A --observe-days 20   # HOMER+ household A: its training days, then day_060
    hearth demo --assist-days 3 --speed 600       # 3 days, 10 household minutes per wall second
    hearth demo --kill predictor@09:00 --kill executor@12:00   # crash services mid-day: they rejoin

What runs (each a separate process, on a Zenoh router on a free loopback port): the recorder (MCAP
of everything), activity, predictor, executor, dialogue (when it exists), mapping (--mapping); then

1. observation: past days (generated for `builtin`, HOMER+ training days for A/B/C) are played
   onto the bus as the simulated home would publish them, without physics; the predictor collects
   them and fits its model (`--model`, the lookup baseline by default: seconds);
2. assistance: each day is lived in the pybullet home (`hearth run sim`): the resident follows the
   day's plan, the activity stand-in reports what they do, the predictor predicts every 10 minutes,
   the executor sends the robot to fetch objects before they are needed and return them after use.
   Scene graphs are the simulator's ground truth unless --mapping is given.

At the end (or after Ctrl-C, which stops everything cleanly) the report is computed from the
recording: per day the predictions, predicted relocations (30-minute window, F1 against the
resident's plan), robot tasks done, objects ready in time, needless moves, questions asked; the
messages recorded against those published; a timeline plot per day (PNG); report.json.
Everything goes to OUT/<UTC time>/ (OUT/latest points to it): recordings/, logs/, state/.
"""

from __future__ import annotations

import argparse
import json
import re
import sys

SERVICES_TO_KILL = ("activity", "predictor", "executor", "recorder", "dialogue", "mapping")


def _kill(value: str) -> tuple[str, int]:
    m = re.fullmatch(r"([a-z_]+)@(\d{1,2}):(\d{2})", value)
    if not m or m.group(1) not in SERVICES_TO_KILL or not (0 <= int(m.group(2)) < 24 and int(m.group(3)) < 60):
        raise argparse.ArgumentTypeError(f"{value!r}: expected SERVICE@HH:MM with SERVICE one of "
                                         f"{', '.join(SERVICES_TO_KILL)} (the simulator is the world, not a service)")
    return m.group(1), int(m.group(2)) * 60 + int(m.group(3))


def _json(value: str) -> dict:
    try:
        d = json.loads(value)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"not JSON: {e}") from None
    if not isinstance(d, dict):
        raise argparse.ArgumentTypeError("expected a JSON object")
    return d


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--household", default="builtin", help="builtin (generated days), or A, B, C (HOMER+) "
                                                          "(default: %(default)s)")
    p.add_argument("--observe-days", type=int, default=30, help="days the predictor learns from before it assists "
                                                                "(default: %(default)s)")
    p.add_argument("--assist-days", type=int, default=1, help="days lived in the simulated home with the robot "
                                                              "helping (default: %(default)s)")
    p.add_argument("--speed", type=float, default=0.0, help="household seconds per wall second in the simulator; "
                                                            "0 = as fast as it computes (default: %(default)s)")
    p.add_argument("--model", default="lookup", help="predictor by name: persistence, lookup, markov, fremen, stot, "
                                                     "slatepro (default: %(default)s)")
    p.add_argument("--model-options", type=_json, default={}, metavar="JSON", help="keyword arguments of the model")
    p.add_argument("--checkpoint", default="", help="a fitted model (stot/slatepro checkpoint) to load instead of "
                                                    "fitting; the observation phase is then skipped")
    p.add_argument("--threshold", type=float, default=0.5, help="executor: probability needed to fetch, the "
                                                                "precision/recall knob (default: %(default)s)")
    p.add_argument("--lead-window", type=int, default=3, choices=range(1, 7), metavar="1..6",
                   help="executor: fetch for moves predicted within this many 10-minute ticks; 3 gave more objects "
                        "ready in time per needless move than the executor's own default 2 on the demo's days "
                        "(default: %(default)s)")
    p.add_argument("--questions", type=_json, default={"daily_budget": 20}, metavar="JSON",
                   help="when a dialogue service exists: the predictor's question policy (hearth.queries "
                        "QueryConfig options; {} = never ask) (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="seed of the generated days, the simulator and the recogniser "
                                                       "stand-in (default: %(default)s)")
    p.add_argument("--out", default="demo_out", help="output folder; each run writes OUT/<UTC time>/ "
                                                     "(default: %(default)s)")
    p.add_argument("--data", default="../shared/homer_plus", help="folder with householdA/B/C for --household A|B|C "
                                                                  "(default: %(default)s)")
    p.add_argument("--kill", type=_kill, action="append", default=[], metavar="SERVICE@HH:MM",
                   help="fault injection: SIGKILL a service at this household time of the first assistance day; "
                        "the demo restarts it and the report shows it rejoined (repeatable)")
    p.add_argument("--no-dialogue", action="store_true", help="do not start the dialogue service (no questions)")
    p.add_argument("--mapping", action="store_true", help="scene graphs from the mapping service instead of the "
                                                          "simulator's ground truth: the simulator publishes lidar, "
                                                          "the robot's camera and the room cameras (slower)")
    p.add_argument("--no-room-cameras", action="store_true", help="with --mapping: no room-camera frames (mapping "
                                                                  "sees only what the robot's camera sees: far worse)")
    p.add_argument("--camera", action="store_true", help="simulator publishes camera frames (default: only when a "
                                                         "mapping service runs)")
    p.add_argument("--no-plots", action="store_true", help="skip the timeline PNGs")
    return p


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    from rich.console import Console

    from hearth.demo.run import OPTIONAL, DemoOptions, run_demo
    from hearth.demo.scenario import ScenarioError
    from hearth.runtime import registry

    if not 0.0 < args.threshold <= 1.0:
        print(f"hearth demo: --threshold must be in (0, 1], got {args.threshold}", file=sys.stderr)
        return 2
    if args.speed < 0:
        print(f"hearth demo: --speed must be >= 0, got {args.speed}", file=sys.stderr)
        return 2
    optional = tuple(s for s in OPTIONAL if not (args.no_dialogue and s == "dialogue"))
    if args.mapping:
        if "mapping" not in registry.available():
            print("hearth demo: --mapping: there is no services/mapping yet", file=sys.stderr)
            return 2
        optional += ("mapping",)
    uses_mapping = "mapping" in optional
    opts = DemoOptions(household=args.household, observe_days=args.observe_days, assist_days=args.assist_days,
                       speed=args.speed, model=args.model, model_options=args.model_options,
                       checkpoint=args.checkpoint, threshold=args.threshold, lead_window=args.lead_window,
                       questions=args.questions,
                       seed=args.seed, out=args.out, data=args.data, kills=list(args.kill), optional=optional,
                       camera=args.camera or uses_mapping, room_cameras=uses_mapping and not args.no_room_cameras,
                       plots=not args.no_plots)
    from hearth.model import names as model_names

    if args.model not in model_names():
        print(f"hearth demo: unknown model {args.model!r}; known: {', '.join(model_names())}", file=sys.stderr)
        return 2
    try:
        return run_demo(opts, Console())
    except ScenarioError as e:
        print(f"hearth demo: {e}", file=sys.stderr)
        return 2
