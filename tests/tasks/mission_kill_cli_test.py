#!/usr/bin/env python3
"""`kestrel mission run` killed mid-run leaves nothing that looks complete (issue 19, item 13).

A finished run into a folder leaves summary.json ("complete": true) and no INCOMPLETE marker; a run
refused for bad input leaves that folder untouched. A second run into the same folder (real time, so it is surely still flying) is killed with SIGKILL once its
chart has started: the previous run's summary.json, flight.png and telemetry.csv are gone, INCOMPLETE
stands there, and every line of the trace written so far is whole JSON.

usage: mission_kill_cli_test.py KESTREL_BINARY
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def main():
    kestrel = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        area = "58.40000,15.52000,58.40144,15.52412"  # the built-in area, flown by one UAV
        done = subprocess.run([kestrel, "mission", "run", "--area", area, "--out", out], capture_output=True, text=True, timeout=300)
        if done.returncode != 0:
            fail("the first run failed: %s %s" % (done.stdout, done.stderr))
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        if summary.get("complete") is not True:
            fail("a finished run's summary.json lacks \"complete\": true")
        if os.path.exists(os.path.join(out, "INCOMPLETE")):
            fail("a finished run left its INCOMPLETE marker")
        for name in ("flight.png", "telemetry.csv", "trace.jsonl"):
            if not os.path.getsize(os.path.join(out, name)):
                fail(name + " is empty after a finished run")

        # A run refused for bad input (exit 2) leaves the finished run as it was.
        rules = os.path.join(tmp, "bad_rules.txt")
        with open(rules, "w") as f:
            f.write("broken: always (state.alt_m > )\n")
        before = {n: os.path.getmtime(os.path.join(out, n)) for n in os.listdir(out)}
        refused = subprocess.run([kestrel, "mission", "run", "--area", area, "--monitors", rules, "--out", out],
                                 capture_output=True)
        if refused.returncode != 2:
            fail("a broken rule gave exit status %d, not 2" % refused.returncode)
        after = {n: os.path.getmtime(os.path.join(out, n)) for n in os.listdir(out)}
        if after != before:
            fail("a refused run changed the folder: %s -> %s" % (sorted(before), sorted(after)))

        child = subprocess.Popen([kestrel, "mission", "run", "--realtime", "--out", out],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        trace = os.path.join(out, "trace.jsonl")
        deadline = time.time() + 60
        lines = 0
        while time.time() < deadline:
            if child.poll() is not None:
                fail("the real-time run ended before it could be killed (status %d)" % child.returncode)
            if os.path.exists(trace):
                with open(trace) as f:
                    lines = sum(1 for _ in f)
            if lines >= 1 and os.path.exists(os.path.join(out, "INCOMPLETE")):
                time.sleep(1.0)  # flying: the chart has started, the control loop runs
                break
            time.sleep(0.1)
        else:
            fail("the real-time run wrote no trace within 60 s")
        child.send_signal(signal.SIGKILL)
        child.wait()

        left = sorted(os.listdir(out))
        if "summary.json" in left:
            fail("a killed run left a summary.json: %s" % left)
        for name in ("flight.png", "telemetry.csv"):
            if name in left:
                fail("a killed run left the previous run's %s: %s" % (name, left))
        if "INCOMPLETE" not in left:
            fail("a killed run left no INCOMPLETE marker: %s" % left)
        if any(".tmp-" in name for name in left):
            fail("a temporary file was left: %s" % left)
        with open(trace) as f:
            records = [json.loads(line) for line in f]
        if not records or records[0].get("event") is not None:
            fail("the trace does not start with the chart's initial macrostep: %s" % records[:1])

        usage = subprocess.run([kestrel, "mission", "run", "--help"], capture_output=True, text=True)
        if "INCOMPLETE" not in usage.stdout or "cleared" not in usage.stdout:
            fail("--help does not say how an output folder is reused and marked")
    print("ok: killed after %d trace lines; left %s" % (lines, left))


if __name__ == "__main__":
    main()
