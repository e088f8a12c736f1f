#!/usr/bin/env python3
"""`kestrel mission run` as search and rescue, through the CLI (issue 15's contract).

1. No arguments (only --out): the built-in two-UAV scene. Every output is there and readable:
   summary.json (the contract's fields and the one-UAV mission's), saliency.geojson Points with
   certainty / is_body / first_seen_t / uav, KML that parses, telemetry per UAV with a UTC column
   from the injected start, a trace per UAV holding the sar.body_confirmed events, report.png.
2. The contract: --plan (a shared survey sample) --scene (written here around its polygon) --uavs 2.
3. Bad input exits 2 naming the file and the item, and flies nothing (no output folder): a pad
   outside the plan's fence, more UAVs than pads, NaN coordinates, an unknown key, an unknown kind.

usage: sar_cli_test.py KESTREL_BINARY SOURCE_DIR
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


def check_default(kestrel, out):
    r = run([kestrel, "mission", "run", "--out", out, "--utc-start", "2026-06-01T10:00:00Z"])
    if r.returncode != 0:
        fail("default run exited %d: %s %s" % (r.returncode, r.stdout, r.stderr))
    if "search and rescue complete: 2 UAVs" not in r.stdout:
        fail("no completion line: " + r.stdout)
    names = set(os.listdir(out))
    want = {"summary.json", "saliency.geojson", "saliency.kml", "paths.geojson", "paths.kml", "report.png",
            "scene.json", "events.jsonl", "trace_uav0.jsonl", "trace_uav1.jsonl", "telemetry_uav0.csv",
            "telemetry_uav1.csv"}
    if not want <= names or "INCOMPLETE" in names:
        fail("outputs: %s" % sorted(names))
    s = json.load(open(os.path.join(out, "summary.json")))
    for k in ("complete", "area", "landed", "finished", "coverage", "flight_time_s", "path_length_m",
              "monitor_violations", "bodies_found", "coverage_pct", "uavs", "separation"):
        if k not in s:
            fail("summary.json lacks " + k)
    if len(s["uavs"]) != 2:
        fail("uavs: %s" % s["uavs"])
    for u in s["uavs"]:
        for k in ("id", "landed", "landing_error_m", "flight_s", "path_m"):
            if k not in u:
                fail("uavs[] lacks " + k)
        if not u["landed"] or u["landing_error_m"] > 0.5 or u["flight_s"] <= 0 or u["path_m"] <= 0:
            fail("uav %s" % u)
    if s["separation"]["min_m"] < 10 or s["separation"]["violation_ticks"] != 0:
        fail("separation %s" % s["separation"])
    if s["coverage_pct"] < 99.9 or s["bodies_found"] < 10:
        fail("coverage %s, bodies %s" % (s["coverage_pct"], s["bodies_found"]))
    geo = json.load(open(os.path.join(out, "saliency.geojson")))
    bodies = 0
    for f in geo["features"]:
        if f["geometry"]["type"] != "Point":
            fail("a saliency feature is not a Point")
        p = f["properties"]
        for k in ("certainty", "is_body", "first_seen_t", "uav"):
            if k not in p:
                fail("saliency property %s missing: %s" % (k, p))
        bodies += p["is_body"]
    if bodies != s["bodies_found"] + s["false_positives"]:
        fail("map bodies %d vs summary %s + %s" % (bodies, s["bodies_found"], s["false_positives"]))
    for kml in ("saliency.kml", "paths.kml"):
        root = ET.parse(os.path.join(out, kml)).getroot()
        if not root.tag.endswith("kml") or not list(root.iter("{http://www.opengis.net/kml/2.2}Placemark")):
            fail(kml + " has no placemarks")
    raised = 0
    for i in (0, 1):
        rows = open(os.path.join(out, "telemetry_uav%d.csv" % i)).read().splitlines()
        if rows[0] != "t,utc,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground":
            fail("telemetry header " + rows[0])
        if not rows[1].startswith("0.00,2026-06-01T10:00:00.000Z,"):
            fail("first telemetry row " + rows[1])
        t_last = float(rows[-1].split(",")[0])
        utc_last = rows[-1].split(",")[1]
        mins, secs = divmod(t_last, 60)
        if not utc_last.startswith("2026-06-01T10:%02d:" % mins):
            fail("utc %s for t %s" % (utc_last, t_last))
        trace = [json.loads(line) for line in open(os.path.join(out, "trace_uav%d.jsonl" % i))]
        raised += sum(1 for rec in trace if rec.get("event") == "sar.body_confirmed")
        if not trace[-1].get("finished"):
            fail("trace %d does not end in the final state" % i)
    events = [json.loads(line) for line in open(os.path.join(out, "events.jsonl"))]
    if raised != sum(1 for e in events if e["event"] == "body_confirmed") or raised < 10:
        fail("chart events %d, map events %d" % (raised, len(events)))
    if open(os.path.join(out, "report.png"), "rb").read(8) != b"\x89PNG\r\n\x1a\n":
        fail("report.png is not a PNG")


def scene_around(plan_file):
    """A scene for the survey sample: 4 bodies, a car, a warm patch, two pads 40 m south."""
    plan = json.load(open(plan_file))
    poly = [it for it in plan["mission"]["items"] if it.get("complexItemType") == "survey"][0]["polygon"]
    lat0 = sum(p[0] for p in poly) / len(poly)
    lon0 = sum(p[1] for p in poly) / len(poly)
    m_lat, m_lon = 1 / 111320.0, 1 / (111320.0 * math.cos(math.radians(lat0)))
    south = min(p[0] for p in poly)

    def at(e, n):
        return {"lat": lat0 + n * m_lat, "lon": lon0 + e * m_lon}

    return {
        "origin": {"lat": lat0, "lon": lon0, "alt_m": 0},
        "bodies": [dict(at(-8, -10), heading_deg=20, kind="person", temperature_c=34, pose="lying"),
                   dict(at(9, 12), heading_deg=100, kind="person", temperature_c=33, pose="lying"),
                   dict(at(-6, 14), heading_deg=0, kind="dummy", temperature_c=30, pose="lying"),
                   dict(at(10, -14), heading_deg=70, kind="person", temperature_c=34, pose="lying")],
        "distractors": [dict(at(0, 0), kind="car", heading_deg=45, size_m=[4.5, 1.8], temperature_c=70),
                        dict(at(-12, 2), kind="warm_patch", heading_deg=0, size_m=[2, 2], temperature_c=33)],
        "pads": [{"uav": 0, "lat": south - 40 * m_lat, "lon": lon0 - 15 * m_lon, "marker_id": 0, "size_m": 2},
                 {"uav": 1, "lat": south - 40 * m_lat, "lon": lon0 + 15 * m_lon, "marker_id": 1, "size_m": 2}],
        "ground": {"texture": "grass", "seed": 4},
        "wind": {"speed_mps": 2, "dir_deg": 250},
        "noise": "thesis",
    }


def check_contract(kestrel, plans, tmp):
    plan = os.path.join(plans, "mavsdk_qgroundcontrol_sample_with_survey.plan")
    scene = os.path.join(tmp, "scene.json")
    json.dump(scene_around(plan), open(scene, "w"), indent=1)
    out = os.path.join(tmp, "contract")
    r = run([kestrel, "mission", "run", "--plan", plan, "--scene", scene, "--uavs", "2", "--out", out])
    if r.returncode != 0:
        fail("contract run exited %d: %s %s" % (r.returncode, r.stdout, r.stderr))
    s = json.load(open(os.path.join(out, "summary.json")))
    if [u["id"] for u in s["uavs"]] != [0, 1] or not all(u["landed"] for u in s["uavs"]):
        fail("contract uavs %s" % s["uavs"])
    if s["coverage_pct"] < 99.9 or s["bodies_found"] != 4 or s["false_positives"] != 0:
        fail("contract: coverage %s, %s bodies, %s false" % (s["coverage_pct"], s["bodies_found"], s["false_positives"]))
    return scene, plan


def check_refusals(kestrel, tmp, scene, plan):
    base = json.load(open(scene))
    cases = []

    def bad(name, text, args, want):
        path = os.path.join(tmp, name)
        open(path, "w").write(text)
        cases.append((name, args(path), want))

    fenced = json.load(open(plan))
    poly = [it for it in fenced["mission"]["items"] if it.get("complexItemType") == "survey"][0]["polygon"]
    # A fence round the survey, its planned home and path (100 m and more around), but ending 17 m
    # south of the survey: not round the pads, 40 m south of it.
    home = fenced["mission"]["plannedHomePosition"]
    lats = [p[0] for p in poly] + [home[0]]
    lons = [p[1] for p in poly] + [home[1]]
    box = [[max(lats) + 1.5e-3, min(lons) - 1.5e-3], [max(lats) + 1.5e-3, max(lons) + 1.5e-3],
           [min(lats) - 1.5e-4, max(lons) + 1.5e-3], [min(lats) - 1.5e-4, min(lons) - 1.5e-3]]
    fenced["geoFence"]["polygons"] = [{"inclusion": True, "polygon": box, "version": 1}]
    fenced_plan = os.path.join(tmp, "fenced.plan")
    json.dump(fenced, open(fenced_plan, "w"))
    cases.append(("pad outside fence", [kestrel, "mission", "run", "--plan", fenced_plan, "--scene", scene],
                  "scene.json: pads[uav 0]: expected the pad inside the plan's geofence"))
    cases.append(("more UAVs than pads", [kestrel, "mission", "run", "--scene", scene, "--uavs", "3"],
                  "scene.json: pads: 3 UAVs need 3 pads"))
    text = json.dumps(base, indent=1)
    bad("nan.json", text.replace('"lat": %r' % base["bodies"][1]["lat"], '"lat": NaN', 1),
        lambda p: [kestrel, "mission", "run", "--scene", p], "nan.json:")
    unknown_key = json.loads(text)
    unknown_key["bodies"][2]["colour"] = "red"
    bad("key.json", json.dumps(unknown_key), lambda p: [kestrel, "mission", "run", "--scene", p],
        "key.json: bodies[2]: unknown key \"colour\"")
    unknown_kind = json.loads(text)
    unknown_kind["distractors"][0]["kind"] = "tractor"
    bad("kind.json", json.dumps(unknown_kind), lambda p: [kestrel, "mission", "run", "--scene", p],
        "kind.json: distractors[0].kind: expected one of car|warm_patch")
    for name, cmd, want in cases:
        out = os.path.join(tmp, "refused-" + name.replace(" ", "_"))
        r = run(cmd + ["--out", out])
        if r.returncode != 2:
            fail("%s: exit %d (%s)" % (name, r.returncode, r.stderr))
        if want not in r.stderr:
            fail("%s: message %r lacks %r" % (name, r.stderr, want))
        if os.path.exists(out):
            fail("%s: an output folder was made: something was flown" % name)


def main():
    kestrel, src = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as tmp:
        check_default(kestrel, os.path.join(tmp, "default"))
        scene, plan = check_contract(kestrel, os.path.join(src, "..", "shared", "data", "plans"), tmp)
        check_refusals(kestrel, tmp, scene, plan)
    print("ok: default, contract and refusals")


if __name__ == "__main__":
    main()
