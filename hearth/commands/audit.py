"""`hearth audit`: look into, check, salvage, export and replay MCAP recordings of Hearth.

    hearth audit info  recordings/h1_20260302T080000Z_000.mcap
    hearth audit show  FILE --key 'hearth/*/activity/**' --since 08:00 --until 09:00 --limit 20
    hearth audit export FILE --key '**/prediction' --format csv --out predictions.csv
    hearth audit verify FILE
    hearth audit recover FILE --out FILE.recovered.mcap
    hearth audit plot FILE --out timeline.png
    hearth audit replay FILE --router tcp/127.0.0.1:7447 --speed 10 --key 'hearth/*/activity/**'

FILE may be one file, several, or a directory (its .mcap files in order); `--session` adds the
other numbered files of the same session. Keys are Zenoh-style expressions: `*` one segment,
`**` any number. Household times (--since/--until) are HH:MM[:SS] on the recording's first
household day, an ISO date-time (UTC unless it says otherwise) or integer nanoseconds.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from mcap.exceptions import McapError

from hearth.recording.session import session_files

log = logging.getLogger("hearth.audit")


def _add_files(p: argparse.ArgumentParser, many: bool = True) -> None:
    if many:
        p.add_argument("files", nargs="+", metavar="FILE", help="MCAP file(s) or a directory of them")
        p.add_argument("--session", action="store_true",
                       help="also read the other numbered files (_000, _001, ...) of each file's session")
    else:
        p.add_argument("file", metavar="FILE", help="one MCAP file")


def _add_filters(p: argparse.ArgumentParser, key_required: bool = False) -> None:
    p.add_argument("--key", action="append", required=key_required, metavar="GLOB",
                   help="key expression to select channels, e.g. 'hearth/*/predictor/**'; repeat for more "
                        + ("(required)" if key_required else "(default: all)"))
    p.add_argument("--exclude", action="append", default=[], metavar="GLOB",
                   help="leave out channels matching this key expression (repeatable)")
    p.add_argument("--since", metavar="TIME", help="household time to start from (inclusive)")
    p.add_argument("--until", metavar="TIME", help="household time to stop at (exclusive)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth audit", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")

    def add(name: str, help_: str, description: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=help_, description=description,
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    s = add("info", "channels, message counts, time spans, session metadata",
            "Summarise a recording: its files (and whether each is complete), the session each belongs to\n"
            "(home, models, start), and per channel (key and schema) the message count, bytes and\n"
            "household time span. Truncated files are counted up to their last complete chunk.")
    _add_files(s)
    s.add_argument("--key", action="append", metavar="GLOB",
                   help="only channels matching this key expression (repeatable)")

    s = add("show", "print messages, decoded, filtered by key and household time",
            "Print recorded messages in order, decoded with the schemas stored in the file:\n"
            "household time, key, schema, sequence and the message as one line of protobuf text.")
    _add_files(s)
    _add_filters(s)
    s.add_argument("--limit", type=int, default=100, help="print at most N messages (0 = all; default: %(default)s)")
    s.add_argument("--full", action="store_true", help="print each message whole, over several lines")
    s.add_argument("--width", type=int, default=240, help="cut one-line messages at this many characters (0 = never)")

    s = add("export", "write selected topics as CSV or JSON",
            "Export the messages of the channels matching --key to a file.\n"
            "csv: one row per message; columns household_time, household_time_ns, log_time_ns, key, schema,\n"
            "     sequence, then every message field seen, nested fields as dotted names\n"
            "     (header.stamp_ns), repeated fields as JSON text in one cell.\n"
            "json: an array of {household_time, ..., key, schema, sequence, message: {fields}}.")
    _add_files(s)
    _add_filters(s, key_required=True)
    s.add_argument("--format", choices=["csv", "json"], required=True, help="output format")
    s.add_argument("--out", required=True, metavar="F", help="output file ('-' = stdout)")

    s = add("verify", "read every record, check CRCs and the summary; exit 1 if a file is damaged",
            "Read every record of each file from the front: magic, header, chunk CRCs, channel and schema\n"
            "references, the data-section CRC, the summary CRC and the summary's statistics and chunk\n"
            "index against what the file really holds. Prints one report per file; exits 1 if any file\n"
            "has a problem (warnings alone do not fail). A file whose writer was killed is reported as\n"
            "truncated, with the offset where it stops.")
    _add_files(s)

    s = add("recover", "salvage a truncated or damaged file into a new, complete one",
            "Walk a damaged file from the front and rewrite every readable schema, channel, message and\n"
            "metadata record into a new, complete MCAP (with summary and index), stepping over damaged\n"
            "chunks. Reports how many messages were saved; the chunk being written when the recorder\n"
            "died is lost (with the recorder's 64 KiB chunks and 1 s flush, that is at most ~1 s).")
    _add_files(s, many=False)
    s.add_argument("--out", required=True, metavar="F", help="the new file (must differ from FILE)")
    s.add_argument("--force", action="store_true", help="overwrite --out if it exists")

    s = add("plot", "a timeline PNG: one row per channel, a tick per message",
            "Draw what the recording holds over time: one row per channel (key), a tick per message,\n"
            "over household time (Header stamps; unstamped messages are left out and counted) or\n"
            "receive time (--clock received).")
    _add_files(s)
    s.add_argument("--key", action="append", metavar="GLOB", help="only channels matching this (repeatable)")
    s.add_argument("--exclude", action="append", default=[], metavar="GLOB", help="leave these channels out")
    s.add_argument("--clock", choices=["household", "received"], default="household", help="x axis (default: %(default)s)")
    s.add_argument("--out", required=True, metavar="PNG", help="image file to write")

    s = add("replay", "publish a recording back onto a bus, at speed N",
            "Publish recorded messages onto a Zenoh router with their original keys, payloads and schemas,\n"
            "keeping the recorded gaps divided by --speed, so a service can be re-run on a past session.\n"
            "Select its inputs with --key and leave out what the re-run service publishes itself, e.g.\n"
            "    hearth audit replay FILE --router tcp/127.0.0.1:7447 --key 'hearth/*/activity/**'\n"
            "--home replays into another home's keys (hearth/<home>/...), apart from a live system.")
    _add_files(s)
    _add_filters(s)
    s.add_argument("--router", required=True, metavar="ENDPOINT", help="router to publish to, e.g. tcp/127.0.0.1:7447")
    s.add_argument("--speed", type=float, default=1.0,
                   help="1 = as recorded, 10 = ten times faster, 0 = as fast as possible (default: %(default)s)")
    s.add_argument("--home", default=None, help="replace the <home> key segment with this one")
    s.add_argument("--with-health", action="store_true",
                   help="also replay the services' recorded health messages (left out by default)")
    s.add_argument("--wait-subscribers", type=float, default=1.0, metavar="S",
                   help="seconds to wait after connecting, so subscribers are matched (default: %(default)s)")
    return p


def _files(args) -> list[Path]:
    from hearth.recording.session import expand_paths

    files = expand_paths(args.files)
    if getattr(args, "session", False):
        out: list[Path] = []
        for f in files:
            for s in session_files(f):
                if s not in out:
                    out.append(s)
        files = out
    return files


def _household_bounds(rec, args) -> tuple[int | None, int | None]:
    from hearth.recording.times import parse_household_time

    if not args.since and not args.until:
        return None, None
    first = next((m.publish_time_ns for m in rec.messages(decode=False) if m.publish_time_ns != m.log_time_ns), None)
    since = parse_household_time(args.since, first) if args.since else None
    until = parse_household_time(args.until, first) if args.until else None
    return since, until


def _selected(rec, args, **kw):
    """rec.messages() with the --key / --exclude / --since / --until of the command line."""
    since, until = _household_bounds(rec, args)
    exclude = list(args.exclude)
    if getattr(args, "action", "") == "replay" and not args.with_health:
        exclude.append("hearth/*/*/health")
    return rec.messages(key=args.key, exclude=exclude or None, household_since_ns=since,
                        household_until_ns=until, **kw)


def _info(args) -> int:
    from rich.console import Console
    from rich.table import Table

    from hearth.recording.reader import Recording
    from hearth.recording.summary import format_ns, summarize

    rec = Recording(_files(args))
    s = summarize(rec, key=args.key)
    con = Console(width=None if sys.stdout.isatty() else 200, soft_wrap=True)
    for f in s.files:
        state = ("[red]truncated: no footer (still being written, or its writer was killed: "
                 "`hearth audit recover`)[/red]" if f in s.truncated else "complete")
        con.print(f"{f}  {f.stat().st_size:,} bytes  {state}")
    for sess in s.sessions:
        con.print(f"session {sess.id}: home {sess.home}, started {format_ns(sess.started_ns)} UTC, "
                  f"models {sess.models or '-'}")
    table = Table(title=f"{s.messages:,} messages on {len(s.channels)} channels")
    for col in ("key", "schema", "messages", "missing", "bytes", "first (household)", "last (household)"):
        table.add_column(col, justify="right" if col in ("messages", "missing", "bytes") else "left")
    for ch in sorted(s.channels.values(), key=lambda c: c.key):
        table.add_row(ch.key, ch.schema or "(opaque)", f"{ch.count:,}", f"{ch.missing:,}", f"{ch.bytes:,}",
                      format_ns(ch.first_household_ns), format_ns(ch.last_household_ns))
    con.print(table)
    con.print(f"missing: {s.missing} messages absent from their key's Header.seq sequence "
              "(lost before they reached the recorder)" if s.missing else
              "missing: none (every key's Header.seq sequence is complete)")
    late = [f"{c.key} (from seq {c.first_seq})" for c in s.channels.values() if c.first_seq > 1]
    if late:
        con.print(f"started before the recording (earlier messages not recorded): {', '.join(sorted(late))}")
    h0, h1 = s.household_span
    con.print(f"household time: {format_ns(h0)} .. {format_ns(h1)}")
    if s.first_log_ns is not None:
        con.print(f"received (wall clock): {format_ns(s.first_log_ns)} .. {format_ns(s.last_log_ns)} "
                  f"({(s.last_log_ns - s.first_log_ns) / 1e9:.1f} s)")
    return 0


def _show(args) -> int:
    from google.protobuf import text_format

    from hearth.recording.reader import Recording
    from hearth.recording.summary import format_ns

    rec = Recording(_files(args))
    limit = args.limit or None
    n = 0
    for m in _selected(rec, args, limit=limit):
        n += 1
        head = f"{format_ns(m.publish_time_ns)}  {m.key}  {m.schema_name or '(opaque)'}  #{m.sequence}"
        if m.decode_error:
            body = f"<{len(m.data)} bytes that do not decode: {m.decode_error}>"
        elif m.message is None:
            body = f"<{len(m.data)} bytes, no schema>"
        elif args.full:
            print(head)
            print(text_format.MessageToString(m.message, indent=2), end="")
            continue
        else:
            body = text_format.MessageToString(m.message, as_one_line=True)
        line = f"{head}  {{{body}}}"
        if args.width and len(line) > args.width:
            line = line[: args.width - 3] + "..."
        print(line)
    if limit and n == limit:
        print(f"(stopped at --limit {limit}; --limit 0 prints all)", file=sys.stderr)
    elif n == 0:
        print("no messages match", file=sys.stderr)
    return 0


def _export(args) -> int:
    from rich.progress import Progress

    from hearth.recording.export import FORMATS
    from hearth.recording.reader import Recording

    rec = Recording(_files(args))
    write = FORMATS[args.format]
    with Progress(transient=True) as progress:
        task = progress.add_task("exporting", total=None)

        def messages():
            for m in _selected(rec, args):
                progress.advance(task)
                yield m

        if args.out == "-":
            n = write(messages(), sys.stdout)
        else:
            with open(args.out, "w", newline="") as out:
                n = write(messages(), out)
    print(f"exported {n} messages to {args.out}", file=sys.stderr)
    return 0 if n else 1


def _verify(args) -> int:
    from hearth.recording.verify import verify

    bad = 0
    for f in _files(args):
        rep = verify(f)
        bad += not rep.ok
        print("\n".join(rep.lines()))
    return 1 if bad else 0


def _recover(args) -> int:
    from hearth.recording.recover import recover

    rep = recover(args.file, args.out, overwrite=args.force)
    print("\n".join(rep.lines()))
    return 0


def _replay(args) -> int:
    import time

    from rich.progress import Progress

    from hearth.bus import ZenohBus
    from hearth.recording.reader import Recording
    from hearth.recording.replay import replay

    rec = Recording(_files(args))
    sessions = rec.sessions()
    home = args.home or (sessions[0].home if sessions else "replay")
    total = sum(1 for _ in _selected(rec, args, decode=False))
    with ZenohBus(home, "replay", router=args.router) as bus:
        publish = bus.publish_raw  # the recorded bytes as they are (Header.seq kept)
        time.sleep(args.wait_subscribers)
        with Progress() as progress:
            task = progress.add_task(f"replaying at {args.speed:g}x" if args.speed else "replaying", total=total)
            rep = replay(_selected(rec, args, decode=False),
                         publish, speed=args.speed, home=args.home, on_progress=lambda k: progress.advance(task, k))
    print(f"published {rep.published} messages to {args.router}: {rep.recorded_span_s:.1f} s recorded "
          f"in {rep.wall_s:.1f} s (worst lag {rep.max_lag_s * 1000:.0f} ms)")
    return 0


def _plot(args) -> int:
    from hearth.recording.plot import timeline
    from hearth.recording.reader import Recording

    r = timeline(Recording(_files(args)), args.out, key=args.key, exclude=args.exclude or None, clock=args.clock)
    note = f" ({r['skipped']} without a household stamp left out)" if r["skipped"] else ""
    print(f"wrote {args.out}: {r['messages']} messages on {r['channels']} channels{note}")
    return 0


ACTIONS = {"info": _info, "show": _show, "export": _export, "verify": _verify, "recover": _recover, "plot": _plot,
           "replay": _replay}


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        return ACTIONS[args.action](args)
    except (FileNotFoundError, FileExistsError, ValueError, McapError) as e:
        print(f"hearth audit {args.action}: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `hearth audit show ... | head`
        return 0
