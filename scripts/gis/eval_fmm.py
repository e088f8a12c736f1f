#!/usr/bin/env python3
"""Agreement of MATCHED.csv (kestrel gis match on FMM's trips) with FMM's published mr.txt:
per GPS point, is our road_id FMM's opath edge?   usage: eval_fmm.py MATCHED.csv mr.txt [MIN_PERCENT]"""
import csv
import sys

m = list(csv.DictReader(open(sys.argv[1])))
fmm = {}
with open(sys.argv[2]) as f:
    next(f)
    for line in f:
        tid, opath = line.split(";")[:2]
        fmm[tid] = opath.split(",")
by_track = {}
for r in m:
    by_track.setdefault(r["track_id"], []).append(r["road_id"])
n = agree = 0
for tid, ours in by_track.items():
    theirs = fmm.get(tid, [])
    for k, rid in enumerate(ours):
        n += 1
        ok = k < len(theirs) and theirs[k] == rid
        agree += ok
        print(f"trip {tid} point {k}: kestrel {rid or '-'} fmm {theirs[k] if k < len(theirs) else '-'} {'' if ok else 'DIFF'}")
print(f"agreement: {agree}/{n} points ({100.0 * agree / max(n, 1):.1f}%)")
if len(sys.argv) > 3 and 100.0 * agree / max(n, 1) < float(sys.argv[3]):
    sys.exit(f"FAIL: agreement below {sys.argv[3]}%")
