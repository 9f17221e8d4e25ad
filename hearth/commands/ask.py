"""`hearth ask`: answer the home's questions yourself, at a terminal.

Run the dialogue service with `--answerer terminal`; this command serves its terminal queryable
(`hearth/<home>/terminal/ask`): each question the predictor decides is worth asking is printed,
and what you type is the answer (object questions: yes / no; activity questions: the activity,
e.g. "breakfast", or "none"). Nothing typed within the question's timeout means "no answer", as
does anything the dialogue service cannot read; either way the prediction stays as it was.

    hearth ask --router tcp/127.0.0.1:7447 --home flat3
"""

from __future__ import annotations

import argparse
import queue
import sys
import threading


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hearth ask", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--router", default="tcp/127.0.0.1:7447", help="Zenoh router endpoint (default tcp/127.0.0.1:7447)")
    p.add_argument("--home", default="home", help="home id of the keys (default: home)")
    p.add_argument("--zenoh-config", help="Zenoh client config file (TLS, credentials)")
    p.add_argument("--count", type=int, default=0, help="stop after this many questions (default 0: until Ctrl-C)")
    return p


class TerminalAnswerer:
    """Serves Question -> Answer from what a person types (`stream`, `out`: the terminal).

    A reader thread takes every line as it is typed (a line typed ahead of a question answers it);
    waiting on that queue, not on select() over a buffered stream, cannot miss a line the stream
    has already buffered."""

    def __init__(self, stream=None, out=None):
        self.stream, self.out = stream or sys.stdin, out or sys.stdout
        self.asked = 0
        self.done = threading.Event()
        self.lines: queue.Queue = queue.Queue()
        self.closed = False  # the input has ended: every later question gets no answer at once
        threading.Thread(target=self._read, name="terminal-input", daemon=True).start()

    def _read(self) -> None:
        for line in iter(self.stream.readline, ""):
            self.lines.put(line.strip())
        self.lines.put(None)

    def _next_line(self, timeout_s: float) -> str | None:
        if self.closed:
            return None
        try:
            line = self.lines.get(timeout=timeout_s)
        except queue.Empty:
            return None
        self.closed = line is None
        return line

    def __call__(self, q):
        from hearth.msgs import Answer

        timeout = q.timeout_s if q.timeout_s > 0 else 30.0
        hint = "yes / no" if q.about else "an activity, or 'none'"
        print(f"\n{q.text}  [{hint}; {timeout:.0f} s]", file=self.out, flush=True)
        text = self._next_line(timeout)
        self.asked += 1
        if text is None:
            print("(no answer)", file=self.out, flush=True)
        return Answer(question_id=q.id, kind=q.kind, answer=text or "", answered=text is not None and text != "",
                      timeout=text is None)


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    from hearth.bus import ZenohBus
    from hearth.msgs import Question
    from services.dialogue.service import terminal_key

    answerer = TerminalAnswerer()
    try:
        bus = ZenohBus(args.home, "terminal", router=args.router, config_file=args.zenoh_config)
    except Exception as e:
        print(f"hearth ask: cannot connect to {args.router}: {e}", file=sys.stderr)
        return 2
    with bus:
        def serve(q):
            reply = answerer(q)
            if args.count and answerer.asked >= args.count:
                answerer.done.set()
            return reply

        bus.serve(terminal_key(args.home), Question, serve)
        from hearth.bus import keys

        bus.liveliness_token(keys.alive(args.home, "terminal"))  # so others can see someone is there
        print(f"waiting for questions on {terminal_key(args.home)} (Ctrl-C to stop)", flush=True)
        try:
            while not answerer.done.wait(0.5):
                pass
        except KeyboardInterrupt:
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
