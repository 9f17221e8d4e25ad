"""`hearth demo` end to end, once, short: a few observed days, one assistance day at full speed, and
four services SIGKILLed in turn mid-day (activity, predictor, executor, recorder).

Checks: the demo finishes with its report; each killed service was restarted and published again
while the others carried on (the simulator's clock and the surviving services kept publishing
during its outage); predictions cover most of the day despite the predictor's outage; the
observation phase (before any kill) was recorded without a message lost, counted against what the
demo published; the killed recorder's file is readable as it was left and the restarted recorder
wrote a file of its own; no child process is left behind.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hearth.recording import Recording

KILLS = ["activity@08:00", "predictor@11:00", "executor@14:00", "recorder@17:00"]
# An outage shorter than this may legitimately see no prediction: the predictor waits up to
# label_wait_s (0.25 s) for each tick's label before predicting without it, and a tick comes every
# few tenths of a second at full speed (typical outages: 1-2 s)
MIN_OUTAGE_S = 1.0


def _children_of(pid: int) -> list[int]:
    out = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                stat = (proc / "stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                out.append(int(proc.name))
    return out


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    args = [sys.executable, "-m", "hearth.cli", "demo", "--observe-days", "4", "--assist-days", "1", "--speed", "0",
            "--out", str(out), "--no-plots", *[a for k in KILLS for a in ("--kill", k)]]
    t0 = time.monotonic()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "COLUMNS": "160"})
    try:
        seen: set[int] = set()
        while proc.poll() is None:  # remember the children, to check none outlives the demo
            seen.update(_children_of(proc.pid))
            time.sleep(0.5)
        output = proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
    run = out / "latest"
    report = json.loads((run / "report.json").read_text()) if (run / "report.json").exists() else None
    return {"code": proc.returncode, "output": output, "run": run, "report": report, "children": seen,
            "wall_s": time.monotonic() - t0}


def test_demo_finishes_with_a_report(demo):
    assert demo["code"] == 0, demo["output"][-4000:]
    assert demo["report"] is not None
    (day,) = demo["report"]["days"]
    # 06:00 … 24:00 every 10 minutes = 109 clocks; the few published while the recorder was down are not in it
    assert 100 <= day["clock_ticks"] <= 109, day
    # the predictor was down for a while, but predicted most of the day's 102 reference ticks
    assert 60 <= day["predictions"] <= 102, day
    assert day["predicted_relocations"] > 0
    assert day["tasks_done"] > 0, "the robot did nothing all day"
    assert "objects ready in time" in demo["output"] and "recording:" in demo["output"]
    print(f"demo with 4 kills: {demo['wall_s']:.0f} s wall; {day['in_time']} in time, {day['needless']} needless")


def test_killed_services_rejoin_while_the_others_carry_on(demo):
    outages = {o["service"]: o for o in demo["report"]["outages"]}
    assert set(outages) == {k.split("@")[0] for k in KILLS}, demo["output"][-3000:]
    for name, o in outages.items():
        assert o["restarted_after_s"] is not None and o["restarted_after_s"] < 5, o
        assert o["output_again_after_s"] is not None, f"{name} never published again after its restart: {o}"
        assert o["others_meanwhile"].get("sim", 0) > 0, f"the simulated home stopped while {name} was down: {o}"
    survivors = {"activity", "predictor", "executor"}
    for name in ("activity", "predictor"):  # killed early: the others must have kept publishing meanwhile
        if outages[name]["output_again_after_s"] < MIN_OUTAGE_S:
            continue  # back too soon for the others to have had a tick to publish (seen once under load: 0.37 s)
        for other in survivors - {name}:
            if other == "executor":
                continue  # the executor publishes only when there is work: not necessarily in every outage
            assert outages[name]["others_meanwhile"].get(other, 0) > 0, (name, other, outages[name])


def test_only_what_was_published_while_the_recorder_was_down_is_missing(demo):
    counts = {m["process"]: m for m in demo["report"]["messages"]}
    replay = counts["replay"]  # the observation phase, before any kill: every message recorded
    assert replay["published"] > 4 * 109 * 3  # labels, clocks, truths and graphs of four days
    assert replay["lost"] == 0, replay
    # the simulator lived through the recorder's outage: what it lost is what Header.seq says it
    # published meanwhile (+ its health messages, which carry no seq gap of their own)
    (outage,) = [o for o in demo["report"]["outages"] if o["service"] == "recorder"]
    sim = counts["sim"]
    assert outage["others_meanwhile"]["sim"] > 0
    assert 0 <= sim["lost"] - outage["others_meanwhile"]["sim"] <= 12, (sim, outage)


def test_recordings_readable_after_the_recorder_was_killed(demo):
    files = sorted((demo["run"] / "recordings").glob("*.mcap"))
    assert len(files) >= 2, files  # the killed recorder's session and the restarted one's
    rec = Recording(files)
    assert rec.truncated_files(), "the SIGKILLed recorder's file should have no footer"
    per_file = {f.name: sum(1 for _ in Recording(f).messages(decode=False)) for f in files}
    assert all(n > 0 for n in per_file.values()), per_file


def test_no_child_outlives_the_demo(demo):
    assert demo["children"], "no child processes were seen"
    alive = [pid for pid in demo["children"] if _is_hearth(pid)]
    assert not alive, f"left running: {alive}"


def _is_hearth(pid: int) -> bool:
    """A live (not zombie) process of ours under that pid (a pid may have been reused since)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text(errors="replace")
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
    return "zombie" not in status.lower() and b"hearth.cli" in cmdline


def test_ctrl_c_stops_everything_cleanly(tmp_path):
    """SIGINT (what Ctrl-C sends) while the services run: every child stopped, exit 130, no orphans."""
    proc = subprocess.Popen([sys.executable, "-m", "hearth.cli", "demo", "--observe-days", "2", "--assist-days", "5",
                             "--out", str(tmp_path), "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    seen: set[int] = set()
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            seen.update(_children_of(proc.pid))
            if len(seen) >= 5:  # router + recorder, activity, predictor, executor (+ dialogue)
                break
            time.sleep(0.2)
        time.sleep(1.0)  # five assistance days: the demo cannot finish before the signal
        proc.send_signal(signal.SIGINT)
        output, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, output[-3000:]
    assert "interrupted" in output
    assert len(seen) >= 5, seen
    assert not [pid for pid in seen if _is_hearth(pid)], "children left running after Ctrl-C"
