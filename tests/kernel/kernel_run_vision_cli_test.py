#!/usr/bin/env python3
"""`kestrel kernel run` with the vision services, the nodes as separate processes over TCP: the
vehicle is flown over tests/kernel/data/vision_scene.json (three people, a body-hot warm patch, a
car) through the deliberative node's command server; the deliberative node's log gets each person
once, confirmed near its true place, nothing at the patch or the car; the vision node writes the
saliency map as GeoJSON when the scan stops (landing). Bad vision config (a missing scene file, a
malformed scene) is exit 2 with "file:line: message" and no node started.

usage: kernel_run_vision_cli_test.py KESTREL SOURCE_DIR
"""
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(sys.argv[2], "scripts", "kernel"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from flight_client import FlightClient  # noqa: E402
from kernel_run_lines import KernelRun  # noqa: E402

kestrel, src = sys.argv[1], os.path.abspath(sys.argv[2])
failures = []
HOME = (58.3950, 15.5780)
PEOPLE = [(2, 25), (-3, 50), (4, 75)]  # east, north metres (the fixture scene)
NOT_BODIES = [(-2, 100), (3, 122)]      # warm patch, car


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, file=sys.stderr)


def en(lat, lon):
    """East, north metres from home (equirectangular; exact enough over 150 m)."""
    return ((lon - HOME[1]) * 111320 * math.cos(math.radians(HOME[0])), (lat - HOME[0]) * 111320)


work = tempfile.mkdtemp(prefix="kernel_vision_")
shutil.copy(os.path.join(src, "tests/kernel/data/vision_scene.json"), os.path.join(work, "scene.json"))
vehicle = os.path.join(src, "examples/vehicles/quadrotor.json")


def config(name, vision):
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write('{\n  "vehicle": %s,\n  "home": [%r, %r],\n  "speed": 5,\n  "processes": true,\n'
                '  "server": {"port": 0, "token": "k"},\n  "vision": %s\n}\n'
                % (json.dumps(vehicle), HOME[0], HOME[1], json.dumps(vision)))
    return path


# Bad input: exit 2, the kernel config's file and line (7: "vision"), the scene's own message.
with open(os.path.join(work, "bad_scene.json"), "w") as f:
    f.write('{"origin": [58.395, 15.578, 0], "objects": [{"kind": "person", "e_m": "north"}]}')
for name, scene, want in [("missing.json", "nowhere.json", "cannot read the scene file"),
                          ("malformed.json", "bad_scene.json", "bad_scene.json")]:
    path = config(name, {"scene": scene})
    r = subprocess.run([kestrel, "kernel", "run", "--config", path], capture_output=True, text=True, timeout=30)
    check(r.returncode == 2, f"{name}: exit {r.returncode}, stderr {r.stderr!r}")
    check(f"{path}:7: 'vision.scene': " in r.stderr and want in r.stderr, f"{name}: message {r.stderr!r}")
    check(r.stdout == "", f"{name}: nothing started: {r.stdout!r}")

path = config("k.json", {"scene": "scene.json", "camera": {"width_px": 320, "height_px": 256, "hfov_deg": 50},
                         "rate_hz": 5, "geojson": "bodies.geojson"})
run = KernelRun(kestrel, path)
p, seen, wait_for = run.proc, run.seen, run.wait_for


started = wait_for(lambda m: m.get("kernel") == "started", 10)
listening = wait_for(lambda m: m.get("node") == "deliberative" and "port" in m, 10)
check(started is not None and set(started["pids"]) == {"flight", "deliberative", "vision"}, f"three processes: {seen}")
if listening is None:
    p.kill()
    sys.exit(1)
wait_for(lambda m: m.get("event") == "link.flight_up" and m.get("node") == "vision", 10)
c = FlightClient(listening["port"], "k")
for cmd, timeout in [({"cmd": "takeoff", "alt_m": 20}, 40),
                     ({"cmd": "goto", "lat": HOME[0] + 140 / 111320, "lon": HOME[1], "alt_m": 20, "speed_mps": 5}, 60),
                     ({"cmd": "land"}, 40)]:
    i = c.send(cmd)
    check(c.wait(i, timeout=timeout) == "done", f"{cmd['cmd']}: {c.status.get(i)}")
written = wait_for(lambda m: m.get("node") == "vision" and m.get("event") == "map_written", 10)
p.send_signal(signal.SIGTERM)
p.wait(timeout=20)
check(p.returncode == 0, f"kernel run exit status {p.returncode}")
run.drain()

bodies = [m["body"] for m in seen if m.get("node") == "deliberative" and m.get("event") == "vision.body_confirmed"]
for person in PEOPLE:
    near = [b for b in bodies if math.dist(en(b["lat"], b["lon"]), person) < 3]
    check(len(near) == 1, f"person at {person}: confirmed {len(near)} times in {bodies}")
    for b in near:
        print(f"person at {person}: confirmed {math.dist(en(b['lat'], b['lon']), person):.2f} m from it, certainty {b['certainty']:.2f}")
check(len(bodies) == len(PEOPLE), f"{len(bodies)} bodies confirmed, {len(PEOPLE)} people")
charts = [m for m in seen if m.get("node") == "vision" and "chart" in m]
check(len(charts) == len(bodies) and all(m["states"] == ["scanning"] for m in charts), f"the chart's logs: {charts}")
check(written is not None, "the vision node wrote the map when the scan stopped")
try:
    with open(os.path.join(work, "bodies.geojson")) as f:
        g = json.load(f)
    points = [ft for ft in g["features"] if ft["properties"]["is_body"]]
    check(len(points) == 3 and all(ft["geometry"]["type"] == "Point" for ft in points), f"GeoJSON bodies: {points}")
    for ft in points:
        lon, lat = ft["geometry"]["coordinates"]
        check(all(math.dist(en(lat, lon), o) > 5 for o in NOT_BODIES), f"a body at the patch or the car: {ft}")
except (OSError, ValueError, KeyError) as e:
    check(False, f"GeoJSON map: {e}")
shutil.rmtree(work, ignore_errors=True)
print(f"{'0 failed' if not failures else str(len(failures)) + ' failed'}")
sys.exit(1 if failures else 0)
