#!/usr/bin/env python3
"""Score a `kestrel mission traffic` run against SUMO's truth for the watched area (issue 16).

  score_mission.py --scene SCENE_DIR --run RUN_DIR [--tolerance 2] [--json]

SCENE_DIR: from mission_scene.py (truth.jsonl, fcd.xml, area.geojson); RUN_DIR: the mission's output
(events.jsonl, tracks_map.csv, summary.json). The matching is score.py's (same cars, ids and times within
the tolerance, one-to-one). Recall counts the true events of the watched area: every car of the event
inside the area polygon at each of the event's times (t, or t_start and t_end), and the event within the
run's simulated span; precision counts every predicted event against all true events (an event the UAVs
saw just outside the area is not false). Prints per type P, R, F1 and the run's tracker figures.

--switches lists the tracker's identity switches as summary.json counts them (every tracked position is
the nearest vehicle's within 4 m; a vehicle's track id changing is a switch), each with the old track's
last position and view and the new track's first, and a kind: `restart` (the new track began within 0.5 s:
the car was lost and started again under a new id), `exchange` (the new track was another car's before)."""
import argparse
import csv
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import score  # noqa: E402

CAR_FIELDS = ("car", "overtaker", "overtaken")


def inside(poly, x, y):
    inn = False
    for i in range(len(poly)):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % len(poly)]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inn = not inn
    return inn


def fcd_rows(fcd_path):
    """(round(t, 1), vehicle, lon, lat, angle) of every vehicle of every step."""
    t = None
    for ev, el in ET.iterparse(fcd_path, events=("start", "end")):
        if ev == "start" and el.tag == "timestep":
            t = round(float(el.get("time")), 1)
        elif ev == "end" and el.tag == "vehicle":
            yield t, el.get("id"), float(el.get("x")), float(el.get("y")), float(el.get("angle"))
            el.clear()


def positions(fcd_path):
    """{(round(t, 1), vehicle): (lon, lat)} of every step."""
    return {(t, v): (lon, lat) for t, v, lon, lat, _ in fcd_rows(fcd_path)}


def centres(fcd_path):
    """{round(t, 1): [(vehicle, lat, lon)]}: the car centres (half a 4.5 m car behind the front bumper)."""
    out = {}
    for t, v, lon, lat, angle in fcd_rows(fcd_path):
        a = math.radians(angle)
        lat -= 2.25 * math.cos(a) / 111132.0
        lon -= 2.25 * math.sin(a) / (111132.0 * math.cos(math.radians(lat)))
        out.setdefault(t, []).append((v, lat, lon))
    return out


def switches(run, fcd_path, gate_m=4.0):
    """The identity switches of a run's positions.csv against the FCD, as the mission's scorer counts them."""
    cars = centres(fcd_path)
    rows = list(csv.DictReader(open(os.path.join(run, "positions.csv"))))
    first, last_of = {}, {}
    last_track, out = {}, []
    for r in rows:
        t, tr = round(float(r["t"]), 1), r["track_id"]
        lat, lon = float(r["lat"]), float(r["lon"])
        first.setdefault(tr, (t, r["view"]))
        best, best_d = None, gate_m
        for v, vlat, vlon in cars.get(t, []):
            d = math.hypot((vlat - lat) * 111132.0, (vlon - lon) * 111132.0 * math.cos(math.radians(lat)))
            if d < best_d:
                best, best_d = v, d
        if best is None:
            continue
        old = last_track.get(best)
        if old is not None and old != tr:
            ot, oview, ov = last_of[old]
            kind = "restart" if t - first[tr][0] <= 0.5 else "exchange"
            out.append({"t": t, "vehicle": best, "kind": kind, "old": old, "old_last_t": ot, "old_view": oview,
                        "old_last_vehicle": ov, "new": tr, "new_first_t": first[tr][0], "new_view": r["view"],
                        "lat": lat, "lon": lon, "error_m": round(best_d, 2)})
        last_track[best] = tr
        last_of[tr] = (t, r["view"], best)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--run", required=True)
    ap.add_argument("--tolerance", type=float, default=2.0)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--switches", action="store_true", help="list the identity switches")
    a = ap.parse_args()
    with open(os.path.join(a.scene, "area.geojson")) as f:
        g = json.load(f)
    geom = g["features"][0]["geometry"] if g.get("type") == "FeatureCollection" else g.get("geometry", g)
    poly = [tuple(p) for p in geom["coordinates"][0]]
    pos = positions(os.path.join(a.scene, "fcd.xml"))
    summary = json.load(open(os.path.join(a.run, "summary.json")))
    times = sorted({t for t, _ in pos})
    t0 = times[0]
    t1 = t0 + summary["mission_s"]
    truth = score.load_jsonl(os.path.join(a.scene, "truth.jsonl"))
    in_span = [e for e in truth if all(t0 <= t <= t1 for t in score.times(e))]

    def watched(e):
        for c in CAR_FIELDS:
            if c not in e:
                continue
            for t in score.times(e):
                p = pos.get((round(t, 1), e[c]))
                if p is None or not inside(poly, *p):
                    return False
        return True

    watched_truth = [e for e in in_span if watched(e)]
    events = score.load_jsonl(os.path.join(a.run, "events.jsonl"))
    with open(os.path.join(a.run, "tracks_map.csv")) as f:
        tv = {row["track_id"]: row["vehicle"] for row in csv.DictReader(f)}
    prec = score.score(truth, events, tv, a.tolerance)
    rec = score.score(watched_truth, events, tv, a.tolerance)
    res = {}
    for typ in score.KEYS:
        p, r = prec[typ]["precision"], rec[typ]["recall"]
        f1 = 2 * p * r / (p + r) if p + r else 0.0
        res[typ] = {"truth_watched": rec[typ]["truth"], "predicted": prec[typ]["predicted"],
                    "precision": round(p, 4), "recall": round(r, 4), "f1": round(f1, 4)}
    out = {"events": res, "latency_s": summary["latency_s"], "tracker": summary["truth"]}
    if a.switches:
        out["switches"] = switches(a.run, os.path.join(a.scene, "fcd.xml"))
    if a.json:
        print(json.dumps(out))
        return
    print(f"{'type':18} {'truth':>6} {'pred':>6} {'P':>7} {'R':>7} {'F1':>7}")
    for typ, r in res.items():
        print(f"{typ:18} {r['truth_watched']:6} {r['predicted']:6} {r['precision']:7.3f} {r['recall']:7.3f} {r['f1']:7.3f}")
    print("latency", json.dumps(summary["latency_s"]))
    print("tracker", json.dumps(summary["truth"]))
    for sw in out.get("switches", []):
        print("switch", json.dumps(sw))


if __name__ == "__main__":
    sys.exit(main())
