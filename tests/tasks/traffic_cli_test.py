#!/usr/bin/env python3
"""`kestrel mission traffic` end to end through the CLI (issue 16's contract) on a small SUMO scene made
at test time (scripts/traffic/mission_scene.py: a crossing, 40 s, seed 11, a 100 m x 100 m area: one UAV,
and the follower for the chart's follow).

1. The run writes every output: tracks.csv (t,track_id,lat,lon, times non-decreasing), positions.csv with
   positive covariances, events.jsonl (each line the `kestrel traffic` contract: "type", a car parameter
   {"car", "tracks"}), event_latency.csv (every latency <= 1 s), telemetry.jsonl, trace.jsonl, scene.png
   (a PNG), summary.json (geolocation RMS <= 2 m against the simulation's truth, every vehicle inside the
   area tracked most of the time) and the tracks map.
2. The tracks feed `kestrel traffic` as they are (the format the reasoning reads) and give events.
3. Bad input exits 2 naming the file and line (an FCD written without --fcd-output.geo), and a chart
   that does not load exits 2.

usage: traffic_cli_test.py KESTREL_BINARY SOURCE_DIR
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900, **kw)


def main():
    kestrel, src = sys.argv[1], sys.argv[2]
    if not shutil.which("sumo") or not shutil.which("netconvert"):
        print("SKIP: SUMO (Debian package sumo) is not installed")
        sys.exit(77)
    tmp = tempfile.mkdtemp(prefix="kestrel-traffic-")
    scene, out = os.path.join(tmp, "scene"), os.path.join(tmp, "run")
    r = run(["/usr/bin/python3", os.path.join(src, "scripts/traffic/mission_scene.py"), scene, "--seed", "11",
             "--duration", "40", "--area-half-m", "50"])
    if r.returncode != 0:
        fail("mission_scene.py: " + r.stderr)
    r = run([kestrel, "mission", "traffic", "--roads", os.path.join(scene, "roads.geojson"), "--fcd",
             os.path.join(scene, "fcd.xml"), "--area", os.path.join(scene, "area.geojson"), "--out", out])
    if r.returncode != 0:
        fail("mission traffic exited %d: %s %s" % (r.returncode, r.stdout, r.stderr))
    names = set(os.listdir(out))
    want = {"tracks.csv", "positions.csv", "events.jsonl", "event_latency.csv", "telemetry.jsonl", "trace.jsonl",
            "scene.png", "summary.json", "tracks_map.csv", "events.geojson"}
    if want - names:
        fail("missing outputs: %s" % sorted(want - names))
    if any(n.endswith(".partial") for n in names):
        fail("partial files left: %s" % sorted(names))
    with open(os.path.join(out, "tracks.csv")) as f:
        rows = list(csv.DictReader(f))
    if not rows or list(rows[0].keys()) != ["t", "track_id", "lat", "lon"]:
        fail("tracks.csv header or rows: %s" % (rows[:1],))
    ts = [float(x["t"]) for x in rows]
    if ts != sorted(ts):
        fail("tracks.csv not in time order")
    with open(os.path.join(out, "positions.csv")) as f:
        for p in csv.DictReader(f):
            if not (float(p["cov_nn_m2"]) > 0 and float(p["cov_ee_m2"]) > 0):
                fail("non-positive covariance: %s" % p)
    events = [json.loads(x) for x in open(os.path.join(out, "events.jsonl")) if x.strip()]
    if not events:
        fail("no events")
    for e in events:
        cars = [v for v in e.values() if isinstance(v, dict) and "car" in v and "tracks" in v]
        if "type" not in e or not cars:
            fail("event not in the contract: %s" % e)
    # Where each happened (traffic::event_place, as `kestrel traffic` says it): on the watched ground,
    # within 150 m of the area's centre (the area is 100 m x 100 m; a car may be just outside it).
    ring = json.load(open(os.path.join(scene, "area.geojson")))
    ring = ring.get("features", [ring])[0].get("geometry", ring) if "features" in ring else ring.get("geometry", ring)
    pts = ring["coordinates"][0]
    clat, clon = sum(p[1] for p in pts) / len(pts), sum(p[0] for p in pts) / len(pts)
    for e in events:
        if not (isinstance(e.get("lat"), float) and isinstance(e.get("lon"), float)):
            fail("event without lat/lon: %s" % e)
        dn, de = (e["lat"] - clat) * 111320.0, (e["lon"] - clon) * 111320.0 * math.cos(math.radians(clat))
        if math.hypot(dn, de) > 150:
            fail("event %.0f m from the area's centre: %s" % (math.hypot(dn, de), e))
    gj = json.load(open(os.path.join(out, "events.geojson")))
    feats = gj.get("features", [])
    if gj.get("type") != "FeatureCollection" or len(feats) != len(events):
        fail("events.geojson: %d features for %d events" % (len(feats), len(events)))
    for f, e in zip(feats, events):
        if f["geometry"] != {"type": "Point", "coordinates": [e["lon"], e["lat"]]} or f["properties"]["type"] != e["type"]:
            fail("events.geojson feature %s is not the event %s" % (f, e))
    with open(os.path.join(out, "event_latency.csv")) as f:
        lat = [float(x["latency_s"]) for x in csv.DictReader(f)]
    if len(lat) != len(events) or max(lat) > 1.0:
        fail("latencies: %s" % lat)
    if open(os.path.join(out, "scene.png"), "rb").read(8) != b"\x89PNG\r\n\x1a\n":
        fail("scene.png is not a PNG")
    summary = json.load(open(os.path.join(out, "summary.json")))
    t = summary["truth"]
    grid = [u for u in summary["uavs"] if not u["follower"]]
    if len(grid) != 1 or len(summary["uavs"]) != 2 or not summary["uavs"][-1]["follower"] or \
            not (0 < t["rms_m"] <= 2.0) or t["seen_fraction"] < 0.8:
        fail("summary: %s" % json.dumps(summary))
    if summary["tracker"]["started"] < 3:
        fail("too few tracks: %s" % summary["tracker"])
    tele = [json.loads(x) for x in open(os.path.join(out, "telemetry.jsonl"))]
    if len(tele) < 30 or "chart" not in tele[0] or tele[0]["uavs"][0]["tilt_deg"] != 90:
        fail("telemetry: %s" % tele[:1])
    # 2. The tracks as `kestrel traffic` reads them.
    r = run([kestrel, "traffic", "--roads", os.path.join(scene, "roads.geojson"), "--tracks", os.path.join(out, "tracks.csv")])
    if r.returncode != 0 or '"type":' not in r.stdout:
        fail("kestrel traffic on the tracks: %d %s %s" % (r.returncode, r.stdout[-300:], r.stderr[-300:]))
    # 3. Bad input.
    bad = os.path.join(tmp, "bad_fcd.xml")
    with open(bad, "w") as f:
        f.write('<fcd-export>\n<timestep time="0.00">\n<vehicle id="a" x="1500.00" y="20.00" angle="90" speed="3"/>\n'
                '</timestep>\n</fcd-export>\n')
    r = run([kestrel, "mission", "traffic", "--roads", os.path.join(scene, "roads.geojson"), "--fcd", bad, "--area",
             os.path.join(scene, "area.geojson"), "--out", os.path.join(tmp, "bad")])
    if r.returncode != 2 or "bad_fcd.xml:3" not in r.stderr or "--fcd-output.geo true" not in r.stderr:
        fail("bad FCD: %d %s" % (r.returncode, r.stderr))
    if os.path.exists(os.path.join(tmp, "bad")):
        fail("bad input left an output folder")
    chart = os.path.join(tmp, "bad.scxml")
    with open(chart, "w") as f:
        f.write("<scxml xmlns='http://www.w3.org/2005/07/scxml' version='1.0' initial='nowhere'/>\n")
    r = run([kestrel, "mission", "traffic", "--roads", os.path.join(scene, "roads.geojson"), "--fcd",
             os.path.join(scene, "fcd.xml"), "--area", os.path.join(scene, "area.geojson"), "--out",
             os.path.join(tmp, "bad2"), "--chart", chart, "--end", "1"])
    if r.returncode != 2 or "bad.scxml" not in r.stderr:
        fail("bad chart: %d %s" % (r.returncode, r.stderr))
    shutil.rmtree(tmp)
    print("ok: %d tracked positions, %d events, RMS %.2f m" % (len(rows), len(events), t["rms_m"]))


if __name__ == "__main__":
    main()
