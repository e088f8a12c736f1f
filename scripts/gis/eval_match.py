#!/usr/bin/env python3
"""Scores MATCHED.csv (kestrel gis match) against truth.csv (fcd_to_tracks.py), row by row.

Right = same road id and same direction. Rows inside SUMO junctions are scored separately
(there the vehicle is between two roads; right = the road it came from or the one it goes to).
With --network NET.geojson (kestrel gis export) a second, junction-tolerant figure is printed:
a wrong row also counts when the matched road shares a vertex with the true road and the true
position is within --tolerance-m of that vertex (SUMO draws junction areas and absorbs very short
OSM ways into them, so near a junction the SUMO edge and the OSM way disagree by metres).

usage: eval_match.py MATCHED.csv TRUTH.csv [--network NET.geojson] [--tolerance-m 10]
"""
import argparse
import csv
import json
import math
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("matched")
    ap.add_argument("truth")
    ap.add_argument("--network")
    ap.add_argument("--tolerance-m", type=float, default=10.0)
    ap.add_argument("--min-percent", type=float, help="exit 1 when right road+direction on roads is below this")
    ap.add_argument("--min-tolerant-percent", type=float, help="exit 1 when the junction-tolerant figure is below this")
    args = ap.parse_args()
    with open(args.matched) as f:
        m = list(csv.DictReader(f))
    with open(args.truth) as f:
        t = list(csv.DictReader(f))
    verts = {}
    if args.network:
        for feat in json.load(open(args.network))["features"]:
            if feat["geometry"]["type"] == "LineString":
                verts[str(feat["properties"]["id"])] = {(round(x, 7), round(y, 7)) for x, y in feat["geometry"]["coordinates"]}

    def near_shared_vertex(a, b, lat, lon):
        if a == b:  # same road, wrong direction: never excused
            return False
        shared = verts.get(a, set()) & verts.get(b, set())
        k = 111320.0 * math.cos(math.radians(lat))
        return any(math.hypot((x - lon) * k, (y - lat) * 111320.0) <= args.tolerance_m for x, y in shared)
    tolerant = 0
    if len(m) != len(t):
        sys.exit(f"row counts differ: {len(m)} matched vs {len(t)} truth")
    # next normal road per track (for junction rows)
    nxt = [None] * len(t)
    upcoming = {}
    for i in range(len(t) - 1, -1, -1):
        r = t[i]
        if r["junction"] == "0":
            upcoming[r["track_id"]] = (r["road_id"], r["direction"])
        nxt[i] = upcoming.get(r["track_id"])
    n = right = road_only = off = 0
    nj = right_j = 0
    for i, (a, b) in enumerate(zip(m, t)):
        got = (a["road_id"], a["direction"])
        want = (b["road_id"], b["direction"])
        if b["junction"] == "1":
            nj += 1
            right_j += got == want or got == nxt[i]
            continue
        n += 1
        right += got == want
        if verts and (got == want or near_shared_vertex(got[0], want[0], float(b["true_lat"]), float(b["true_lon"]))):
            tolerant += 1
        road_only += a["road_id"] == b["road_id"]
        off += a["road_id"] == ""
    print(f"positions on roads: {n}; right road+direction: {right} ({100.0 * right / max(n, 1):.2f}%); "
          f"right road: {100.0 * road_only / max(n, 1):.2f}%; off-road: {off}")
    print(f"positions in junctions: {nj}; right (incoming or outgoing road+direction): "
          f"{100.0 * right_j / max(nj, 1):.2f}%")
    print(f"all positions: {n + nj}; right: {100.0 * (right + right_j) / max(n + nj, 1):.2f}%")
    if verts:
        print(f"positions on roads, junction-tolerant ({args.tolerance_m:g} m): {100.0 * tolerant / max(n, 1):.2f}%")
    if args.min_percent is not None and 100.0 * right / max(n, 1) < args.min_percent:
        sys.exit(f"FAIL: right road+direction below {args.min_percent}%")
    if args.min_tolerant_percent is not None and 100.0 * tolerant / max(n, 1) < args.min_tolerant_percent:
        sys.exit(f"FAIL: junction-tolerant figure below {args.min_tolerant_percent}%")


if __name__ == "__main__":
    main()
