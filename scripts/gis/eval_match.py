#!/usr/bin/env python3
"""Scores MATCHED.csv (kestrel gis match) against truth.csv (fcd_to_tracks.py), row by row.

Right = same road id and same direction. Rows inside SUMO junctions are scored separately
(there the vehicle is between two roads; right = the road it came from or the one it goes to).
"""
import csv
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: eval_match.py MATCHED.csv TRUTH.csv")
    with open(sys.argv[1]) as f:
        m = list(csv.DictReader(f))
    with open(sys.argv[2]) as f:
        t = list(csv.DictReader(f))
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
        road_only += a["road_id"] == b["road_id"]
        off += a["road_id"] == ""
    print(f"positions on roads: {n}; right road+direction: {right} ({100.0 * right / max(n, 1):.2f}%); "
          f"right road: {100.0 * road_only / max(n, 1):.2f}%; off-road: {off}")
    print(f"positions in junctions: {nj}; right (incoming or outgoing road+direction): "
          f"{100.0 * right_j / max(nj, 1):.2f}%")
    print(f"all positions: {n + nj}; right: {100.0 * (right + right_j) / max(n + nj, 1):.2f}%")


if __name__ == "__main__":
    main()
