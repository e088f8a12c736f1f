#!/usr/bin/env python3
"""Drives `kestrel sim serve` through its TCP interface from a separate client process.

usage: sim_serve_cli_test.py KESTREL SOURCE_DIR
"""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(sys.argv[2], "scripts", "kernel"))
from flight_client import FlightClient  # noqa: E402

kestrel, src = sys.argv[1], sys.argv[2]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


def start(*extra):
    p = subprocess.Popen([kestrel, "sim", "serve", "--token", "t0k", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = json.loads(p.stdout.readline())
    return p, first["port"]


def stop(p):
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=20)
    check(p.returncode == 0, f"sim serve exit status {p.returncode}: {err}")
    return err


def lockstep_session(trace):
    """A scripted flight in lockstep; returns the telemetry lines received."""
    p, port = start("--lockstep", "--trace", trace, "--vehicle", os.path.join(src, "examples/vehicles/rmax_windy.json"))
    # Anything but the token first: the connection is closed.
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.sendall(b'{"id":1,"cmd":"hover"}\n')
    data = b""
    while True:
        chunk = s.recv(4096)
        if not chunk:
            break
        data += chunk
    check(b'"ok":false' in data, f"unauthenticated first line answered {data!r} before closing")
    s.close()

    c = FlightClient(port, "t0k")
    c.subscribe(2)
    # Malformed lines: an error, and the connection stays up.
    c.send_raw("{not json")
    c.send_raw('{"id":105,"cmd":"barrel_roll"}')
    c.send_raw('{"id":106,"cmd":"takeoff","alt_m":-3}')
    i = c.send({"cmd": "takeoff", "alt_m": 15})
    check(c.wait(i, final=("accepted", "rejected")) == "accepted", "takeoff accepted")
    check(c.last(105) == "rejected" and "unknown command" in c.status[105][-1]["error"], f"unknown command: {c.status.get(105)}")
    check(c.last(106) == "rejected", f"out of range: {c.status.get(106)}")
    check(len(c.errors) == 1 and "malformed" in c.errors[0]["error"], f"malformed line: {c.errors}")
    st = c.send({"cmd": "step", "seconds": 25})
    c.wait(st)
    check(c.last(i) == "done", f"takeoff done after 25 s: {c.status.get(i)}")
    check(abs(c.telemetry[-1]["alt_m"] - 15) < 0.5, f"altitude {c.telemetry[-1]}")
    check(c.telemetry[-1]["mode"] == "hover", f"mode {c.telemetry[-1]['mode']}")
    tele = c.telemetry[-1]
    g = c.send({"cmd": "goto", "lat": tele["lat"] + 0.0004, "lon": tele["lon"], "alt_m": 20, "speed_mps": 6})
    far = c.send({"cmd": "goto", "lat": tele["lat"] + 0.2, "lon": tele["lon"], "alt_m": 20})
    c.wait(c.send({"cmd": "step", "seconds": 30}))
    check(c.last(g) == "done", f"goto done: {c.status.get(g)} (all: {c.status}, errors: {c.errors})")
    check(c.last(far) == "rejected" and "geofence" in c.status[far][-1]["error"], f"goto outside the fence: {c.status.get(far)}")
    pt = c.send({"cmd": "set_ptu", "pan_deg": 30, "tilt_deg": -60})
    land = c.send({"cmd": "land"})
    c.wait(c.send({"cmd": "step", "seconds": 40}))
    check(c.last(pt) == "done", f"set_ptu done: {c.status.get(pt)}")
    check(c.last(land) == "done", f"land done: {c.status.get(land)}")
    last = c.telemetry[-1]
    check(last["on_ground"] is True and abs(last["alt_m"]) < 0.2, f"landed: {last}")
    check(abs(last["pan_deg"] - 30) < 0.01 and abs(last["tilt_deg"] + 60) < 0.01, f"ptu: {last}")
    for t in c.telemetry:
        for k in ("t", "lat", "lon", "alt_m", "vn", "ve", "vd", "roll_deg", "pitch_deg", "yaw_deg", "mode", "battery_pct"):
            if k not in t:
                check(False, f"telemetry field {k} missing")
                break
    # t advances at the subscribed 2 Hz of virtual time
    ts = [t["t"] for t in c.telemetry]
    check(all(abs((b - a) - 0.5) < 0.011 for a, b in zip(ts, ts[1:])), "telemetry at 2 Hz of virtual time")
    lines = [json.dumps(t, sort_keys=True) for t in c.telemetry]
    c.sock.close()
    stop(p)
    return lines


with tempfile.TemporaryDirectory() as d:
    a = lockstep_session(os.path.join(d, "a.jsonl"))
    b = lockstep_session(os.path.join(d, "b.jsonl"))
    check(len(a) > 100 and a == b, f"lockstep runs differ ({len(a)} vs {len(b)} telemetry lines)")
    ta, tb = open(os.path.join(d, "a.jsonl")).read(), open(os.path.join(d, "b.jsonl")).read()
    check(len(ta) > 0 and ta == tb, "lockstep traces differ")

# A killed `sim serve --trace` keeps every record written before the kill (the trace is a
# line-flushed log): it used to leave 0 bytes after a take-off and a go-to.
with tempfile.TemporaryDirectory() as d:
    trace = os.path.join(d, "killed.jsonl")
    p, port = start("--lockstep", "--trace", trace)
    c = FlightClient(port, "t0k")
    c.subscribe(1)
    i = c.send({"cmd": "takeoff", "alt_m": 15})
    c.wait(c.send({"cmd": "step", "seconds": 25}))
    tele = c.telemetry[-1]
    g = c.send({"cmd": "goto", "lat": tele["lat"] + 0.0003, "lon": tele["lon"], "alt_m": 20})
    c.wait(c.send({"cmd": "step", "seconds": 2}))
    check(c.last(i) == "done" and c.last(g) == "accepted", f"takeoff and goto before the kill: {c.status}")
    p.kill()
    p.wait()
    lines = open(trace).read().splitlines()
    events = [json.loads(line).get("event") for line in lines]  # every line whole JSON
    check("cmd.takeoff" in events and "cmd.goto" in events, f"killed trace keeps takeoff and goto: {len(lines)} lines")
    print(f"killed sim serve: {len(lines)} trace records kept")

# Real time, 20x faster (SCHED_FIFO asked for; ignored without the privilege): a takeoff completes
# within a few wall seconds.
p, port = start("--speed", "20", "--realtime-priority", "--vehicle", os.path.join(src, "examples/vehicles/quadrotor.json"))
c = FlightClient(port, "t0k")
i = c.send({"cmd": "takeoff", "alt_m": 8})
check(c.wait(i, timeout=20) == "done", f"real-time takeoff: {c.status.get(i)}")
c.sock.close()
err = stop(p)
check("jitter p50" in err, f"loop statistics on stop: {err}")

# Ground-link heartbeats (real time, 20x): a client that heartbeats holds the link; when its
# heartbeats stop while the TCP connection stays open (a radio out of range), the vehicle holds.
p, port = start("--speed", "20", "--heartbeat-timeout", "0.5", "--vehicle", os.path.join(src, "examples/vehicles/quadrotor.json"))
c = FlightClient(port, "t0k")
c.subscribe(0.5)  # every 2 s of vehicle time = every 0.1 s of wall time
c.send_raw('{"cmd":"heartbeat"}')
i = c.send({"cmd": "takeoff", "alt_m": 8})
for _ in range(200):  # 10 s of wall time at most, a heartbeat every 50 ms
    c.send_raw('{"cmd":"heartbeat"}')
    c.pump(0.05)
    if c.last(i) == "done":
        break
check(c.last(i) == "done", f"takeoff with heartbeats: {c.status.get(i)}")
check(all(t["mode"] != "fs_link_hold" for t in c.telemetry), "no link failsafe while heartbeats come")
c.telemetry.clear()
deadline = time.monotonic() + 1.5  # silent for 1.5 s real (30 s of vehicle time): connection open, link not
while time.monotonic() < deadline:
    c.pump(0.05)
modes = [t["mode"] for t in c.telemetry]
check("fs_link_hold" in modes, f"heartbeats stopped -> link hold: {sorted(set(modes))}")
c.sock.close()
stop(p)

# Execution monitoring on a commanded flight (lockstep): a rule the climb breaks is the chart event
# monitor.<rule> in the trace and counted on stderr at stop; a broken rule is bad input naming
# file:line:col.
with tempfile.TemporaryDirectory() as d:
    rules = os.path.join(d, "rules.txt")
    with open(rules, "w") as f:
        f.write("# commanded flight\nlow: always state.alt_m < 10\n")
    trace = os.path.join(d, "mon.jsonl")
    p, port = start("--lockstep", "--trace", trace, "--monitors", rules)
    c = FlightClient(port, "t0k")
    i = c.send({"cmd": "takeoff", "alt_m": 15})
    c.wait(c.send({"cmd": "step", "seconds": 25}))
    check(c.last(i) == "done", f"monitored takeoff: {c.status.get(i)}")
    c.sock.close()
    err = stop(p)
    check("1 monitoring violation(s): low at" in err, f"violation count on stop: {err}")
    check('"event":"monitor.low"' in open(trace).read(), "monitor.low in the trace")
    with open(rules, "w") as f:
        f.write("ok: always true\nbroken: always (state.alt_m > )\n")
    r = subprocess.run([kestrel, "sim", "serve", "--monitors", rules], capture_output=True, text=True)
    check(r.returncode == 2 and f"{rules}:2:31: monitor rule 'broken'" in r.stderr, f"broken rule: {r.returncode} {r.stderr}")

# Bad usage and bad input.
r = subprocess.run([kestrel, "sim", "serve", "--speed", "fast"], capture_output=True, text=True)
check(r.returncode == 2 and "expects a number" in r.stderr, f"bad --speed: {r.returncode} {r.stderr}")
with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
    f.write('{\n  "airframe": {"mass_kg": -1}\n}\n')
r = subprocess.run([kestrel, "sim", "serve", "--vehicle", f.name], capture_output=True, text=True)
check(r.returncode == 2 and f"{f.name}:2:" in r.stderr, f"bad vehicle file: {r.returncode} {r.stderr}")
os.unlink(f.name)

print(f"{'0 failed' if not failures else str(len(failures)) + ' failed'}")
sys.exit(1 if failures else 0)
