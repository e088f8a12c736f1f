#!/usr/bin/env python3
"""The fleet options of the CLI: bad ones are exit status 2 before anything flies (a reused output
folder is left as it was), and a vehicle with no broker at all flies, serves and stops as usual.

usage: fleet_cli_test.py KESTREL
"""
import json
import os
import signal
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fleet_harness import check, failures, free_port  # noqa: E402

KESTREL = sys.argv[1]
AREA = "58.3950,15.5780,58.3960,15.5795"


def run(*args):
    return subprocess.run([KESTREL, *args], capture_output=True, text=True, timeout=120)


with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "run")
    for args, what in [
        (["mission", "run", "--area", AREA, "--out", out, "--mqtt", "nope"], "HOST:PORT"),
        (["mission", "run", "--area", AREA, "--out", out, "--mqtt", "h:70000"], "HOST:PORT"),
        (["mission", "run", "--area", AREA, "--out", out, "--fleet", "f"], "--fleet goes with --mqtt"),
        (["mission", "run", "--area", AREA, "--out", out, "--mqtt", "h:1", "--name", "a/b"], "--name expects"),
        (["sim", "serve", "--mqtt", "a:b"], "HOST:PORT"),
        (["sim", "serve", "--name", "x"], "go with --mqtt"),
        (["fleet", "watch"], "--broker HOST:PORT is required"),
        (["fleet", "watch", "--broker", "127.0.0.1:0"], "HOST:PORT"),
        (["fleet", "watch", "--broker", "127.0.0.1:1", "--fleet", "#"], "--fleet expects"),
        (["fleet", "listen"], "unknown verb"),
    ]:
        r = run(*args)
        check(r.returncode == 2 and what in r.stderr, f"{' '.join(args)}: exit {r.returncode}, stderr {r.stderr!r}")
    check(not os.path.exists(out), "a refused run created its output folder")

    # No broker listening: the mission flies as without --mqtt; the messages are reported unsent.
    port = free_port()
    r = run("mission", "run", "--area", AREA, "--out", out, "--mqtt", f"127.0.0.1:{port}", "--name", "alone")
    check(r.returncode == 0, f"mission without a broker: exit {r.returncode}: {r.stderr[-300:]}")
    line = [x for x in r.stderr.splitlines() if x.startswith("kestrel fleet: {")]
    if check(len(line) == 1, f"one 'kestrel fleet:' line: {r.stderr[-300:]}"):
        st = json.loads(line[0][len("kestrel fleet: "):])
        check(st["connects"] == 0 and st["sent"] == 0 and st["connect_failures"] > 0, f"figures without a broker: {st}")
        check(st["published"] > 1000 and st["unsent"] + st["dropped"] == st["published"], f"every message accounted: {st}")

    p = subprocess.Popen([KESTREL, "sim", "serve", "--lockstep", "--mqtt", f"127.0.0.1:{port}"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready = json.loads(p.stdout.readline())
    check(ready["lockstep"] is True, f"sim serve ready: {ready}")
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=30)
    check(p.returncode == 0 and "kestrel fleet: {" in err, f"sim serve without a broker stops: {p.returncode} {err[-300:]}")

if failures:
    sys.exit(1)
print("fleet cli: bad options refused with exit 2, flights without a broker unaffected")
