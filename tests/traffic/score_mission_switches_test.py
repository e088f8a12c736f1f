#!/usr/bin/env python3
"""scripts/traffic/score_mission.py --switches on a made-up run: car A tracked by track 1, then by a new
track 2 (a restart); cars A and B exchanging tracks 2 and 3 (an exchange each); a position farther than
4 m from every car is no switch. Exit 0 when the listed switches are exactly those."""
import json
import os
import subprocess
import sys
import tempfile

root = sys.argv[1]
M = 111132.0  # metres per degree of latitude (the scorer's)
LAT0, LON0 = 58.4108, 15.6214


def ll(e, n):
    import math
    return LAT0 + n / M, LON0 + e / (M * math.cos(math.radians(LAT0)))


with tempfile.TemporaryDirectory() as d:
    scene, run = os.path.join(d, "scene"), os.path.join(d, "run")
    os.makedirs(scene)
    os.makedirs(run)
    # Two cars driving east (angle 90), A on n = 0, B on n = 20; front bumper 2.25 m ahead of the centre.
    steps = []
    for k in range(10):
        t = 0.1 * k
        cars = [("A", 1.0 * k, 0.0), ("B", 1.0 * k, 20.0)]
        vs = "".join(f'<vehicle id="{v}" x="{ll(e + 2.25, n)[1]:.9f}" y="{ll(e + 2.25, n)[0]:.9f}" angle="90" speed="10"/>'
                     for v, e, n in cars)
        steps.append(f'<timestep time="{t:.2f}">{vs}</timestep>')
    open(os.path.join(scene, "fcd.xml"), "w").write("<fcd-export>" + "".join(steps) + "</fcd-export>\n")
    sq = [ll(-50, -50), ll(50, -50), ll(50, 50), ll(-50, 50), ll(-50, -50)]
    json.dump({"type": "Polygon", "coordinates": [[[lon, lat] for lat, lon in sq]]}, open(os.path.join(scene, "area.geojson"), "w"))
    open(os.path.join(scene, "truth.jsonl"), "w").write("")
    # (t, track, east, north): A by 1, then 2 (a restart at 0.1: track 2 is new); at 0.8 tracks 2 and 3
    # exchange cars (both older than 0.5 s: exchanges); at 0.9 track 9 is 10 m from every car.
    pts = [(0.0, 1, 0, 0), (0.0, 3, 0, 20)]
    for k in range(1, 8):
        pts += [(0.1 * k, 2, k, 0.3), (0.1 * k, 3, k, 20)]
    pts += [(0.8, 3, 8, 0), (0.8, 2, 8, 20), (0.9, 9, 9, 10)]
    with open(os.path.join(run, "positions.csv"), "w") as f:
        f.write("t,track_id,lat,lon,cov_nn_m2,cov_ne_m2,cov_ee_m2,view,colour\n")
        for t, tr, e, n in pts:
            lat, lon = ll(e, n)
            f.write(f"{t:.3f},{tr},{lat:.9f},{lon:.9f},0.2,0,0.2,0,1\n")
    open(os.path.join(run, "events.jsonl"), "w").write("")
    open(os.path.join(run, "tracks_map.csv"), "w").write("track_id,vehicle\n1,A\n2,A\n3,B\n")
    json.dump({"mission_s": 0.9, "latency_s": {}, "truth": {}}, open(os.path.join(run, "summary.json"), "w"))
    r = subprocess.run([sys.executable, os.path.join(root, "scripts/traffic/score_mission.py"), "--scene", scene, "--run", run,
                        "--switches", "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout, r.stderr)
        sys.exit(1)
    got = [(s["t"], s["vehicle"], s["kind"], s["old"], s["new"]) for s in json.loads(r.stdout)["switches"]]
    want = [(0.1, "A", "restart", "1", "2"), (0.8, "A", "exchange", "2", "3"), (0.8, "B", "exchange", "3", "2")]
    if got != want:
        print("switches:", got, "expected:", want)
        sys.exit(1)
print("ok")
