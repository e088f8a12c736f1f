#!/usr/bin/env python3
"""The MAVLink vehicle backend against Kestrel's MAVLink-speaking simulator in another process.

1. The default one-UAV push-button mission (the built-in example area) flown in-process lands
   within 0.5 m of home; the same mission flown through `--vehicle mavlink:udp:127.0.0.1:PORT`
   against `kestrel sim serve --mavlink 0` (its home set to the mission's) visits the same chart
   states and lands within 0.5 m too — as the mission measures it and as the simulator's own
   JSON telemetry reports the simulated vehicle.
2. The simulator's geofence ceiling (20 m, under the 30 m scan height) trips its own failsafe
   during the climb: the autopilot leaves guided control, the backend reports autopilot.failsafe,
   the mission chart hands over (fs_autopilot) and ends when the autopilot has landed it.
Ports are chosen free at run time (port 0). Usage: backend_test.py KESTREL WORK_DIR
"""
import json
import math
import os
import socket
import subprocess
import sys

KESTREL, WORK = sys.argv[1], sys.argv[2]
SPEED = 10
AREA = "58.40000,15.52000,58.40144,15.52412"  # the built-in example area's corners
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, flush=True)


def dist_m(a, b):
    dn = (a[0] - b[0]) * 111320.0
    de = (a[1] - b[1]) * 111320.0 * math.cos(math.radians(a[0]))
    return math.hypot(dn, de)


def run(args, **kw):
    print("+", " ".join(args), flush=True)
    return subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600, **kw)


def start_sim(home, extra=()):
    p = subprocess.Popen([KESTREL, "sim", "serve", "--home", "%.9f,%.9f" % tuple(home), "--mavlink", "0",
                          "--speed", str(SPEED), "--no-link-failsafe", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready = json.loads(p.stdout.readline())
    return p, ready


def stop(p):
    p.terminate()
    try:
        p.wait(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()


def sim_telemetry(ready, until=lambda t: True, lines=100):
    """The first telemetry line of the simulator's JSON protocol (the simulated vehicle's estimate)
    for which until(line) holds, or the last of `lines` (20 s real at 5 Hz)."""
    s = socket.create_connection(("127.0.0.1", ready["port"]), timeout=10)
    f = s.makefile("rw")
    f.write(json.dumps({"auth": ready["token"]}) + "\n")
    f.flush()
    assert json.loads(f.readline()).get("ok")
    f.write('{"cmd":"subscribe","rate_hz":5}\n')
    f.flush()
    seen = 0
    while True:
        line = json.loads(f.readline())
        if line.get("type") == "telemetry":
            seen += 1
            if until(line) or seen >= lines:
                s.close()
                return line


def summary(d):
    with open(os.path.join(d, "summary.json")) as f:
        return json.load(f)


os.makedirs(WORK, exist_ok=True)

# 1. In-process, then through MAVLink.
a_dir = os.path.join(WORK, "in_process")
r = run([KESTREL, "mission", "run", "--area", AREA, "--out", a_dir])
check(r.returncode == 0, "in-process mission exit %d: %s" % (r.returncode, r.stderr[-500:]))
a = summary(a_dir)
home = a["home"]
check(a["landing_error_m"] < 0.5, "in-process landing error %.3f m" % a["landing_error_m"])

sim, ready = start_sim(home)
try:
    b_dir = os.path.join(WORK, "mavlink")
    r = run([KESTREL, "mission", "run", "--vehicle", "mavlink:udp:127.0.0.1:%d" % ready["mavlink"],
             "--sim-speed", str(SPEED), "--out", b_dir])
    print(r.stdout, flush=True)
    check(r.returncode == 0, "MAVLink mission exit %d: %s" % (r.returncode, r.stderr[-500:]))
    b = summary(b_dir)
    check(b["finished"] and b["landed"], "MAVLink mission finished %s landed %s" % (b["finished"], b["landed"]))
    check(b["landing_error_m"] < 0.5, "MAVLink mission landing error %.3f m" % b["landing_error_m"])
    check(b["modes_visited"] == a["modes_visited"], "chart states %s vs in-process %s" % (b["modes_visited"], a["modes_visited"]))
    check(b["coverage"] > 0.95, "MAVLink mission coverage %.3f" % b["coverage"])
    check(dist_m(b["home"], home) < 0.05, "the mission's home is the autopilot's")
    t = sim_telemetry(ready, lambda t: t["on_ground"] and abs(t["vd"]) < 0.05)
    d = dist_m((t["lat"], t["lon"]), home)
    check(t["on_ground"] and d < 0.5, "the simulator's vehicle: on_ground %s, %.3f m from home (%s)" % (t["on_ground"], d, t))
    print("in-process landed %.3f m from home; through MAVLink %.3f m (mission), %.3f m (simulator)"
          % (a["landing_error_m"], b["landing_error_m"], d), flush=True)
finally:
    stop(sim)

# 2. The autopilot's own failsafe.
fence = os.path.join(WORK, "ceiling.json")
with open(fence, "w") as f:
    s = 0.01
    json.dump({"polygon": [[home[0] - s, home[1] - s], [home[0] - s, home[1] + s], [home[0] + s, home[1] + s],
                           [home[0] + s, home[1] - s]], "max_alt_m": 20}, f)
sim, ready = start_sim(home, ["--geofence", fence])
try:
    c_dir = os.path.join(WORK, "autopilot_failsafe")
    r = run([KESTREL, "mission", "run", "--vehicle", "mavlink:udp:127.0.0.1:%d" % ready["mavlink"],
             "--sim-speed", str(SPEED), "--out", c_dir])
    print(r.stdout, flush=True)
    check(r.returncode == 1, "a mission ended by the autopilot's failsafe exits 1, got %d" % r.returncode)
    c = summary(c_dir)
    check("fs_autopilot" in c["modes_visited"] and "scan" not in c["modes_visited"], "chart states %s" % c["modes_visited"])
    check(c["landed"] and c["finished"], "landed %s finished %s" % (c["landed"], c["finished"]))
    check("autopilot took control" in json.dumps(c), "summary names the autopilot's takeover")
    with open(os.path.join(c_dir, "trace.jsonl")) as f:
        events = [json.loads(l).get("event") for l in f]
    check("autopilot.failsafe" in events, "the chart got autopilot.failsafe")
    t = sim_telemetry(ready, lambda t: t["on_ground"] and abs(t["vd"]) < 0.05)
    check(t["on_ground"] and t["alt_m"] < 0.5, "the simulator's vehicle landed (alt %.2f)" % t["alt_m"])
finally:
    stop(sim)

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("mavlink backend: all checks passed")
