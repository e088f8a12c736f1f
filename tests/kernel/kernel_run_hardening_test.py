#!/usr/bin/env python3
"""`kestrel kernel run` with the nodes as separate processes (issue 19: every command gets a final
result): a go-to relayed by the deliberative node is in flight when the flight node's process is
killed (SIGKILL). Before, the client kept "accepted" for ever (the deliberative node waited for a
reply that could not come); now the deliberative node fails every relayed command still open when
it loses the flight link, and rejects new ones while the link is down.

usage: kernel_run_hardening_test.py KESTREL SOURCE_DIR
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(sys.argv[2], "scripts", "kernel"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from flight_client import FlightClient  # noqa: E402
from kernel_run_lines import KernelRun  # noqa: E402

kestrel, src = sys.argv[1], sys.argv[2]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


cfg = {"vehicle": os.path.join(src, "examples/vehicles/quadrotor.json"), "speed": 4, "heartbeat_s": 0.1,
       "processes": True, "vision": False, "server": {"port": 0, "token": "k"}}
with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
    json.dump(cfg, f)
run = KernelRun(kestrel, f.name)
p, seen, wait_for = run.proc, run.seen, run.wait_for


try:
    started = wait_for(lambda m: m.get("kernel") == "started", 10)
    listening = wait_for(lambda m: m.get("node") == "deliberative" and "port" in m, 10)
    check(started is not None and listening is not None, f"kernel start lines: {seen}")
    pids = started["pids"]
    wait_for(lambda m: m.get("event") == "link.deliberative_up", 10)
    c = FlightClient(listening["port"], "k")
    i = c.send({"cmd": "takeoff", "alt_m": 10})
    check(c.wait(i, timeout=30) == "done", f"takeoff through the deliberative node: {c.status.get(i)}")
    # A go-to of about 800 m at 2 m/s: minutes of virtual time, still running when the node dies.
    g = c.send({"cmd": "goto", "lat": 58.3955, "lon": 15.5900, "alt_m": 20, "speed_mps": 2})
    c.wait(g, final=("accepted", "done", "failed", "rejected"), timeout=10)
    check(c.last(g) == "accepted", f"the go-to is accepted: {c.status.get(g)}")
    os.kill(pids["flight"], signal.SIGKILL)
    killed = time.monotonic()
    try:
        status = c.wait(g, timeout=10)
    except Exception as e:  # noqa: BLE001 - before the fix: no answer at all
        status = f"no final answer ({e})"
    reply = c.status.get(g, [{}])[-1]
    check(status == "failed" and "flight node link lost" in reply.get("error", ""),
          f"the go-to in flight when the flight node died is failed with the reason: {status} {c.status.get(g)}")
    check(time.monotonic() - killed < 5, f"answered {time.monotonic() - killed:.2f} s after the kill")
    n = c.send({"cmd": "hover"})
    check(c.wait(n, timeout=10) == "rejected", f"a command while the flight node is gone is rejected: {c.status.get(n)}")
finally:
    p.send_signal(signal.SIGTERM)
    try:
        p.wait(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
    os.unlink(f.name)
print(f"{'0 failed' if not failures else str(len(failures)) + ' failed'}")
sys.exit(1 if failures else 0)
